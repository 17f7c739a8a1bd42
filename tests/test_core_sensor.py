"""Sensor footprints: hand-computed answers, the strict-supercover occlusion rule, symmetry, and errors."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt import GridMap, InstanceError, Sensor, footprints
from sweepopt.sensor import ray_cells

from .strategies import grids


def grid_of(text: str) -> GridMap:
    rows = [r.strip() for r in text.strip().splitlines()]
    return GridMap(np.array([[ch == "#" for ch in r] for r in rows]))


def sensed(grid: GridMap, sensor: Sensor, cell) -> set[tuple[int, int]]:
    fp = footprints(grid, sensor).footprint(cell)
    return {divmod(int(k), grid.width) for k in fp}


def box(r0, r1, c0, c1):
    return {(r, c) for r in range(r0, r1 + 1) for c in range(c0, c1 + 1)}


OPEN5 = GridMap(np.zeros((5, 5), bool))


# -- known answers ---------------------------------------------------------------------------------
def test_square_footprints_on_open_ground():
    assert sensed(OPEN5, Sensor(0), (2, 2)) == {(2, 2)}
    assert sensed(OPEN5, Sensor(1), (2, 2)) == box(1, 3, 1, 3)
    assert sensed(OPEN5, Sensor(2), (2, 2)) == box(0, 4, 0, 4)
    assert sensed(OPEN5, Sensor(1), (0, 0)) == box(0, 1, 0, 1)  # clipped at the border


def test_disc_footprints_on_open_ground():
    assert sensed(OPEN5, Sensor(1, "disc"), (2, 2)) == {(2, 2), (1, 2), (3, 2), (2, 1), (2, 3)}
    r2 = sensed(OPEN5, Sensor(2, "disc"), (2, 2))
    assert len(r2) == 13
    assert r2 == {(r, c) for r in range(5) for c in range(5) if (r - 2) ** 2 + (c - 2) ** 2 <= 4}
    assert (0, 1) not in r2 and (1, 1) in r2


def test_occlusion_behind_a_wall():
    g = grid_of("""
        ..#..
        ..#..
        .....
    """)
    got = sensed(g, Sensor(4), (0, 0))
    # the wall hides everything right of it on rows 0-1; obstacles are never "sensed"
    assert (0, 2) not in got and (0, 3) not in got and (1, 4) not in got
    assert box(0, 1, 0, 1) <= got
    # row 2: the segment to (2, 3) crosses wall cell (1, 2) for t in [1/2, 3/4]; the one to (2, 2)
    # touches its corner (1.5, 1.5); the one to (2, 1) meets only free cells (1, 0) and (1, 1)
    assert (2, 3) not in got and (2, 2) not in got
    assert (2, 1) in got and (2, 0) in got
    assert got == {(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (2, 1)}  # (2, 4) is behind (1, 2) too
    assert sensed(g, Sensor(4, occlusion=False), (0, 0)) == {c for c in box(0, 2, 0, 4) if not g.obstacles[c]}


def test_corridor_behind_an_obstacle():
    g = grid_of("..#..")
    assert sensed(g, Sensor(3), (0, 0)) == {(0, 0), (0, 1)}
    assert sensed(g, Sensor(3), (0, 4)) == {(0, 3), (0, 4)}
    assert sensed(g, Sensor(3, occlusion=False), (0, 0)) == {(0, 0), (0, 1), (0, 3)}


@pytest.mark.parametrize("blocked, visible", [
    ((), True),
    (((0, 1),), False),   # the segment to the diagonal touches this cell's corner: hidden
    (((1, 0),), False),
    (((0, 1), (1, 0)), False),
])
def test_corner_touch_rule_for_the_diagonal_neighbour(blocked, visible):
    # DESIGN.md: a cell the segment only touches at a corner counts, so ONE orthogonal obstacle hides the
    # diagonal neighbour (and by symmetry the other way round)
    obs = np.zeros((2, 2), bool)
    for c in blocked:
        obs[c] = True
    g = GridMap(obs)
    assert ((1, 1) in sensed(g, Sensor(1), (0, 0))) is visible
    assert ((0, 0) in sensed(g, Sensor(1), (1, 1))) is visible


def test_corner_touch_at_distance():
    # segment (0,0)-(2,2) passes through the corner point (0.5, 0.5) of cell (0, 1), but not near (0, 2)
    obs = np.zeros((3, 3), bool)
    obs[0, 1] = True
    assert (2, 2) not in sensed(GridMap(obs), Sensor(2), (0, 0))
    obs = np.zeros((3, 3), bool)
    obs[0, 2] = True
    assert (2, 2) in sensed(GridMap(obs), Sensor(2), (0, 0))


def test_ray_cells_known_answers():
    assert ray_cells(0, 0) == []
    assert ray_cells(0, 1) == []
    assert ray_cells(1, 1) == [(0, 1), (1, 0)]
    assert ray_cells(0, -3) == [(0, -2), (0, -1)]
    # (2, 1): passes (0.5, 0.25), (1, 0.5) and (1.5, 0.75): cells (1, 0) and (1, 1) only
    assert ray_cells(2, 1) == [(1, 0), (1, 1)]
    assert ray_cells(1, 2) == [(0, 1), (1, 1)]
    # the main diagonal of length 2 touches five cells besides its ends
    assert ray_cells(2, 2) == [(0, 1), (1, 0), (1, 1), (1, 2), (2, 1)]
    # (3, 1) passes the corner point (1.5, 0.5) at t = 1/2: all four cells round it count
    assert ray_cells(3, 1) == [(1, 0), (1, 1), (2, 0), (2, 1)]


# -- an independent oracle: separating-axis test of the closed segment against each closed square --
def _meets(p, q, cell) -> bool:
    (r0, c0), (r1, c1) = p, q
    lo_r, hi_r = Fraction(2 * cell[0] - 1, 2), Fraction(2 * cell[0] + 1, 2)
    lo_c, hi_c = Fraction(2 * cell[1] - 1, 2), Fraction(2 * cell[1] + 1, 2)
    if max(r0, r1) < lo_r or min(r0, r1) > hi_r or max(c0, c1) < lo_c or min(c0, c1) > hi_c:
        return False
    side = [(r1 - r0) * (c - c0) - (c1 - c0) * (r - r0) for r in (lo_r, hi_r) for c in (lo_c, hi_c)]
    return not (all(s > 0 for s in side) or all(s < 0 for s in side))


def oracle(grid: GridMap, sensor: Sensor, p) -> set[tuple[int, int]]:
    out = set()
    R = sensor.range
    for r in range(max(0, p[0] - R), min(grid.height, p[0] + R + 1)):
        for c in range(max(0, p[1] - R), min(grid.width, p[1] + R + 1)):
            dr, dc = r - p[0], c - p[1]
            if grid.obstacles[r, c] or (sensor.shape == "disc" and dr * dr + dc * dc > R * R):
                continue
            if sensor.occlusion:
                lo_r, hi_r = min(p[0], r), max(p[0], r)
                lo_c, hi_c = min(p[1], c), max(p[1], c)
                if any(grid.obstacles[i, j] and (i, j) not in (p, (r, c)) and _meets(p, (r, c), (i, j))
                       for i in range(lo_r, hi_r + 1) for j in range(lo_c, hi_c + 1)):
                    continue
            out.add((r, c))
    return out


@given(st.integers(-4, 4), st.integers(-4, 4))
def test_ray_cells_match_separating_axis_oracle(dr, dc):
    want = sorted((i, j) for i in range(min(0, dr), max(0, dr) + 1) for j in range(min(0, dc), max(0, dc) + 1)
                  if (i, j) not in ((0, 0), (dr, dc)) and _meets((0, 0), (dr, dc), (i, j)))
    assert ray_cells(dr, dc) == want


@given(grids(max_side=9, max_density=0.4, connected=False), st.integers(0, 3), st.sampled_from(["square", "disc"]),
       st.booleans())
def test_footprints_match_oracle(grid, radius, shape, occlusion):
    sensor = Sensor(radius, shape, occlusion)
    for p in map(tuple, np.argwhere(grid.free)[::3]):
        assert sensed(grid, sensor, p) == oracle(grid, sensor, p)


# -- properties ------------------------------------------------------------------------------------
@settings(max_examples=120)
@given(grids(max_side=10, max_density=0.4, connected=False), st.integers(1, 3), st.sampled_from(["square", "disc"]))
def test_visibility_is_symmetric(grid, radius, shape):
    free = np.argwhere(grid.free)
    owner, target = footprints(grid, Sensor(radius, shape)).pairs(free)
    flat = free[:, 0] * grid.width + free[:, 1]
    index = {int(k): i for i, k in enumerate(flat)}
    vis = np.zeros((len(free), len(free)), bool)
    vis[owner, [index[int(t)] for t in target]] = True
    np.testing.assert_array_equal(vis, vis.T)
    assert vis.diagonal().all()  # a robot always senses its own cell


@given(grids(max_side=10, max_density=0.4, connected=False), st.integers(0, 3), st.sampled_from(["square", "disc"]))
def test_occlusion_off_sees_every_free_cell_in_range(grid, radius, shape):
    sensor = Sensor(radius, shape, occlusion=False)
    for p in map(tuple, np.argwhere(grid.free)[::2]):
        want = {(r, c) for r, c in map(tuple, np.argwhere(grid.free))
                if (max(abs(r - p[0]), abs(c - p[1])) <= radius if shape == "square"
                    else (r - p[0]) ** 2 + (c - p[1]) ** 2 <= radius ** 2)}
        assert sensed(grid, sensor, p) == want
        # occlusion only ever removes cells
        assert sensed(grid, Sensor(radius, shape, True), p) <= want


@given(grids(max_side=8, max_density=0.3), st.integers(0, 2), st.integers(0, 2**16))
def test_mask_counts_and_step_masks_agree(grid, radius, seed):
    rng = np.random.default_rng(seed)
    free = np.argwhere(grid.free)
    pos = free[rng.integers(0, len(free), size=(4, 3))]  # (T=4, N=3, 2)
    fp = footprints(grid, Sensor(radius))
    steps = fp.step_masks(pos)
    for t in range(4):
        np.testing.assert_array_equal(steps[t], fp.mask(pos[t]).ravel())
    counts = fp.counts(pos.reshape(-1, 2))
    np.testing.assert_array_equal(counts > 0, fp.mask(pos.reshape(-1, 2)))
    assert counts.sum() == sum(len(fp.footprint(tuple(map(int, p)))) for p in pos.reshape(-1, 2))


def test_footprints_are_cached_per_map_and_sensor():
    g = GridMap(np.zeros((3, 3), bool))
    assert footprints(g, Sensor(1)) is footprints(g, Sensor(1))
    assert footprints(g, Sensor(1)) is not footprints(g, Sensor(2))
    assert footprints(g, Sensor(1)) is not footprints(GridMap(np.zeros((3, 3), bool)), Sensor(1))


# -- errors ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, match", [
    ({"range": -1}, r"sensor.range must be >= 0, got -1"),
    ({"range": 1.5}, r"sensor.range must be an integer"),
    ({"range": True}, r"sensor.range must be an integer"),
    ({"shape": "hexagon"}, r"sensor.shape must be one of square, disc"),
    ({"occlusion": "yes"}, r"sensor.occlusion must be true or false"),
])
def test_bad_sensor(kw, match):
    with pytest.raises(InstanceError, match=match):
        Sensor(**kw)


def test_sensor_from_dict_unknown_key():
    with pytest.raises(InstanceError, match="unknown key.*fov"):
        Sensor.from_dict({"range": 1, "fov": 90})
    assert Sensor.from_dict({"range": 2, "shape": "disc"}) == Sensor(2, "disc")
