"""The exact contamination simulation: hand-known corridors, delays, R = 0, and a naive reference."""

from __future__ import annotations

from collections import deque
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sweepopt import GridMap, Sensor, footprints
from sweepopt.check.contamination import iter_contamination, simulate

from .strategies import grids


def corridor(width: int, height: int = 12, walls: bool = False) -> GridMap:
    obs = np.zeros((height, width + 2 * walls), bool)
    if walls:
        obs[:, 0] = obs[:, -1] = True
    return GridMap(obs, name=f"corridor-{width}")


def walk_down(col: int, height: int) -> np.ndarray:
    return np.array([[(r, col)] for r in range(height)])


@pytest.mark.parametrize("R", [1, 2, 3])
@pytest.mark.parametrize("walls", [False, True])
def test_corridor_2r_plus_1_wide_is_secure(R, walls):
    g = corridor(2 * R + 1, walls=walls)
    res = simulate(g, Sensor(R), walk_down(R + walls, g.height))
    assert res.secure
    assert res.n_events == 0
    assert res.counts[-1] == 0
    assert res.counts[0] == g.n_free - (R + 1) * (2 * R + 1)


@pytest.mark.parametrize("R", [1, 2, 3])
def test_corridor_2r_plus_2_wide_leaves_the_far_column(R):
    g = corridor(2 * R + 2)
    res = simulate(g, Sensor(R), walk_down(R, g.height))
    assert not res.secure
    assert res.final[:, 2 * R + 1].all()  # the column no footprint reaches
    # and, once the gap is open, everything behind the robot: all but its last footprint
    last = footprints(g, Sensor(R)).mask([(g.height - 1, R)])
    assert (res.final == (g.free & ~last)).all()
    first = res.first
    # row 0 leaves the footprint at step R + 1, next to the never-seen column
    assert first.step == R + 1
    assert first.rows == (0,)
    assert sorted(map(tuple, first.cells.tolist())) == [(0, c) for c in range(2 * R + 1)]
    assert (0, 2 * R) in set(map(tuple, first.breach.tolist()))
    assert first.robots == (0,)


def two_robot_sweep(R: int, height: int, wait_at: int, delay: int) -> tuple[GridMap, np.ndarray]:
    """Two robots side by side down a corridor 2(2R+1) wide; robot 1 waits ``delay`` steps at row ``wait_at``."""
    g = corridor(2 * (2 * R + 1), height)
    p0 = [(r, R) for r in range(height)]
    p1 = [(r, 3 * R + 1) for r in range(wait_at + 1)] + [(wait_at, 3 * R + 1)] * delay
    p1 += [(r, 3 * R + 1) for r in range(wait_at + 1, height)]
    T = max(len(p0), len(p1))
    p0 += [p0[-1]] * (T - len(p0))
    return g, np.stack([np.array(p0), np.array(p1)], axis=1)


@pytest.mark.parametrize("R", [1, 2])
def test_two_robots_in_step_are_secure(R):
    g, pos = two_robot_sweep(R, 16, wait_at=5, delay=0)
    assert simulate(g, Sensor(R), pos).secure


@pytest.mark.parametrize("R", [1, 2])
def test_a_delay_up_to_2r_keeps_the_staircase_closed(R):
    g, pos = two_robot_sweep(R, 16, wait_at=5, delay=2 * R)
    assert simulate(g, Sensor(R), pos).secure


@pytest.mark.parametrize("R", [1, 2])
@pytest.mark.parametrize("extra", [1, 3])
def test_a_longer_delay_recontaminates_at_the_right_step(R, extra):
    j = 5
    g, pos = two_robot_sweep(R, 18, wait_at=j, delay=2 * R + extra)
    res = simulate(g, Sensor(R), pos)
    first = res.first
    assert first is not None
    # the gap opens when robot 0's rear row passes robot 1's front row by one: r0 - R > r1 + R
    assert first.step == j + 2 * R + 2
    assert j + R + 1 in first.rows
    assert (j + R + 1, 2 * R) in set(map(tuple, first.breach.tolist()))
    assert first.robots == (0,)
    assert not res.secure  # the cleared half behind robot 0 stays contaminated


def test_range_zero_never_blocks():
    g = corridor(1, height=6)
    res = simulate(g, Sensor(0), walk_down(0, 6))
    assert not res.secure
    assert res.n_events == 5  # every move leaves the previous cell open to the unseen part
    assert res.counts.tolist() == [5] * 6


def test_keep_masks_and_iterator_agree():
    g, pos = two_robot_sweep(1, 10, wait_at=3, delay=4)
    res = simulate(g, Sensor(1), pos, keep_masks=True)
    fp = footprints(g, Sensor(1))
    for t, c, s in iter_contamination(g, Sensor(1), pos):
        assert (c == res.masks[t]).all()
        assert (s == fp.mask(pos[t])).all()
        assert int(c.sum()) == res.counts[t]
    assert (res.masks[-1] == res.final).all()


def test_max_events_caps_details_not_the_count():
    g = corridor(1, height=8)
    res = simulate(g, Sensor(0), walk_down(0, 8), max_events=2)
    assert len(res.events) == 2
    assert res.n_events == 7


