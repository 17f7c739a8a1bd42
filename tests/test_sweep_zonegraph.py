"""The zone graph and the robot-to-zone assignment: known answers on hand-drawn maps, and the figure."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from sweepopt import GridMap, load_instance
from sweepopt.errors import TooFewRobotsError
from sweepopt.plotting import plot_zone_graph
from sweepopt.plotting.zonegraph import EVENT_COLOURS
from sweepopt.sweep import plan_bounds
from sweepopt.sweep.assign import assign_robots, assignment_bound, shares
from sweepopt.sweep.waves import clearing_waves
from sweepopt.sweep.zonegraph import zone_graph

from .conftest import INSTANCES
from .sweep_maps import DEAD_END, POCKET

MAPS = INSTANCES / "maps"


def grid_of(rows: list[str]) -> GridMap:
    return GridMap(np.array([[c == "#" for c in r] for r in rows]))


def events_of(zg) -> dict[str, int]:
    return {k: v for k, v in zg.events().items() if v}


def attrs(zg, v) -> tuple:
    d = zg.graph.nodes[v]
    return d["start"], d["end"], d["need"], d["event"], d["active"]





@pytest.mark.parametrize("name, events", [
    ("sweep-corridor-3.txt", {"start": 1, "continue": 12, "end": 1}),
    ("sweep-corridor-4.txt", {"start": 1, "continue": 12, "end": 1}),
    ("sweep-tee.txt", {"start": 1, "continue": 13, "end": 1}),
    ("sweep-room-two-doors.txt", {"start": 1, "continue": 9, "split": 1, "merge": 1, "end": 1}),
])
def test_events_of_the_bundled_maps(name, events):
    zg = zone_graph(load_instance(MAPS / name, range=1).grid.free, 1)
    assert events_of(zg) == events
    assert all(d["active"] for _, d in zg.graph.nodes(data=True))


def test_room_two_doors_splits_at_the_doors_and_merges_below():
    zg = zone_graph(load_instance(MAPS / "sweep-room-two-doors.txt", range=1).grid.free, 1)
    # frame row 3 is the hall's last line (cols 1-13, needs 5); row 4 holds the two doors, 2 cells wide each
    assert attrs(zg, (3, 0)) == (1, 13, 5, "split", True)
    assert attrs(zg, (4, 0)) == (3, 4, 1, "continue", True)
    assert attrs(zg, (4, 1)) == (10, 11, 1, "continue", True)
    assert attrs(zg, (5, 0)) == (1, 13, 5, "merge", True)
    assert sorted(zg.graph.successors((3, 0))) == [(4, 0), (4, 1)]
    assert sorted(zg.graph.predecessors((5, 0))) == [(4, 0), (4, 1)]


def test_dead_end_zone_graph():
    zg = zone_graph(grid_of(DEAD_END).free, 1)
    assert attrs(zg, (0, 0)) == (0, 5, 2, "split", True)
    assert attrs(zg, (3, 0)) == (0, 2, 1, "dead end", True)
    assert attrs(zg, (5, 0)) == (4, 9, 2, "continue", True)
    assert events_of(zg) == {"split": 1, "continue": 7, "dead end": 1, "end": 1}
    assert assignment_bound(zg) == (2, 0)


def test_pocket_is_born_inactive_and_cleared_after_the_line_passes():
    zg = zone_graph(grid_of(POCKET).free, 1)
    assert attrs(zg, (2, 1)) == (3, 3, 1, "born", False)
    waves = clearing_waves(zg)
    assert [(w.kind, w.line) for w in waves] == [("line", 0), ("line", 1), ("line", 2), ("line", 3), ("pocket", 3)]
    assert waves[-1].cleared == ((2, 1),)
    assert waves.bound == 3


# -- the assignment: robots per zone ----------------------------------------------------------------

def test_dead_end_frees_a_robot_that_is_transferred_to_the_widening_corridor():
    zg = zone_graph(grid_of(DEAD_END).free, 1)
    a = assign_robots(zg, 2)
    assert a.solver.status == "optimal"
    holds = {v: n for (_, v), n in a.holds.items()}
    assert holds[(0, 0)] == 2
    assert holds[(3, 0)] == 1 and holds[(3, 1)] == 1            # both corridors held on line 3
    assert holds[(4, 0)] == 2 and holds[(5, 0)] == 2            # both robots in the right corridor after it
    # one transfer: the robot of the dead end, to the zone below the right corridor's line 3
    assert [(u, v, n) for u, v, n, _ in a.transfers] == [((3, 0), (4, 0), 1)]
    assert a.summary()["transfers"] == 1


def test_room_two_doors_every_door_held_and_the_spare_robot_waits_behind_one():
    zg = zone_graph(load_instance(MAPS / "sweep-room-two-doors.txt", range=1).grid.free, 1)
    a = assign_robots(zg, 5)
    holds = {v: n for (_, v), n in a.holds.items()}
    assert holds[(3, 0)] == 5 and holds[(5, 0)] == 5
    assert holds[(4, 0)] >= 1 and holds[(4, 1)] >= 1 and holds[(4, 0)] + holds[(4, 1)] == 5
    # two doors of two cells hold four robots: the fifth waits behind one of them
    assert sum(a.behind.values()) == 1 and a.transfers == []
    # every stage holds the whole team, and every zone at least its need
    for (s, v), n in a.holds.items():
        assert n >= zg.graph.nodes[v]["need"]
    per_stage: dict = {}
    for (s, _), n in a.holds.items():
        per_stage[s] = per_stage.get(s, 0) + n
    assert set(per_stage.values()) == {5}


def test_corridors_hold_their_need():
    for name, n in (("sweep-corridor-3.txt", 1), ("sweep-corridor-4.txt", 2)):
        zg = zone_graph(load_instance(MAPS / name, range=1).grid.free, 1)
        a = assign_robots(zg, n)
        assert set(a.holds.values()) == {n} and a.transfers == [] and a.behind == {}


def test_tee_stem_takes_the_whole_team_two_behind_the_line():
    zg = zone_graph(load_instance(MAPS / "sweep-tee.txt", range=1).grid.free, 1)
    a = assign_robots(zg, 5)
    stem = [(s, v) for (s, v) in a.holds if zg.graph.nodes[v]["width"] == 3]
    assert stem and all(a.holds[key] == 5 and a.behind[key] == 2 for key in stem)


AISLES = ["." * 20,
          "..#..#..#..#..#..#..",
          "..#..#..#..#..#..#..",
          "." * 20]


def test_the_ordered_assignment_shares_spare_robots_out_along_the_aisles():
    """Nine robots on a line of 20 cells that splits into seven aisles of one robot's need each: the
    flow model puts both spare robots in the middle aisles (its only cost is a centre shift); the
    ordered one where the robots along the line are (cumulative shares 1.1, 2.5, 3.8, 5.2, 6.5, 7.9,
    rounded), so no robot walks past its neighbours' aisles."""
    zg = zone_graph(~grid_of(AISLES).obstacles, 1)
    aisles = sorted(v for v in zg.graph.nodes if v[0] == 1)

    def per_aisle(a):
        return [a.holds[(1, v)] for v in aisles]
    flow, ordered = assign_robots(zg, 9, balance_cost=0.0), assign_robots(zg, 9)
    assert flow.size["kind"] == "flow" and per_aisle(flow) == [1, 1, 2, 2, 1, 1, 1]
    assert ordered.size["kind"] == "ordered" and per_aisle(ordered) == [1, 1, 2, 1, 2, 1, 1]
    assert ordered.solver.status == "optimal"
    # the robots come back together in the same shares
    below = sorted(v for v in zg.graph.nodes if v[0] == 2)
    assert [ordered.flows[(2, v, (3, 0))] for v in below] == per_aisle(ordered)


