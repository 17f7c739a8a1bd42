"""The two clearing orders (row scan and pockets), the look-ahead of idle robots, the executor's
optional targets, and the relay's lanes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Sensor, check
from sweepopt.errors import SweepoptError, UnknownOptionError
from sweepopt.sweep.executor import execute
from sweepopt.sweep.solver import PACINGS, plan_bounds, sweep_milp
from sweepopt.sweep.stops import _lanes_back, look_ahead
from sweepopt.sweep.traffic import match
from sweepopt.sweep.waves import least_team, row_waves
from sweepopt.sweep.zonegraph import zone_graph
from sweepopt.sweep.zones import Zone

from .sweep_maps import POCKET
from .test_sweep_milp import assert_secure_by_both, small_maps


def grid_of(rows: list[str]) -> GridMap:
    return GridMap(np.array([[c == "#" for c in r] for r in rows]))


def test_the_row_scan_clears_a_pocket_with_the_line_one_wave_a_line():
    g = grid_of(POCKET)
    zg = zone_graph(g.free, 2)  # R = 2: a run of up to 5 cells needs one robot
    rows = row_waves(zg)
    # one wave per line; line 2 holds the pocket's cell (2, 3), zone (2, 1), with its two side runs
    assert [w.line for w in rows] == [0, 1, 2, 3] and rows.order == "row scan"
    assert [w.cleared for w in rows][2] == ((2, 0), (2, 1), (2, 2))
    assert rows.bound == 3  # the three runs of line 2
    # the pocket order leaves the pocket to the end and clears it from its opening: one robot less
    pockets = least_team(zg)
    assert pockets.order == "pockets" and [(w.kind, w.cleared) for w in pockets][-1] == ("pocket", ((2, 1),))
    assert pockets.bound == 2


def test_plan_bounds_puts_the_row_scan_first_where_the_team_affords_it():
    i = Instance(grid=grid_of(POCKET), sensor=Sensor(2))
    least = plan_bounds(i, "top-to-bottom")
    assert least.assignment == 2
    assert [w.order for w in least.options] == ["pockets"]  # 2 robots cannot hold the pocket's line
    roomy = plan_bounds(i, "top-to-bottom", robots=3)
    assert [w.order for w in roomy.options] == ["row scan", "pockets"] and roomy.waves.order == "row scan"


def test_a_team_that_affords_the_row_scan_sweeps_with_it_and_both_orders_are_listed():
    i = Instance(grid=grid_of(POCKET), sensor=Sensor(2))
    plan = sweepopt.sweep(i, method="milp", robots=3, direction="top-to-bottom")
    assert plan.report["secure"]
    assert plan.meta["clearing_order"] in ("row scan", "pockets")
    orders = [t["order"] for t in plan.meta["teams"]]
    assert orders[0] == "row scan"
    assert_secure_by_both(plan, i.grid)


def test_look_ahead_sends_an_idle_robot_to_the_stop_where_it_is_next_needed():
    starts = [(0, 0), (0, 5)]
    # phase 0 needs only (1, 0); robot 2's cell (0, 5) is idle; phase 1 needs (1, 0) and (3, 5)
    phases = [[(1, 0), (0, 5)], [(1, 0), (3, 5)]]
    ahead, optional = look_ahead(starts, phases, [1, 2])
    assert ahead[0] == [(1, 0), (3, 5)] and optional[0] == {(3, 5)}
    assert sorted(ahead[1]) == [(1, 0), (3, 5)] and optional[1] == frozenset()


def test_look_ahead_keeps_an_idle_robot_where_it_is_when_it_is_never_needed_again():
    ahead, optional = look_ahead([(0, 0), (0, 3)], [[(1, 0), (0, 3)]], [1])
    assert ahead == [[(1, 0), (0, 3)]] and optional == [frozenset({(0, 3)})]


def test_match_gives_the_needed_targets_to_the_nearest_robots_first():
    pos = [(0, 0), (0, 9)]
    # by total distance the far optional target would go to robot 0 and the needed one to robot 1
    assert match(pos, [(0, 1), (0, 8)]) == [(0, 1), (0, 8)]
    assert match(pos, [(0, 10), (0, 1)], optional=frozenset({(0, 10)})) == [(0, 1), (0, 10)]


def test_a_phase_ends_without_waiting_for_its_optional_targets():
    g = GridMap(np.zeros((3, 12), dtype=bool))
    starts = [(0, 0), (2, 0)]
    phases = [[(0, 1), (2, 11)], [(0, 2), (2, 11)]]
    waited = execute(g, Sensor(1), starts, phases)
    ahead = execute(g, Sensor(1), starts, phases, optional=[frozenset({(2, 11)}), frozenset()])
    assert waited.phase_ends[0] >= 11  # everyone waits for the walk along the bottom
    assert ahead.phase_ends[0] <= 2 < 11 <= ahead.phase_ends[-1] < waited.phase_ends[-1]
    # while its target is optional the walker is never forced (only from phase 1, which needs it)
    assert all(t > ahead.phase_ends[0] for t, _, _ in ahead.forced)
    assert [p[-1] for p in ahead.paths] == [(0, 2), (2, 11)]


def test_pacing_ahead_is_a_pacing_and_an_unknown_one_is_refused():
    assert "ahead" in PACINGS
    i = Instance(grid=grid_of(POCKET), sensor=Sensor(1))
    plan = sweepopt.sweep(i, method="milp", pacing="ahead")
    assert plan.meta["pacing"] == "ahead" and plan.report["secure"]
    with pytest.raises(UnknownOptionError, match="valid: auto, relay, stages, ahead"):
        sweepopt.sweep(i, method="milp", pacing="fast")


@settings(max_examples=20, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                                  HealthCheck.filter_too_much])
@given(grid=small_maps(), radius=st.integers(1, 2), extra=st.integers(0, 2),
       pacing=st.sampled_from(["ahead", "stages", "relay"]))
def test_every_pacing_and_team_gives_plans_the_checker_agrees_with(grid, radius, extra, pacing):
    i = Instance(grid=grid, sensor=Sensor(radius))
    try:
        least = plan_bounds(i, "top-to-bottom").assignment
        plan = sweepopt.sweep(i, "milp", robots=least + extra, direction="top-to-bottom", pacing=pacing)
    except SweepoptError:
        assume(False)
    assert plan.report["secure"] == check(plan, grid)["secure"]
    # a plan with no forced move and that ran to the end is secure by construction
    if plan.meta["executor"]["forced"] == 0 and plan.meta["stopped"] != "time" and not plan.meta["executor"]["stalled"]:
        assert plan.report["secure"]


def test_cooperative_astar_stops_at_its_deadline_with_conflict_free_paths_so_far():
    from sweepopt.paths.cooperative import TimeUp, cooperative_astar

    g = GridMap(np.zeros((4, 8), dtype=bool))
    calls = []

    def deadline() -> bool:  # time runs out on the third leg
        calls.append(1)
        return len(calls) > 2

    routes = [[((3, 0), 0), ((3, 7), None)], [((0, 7), 0), ((0, 0), None)], [((1, 3), 0), ((2, 5), None)]]
    with pytest.raises(TimeUp) as e:
        cooperative_astar(g, [(0, 0), (3, 7), (2, 2)], routes, deadline=deadline)
    paths = e.value.paths
    assert len(paths) == 3 and len({len(p) for p in paths}) == 1  # cut where every robot is planned
    for t in range(len(paths[0])):
        assert len({tuple(p[t]) for p in paths}) == 3
    assert [tuple(p[0]) for p in paths] == [(0, 0), (3, 7), (2, 2)]


def test_the_heuristic_sweep_returns_its_plan_so_far_when_time_runs_out(monkeypatch):
    import importlib

    coop = importlib.import_module("sweepopt.paths.cooperative")
    real = coop.cooperative_astar

    def slow(*a, deadline=None, **k):  # the deadline has passed before the first leg
        return real(*a, deadline=lambda: True, **k)

    monkeypatch.setattr(coop, "cooperative_astar", slow)
    i = Instance(grid=GridMap(np.zeros((6, 6), dtype=bool)), sensor=Sensor(1))
    plan = sweepopt.sweep(i, method="heuristic", time_limit=5)
    assert plan.meta["stopped"] == "time" and not plan.report["secure"]
    assert plan.report == check(plan, i.grid)


def test_direction_best_tries_every_direction_the_least_team_affords_and_keeps_the_best_plan():
    # a square with one block off the centre: every direction needs two robots at R = 1
    i = Instance(grid=grid_of([".....", ".....", ".#...", ".....", "....."]), sensor=Sensor(1))
    assert len({plan_bounds(i, d).assignment for d in ("top-to-bottom", "left-to-right")}) == 1
    plan = sweepopt.sweep(i, method="milp", direction="best")
    teams = plan.meta["teams"]
    assert {t["direction"] for t in teams} == {"top-to-bottom", "bottom-to-top", "left-to-right", "right-to-left"}
    same = [t for t in teams if t["secure"] and t["robots"] == plan.n_robots]
    assert plan.report["secure"] and plan.report["mission_time"] == min(t["mission_time"] for t in same)
    assert plan.meta["direction"] in {t["direction"] for t in same if t["mission_time"] == plan.report["mission_time"]}


def test_with_a_time_limit_the_next_direction_waits_for_time_for_a_multiple_of_the_last_try(monkeypatch):
    from sweepopt.sweep import solver

    i = Instance(grid=grid_of([".....", ".....", ".#...", ".....", "....."]), sensor=Sensor(1))
    every = sweepopt.sweep(i, method="milp", direction="best", time_limit=60)
    assert len({t["direction"] for t in every.meta["teams"]}) == 4  # each try well under a second
    monkeypatch.setattr(solver, "OTHER_DIRECTION_AFTER", 1e9)  # never time for another direction
    first = sweepopt.sweep(i, method="milp", direction="best", time_limit=60)
    assert first.report["secure"] and {t["direction"] for t in first.meta["teams"]} == {first.meta["direction"]}
    assert first.meta["direction"] == first.meta["directions_ranked"][0]


def test_the_relay_stops_once_it_is_far_behind_its_timed_schedule(monkeypatch):
    from sweepopt.sweep import solver

    i = Instance(grid=grid_of(POCKET), sensor=Sensor(1))
    assert sweepopt.sweep(i, method="milp", pacing="relay", direction="top-to-bottom").report["secure"]
    monkeypatch.setattr(solver, "RELAY_STRETCH", -1000.0)  # no step at all is within the schedule
    monkeypatch.setattr(solver, "WALK_STRETCH", -1000.0)
    plan = sweepopt.sweep(i, method="milp", pacing="relay", direction="top-to-bottom")
    assert plan.meta["executor"]["stalled"] and plan.meta["stopped"] == "stalled" and not plan.report["secure"]
    # it says why: the step limit, per try too
    assert plan.meta["executor"]["stall"] == "steps" and {t["stall"] for t in plan.meta["paced"]} == {"steps"}
    from sweepopt.cli.sweep_cmd import report_lines

    text = "\n".join(report_lines(plan, i))
    assert "stalled: the step limit was reached before the last stop" in text
    assert "stalled: steps)" in text  # the other lanes' try, in the pacing line


AISLES = ["..............",
          "....######....",
          "..............",
          "....######....",
          "..............",
          "....######....",
          "..............",
          "....######....",
          ".............."]


def test_aligned_lanes_start_the_robots_in_the_aisles_they_keep():
    """Steady lanes spread the open first column evenly and robots step sideways into the aisles
    later; aligned lanes (the same from the last stage back) start them in the aisles."""
    i = Instance(grid=grid_of(AISLES), sensor=Sensor(1))
    p = sweep_milp(i, direction="left-to-right", pacing="relay", compact=False)
    tried = {x["lanes"]: x for x in p.meta["paced"] if x["links"] == "all"}
    assert p.report["secure"] and p.meta["lanes"] == "aligned"
    assert sorted(int(path[0][0]) for path in p.paths) == [0, 2, 4, 6, 8]
    assert p.report["total_waiting"] == 0
    assert tried["aligned"]["mission_time"] < tried["steady"]["mission_time"]


def test_lanes_back_pulls_a_stage_towards_the_next_unless_two_robots_would_share_a_cell():
    z = Zone(0, 7, 2)
    stages = [((0, 1), (0, 5)), ((1, 2), (1, 6))]
    lanes = [[(0, z, 0, 2)], [(1, z, 0, 2)]]
    assert _lanes_back(stages, lanes, 2) == [((0, 2), (0, 6)), ((1, 2), (1, 6))]
    # a waiting robot already stands on (0, 6): the guard keeps its cells
    stages = [((0, 1), (0, 5), (0, 6)), ((1, 2), (1, 6), (0, 6))]
    assert _lanes_back(stages, lanes, 2)[0] == ((0, 1), (0, 5), (0, 6))


def test_the_walk_chained_relay_follows_only_a_relay_that_held_or_stopped_at_once(monkeypatch):
    """The walk's tries and the tries chained by arrival (which walk too) come under the same rule."""
    from sweepopt.sweep import solver

    i = Instance(grid=grid_of(POCKET), sensor=Sensor(1))
    monkeypatch.setattr(solver, "RELAY_STRETCH", -1000.0)  # the Manhattan relays stall at once
    monkeypatch.setattr(solver, "WALK_DETOUR", 0.0)

    def chains(after: float) -> list:
        monkeypatch.setattr(solver, "WALK_AFTER", after)
        plan = sweepopt.sweep(i, method="milp", direction="top-to-bottom")
        return [t["chain"] for t in plan.meta["paced"] if t["pacing"] == "relay" and t["links"] == "all"]

    assert chains(-1.0) == ["manhattan", "manhattan"]  # none held, none quick: the time goes to the stages
    assert chains(60.0) == ["manhattan", "manhattan", "walk", "walk", "timed", "timed"]
    monkeypatch.setattr(solver, "WALK_DETOUR", 100.0)  # no walk that much longer than its Manhattan length
    assert chains(60.0) == ["manhattan", "manhattan"]


