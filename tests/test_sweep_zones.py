"""Zones, the row-scan bound, the sweep frame, lanes and intact line positions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sweepopt import GridMap, Sensor, min_robots
from sweepopt.errors import InstanceError, TooFewRobotsError, UnknownOptionError
from sweepopt.instance import DIRECTIONS
from sweepopt.sweep import Frame, row_zones
from sweepopt.sweep.repair import assign_to_zones, line_positions, spread
from sweepopt.sweep.setup import lane_cells, make_setup
from sweepopt.sweep.zones import Zone, zone_need

from .strategies import grids


def ascii_grid(text: str) -> GridMap:
    rows = [r for r in text.strip().splitlines()]
    return GridMap(np.array([[ch == "#" for ch in r] for r in rows], dtype=bool))


# -- zones and the bound ---------------------------------------------------------------------------

def test_zone_need_is_ceil_of_width_over_2r_plus_1():
    assert [zone_need(w, 1) for w in (1, 3, 4, 9, 10)] == [1, 1, 2, 3, 4]
    assert [zone_need(w, 3) for w in (7, 8, 9, 14, 15)] == [1, 2, 2, 2, 3]


def test_row_with_zones_3_and_9_wide_needs_1_plus_3_at_r1():
    zones = row_zones(np.array([1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1], bool), 1)
    assert [(z.start, z.end, z.width, z.need) for z in zones] == [(0, 2, 3, 1), (4, 12, 9, 3)]
    g = ascii_grid("""
...#.........
#############
""")
    m = min_robots(g, Sensor(1))
    assert (m.count, m.line, m.axis, m.widths, m.needs) == (4, 0, "row", [3, 9], [1, 3])
    assert m.counts.tolist() == [4, 0]


def test_paper_figure_6_zone_of_9_at_r3_needs_2():
    assert zone_need(9, 3) == 2


def test_bound_is_set_by_the_first_line_with_the_most_needs_and_reports_every_line():
    g = ascii_grid("""
..........
...#..#...
.#.#..#.#.
..........
""")
    m = min_robots(g, 0)
    assert m.counts.tolist() == [10, 8, 6, 10]
    assert (m.count, m.line) == (10, 0)
    m1 = min_robots(g, 1)
    # row 2: zones 1, 1, 2, 1, 1 wide -> 5 robots; rows 0 and 3: 10 wide -> 4
    assert m1.counts.tolist() == [4, 3, 5, 4]
    assert (m1.count, m1.line, m1.widths) == (5, 2, [1, 1, 2, 1, 1])


def test_directions_scan_the_other_axis_and_report_map_lines():
    g = ascii_grid("""