def test_shares_follow_the_parts_left_to_right_and_stay_in_the_run():
    whole = {"start": 0, "end": 9}
    assert shares(whole, [{"start": 0, "end": 0}, {"start": 9, "end": 9}]) == [0.5]
    # a part beyond the run (a merge from a wider zone) is clipped to its ends
    assert shares(whole, [{"start": -10, "end": -5}, {"start": 2, "end": 3}]) == [0.0]


def test_too_few_robots_names_the_line():
    zg = zone_graph(load_instance(MAPS / "sweep-tee.txt", range=1).grid.free, 1)
    with pytest.raises(TooFewRobotsError, match=r"4 robots cannot hold line 1: its 1 zone need 5"):
        assign_robots(zg, 4)


# -- the figure -------------------------------------------------------------------------------------

def test_plot_zone_graph_colours_events_and_dashes_pockets():
    g = grid_of(POCKET)
    zg = zone_graph(g.free, 1)
    ax = plot_zone_graph(zg, g)
    lines = ax.get_lines()
    assert len(lines) == zg.graph.number_of_nodes()
    colours = {ln.get_color() for ln in lines}
    assert {EVENT_COLOURS["split"], EVENT_COLOURS["born"], EVENT_COLOURS["end"]} <= colours
    born = [ln for ln in lines if ln.get_color() == EVENT_COLOURS["born"]]
    assert len(born) == 1 and born[0].get_linestyle() == "--"
    assert all(ln.get_linestyle() == "-" for ln in lines if ln.get_color() != EVENT_COLOURS["born"])
    assert len(ax.collections) == 1 and len(ax.collections[0].get_segments()) == zg.graph.number_of_edges()
    assert "1 in pockets" in ax.get_title()


def test_plot_zone_graph_maps_a_transposed_frame_back_to_the_map(tmp_path):
    inst = load_instance(MAPS / "sweep-room-two-doors.txt", range=1)
    bounds = plan_bounds(inst, "left-to-right")
    ax = Figure().add_subplot()
    assert plot_zone_graph(bounds, inst.grid, ax=ax) is ax
    # lines are columns: every zone segment is vertical, within the map
    for ln in ax.get_lines():
        x, y = ln.get_data()
        assert x[0] == x[1] and 0 <= min(y) and max(y) <= inst.grid.height
    assert "left-to-right" in ax.get_title()
    ax.figure.savefig(tmp_path / "z.png")
    assert (tmp_path / "z.png").stat().st_size > 0
    with pytest.raises(TypeError, match="ZoneGraph or SweepBounds"):
        plot_zone_graph(inst.grid, inst.grid)
