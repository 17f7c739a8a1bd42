"""Cutting a closed tour into near-equal parts and sending robots to them (the paper's split)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..grid import GridMap
from ..paths.astar import astar, bfs_distances
from ..types import Cell

__all__ = ["equal_cuts", "assign_parts", "build_paths", "step_costs"]


def step_costs(grid: GridMap, cycle: np.ndarray) -> np.ndarray:
    """Cost of each move of the closed walk (move k goes from ``cycle[k]`` to ``cycle[k + 1 mod K]``)."""
    if grid.weights is None:
        return np.ones(len(cycle))
    w = grid.weights
    nxt = np.roll(cycle, -1, axis=0)
    return 0.5 * (w[cycle[:, 0], cycle[:, 1]] + w[nxt[:, 0], nxt[:, 1]])


def equal_cuts(grid: GridMap, cycle: np.ndarray, n: int) -> np.ndarray:
    """Start indices of ``n`` parts of near-equal cost; part ``i`` is ``cycle[cuts[i] : cuts[i + 1]]``.

    >>> import numpy as np
    >>> g = GridMap(np.zeros((1, 8), bool))
    >>> equal_cuts(g, np.zeros((8, 2), int), 4).tolist()
    [0, 2, 4, 6]
    """
    k = len(cycle)
    n = min(n, k)
    cost = step_costs(grid, cycle)
    # a part of c cells costs the c - 1 moves inside it; balance the cumulative cost of cells
    cum = np.concatenate([[0.0], np.cumsum(cost)])[:k]
    targets = np.arange(n) * (cum[-1] + cost[-1]) / n
    cuts = np.searchsorted(cum, targets - 1e-9)
    cuts = np.unique(np.clip(cuts, 0, k - 1))
    # guarantee n distinct cuts when K >= n
    if len(cuts) < n:
        cuts = np.round(np.arange(n) * k / n).astype(int)
    return cuts.astype(np.int64)


def parts_of(cycle: np.ndarray, cuts: np.ndarray) -> list[np.ndarray]:
    k = len(cycle)
    out = []
    for i, c in enumerate(cuts):
        e = cuts[i + 1] if i + 1 < len(cuts) else k
        out.append(cycle[c:e])
    return out


def assign_parts(grid: GridMap, starts: list[Cell], part_firsts: list[Cell]) -> list[int]:
    """Which part each robot takes: a min-max-minded assignment on shortest travel (squared moves)."""
    d = bfs_distances(grid, list(starts))  # (N, H, W)
    fr = np.array([p[0] for p in part_firsts])
    fc = np.array([p[1] for p in part_firsts])
    cost = d[:, fr, fc]
    cost = np.where(np.isfinite(cost), cost, 1e9)
    rows, cols = linear_sum_assignment(cost**2)
    out = [0] * len(starts)
    for r, c in zip(rows, cols):
        out[int(r)] = int(c)
    return out


def build_paths(grid: GridMap, parts: list[np.ndarray], starts: list[Cell] | None,
                assignment: list[int] | None = None) -> list[np.ndarray]:
    """Per robot: travel (A*) from its start to its part's first cell, then the part."""
    if starts is None:
        return [p.copy() for p in parts]
    if assignment is None:
        assignment = assign_parts(grid, starts, [tuple(map(int, p[0])) for p in parts])
    paths = []
    for start, j in zip(starts, assignment):
        part = parts[j]
        first = (int(part[0, 0]), int(part[0, 1]))
        travel = astar(grid, start, first)
        paths.append(np.vstack([np.asarray(travel[:-1], dtype=np.int64).reshape(-1, 2), part]))
    return paths
