"""Known answers for the parts of the sweep's solver method, one at a time, on maps small enough to work out
by hand: the clearing waves of a pocket (with and without a team budget), the line keeper's holds and forced
moves, the timing LP, the robot-to-zone assignment over the stages, and the time limit."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Plan, Sensor, check
from sweepopt.sweep.assign import assign_robots
from sweepopt.sweep.executor import Execution, LineKeeper, execute, safe_moves
from sweepopt.sweep.setup import swept_component
from sweepopt.sweep.timing import _cover, roles, timed_roles, timing_lp
from sweepopt.sweep.traffic import WalkLengths
from sweepopt.sweep.waves import clearing_waves, least_team
from sweepopt.sweep.zonegraph import zone_graph

from .strategies import grids

from .sweep_maps import DEAD_END


def grid_of(rows: list[str]) -> GridMap:
    return GridMap(np.array([[c == "#" for c in r] for r in rows]))


def plan_of(paths: list[list[tuple[int, int]]], grid: GridMap, sensor: Sensor) -> Plan:
    return Plan("sweep", tuple(np.array(p) for p in paths), sensor, grid.shape, None,
                meta={"direction": "top-to-bottom"})


def kinds(waves) -> list[tuple[str, int, int]]:
    return [(w.kind, w.line, w.depth) for w in waves]


# -- clearing waves: a pocket under a U-shaped obstacle that opens downward ----------------------------

# Columns 1-3 of rows 1-3 hold a U opening downward; its inside, (2, 2) and (3, 2), is reached by the line
# only from below, through row 4 (the pocket).  Line 4 has two zones: the opening, columns 0-2 (needs 1
# robot at R = 1), and columns 4-8 (needs 2).  Below row 4 the right part narrows to columns 4-5 (needs 1).
U_POCKET = [".........",
            ".###.....",
            ".#.#.....",
            ".#.#.....",
            "...#.....",
            "...#..###",
            "...#..###"]
OPENING = (4, 0)          # zone 0 of line 4: columns 0-2, under the pocket
POCKET = [(3, 1), (2, 1)]  # the pocket's zones, from its opening up


def u_pocket():
    return zone_graph(grid_of(U_POCKET).free, 1)


def test_u_pocket_zone_graph():
    zg = u_pocket()
    d = zg.graph.nodes
    assert [d[v]["active"] for v in POCKET] == [False, False]
    assert d[(2, 1)]["event"] == "born" and d[OPENING]["event"] == "merge"
    assert (d[OPENING]["start"], d[OPENING]["end"], d[OPENING]["need"]) == (0, 2, 1)
    # the lines' active zones need 3 robots at most; rows 2-3 hold 4 zones' worth counting the pocket
    assert [zg.need(k) for k in range(zg.first, zg.last + 1)] == [3, 3, 3, 3, 3, 2, 2]


@pytest.mark.parametrize("step", ["front", "zone"])
def test_eager_waves_clear_the_pocket_from_its_opening_once_the_line_opens_it(step):
    zg = u_pocket()
    w = clearing_waves(zg, step=step)
    assert kinds(w) == [("line", k, 0) for k in range(5)] + [("pocket", 4, 1), ("pocket", 4, 2),
                                                              ("line", 5, 0), ("line", 6, 0)]
    assert [x.cleared for x in w if x.kind == "pocket"] == [((3, 1),), ((2, 1),)]
    # while the pocket is cleared, the whole of line 4 stands guard: 1 + 2 robots, and 1 in the pocket
    assert w[5].guards == ((3, 1), (4, 0), (4, 1)) and w[6].guards == ((2, 1), (4, 0), (4, 1))
    assert [x.need(zg) for x in w] == [3, 3, 3, 3, 3, 4, 4, 2, 2]
    assert (w.bound, w.bound_wave) == (4, 5)


@pytest.mark.parametrize("step", ["front", "zone"])
def test_with_a_budget_below_the_eager_bound_the_pocket_waits_with_its_opening_guarded(step):
    zg = u_pocket()
    w = clearing_waves(zg, budget=3, step=step)
    # the line moves on to line 5 first, the opening (4, 0) still among the guards; there the right part
    # has narrowed to one robot, and the pocket fits beside the line
    assert kinds(w) == [("line", k, 0) for k in range(6)] + [("pocket", 5, 1), ("pocket", 5, 2), ("line", 6, 0)]
    assert w[5].cleared == ((5, 0), (5, 1)) and w[5].guards == ((4, 0), (5, 0), (5, 1))
    assert OPENING not in w[6].guards  # released once the pocket's first zone is clear
    assert [x.need(zg) for x in w] == [3, 3, 3, 3, 3, 3, 3, 3, 2]
    assert w.bound == 3 <= 3
    assert least_team(zg).bound == 3


def test_a_budget_too_small_for_the_line_itself_clears_the_pocket_last():
    zg = u_pocket()
    w = clearing_waves(zg, budget=2)
    assert w.bound == 3 > 2  # the line needs 3: no order keeps within 2
    # the pocket never fits beside the line: its opening is guarded to the last line, then it is cleared
    assert kinds(w) == [("line", k, 0) for k in range(7)] + [("pocket", 6, 1), ("pocket", 6, 2)]
    assert [OPENING in x.guards for x in w] == [False] * 4 + [True] * 3 + [False] * 2


def test_the_u_pocket_is_swept_securely_below_the_row_scan():
    inst = Instance(grid=grid_of(U_POCKET), sensor=Sensor(1))
    plan = sweepopt.sweep(inst)
    # the row scan counts the pocket on rows 2-3 (1 + 1 + 2 = 4); waiting for it saves a robot
    assert plan.meta["bounds"]["row_scan"] == 4 and plan.meta["bounds"]["assignment"] == 3
    assert plan.n_robots == 3 and plan.report["secure"] and plan.meta["executor"]["forced"] == 0


def _line_floor(zg) -> int:
    return max((zg.need(k) for k in range(zg.first, zg.last + 1)), default=0)


@pytest.mark.parametrize("rows", [U_POCKET,
                                  [".......", "..###..", "..#.#..", "......."],
                                  ["......####", "...#..####", "...#..####", "...#..####", "####..####",
                                   "####......", "####......"]])
@pytest.mark.parametrize("radius", [1, 2])
def test_least_team_between_the_line_need_and_the_eager_bound_on_hand_drawn_maps(rows, radius):
    zg = zone_graph(grid_of(rows).free, radius)
    least = least_team(zg)
    assert _line_floor(zg) <= least.bound <= min(clearing_waves(zg, step=s).bound for s in ("front", "zone"))


@given(grids(min_side=3, max_side=12, max_density=0.35))
def test_least_team_between_the_line_need_and_the_eager_bound(grid):
    comp = swept_component(grid.free)
    for radius in (1, 2):
        zg = zone_graph(comp, radius)
        least = least_team(zg)
        assert _line_floor(zg) <= least.bound <= clearing_waves(zg).bound
        # the waves it returns keep within their own bound, and clear every zone once
        assert max(w.need(zg) for w in least) == least.bound
        cleared = [v for w in least for v in w.cleared]
        assert sorted(cleared) == sorted(zg.graph.nodes)


# -- the line keeper ---------------------------------------------------------------------------------

ROOM = GridMap(np.zeros((7, 5), dtype=bool))  # an open room, 5 columns: two robots at R = 1 see it across


def test_a_sideways_step_out_of_the_line_is_held_back_while_the_neighbour_moves_on():
    sensor = Sensor(1)
    # the line stands on row 1 (robot 0 sees columns 0-2, robot 1 columns 3-4); then robot 0 is to
    # take (2, 0) and robot 1 (3, 3).  At step 2 robot 1 goes down from (2, 4) to (3, 4) while robot 0
    # would step sideways from (2, 1) to (2, 0): column 2 would be seen by nobody, and contamination
    # from row 4 would run up it to row 0, cleared and out of sight.  Robot 0 is held one step.
    ex = execute(ROOM, sensor, [(1, 1), (1, 4)], [[(2, 0), (3, 3)], [(5, 1), (5, 3)]])
    assert ex.holds == 1 and ex.forced == [] and not ex.stalled
    assert ex.paths[0][:4] == [(1, 1), (2, 1), (2, 1), (2, 0)]
    assert ex.paths[1][:4] == [(1, 4), (2, 4), (3, 4), (3, 3)]
    plan = plan_of(ex.paths, ROOM, sensor)
    rep = check(plan, ROOM)
    assert rep["secure"] and rep["breaches"] == 0

    # the same decision, asked of the keeper itself at step 1
    keeper = LineKeeper(ROOM, sensor, [(2, 1), (2, 4)])
    keeper.contaminated[:] = False
    keeper.contaminated[4 * 5:] = True  # rows 4-6 unseen since the start; row 0 cleared, out of sight
    assert keeper.safe({0: (2, 0), 1: (3, 4)}) is None  # together: the line gives way
    counts, seen, contaminated = keeper.trial({0: (2, 0), 1: (3, 4)})
    lost = keeper.breach(contaminated).reshape(ROOM.shape)
    assert lost[0].all() and lost[1:].sum() == 0  # up column 2 to row 0, then all along it
    assert keeper.safe({1: (3, 4)}) is not None  # robot 1 alone keeps it
    assert keeper.safe({0: (2, 0)}) is None      # robot 0 alone does not


# two robots bound for one cell, (0, 5): robot 0, from (0, 4), would break the line; robot 1, from
# (1, 5), would not
CORNER = ["......",
          "..#...",
          "....##",
          "...#.#",
          "......"]


def test_a_robot_held_for_a_conflict_moves_when_the_other_robots_move_is_held_back():
    grid, sensor = grid_of(CORNER), Sensor(1)
    keeper = LineKeeper(grid, sensor, [(0, 4), (1, 5)])
    rows = np.arange(grid.height * grid.width) // grid.width
    keeper.contaminated = keeper.free & ~keeper.seen & (rows >= 2)  # below the line on row 1
    keeper.guard = keeper.free & (rows == 0)  # row 0 is cleared and must stay so
    target = (0, 5)
    # robot 0 stepping right would leave column 3 to nobody: contamination runs up it from row 2
    assert keeper.safe({0: target}) is None
    assert keeper.safe({1: target}) is not None  # robot 1 stepping up loses only walls (row 2)
    out = Execution(paths=[])
    moves, state = safe_moves(keeper, [target, target], {0: target, 1: target}, None, out)
    assert moves == {1: target} and state is not None
    assert out.holds == 1 and out.blocked == 0  # robot 0 held back for the line, robot 1 not for robot 0


def test_the_executor_counts_a_move_made_on_the_second_pass_once_never_below_zero():
    # on the default terrain at R = 1 (left to right) moves held back at first for the line are made on
    # the pass for conflicts; they were taken off the conflict count, which went to -2 (holds 24)
    from sweepopt.sweep import solver

    inst = sweepopt.load_instance(sweepopt.bundled_instance("default")).replace(range=1)
    p = solver._sweep_once(inst, robots=None, direction="left-to-right", time_limit=20, progress=None,
                           pacing="relay")
    ex = p.meta["executor"]
    assert p.report["secure"] and ex["blocked"] == 0 and ex["holds"] == 22


# a room (rows 0-2) over a corridor one cell wide: the robot in the corridor's mouth alone seals it
MOUTH = [".....",
         ".....",
         ".....",
         "##.##",
         "##.##",
         "##.##",
         "##.##"]


def test_leaving_a_corridor_mouth_that_one_robot_alone_seals_is_forced_and_recorded():
    grid, sensor = grid_of(MOUTH), Sensor(1)
    room = np.zeros(grid.shape, dtype=bool)
    room[:3] = True  # the cleared area the phase must keep clear
    ex = execute(grid, sensor, [(3, 2)], [[(0, 0)]], guards=lambda p: room.ravel())
    assert not ex.stalled and ex.paths[0][-1] == (0, 0)
    assert ex.forced, "every way to (0, 0) lets the corridor into the room"
    assert ex.holds > 0  # each forced move was first held back
    for (step, robot, n), cells in zip(ex.forced, ex.breaches):
        assert robot == 0 and n == len(cells) > 0 and 1 <= step <= len(ex.paths[0]) - 1
        assert all(room[c] for c in cells)
    assert not check(plan_of(ex.paths, grid, sensor), grid)["secure"]


def test_the_keeper_holds_nothing_where_every_move_is_safe():
    ex = execute(ROOM, Sensor(1), [(1, 1), (1, 3)], [[(r, 1), (r, 3)] for r in range(2, 6)])
    assert ex.holds == 0 and ex.forced == [] and ex.phase_ends == [1, 2, 3, 4]


# -- the timing LP -----------------------------------------------------------------------------------

# two roles, three stages.  Role 0: (0, 0) -> (0, 4) -> (0, 5), legs of 4 and 1; role 1: (2, 0) -> (2, 1)
# -> (2, 6), legs of 1 and 5.  At stage 1 the two are linked (each leaves only once the other stands).
ROUTE = [[(0, 0), (0, 4), (0, 5)], [(2, 0), (2, 1), (2, 6)]]
LINK = [[[], []], [[1], [0]], [[], []]]


def test_timing_lp_on_two_linked_roles():
    t = timing_lp(ROUTE, LINK)
    assert t.solver.status == "optimal"
    # role 0 reaches its stop of stage 1 at 4 and leaves at once; role 1 may not leave before role 0
    # stands, so it leaves at 4 and arrives at 4 + 5 = 9: the mission time
    assert t.arrive[0, 1] == pytest.approx(4) and t.depart[0, 1] == pytest.approx(4)
    assert t.depart[1, 1] == pytest.approx(4)
    assert t.arrive[1, 2] == pytest.approx(9)
    assert t.mission_time == pytest.approx(9)
    assert t.summary()["mission_time_bound"] == pytest.approx(9)
    assert t.size == {"columns": 2 * 2 * 3 + 1, "rows": 16}  # per role: a >= 0, 3 x (d >= a), 2 legs, 1 link, M >= a
    # no role leaves before it arrives, and legs take their length
    for r, rt in enumerate(ROUTE):
        for p in range(len(rt) - 1):
            leg = abs(rt[p][0] - rt[p + 1][0]) + abs(rt[p][1] - rt[p + 1][1])
            assert t.depart[r, p] >= t.arrive[r, p] - 1e-9
            assert t.arrive[r, p + 1] >= t.depart[r, p] + leg - 1e-9


def test_a_zone_waits_for_the_first_robots_that_see_its_run_whole():
    # a run of columns 0..7 at R = 2; roles 10..13 stand on columns 1, 3, 5, 7 and arrive at 5, 0, 0, 9
    # the first two to arrive (3 and 5: columns 1..7) miss column 0, so the third (column 1) comes in;
    # then column 3 is not needed (1 and 5 see 0..7); the last (column 7, at 9) nobody waits on
    assert _cover([10, 11, 12, 13], [1, 3, 5, 7], np.array([5, 0, 0, 9]), 0, 7, 2) == [10, 12]
    # then thinned, latest first: columns 2 and 6 see 0..8 without column 3
    assert _cover([0, 1, 2], [2, 3, 6], np.array([0, 1, 2]), 0, 8, 2) == [0, 2]
    # the first to arrive alone sees the run: nobody else is waited on
    assert _cover([4, 5, 6], [2, 3, 4], np.array([1, 0, 2]), 1, 5, 2) == [5]
    # if even all of them leave a hole, all are kept
    assert _cover([0, 1], [0, 9], np.array([0, 0]), 0, 9, 2) == [0, 1]


def test_timing_lp_without_links_is_the_longest_route():
    t = timing_lp(ROUTE, [[[], []]] * 3)
    assert t.mission_time == pytest.approx(6)  # role 1: 1 + 5; role 0: 4 + 1
    assert t.depart[1, 1] == pytest.approx(t.arrive[1, 1])


def test_timing_lp_waiting_is_what_the_chain_needs():
    t = timing_lp(ROUTE, LINK)
    assert t.arrive[1, 1] == pytest.approx(1)
    assert t.waiting == pytest.approx(3)


# -- roles chained by the walk, not the Manhattan distance ---------------------------------------------

# (1, 5) is a wall: from (1, 6) to (1, 0) is 6 apart but a walk of 10 (down round the walls)
WALLED = GridMap(np.array([[c == "#" for c in row] for row in ["..#.#..", ".....#.", "....#..", "......."]]))


def test_walk_lengths_go_round_walls_and_say_when_cells_are_apart():
    w = WalkLengths(WALLED)
    assert w((1, 6), (1, 0)) == 10 and w.manhattan((1, 6), (1, 0)) == 6
    assert w((3, 0), (3, 6)) == 6  # a free straight line: no search
    split = GridMap(np.array([[False, True, False]]))
    assert WalkLengths(split)((0, 0), (0, 2)) == float("inf")


def test_roles_are_chained_by_the_walk():
    starts, stops = [(1, 6), (2, 1)], [[(1, 0), (3, 1)]]
    # by Manhattan distance (7 against 9) role 0 would walk round the walls: 10 + 1 = 11 moves
    assert roles(starts, stops) == [[(1, 6), (1, 0)], [(2, 1), (3, 1)]]
    # by the walk the two cross over: 7 + 2 = 9 moves
    assert roles(starts, stops, WalkLengths(WALLED)) == [[(1, 6), (3, 1)], [(2, 1), (1, 0)]]


def test_timing_lp_legs_take_their_walk():
    route = [[(1, 6), (1, 0)]]
    assert timing_lp(route, [[[]], [[]]]).mission_time == pytest.approx(6)
    assert timing_lp(route, [[[]], [[]]], length=WalkLengths(WALLED)).mission_time == pytest.approx(10)


@given(grids(min_side=1, max_side=9, max_density=0.4, connected=False), st.integers(0, 2**31 - 1))
def test_walk_lengths_are_the_shortest_paths(grid, seed):
    from sweepopt.paths.astar import bfs_distances

    free = [tuple(map(int, c)) for c in np.argwhere(grid.free)]
    rng = np.random.default_rng(seed)
    a, b = free[rng.integers(len(free))], free[rng.integers(len(free))]
    true = bfs_distances(grid, a)
    w = WalkLengths(grid)
    # the staircase test says exactly when the walk is the Manhattan distance
    assert w.monotone(a, b) == (true[b] == w.manhattan(a, b))
    assert w(a, b) == true[b]
    targets = free[: 6]
    assert np.array_equal(WalkLengths(grid).rows([a], targets, None)[0], [true[t] for t in targets])
    # within a limit, farther pairs get the limit plus one (a lower bound)
    near = WalkLengths(grid).rows([a], targets, 2)[0]
    assert np.array_equal(near, [true[t] if true[t] <= 2 else 3 for t in targets])


def test_walk_lengths_stop_searching_when_their_time_is_up():
    w = WalkLengths(WALLED, stop=0.0)  # long past
    assert w.expired and w((1, 6), (1, 0)) == 6  # the Manhattan distance stands in
    assert w((3, 0), (3, 6)) == 6  # what is known without a search is still exact
    # roles are still chained (on the lower bounds)
    assert roles([(1, 6), (2, 1)], [[(1, 0), (3, 1)]], w) == [[(1, 6), (1, 0)], [(2, 1), (3, 1)]]


def test_walk_lengths_search_in_chunks(monkeypatch):
    monkeypatch.setattr(WalkLengths, "ROW_CELLS", 1)  # one source per Dijkstra call
    got = WalkLengths(WALLED).rows([(1, 6), (2, 1), (0, 0)], [(1, 0), (3, 1)], None)
    assert got.tolist() == [[10.0, 7.0], [2.0, 1.0], [1.0, 4.0]]


@given(grids(min_side=3, max_side=9, max_density=0.35), st.integers(1, 4), st.integers(0, 2**31 - 1))
def test_roles_match_each_stage_at_least_total_walk(grid, n, seed):
    import itertools

    free = [tuple(map(int, c)) for c in np.argwhere(grid.free)]
    if len(free) < 2 * n:
        return
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(free), 2 * n, replace=False)
    starts, stops = [free[i] for i in pick[:n]], [free[i] for i in pick[n:]]
    w = WalkLengths(grid)
    route = roles(starts, [stops], w)
    assert sorted(r[1] for r in route) == sorted(stops)
    best = min(sum(w(a, b) for a, b in zip(starts, perm)) for perm in itertools.permutations(stops))
    assert sum(w(r[0], r[1]) for r in route) == best


# -- the assignment over the stages: a dead end frees a robot ------------------------------------------



def test_assignment_over_the_waves_transfers_the_robot_a_dead_end_frees():
    zg = zone_graph(grid_of(DEAD_END).free, 1)
    waves = clearing_waves(zg)
    layers = [w.guards for w in waves]
    assert layers == [((0, 0),), ((1, 0), (1, 1)), ((2, 0), (2, 1)), ((3, 0), (3, 1)), ((4, 0),), ((5, 0),),
                      ((6, 0),)]
    a = assign_robots(zg, 2, layers)
    assert a.solver.status == "optimal"
    assert {k: n for k, n in a.holds.items()} == {
        (0, (0, 0)): 2, (1, (1, 0)): 1, (1, (1, 1)): 1, (2, (2, 0)): 1, (2, (2, 1)): 1,
        (3, (3, 0)): 1, (3, (3, 1)): 1, (4, (4, 0)): 2, (5, (5, 0)): 2, (6, (6, 0)): 2}
    # stage 3 -> 4: one robot continues down the right corridor, the other leaves the dead end and is
    # transferred behind the line to (4, 0): up the left corridor, across the hall and down the right one
    assert a.flows[(3, (3, 0), (4, 0))] == 1 and a.flows[(3, (3, 1), (4, 0))] == 1
    assert [(u, v, n) for u, v, n, _ in a.transfers] == [((3, 0), (4, 0), 1)]
    # its zone-graph distance: 7 edges of 1 + |centre shift| (centres 1, 1, 1, 2.5, 4.5, 4.5, 4.5, 4.5)
    assert a.transfers[0][3] == pytest.approx(10.5) and a.travel == pytest.approx(10.5)
    assert a.behind == {}
    s = a.summary()
    assert s["transfers"] == 1 and s["stages"] == 7 and s["status"] == "optimal"


def test_assignment_over_the_waves_with_a_spare_robot_waits_behind_the_narrow_corridor():
    zg = zone_graph(grid_of(DEAD_END).free, 1)
    layers = [w.guards for w in clearing_waves(zg)]
    a = assign_robots(zg, 3, layers)
    assert a.holds[(4, (4, 0))] == 3 and a.behind == {(4, (4, 0)): 1}  # 3 robots, 2 cells
    assert sum(n for (s, _), n in a.holds.items() if s == 0) == 3
    assert [(u, v, n) for u, v, n, _ in a.transfers] == [((3, 0), (4, 0), 1)]


# -- the time limit ----------------------------------------------------------------------------------

def test_time_limit_on_the_bundled_default_terrain_is_secure():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"), range=2)
    plan = sweepopt.sweep(inst, time_limit=10.0)
    assert plan.meta["stopped"] == "secure" and plan.report["secure"]
    assert not [v for v in plan.report.violations if v.kind == "recontamination"]


@pytest.mark.parametrize("limit", [0.05, 0.5, 1.5])
def test_time_limit_on_a_mid_map_returns_a_labelled_plan(maps_dir, limit):
    inst = sweepopt.load_instance(maps_dir / "random-64-64-10.map", range=2)
    t0 = time.perf_counter()
    plan = sweepopt.sweep(inst, time_limit=limit)
    took = time.perf_counter() - t0
    assert took < limit + 3.0  # the assignment MILP gets at least 0.3 s, the rest is start-up (on a busy machine)
    stopped = plan.meta["stopped"]
    assert stopped in ("time", "secure", "stalled", "forced")  # the kept plan says why it ended
    assert plan.report is not None and check(plan, inst.grid)["secure"] == plan.report["secure"]
    assert (stopped == "secure") == plan.report["secure"]
    if stopped == "time":
        assert plan.meta["executor"]["hurried"]


@pytest.mark.parametrize("name", ["room-32-32-4", "maze-32-32-2"])
def test_secure_plans_count_breaches_swept_again_but_list_no_recontamination(maps_dir, name):
    inst = sweepopt.load_instance(maps_dir / f"{name}.map", range=2)
    plan = sweepopt.sweep(inst, time_limit=30)
    rep = plan.report
    assert plan.meta["stopped"] == "secure" and rep["secure"] and rep["valid"]
    assert rep["contaminated_end"] == 0
    assert [v for v in rep.violations if v.kind == "recontamination"] == []


def test_an_unknown_pacing_is_refused_with_the_valid_ones():
    from sweepopt.errors import UnknownOptionError
    from sweepopt.sweep.solver import sweep_milp

    inst = sweepopt.Instance(grid=GridMap(np.zeros((4, 3), bool)), sensor=Sensor(1))
    with pytest.raises(UnknownOptionError, match="valid: auto, relay, stages"):
        sweep_milp(inst, pacing="fast")


def test_timed_roles_give_the_far_stop_to_the_role_that_arrives_first():
    """Two roles on a row: one reaches (0, 8) at step 1, the other (0, 10) at step 20. Least walk
    sends the late one on to the far stop (0, 40), arriving at 50; chained by arrival the early one
    goes (arriving at 33) and the late one steps to (0, 9) (at 21)."""
    starts = [(0, 7), (0, 30)]
    stages = [[(0, 8), (0, 10)], [(0, 9), (0, 40)]]
    assert roles(starts, stages) == [[(0, 7), (0, 8), (0, 9)], [(0, 30), (0, 10), (0, 40)]]
    unlinked = lambda p, cells: [[] for _ in cells]  # noqa: E731
    assert timed_roles(starts, stages, None, unlinked) == [[(0, 7), (0, 8), (0, 40)], [(0, 30), (0, 10), (0, 9)]]
    assert roles(starts, stages, linked=unlinked) == timed_roles(starts, stages, None, unlinked)
    # linked to the late role at (0, 8), the early one leaves at 20 too: the far stop is then reached
    # sooner from (0, 10) (50 against 52), as least walk has it
    both = lambda p, cells: [[1], [0]] if p == 1 else [[], []]  # noqa: E731
    assert timed_roles(starts, stages, None, both) == [[(0, 7), (0, 8), (0, 9)], [(0, 30), (0, 10), (0, 40)]]