# -- a naive reference, straight from the definition --------------------------------------------------
# Visibility is computed here on its own, without the package's footprints: a cell q is seen from p
# when it is in range and no obstacle cell other than p and q meets the closed segment between their
# centres (a corner touch counts), by exact clipping of the segment to each closed unit square.
def _segment_meets_square(p: tuple[int, int], q: tuple[int, int], cell: tuple[int, int]) -> bool:
    lo_t, hi_t = Fraction(0), Fraction(1)
    for a, b, lo in ((p[0], q[0], cell[0]), (p[1], q[1], cell[1])):
        start, delta = Fraction(2 * a + 1, 2), Fraction(b - a)  # centre coordinate and its change
        if delta == 0:
            if not lo <= start <= lo + 1:
                return False
            continue
        t1, t2 = (lo - start) / delta, (lo + 1 - start) / delta
        lo_t, hi_t = max(lo_t, min(t1, t2)), min(hi_t, max(t1, t2))
        if lo_t > hi_t:
            return False
    return True


def reference_footprint(grid: GridMap, sensor: Sensor, p: tuple[int, int]) -> set:
    R = sensor.range
    out = set()
    for r in range(max(0, p[0] - R), min(grid.height, p[0] + R + 1)):
        for c in range(max(0, p[1] - R), min(grid.width, p[1] + R + 1)):
            dr, dc = r - p[0], c - p[1]
            if not grid.is_free((r, c)) or (sensor.shape == "disc" and dr * dr + dc * dc > R * R):
                continue
            if sensor.occlusion:
                lo_r, hi_r, lo_c, hi_c = min(p[0], r), max(p[0], r), min(p[1], c), max(p[1], c)
                blocked = any(grid.obstacles[a, b] and (a, b) not in (p, (r, c))
                              and _segment_meets_square(p, (r, c), (a, b))
                              for a in range(lo_r, hi_r + 1) for b in range(lo_c, hi_c + 1))
                if blocked:
                    continue
            out.add((r, c))
    return out


def reference(grid: GridMap, sensor: Sensor, positions: np.ndarray) -> list[set]:
    free = {tuple(c) for c in np.argwhere(grid.free).tolist()}
    seen = [set().union(*(reference_footprint(grid, sensor, (int(r), int(c))) for r, c in p)) for p in positions]
    c = free - seen[0]
    out = [c]
    for t in range(len(positions) - 1):
        passable = free - (seen[t] & seen[t + 1])
        reach = set(c)
        queue = deque(c)
        while queue:
            r, k = queue.popleft()
            for q in ((r - 1, k), (r + 1, k), (r, k - 1), (r, k + 1)):
                if q in passable and q not in reach:
                    reach.add(q)
                    queue.append(q)
        c = reach - seen[t + 1]
        out.append(c)
    return out


@st.composite
def walks(draw):
    g = draw(grids(min_side=3, max_side=9, max_density=0.3))
    free = np.argwhere(g.free)
    n = draw(st.integers(1, 3))
    steps = draw(st.integers(1, 12))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    pos = np.empty((steps + 1, n, 2), np.int64)
    pos[0] = free[rng.integers(len(free), size=n)]
    for t in range(steps):
        for i in range(n):
            nb = [tuple(pos[t, i])] + g.neighbours(tuple(pos[t, i]))
            pos[t + 1, i] = nb[rng.integers(len(nb))]
    sensor = Sensor(draw(st.integers(0, 2)), draw(st.sampled_from(["square", "disc"])), draw(st.booleans()))
    return g, sensor, pos


@given(walks())
def test_simulation_matches_the_definition(case):
    g, sensor, pos = case
    ref = reference(g, sensor, pos)
    res = simulate(g, sensor, pos, keep_masks=True)
    for t, c in enumerate(ref):
        got = {tuple(x) for x in np.argwhere(res.masks[t]).tolist()}
        assert got == c, f"step {t}"
    new = [0] + [len(ref[t + 1] - ref[t]) for t in range(len(ref) - 1)]
    assert res.new_counts.tolist() == new
    assert res.secure == (not ref[-1])


def test_reference_visibility_on_hand_known_cases():
    obs = np.zeros((3, 3), bool)
    obs[1, 1] = True
    g = GridMap(obs)
    seen = reference_footprint(g, Sensor(2), (0, 0))
    assert (2, 2) not in seen  # behind the centre obstacle
    assert (0, 2) in seen and (2, 0) in seen  # along the free border
    obs = np.zeros((2, 2), bool)
    obs[0, 1] = True
    g = GridMap(obs)
    # the diagonal from (1, 1) to (0, 0) touches the corner of obstacle (0, 1): a strict supercover blocks it
    assert (0, 0) not in reference_footprint(g, Sensor(1), (1, 1))


@given(walks())
def test_footprints_match_the_exact_segment_reference(case):
    g, sensor, pos = case
    fp = footprints(g, sensor)
    for p in {(int(r), int(c)) for r, c in pos.reshape(-1, 2)}:
        got = {tuple(x) for x in np.argwhere(fp.mask([p])).tolist()}
        assert got == reference_footprint(g, sensor, p), p