def test_detour_is_how_much_longer_the_roles_walk():
    from sweepopt.sweep.solver import detour
    from sweepopt.sweep.traffic import WalkLengths

    walls = grid_of(["..#.#..", ".....#.", "....#..", "......."])
    # (1, 6) -> (1, 0): 6 apart, a walk of 10; (3, 0) -> (3, 6): a straight 6
    assert detour([[(1, 6), (1, 0)], [(3, 0), (3, 6)]], WalkLengths(walls)) == pytest.approx(16 / 12)
    assert detour([[(3, 0)], [(3, 6)]], WalkLengths(walls)) == 1.0  # no leg at all


HALL = ["............",
        "............",
        "............",
        "#####..#####",
        "#####..#####",
        "#####..#####",
        "#####..#####"]


def test_spare_robots_unlinked_shorten_the_relay_where_zones_hold_more_than_they_need(monkeypatch):
    """Left to right at R = 1 the hall's columns need one robot each (three free cells), but the
    corridor's two columns three (seven cells). The team of three goes on to the last columns, where
    one robot sees the run whole; with every robot on a zone linked to all the others, each waited for
    the last of them (17 steps, waiting 13). Linked to the first that sees it whole, 13 steps."""
    from sweepopt.sweep import solver, timing

    seen = []
    real = timing.cover_links

    def spy(zg, route, link, zone_at, nodes, arrive):
        out = real(zg, route, link, zone_at, nodes, arrive)
        seen.append((link, out))
        return out

    monkeypatch.setattr(timing, "cover_links", spy)
    monkeypatch.setattr(solver, "has_passages", lambda zg: False)  # the even stops' relay only
    i = Instance(grid=grid_of(HALL), sensor=Sensor(1))
    p = sweep_milp(i, direction="left-to-right", pacing="relay", compact=False)
    assert check(p, i.grid).valid and p.report["secure"] and p.n_robots == 3
    assert p.meta["links"] == "cover" and (p.report["mission_time"], p.report["total_waiting"]) == (13, 5)
    full = [x for x in p.meta["paced"] if x["links"] == "all"]
    assert min(x["mission_time"] for x in full) == 17
    # the cover's links are some of the zone's links, never new ones, and some role lost some
    assert seen and all(set(b) <= set(a) for link, out in seen for sa, sb in zip(link, out) for a, b in zip(sa, sb))
    assert any(out != link for link, out in seen)

    monkeypatch.setattr(solver, "COVER_LINKS", False)
    q = sweep_milp(i, direction="left-to-right", pacing="relay", compact=False)
    assert {x["links"] for x in q.meta["paced"]} == {"all"}
    assert (q.report["mission_time"], q.report["total_waiting"]) == (17, 13)


