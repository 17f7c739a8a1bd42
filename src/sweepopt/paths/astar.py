"""A* on the 4-connected grid, and BFS distance fields.

Moves go to a 4-adjacent free cell and cost 1 (or, on weighted maps with ``weighted=True``, the mean
of the two cells' terrain weights).  The heuristic is the Manhattan distance times the smallest weight,
so A* returns a shortest path.
"""

from __future__ import annotations

import heapq
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path

from ..errors import InstanceError, NoPathError
from ..grid import GridMap
from ..types import NEIGHBOURS, Cell, Path

__all__ = ["astar", "astar_length", "bfs_distances", "grid_graph"]


def _check_cell(grid: GridMap, cell: Cell, what: str) -> Cell:
    cell = (int(cell[0]), int(cell[1]))
    if not grid.in_bounds(cell):
        raise InstanceError(f"{what} {list(cell)} is outside the {grid.height}x{grid.width} map")
    if not grid.is_free(cell):
        raise InstanceError(f"{what} {list(cell)} is on an obstacle")
    return cell


def astar(grid: GridMap, start: Cell, goal: Cell, *, weighted: bool = False,
          blocked: frozenset[Cell] | set[Cell] = frozenset()) -> Path:
    """Shortest 4-connected path from ``start`` to ``goal``, both included.

    ``blocked`` cells are treated as obstacles (the ends excepted).  Raises :class:`NoPathError`
    when the goal cannot be reached.

    >>> import numpy as np
    >>> g = GridMap(np.array([[0, 0, 0], [1, 1, 0], [0, 0, 0]], bool))
    >>> astar(g, (0, 0), (2, 0))
    [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0)]
    """
    start = _check_cell(grid, start, "start")
    goal = _check_cell(grid, goal, "goal")
    if start == goal:
        return [start]
    obs = grid.obstacles
    h, w = grid.shape
    weights = grid.weights if (weighted and grid.weights is not None) else None
    wmin = float(weights[grid.free].min()) if weights is not None else 1.0
    gr, gc = goal

    def heur(r: int, c: int) -> float:
        return (abs(r - gr) + abs(c - gc)) * wmin

    g_cost: dict[Cell, float] = {start: 0.0}
    parent: dict[Cell, Cell] = {}
    counter = 0
    heap: list[tuple[float, float, int, Cell]] = [(heur(*start), -0.0, counter, start)]
    closed: set[Cell] = set()
    while heap:
        _, neg_g, _, cur = heapq.heappop(heap)
        g = -neg_g  # entries hold -g for the tie-break (deeper first)
        if cur in closed:
            continue
        if cur == goal:
            path = [cur]
            while cur in parent:
                cur = parent[cur]
                path.append(cur)
            return path[::-1]
        closed.add(cur)
        r, c = cur
        for dr, dc in NEIGHBOURS:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < h and 0 <= nc < w) or obs[nr, nc]:
                continue
            nxt = (nr, nc)
            if nxt in closed or (nxt in blocked and nxt != goal):
                continue
            step = 1.0 if weights is None else 0.5 * (weights[r, c] + weights[nr, nc])
            ng = g + step
            if ng < g_cost.get(nxt, float("inf")):
                g_cost[nxt] = ng
                parent[nxt] = cur
                counter += 1
                # tie-break towards larger g (deeper nodes) to expand fewer nodes
                heapq.heappush(heap, (ng + heur(nr, nc), -ng, counter, nxt))
    raise NoPathError(f"no path from {list(start)} to {list(goal)}: they are not connected")


def astar_length(grid: GridMap, start: Cell, goal: Cell) -> int:
    """Number of moves on a shortest path (raises :class:`NoPathError`)."""
    return len(astar(grid, start, goal)) - 1


@lru_cache(maxsize=8)
def _graph(grid: GridMap) -> sp.csr_matrix:
    h, w = grid.shape
    free = grid.free
    idx = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    right = free[:, :-1] & free[:, 1:]
    rows.append(idx[:, :-1][right])
    cols.append(idx[:, 1:][right])
    down = free[:-1, :] & free[1:, :]
    rows.append(idx[:-1, :][down])
    cols.append(idx[1:, :][down])
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    data = np.ones(len(r) * 2)
    return sp.csr_matrix((data, (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(h * w, h * w))


def grid_graph(grid: GridMap) -> sp.csr_matrix:
    """Sparse adjacency matrix of the free cells (flat indices ``r * width + c``), unit weights."""
    return _graph(grid)


def bfs_distances(grid: GridMap, sources: list[Cell] | Cell) -> np.ndarray:
    """Move counts from each source to every cell: ``(len(sources), H, W)`` floats, ``inf`` if unreachable.

    A single cell gives an ``(H, W)`` array.
    """
    single = isinstance(sources, tuple) and len(sources) == 2 and isinstance(sources[0], (int, np.integer))
    srcs = [sources] if single else list(sources)
    for s in srcs:
        _check_cell(grid, s, "source")
    idx = [int(r) * grid.width + int(c) for r, c in srcs]
    d = shortest_path(_graph(grid), unweighted=True, directed=False, indices=idx)
    d = np.asarray(d).reshape(len(srcs), grid.height, grid.width)
    return d[0] if single else d