.....
.###.
.....
""")
    down = min_robots(g, 0, "top-to-bottom")
    assert (down.count, down.line, down.axis) == (5, 0, "row")
    up = min_robots(g, 0, "bottom-to-top")
    assert (up.count, up.line) == (5, 2)  # the first line met from the bottom
    lr = min_robots(g, 0, "left-to-right")
    assert (lr.count, lr.line, lr.axis) == (3, 0, "column")
    assert lr.counts.tolist() == [3, 2, 2, 2, 3]
    rl = min_robots(g, 0, "right-to-left")
    assert (rl.count, rl.line) == (3, 4)
    assert rl.counts.tolist() == lr.counts.tolist()


def test_min_robots_rejects_unknown_direction_and_bad_sensor():
    g = ascii_grid("...")
    with pytest.raises(UnknownOptionError, match="valid: top-to-bottom"):
        min_robots(g, 1, "diagonal")
    with pytest.raises(InstanceError, match="range"):
        min_robots(g, -1)
    with pytest.raises(InstanceError, match="Sensor"):
        min_robots(g, "two")


@given(grids(min_side=1, max_side=12, connected=False), st.integers(0, 3))
def test_bound_matches_a_plain_python_scan(grid, radius):
    expected = []
    for row in grid.free:
        total, run = 0, 0
        for f in list(row) + [False]:
            if f:
                run += 1
            elif run:
                total += -(-run // (2 * radius + 1))
                run = 0
        expected.append(total)
    m = min_robots(grid, radius)
    assert m.counts.tolist() == expected
    assert m.count == max(expected)


# -- the frame -------------------------------------------------------------------------------------

@given(grids(min_side=1, max_side=9, connected=False), st.sampled_from(DIRECTIONS))
def test_frame_round_trips_arrays_and_cells(grid, direction):
    f = Frame(direction, grid.shape)
    a = f.to_frame(grid.obstacles)
    assert a.shape == f.frame_shape
    assert np.array_equal(f.to_map(a), grid.obstacles)
    cells = np.argwhere(np.ones(grid.shape, bool))
    fc = f.to_frame_cells(cells)
    assert np.array_equal(f.to_map_cells(fc), cells)
    # a cell keeps its value through the transform
    assert np.array_equal(a[fc[:, 0], fc[:, 1]], grid.obstacles[cells[:, 0], cells[:, 1]])
    for k in range(f.frame_shape[0]):
        assert f.frame_line(f.map_line(k)) == k


def test_frame_sends_the_first_swept_line_to_frame_row_0():
    shape = (4, 6)
    assert Frame("top-to-bottom", shape).to_frame_cell((0, 5)) == (0, 5)
    assert Frame("bottom-to-top", shape).to_frame_cell((3, 5)) == (0, 5)
    assert Frame("left-to-right", shape).to_frame_cell((2, 0)) == (0, 2)
    assert Frame("right-to-left", shape).to_frame_cell((2, 5)) == (0, 2)
    with pytest.raises(UnknownOptionError):
        Frame("sideways", shape)


# -- set-up and positions -------------------------------------------------------------------------

def test_lanes_give_distinct_starts_on_the_first_free_row():
    g = ascii_grid("""
##....####
..........
..........
""")
    s = make_setup(g, 3)
    # lanes are columns 0-2, 3-5 and 6-9; each start is on its lane's first free row, nearest its centre
    assert s.starts == ((0, 2), (0, 5), (1, 8))
    assert s.goals == ((2, 1), (2, 5), (2, 8))
    assert s.unreachable == 0


def test_setup_counts_unreachable_free_cells():
    g = ascii_grid("""
.....#.
.....#.
#######
""")
    s = make_setup(g, 1)
    assert s.unreachable == 2
    assert lane_cells(s.component, 2) == [(0, 1), (0, 4)]  # lane 2 centre 5 is a wall: nearest free cell


def test_spread_makes_neighbouring_footprints_meet():
    for width in range(1, 30):
        for radius in (1, 2, 3):
            z = Zone(5, 5 + width - 1, zone_need(width, radius))
            for k in range(z.need, min(width, z.need + 3) + 1):
                cols = spread(z, k)
                seen = np.zeros(width, bool)
                for c in cols:
                    seen[max(0, c - radius - 5): c + radius - 5 + 1] = True
                assert seen.all(), (width, radius, k, cols)
                assert len(set(cols)) == len(cols)


def test_assignment_keeps_order_and_gives_each_zone_its_need():
    zones = [Zone(0, 2, 1), Zone(4, 12, 3), Zone(14, 15, 1)]
    out = assign_to_zones([0, 1, 5, 6, 7, 15], zones)
    assert out == sorted(out)
    assert [out.count(z) for z in range(3)] >= [1, 3, 1] and all(out.count(z) >= zones[z].need for z in range(3))
    with pytest.raises(TooFewRobotsError, match="line 7"):
        assign_to_zones([0, 1, 2], zones, line=7)


def test_line_positions_make_the_line_intact_and_keep_an_intact_line():
    row = np.array([1, 1, 1, 0] + [1] * 9, bool)
    p = line_positions(row, 1, [0, 3, 6, 12])
    assert p.cols == (1, 5, 8, 11) and all(p.sync)
    kept = line_positions(row, 1, [1, 5, 8, 11])
    assert kept.cols == (1, 5, 8, 11)
    # extras keep their cells; a robot that cannot get its own cell becomes a waypoint
    narrow = np.array([0, 1, 1, 0], bool)
    q = line_positions(narrow, 1, [0, 1, 2])
    assert sum(q.sync) == 2 and set(c for c, s in zip(q.cols, q.sync) if s) == {1, 2}
