"""A* on the 4-connected grid: known paths, BFS agreement, weighted costs, and errors."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt import GridMap, InstanceError, NoPathError, astar
from sweepopt.paths import astar_length, bfs_distances

from .strategies import grids


def bfs(grid: GridMap, start) -> dict:
    dist = {start: 0}
    queue = deque([start])
    while queue:
        r, c = queue.popleft()
        for nb in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            if grid.is_free(nb) and nb not in dist:
                dist[nb] = dist[(r, c)] + 1
                queue.append(nb)
    return dist


def assert_legal(grid: GridMap, path, start, goal):
    assert path[0] == start and path[-1] == goal
    for a, b in zip(path, path[1:]):
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1
    assert all(grid.is_free(c) for c in path)


# -- known answers ---------------------------------------------------------------------------------
def test_path_around_a_wall():
    g = GridMap(np.array([[0, 0, 0], [1, 1, 0], [0, 0, 0]], bool))
    assert astar(g, (0, 0), (2, 0)) == [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0)]
    assert astar_length(g, (0, 0), (2, 0)) == 6


def test_start_equals_goal():
    g = GridMap(np.zeros((2, 2), bool))
    assert astar(g, (1, 1), (1, 1)) == [(1, 1)]


def test_blocked_cells_force_a_detour():
    g = GridMap(np.zeros((3, 3), bool))
    path = astar(g, (1, 0), (1, 2), blocked={(1, 1)})
    assert len(path) == 5 and (1, 1) not in path
    assert astar(g, (1, 0), (1, 1), blocked={(1, 1)}) == [(1, 0), (1, 1)]  # the goal itself is allowed


def test_weighted_path_avoids_heavy_cells():
    obs = np.zeros((3, 3), bool)
    w = np.ones((3, 3))
    w[1, 1] = 100.0
    g = GridMap(obs, weights=w)
    assert (1, 1) in astar(g, (1, 0), (1, 2))  # unweighted by default: straight through
    path = astar(g, (1, 0), (1, 2), weighted=True)
    assert (1, 1) not in path and len(path) == 5


def test_bfs_distances_known_field():
    g = GridMap(np.array([[0, 0, 0], [1, 1, 0], [0, 0, 0]], bool))
    d = bfs_distances(g, (0, 0))
    assert d.shape == (3, 3)
    assert d[2, 0] == 6 and d[0, 2] == 2 and np.isinf(d[1, 0])
    assert bfs_distances(g, [(0, 0), (2, 0)]).shape == (2, 3, 3)


# -- properties ------------------------------------------------------------------------------------
@settings(max_examples=120)
@given(grids(max_side=12, max_density=0.35, connected=False), st.integers(0, 2**16))
def test_astar_length_equals_bfs_length(grid, seed):
    rng = np.random.default_rng(seed)
    free = [tuple(map(int, c)) for c in np.argwhere(grid.free)]
    start = free[rng.integers(len(free))]
    dist = bfs(grid, start)
    d_field = bfs_distances(grid, start)
    for goal in [free[i] for i in rng.integers(0, len(free), size=5)]:
        if goal in dist:
            path = astar(grid, start, goal)
            assert_legal(grid, path, start, goal)
            assert len(path) - 1 == dist[goal] == d_field[goal]
        else:
            assert np.isinf(d_field[goal])
            with pytest.raises(NoPathError):
                astar(grid, start, goal)


def dijkstra_cost(grid: GridMap, start, goal) -> float:
    import heapq

    dist = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        d, cur = heapq.heappop(heap)
        if cur == goal:
            return d
        if d > dist[cur]:
            continue
        for nb in grid.neighbours(cur):
            nd = d + grid.move_cost(cur, nb)
            if nd < dist.get(nb, float("inf")):
                dist[nb] = nd
                heapq.heappush(heap, (nd, nb))
    return float("inf")


@given(grids(max_side=10, max_density=0.3), st.integers(0, 2**16))
def test_weighted_astar_cost_equals_dijkstra(grid, seed):
    rng = np.random.default_rng(seed)
    g = GridMap(grid.obstacles, weights=rng.uniform(0.5, 4.0, grid.shape))
    free = [tuple(map(int, c)) for c in np.argwhere(g.free)]
    start, goal = free[rng.integers(len(free))], free[rng.integers(len(free))]
    path = astar(g, start, goal, weighted=True)
    assert_legal(g, path, start, goal)
    cost = sum(g.move_cost(a, b) for a, b in zip(path, path[1:]))
    assert cost == pytest.approx(dijkstra_cost(g, start, goal))


# -- errors ----------------------------------------------------------------------------------------
def test_no_path_when_disconnected():
    g = GridMap(np.array([[0, 1, 0]], bool))
    with pytest.raises(NoPathError, match=r"no path from \[0, 0\] to \[0, 2\]"):
        astar(g, (0, 0), (0, 2))


@pytest.mark.parametrize("start, goal, match", [
    ((0, 1), (0, 0), r"start \[0, 1\] is on an obstacle"),
    ((0, 0), (0, 1), r"goal \[0, 1\] is on an obstacle"),
    ((5, 0), (0, 0), r"start \[5, 0\] is outside the 1x3 map"),
    ((0, 0), (0, -1), r"goal \[0, -1\] is outside"),
])
def test_bad_ends(start, goal, match):
    g = GridMap(np.array([[0, 1, 0]], bool))
    with pytest.raises(InstanceError, match=match):
        astar(g, start, goal)


def test_bfs_source_on_obstacle():
    g = GridMap(np.array([[0, 1, 0]], bool))
    with pytest.raises(InstanceError, match="source"):
        bfs_distances(g, (0, 1))