NOOK = ["###....",
        "....#..",
        "..#....",
        "...#.#.",
        ".....#."]


def test_relay_robots_leave_once_their_links_stand_not_at_the_lps_departures(monkeypatch):
    """The timing LP, least waiting once the mission is least, puts off the departures of robots off
    the critical chain; held to them, the relay took 10 steps here (waiting 9), leaving as soon as the
    linked roles stand 9 (waiting 6). The LP is the same both ways (10 steps to walk every stop; the
    plan ends once nothing is contaminated)."""
    from sweepopt.sweep import solver

    i = Instance(grid=grid_of(NOOK), sensor=Sensor(1))

    monkeypatch.setattr(solver, "has_passages", lambda zg: False)  # the even stops' relay only

    def relay(release: bool):
        monkeypatch.setattr(solver, "LP_RELEASE", release)
        p = sweep_milp(i, direction="top-to-bottom", pacing="relay", compact=False)
        assert check(p, i.grid).valid and p.report["secure"]
        return p.report["mission_time"], p.report["total_waiting"], p.meta["timing"]["mission_time_bound"]

    held, free = relay(True), relay(False)
    assert held[:2] == (10, 9) and free[:2] == (9, 6)
    assert held[2] == free[2] == 10


def test_a_relay_far_behind_its_pace_gives_up_before_its_step_limit(monkeypatch):
    """Once a quarter of its step limit is walked, a relay whose roles' pace puts its last stops more
    than ``PACE`` times the limit away stops (stall ``pace``): the time is the stage pacing's."""
    from sweepopt.sweep import solver, timing

    i = Instance(grid=grid_of(["........"] * 40), sensor=Sensor(1))
    monkeypatch.setattr(solver, "RELAY_STRETCH", 0.01)  # a step limit of 1 + 2 (40 + 8) = 97: checked from step 24
    p = sweep_milp(i, direction="top-to-bottom", pacing="relay")
    assert p.report["secure"] and p.meta["executor"]["stall"] is None and p.report["mission_time"] > 32
    monkeypatch.setattr(timing, "PACE", 1e-9)  # every pace is too slow
    q = sweep_milp(i, direction="top-to-bottom", pacing="relay")
    assert not q.report["secure"] and q.meta["executor"]["stall"] == "pace"
    assert q.meta["executor"]["steps"] == 32  # the first step checked (every 16th, from a quarter of 97)


