"""Cooperative A*: conflict-free plans, BFS-optimal single robots, sync points, error paths."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sweepopt import GridMap, InstanceError, NoPathError, RoutingError, UnknownOptionError
from sweepopt.check.moves import conflicts, step_violations
from sweepopt.paths import astar_length, bfs_distances
from sweepopt.paths.cooperative import ORDERS, cooperative_astar, plan_mapf, sum_of_costs

from .strategies import grids


def stacked(paths) -> np.ndarray:
    T = max(len(p) for p in paths)
    return np.stack([np.vstack([p, np.repeat(p[-1:], T - len(p), axis=0)]) for p in paths], axis=1)


def assert_sound(grid, paths, starts, goals):
    assert not step_violations(grid, tuple(paths))
    nv, ns, _ = conflicts(stacked(paths), grid.width)
    assert (nv, ns) == (0, 0)
    for p, s, g in zip(paths, starts, goals):
        assert tuple(p[0]) == tuple(s) and tuple(p[-1]) == tuple(g)


@st.composite
def teams(draw):
    g = draw(grids(min_side=4, max_side=12, max_density=0.25))
    free = [tuple(c) for c in np.argwhere(g.free).tolist()]
    n = draw(st.integers(1, min(6, len(free) // 2)))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    pick = rng.permutation(len(free))
    starts = [free[k] for k in pick[:n]]
    goals = [free[k] for k in rng.permutation(len(free))[:n]]
    return g, starts, goals


@given(teams(), st.sampled_from(ORDERS.keys()))
def test_plans_never_have_conflicts(team, order):
    g, starts, goals = team
    try:
        paths = plan_mapf(g, starts, goals, order=order)
    except NoPathError as e:  # allowed, but it must say who and which leg
        assert "robot" in str(e) and "leg" in str(e)
        return
    assert_sound(g, paths, starts, goals)


@given(grids(min_side=3, max_side=14), st.data())
def test_single_robot_path_has_bfs_length(g, data):
    free = [tuple(c) for c in np.argwhere(g.free).tolist()]
    s = data.draw(st.sampled_from(free))
    t = data.draw(st.sampled_from(free))
    (p,) = cooperative_astar(g, [s], [[(t, None)]])
    assert len(p) - 1 == astar_length(g, s, t)
    assert_sound(g, [p], [s], [t])


def test_waypoints_are_passed_in_order():
    g = GridMap(np.zeros((5, 5), bool))
    (p,) = cooperative_astar(g, [(0, 0)], [[((4, 0), None), ((0, 4), None), ((4, 4), None)]])
    cells = [tuple(c) for c in p.tolist()]
    i, j = cells.index((4, 0)), cells.index((0, 4))
    assert i < j and cells[-1] == (4, 4)
    assert len(p) - 1 == 4 + 8 + 4


def test_sync_points_make_robots_wait_for_each_other():
    g = GridMap(np.zeros((10, 6), bool))
    # robot 0's sync point is 2 steps away, robot 1's is 8 steps away: both leave at step 8
    starts = [(0, 0), (0, 5)]
    routes = [[((2, 0), 1), ((9, 0), None)], [((8, 5), 1), ((9, 5), None)]]
    p0, p1 = cooperative_astar(g, starts, routes)
    assert_sound(g, [p0, p1], starts, [(9, 0), (9, 5)])
    c0 = [tuple(c) for c in p0.tolist()]
    c1 = [tuple(c) for c in p1.tolist()]
    assert c0.index((2, 0)) == 2 and c1.index((8, 5)) == 8
    assert all(c == (2, 0) for c in c0[2:9])  # robot 0 waits on its sync point until step 8
    assert c0[9] != (2, 0)  # and leaves with the release
    assert len(p0) - 1 == 8 + 7
    assert len(p1) - 1 == 9


def test_sync_lines_in_sequence_and_robots_outside_them():
    g = GridMap(np.zeros((12, 9), bool))
    starts = [(0, 0), (0, 4), (0, 8)]
    routes = [
        [((3, 0), 1), ((6, 0), 2), ((11, 0), None)],
        [((5, 4), 1), ((6, 4), 2), ((11, 4), None)],
        [((11, 8), None)],  # no sync at all
    ]
    paths = cooperative_astar(g, starts, routes)
    assert_sound(g, paths, starts, [(11, 0), (11, 4), (11, 8)])
    c = [[tuple(x) for x in p.tolist()] for p in paths]
    # line 1 released at step 5 (robot 1's arrival), line 2 at max(5 + 3, 5 + 1) = 8
    assert c[0][5] == (3, 0) and c[0][6] != (3, 0)
    assert c[0][8] == (6, 0) and c[1][8] == (6, 4) and c[1][7] == (6, 4)
    assert c[0][9] != (6, 0) and c[1][9] != (6, 4)
    assert len(paths[2]) - 1 == 11


def test_goal_on_the_only_way_is_resolved_by_reordering():
    # a dead-end corridor: robot 0's goal is in the mouth, robot 1 must pass it to reach the end;
    # planned in the given order robot 1 fails, so the phase is replanned with robot 1 first
    obs = np.ones((3, 6), bool)
    obs[1, :] = False
    obs[0, 0] = obs[2, 0] = False
    g = GridMap(obs)
    starts, goals = [(0, 0), (2, 0)], [(1, 2), (1, 5)]
    for restarts in (0, 1):
        paths = plan_mapf(g, starts, goals, restarts=restarts)
        assert_sound(g, paths, starts, goals)
    assert [len(p) - 1 for p in paths] == [4, 6]  # robot 0 follows robot 1 in


def test_impossible_swap_in_a_corridor_fails_clearly():
    g = GridMap(np.zeros((1, 3), bool))
    with pytest.raises(RoutingError, match=r"cooperative A\*: robot \d, leg \[0, \d\] -> \[0, \d\] \(goal\)"):
        plan_mapf(g, [(0, 0), (0, 2)], [(0, 2), (0, 0)])  # the robots block each other: a routing failure


def test_unreachable_goal_names_robot_and_leg():
    obs = np.zeros((3, 5), bool)
    obs[:, 2] = True
    g = GridMap(obs)
    with pytest.raises(NoPathError, match=r"robot 1, leg \[0, 4\] -> \[2, 0\] \(goal\): the target is not connected") as e:
        plan_mapf(g, [(0, 0), (0, 4)], [(2, 1), (2, 0)])
    assert not isinstance(e.value, RoutingError)  # no way at all: the input's fault, not the planner's


def test_too_small_horizon_names_robot_and_leg():
    g = GridMap(np.zeros((1, 8), bool))
    with pytest.raises(NoPathError, match=r"robot 0, leg \[0, 0\] -> \[0, 7\] \(goal\): no conflict-free path "
                                          r"within the horizon \(step 5\)"):
        cooperative_astar(g, [(0, 0)], [[((0, 7), None)]], horizon=5)


def test_sync_point_leg_is_named():
    g = GridMap(np.zeros((1, 8), bool))
    with pytest.raises(NoPathError, match=r"robot 0, leg \[0, 0\] -> \[0, 6\] \(sync point 3\)"):
        cooperative_astar(g, [(0, 0)], [[((0, 6), 3), ((0, 7), None)]], horizon=4)


@pytest.mark.parametrize("starts, routes, match", [
    ([(0, 0), (0, 0)], [[((1, 1), None)], [((1, 2), None)]], "both start on"),
    ([(0, 0), (0, 1)], [[((1, 1), None)], [((1, 1), None)]], "share the goal"),
    ([(0, 0)], [[((1, 1), 2)]], "must have sync None"),
    ([(0, 0)], [[((1, 1), 2), ((1, 2), 1), ((2, 2), None)]], "sync ids must increase"),
    ([(0, 0)], [[]], "is empty"),
    ([(5, 5)], [[((1, 1), None)]], "outside the 3x3 map"),
    ([(0, 0)], [[((1, 1), None)], [((1, 2), None)]], "2 routes for 1 starts"),
    ([(0, 0), (0, 2)], [[((2, 0), 1), ((2, 1), None)], [((2, 0), 1), ((2, 2), None)]], "same cell"),
])
def test_bad_input_is_an_instance_error(starts, routes, match):
    g = GridMap(np.zeros((3, 3), bool))
    with pytest.raises(InstanceError, match=match):
        cooperative_astar(g, starts, routes)


def test_start_on_obstacle_and_bad_order():
    g = GridMap(np.array([[0, 1], [0, 0]], bool))
    with pytest.raises(InstanceError, match="on an obstacle"):
        cooperative_astar(g, [(0, 1)], [[((1, 1), None)]])
    with pytest.raises(InstanceError, match="permutation"):
        cooperative_astar(g, [(0, 0)], [[((1, 1), None)]], order=[1])
    with pytest.raises(UnknownOptionError, match="valid: given, longest-first, shortest-first"):
        plan_mapf(g, [(0, 0)], [(1, 1)], order="random")


def test_progress_and_sum_of_costs():
    g = GridMap(np.zeros((4, 4), bool))
    seen = []
    paths = plan_mapf(g, [(0, 0), (3, 3)], [(3, 0), (0, 1)], progress=lambda s, d, t: seen.append((s, d, t)))
    assert seen[-1] == ("cooperative A*", 2, 2)
    d = bfs_distances(g, [(3, 0), (0, 1)])
    assert sum_of_costs(paths) == int(d[0][0, 0] + d[1][3, 3])
    assert sum_of_costs([np.array([[0, 0], [0, 1], [0, 1]])]) == 1


@st.composite
def synced_teams(draw):
    g, starts, goals = draw(teams())
    free = [tuple(c) for c in np.argwhere(g.free).tolist()]
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    n_lines = draw(st.integers(1, 3))
    routes = [[] for _ in starts]
    for k in range(n_lines):
        cells = rng.permutation(len(free))
        for i in range(len(starts)):
            if rng.random() < 0.7:
                routes[i].append((free[cells[i]], 10 * k + 1))
            if rng.random() < 0.2:
                routes[i].append((free[rng.integers(len(free))], None))
    for i, gl in enumerate(goals):
        routes[i].append((gl, None))
    return g, starts, goals, routes


@given(synced_teams())
def test_sync_lines_hold_on_random_teams(case):
    g, starts, goals, routes = case
    try:
        paths = cooperative_astar(g, starts, routes)
    except NoPathError as e:
        assert "robot" in str(e) and "leg" in str(e)
        return
    assert_sound(g, paths, starts, goals)
    pos = stacked(paths)
    # every sync line has a step at which all its robots stand on their sync points together,
    # and each robot meets its stops in route order
    release = {}
    for k in sorted({s for r in routes for _, s in r if s is not None}):
        members = [(i, c) for i, r in enumerate(routes) for c, s in r if s == k]
        together = [t for t in range(len(pos)) if all(tuple(pos[t, i]) == c for i, c in members)]
        assert together, f"sync line {k} never gathers"
        release[k] = together
    for i, r in enumerate(routes):
        t = 0
        for c, s in r:
            hits = [u for u in range(t, len(pos)) if tuple(pos[u, i]) == c]
            if s is not None:
                hits = [u for u in hits if u in release[s]]
            assert hits, f"robot {i} misses stop {c}"
            t = hits[0]


def test_a_parked_robot_in_the_way_is_moved_on_along_its_route():
    # a 1-wide corridor: robot 0 parks on its sync-1 point, robot 1 (sync 2) must pass that cell;
    # robot 0 is moved on to its sync-3 point at the end of the corridor, ahead of its phase
    g = GridMap(np.zeros((1, 8), bool))
    starts = [(0, 2), (0, 0)]
    routes = [[((0, 3), 1), ((0, 7), 3), ((0, 7), None)], [((0, 5), 2), ((0, 6), None)]]
    paths = cooperative_astar(g, starts, routes, restarts=0)
    assert_sound(g, paths, starts, [(0, 7), (0, 6)])
    c0 = [tuple(x) for x in paths[0].tolist()]
    c1 = [tuple(x) for x in paths[1].tolist()]
    assert c0.index((0, 7)) <= c1.index((0, 5))  # robot 1 follows it down the corridor