def test_the_look_ahead_follows_a_secure_stage_pacing_while_about_as_long_a_try_fits(monkeypatch):
    from sweepopt.sweep import solver

    i = Instance(grid=grid_of(POCKET), sensor=Sensor(1))
    monkeypatch.setattr(solver, "RELAY_STRETCH", -1000.0)  # the relays stall at once: the stages pace it
    monkeypatch.setattr(solver, "WALK_STRETCH", -1000.0)

    def pacings(after: float) -> list:
        monkeypatch.setattr(solver, "AHEAD_AFTER", after)
        plan = sweepopt.sweep(i, method="milp", direction="top-to-bottom", time_limit=60)
        assert plan.report["secure"]
        return [t["pacing"] for t in plan.meta["paced"] if t["pacing"] != "relay"]

    assert pacings(1.5) == ["stages", "ahead"]
    assert pacings(1e9) == ["stages"]  # no time left for another try that long


SHELVES = ["................", "................"] + ["...####..####...", "...####..####...",
                                                      "................", "................"] * 3


def test_aisle_stops_near_the_shelf_gaps_shorten_a_warehouse_sweep(monkeypatch):
    """At R = 2 an aisle of 16 cells needs 4 robots; the even spread stands them on columns 1, 5, 9
    and 13, two of them 2 columns from the gaps of the shelf rows (columns 0-2, 7-8, 13-15), so every
    shelf row waits for two walks to a gap and back. The passage cover stands them in the gaps'
    columns (2, 7, 8, 13): 14 steps instead of 18, waiting 4 instead of 18."""
    from sweepopt.sweep import solver
    from sweepopt.sweep.stops import passage_spread

    shelf = np.array([c == "." for c in SHELVES[2]])
    assert passage_spread(Zone(0, 15, 4), 4, 2, [shelf]) == [2, 7, 8, 13]
    assert passage_spread(Zone(0, 15, 4), 5, 2, [shelf]) is None  # more robots than the need: no cover rule
    i = Instance(grid=grid_of(SHELVES), sensor=Sensor(2))
    p = sweep_milp(i, direction="top-to-bottom", compact=False)
    assert check(p, i.grid).valid and p.report["secure"] and p.n_robots == 4
    assert p.meta["stops"] == "passages" and p.meta["lanes"] == "passages"
    assert (p.report["mission_time"], p.report["total_waiting"]) == (14, 4)
    # compaction then pulls the four waits past the robots' last moves
    q = sweep_milp(i, direction="top-to-bottom")
    assert q.report["secure"] and (q.report["mission_time"], q.report["total_waiting"]) == (14, 0)
    assert q.meta["compaction"]["waiting_before"] == 4 and q.report["total_distance"] == p.report["total_distance"]
    monkeypatch.setattr(solver, "has_passages", lambda zg: False)
    even = sweep_milp(i, direction="top-to-bottom", compact=False)
    assert even.report["secure"] and (even.report["mission_time"], even.report["total_waiting"]) == (18, 18)
    assert even.meta["stops"] == "even"


def test_an_open_hall_has_no_passage_tries_and_a_shelf_map_has():
    from sweepopt.sweep.solver import has_passages

    assert not has_passages(zone_graph(np.ones((5, 9), bool), 1))
    comp = np.array([[c == "." for c in row] for row in SHELVES])
    assert has_passages(zone_graph(comp, 2))
    p = sweep_milp(Instance(grid=GridMap(np.zeros((5, 9), bool)), sensor=Sensor(1)), direction="top-to-bottom")
    assert p.report["secure"] and all("passages" not in (t["assignment"] or "") for t in p.meta["teams"])
