"""Cutting a closed tour into near-equal parts and sending robots to them (the paper's split)."""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..grid import GridMap
from ..paths.astar import astar, bfs_distances
from ..types import Cell

__all__ = ["equal_cuts", "assign_parts", "build_paths", "step_costs", "parts_of", "part_costs", "split_makespan",
           "open_parts", "open_part_cells"]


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
    """The parts between sorted cut positions; the last part wraps round the end of the walk to ``cuts[0]``."""
    k = len(cycle)
    out = [cycle[c:(cuts[i + 1] if i + 1 < len(cuts) else k)] for i, c in enumerate(cuts)]
    if cuts[0] != 0:
        out[-1] = np.vstack([cycle[cuts[-1]:], cycle[: cuts[0]]])
    return out


def part_costs(move: np.ndarray, cuts: np.ndarray) -> np.ndarray:
    """Cost of each part between sorted cycle positions ``cuts`` (part ``j`` from ``cuts[j]`` up to the
    cell before ``cuts[j + 1]``, cyclically): the moves inside it, ``move[k]`` from cell ``k`` to ``k + 1``.

    >>> part_costs(np.ones(6), np.array([0, 2, 3])).tolist()
    [1.0, 0.0, 2.0]
    """
    K = len(move)
    cum = np.concatenate([[0.0], np.cumsum(move)])
    total = float(move.sum())
    n = len(cuts)
    out = np.empty(n)
    for j in range(n):
        p, q = int(cuts[j]), int(cuts[(j + 1) % n])
        if n == 1:
            out[j] = total - move[(p - 1) % K]
            continue
        end = q - 1 if q > 0 else K - 1
        out[j] = cum[end] - cum[p] if end >= p else total - cum[p] + cum[end]
    return out


def split_makespan(costs: np.ndarray, travel_at_cuts: np.ndarray | None, assign) -> float:
    """Largest ``travel + part cost`` over robots (``travel_at_cuts[r, j]``: robot ``r`` to part ``j``'s
    first cell, ``assign[r] = j``); without travel, the largest part."""
    if travel_at_cuts is None:
        return float(np.max(costs))
    return float(max(travel_at_cuts[r, j] + costs[j] for r, j in enumerate(assign)))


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
                assignment: list[int] | None = None, *, weighted: bool = False) -> list[np.ndarray]:
    """Per robot: travel (A*, by terrain cost when ``weighted``) from its start to its part's first cell,
    then the part.  Without starts robot ``r`` takes part ``assignment[r]`` (default: part ``r``)."""
    if starts is None:
        return [parts[j].copy() for j in (assignment or range(len(parts)))]
    if assignment is None:
        assignment = assign_parts(grid, starts, [tuple(map(int, p[0])) for p in parts])
    paths = []
    for start, j in zip(starts, assignment):
        part = parts[j]
        first = (int(part[0, 0]), int(part[0, 1]))
        travel = astar(grid, start, first, weighted=weighted)
        paths.append(np.vstack([np.asarray(travel[:-1], dtype=np.int64).reshape(-1, 2), part]))
    return paths


def open_parts(cycle: np.ndarray, n: int, sensed: list[np.ndarray], counts: np.ndarray,
               starts: int = 24, deadline: float | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """``n`` parts of the closed walk ``cycle`` with the stretches between them left out where no cell
    loses its last sensing: ``(first, cells)``, part ``i`` is ``cells[i]`` cells from position
    ``first[i]`` (round the end of the walk), sorted by ``first``; None when no such parts are shorter
    than the equal cut's (unweighted moves).

    ``sensed[k]``: the flat cells that position ``k`` senses; ``counts``: how many positions of every
    robot's path (this walk's included, with repetition) sense each flat cell.  The robots that cover
    a walk need not walk all of it: a stretch that only passes cells other stretches see (the way back
    along an aisle, a corridor walked twice) is where one part can end and the next begin.  For a
    longest part of ``M`` moves, parts are laid greedily from a start: a part takes ``M + 1`` cells and
    the positions after it are left out while every cell they sense is still sensed elsewhere (the
    counts are updated as they go); ``M`` is the least for which some of ``starts`` evenly spaced
    starts needs at most ``n`` parts (bisection).  Leftover robots split the longest parts, or stand on
    cells left out when every part is one cell; there are always ``n`` parts (None if the walk has fewer
    than ``n`` cells).  At ``deadline`` (``time.perf_counter()``) the bisection stops with the shortest
    parts found so far (a walk of 9000 cells takes about 2 s).

    >>> c = np.array([[0, x] for x in range(6)] + [[0, x] for x in range(4, 0, -1)])   # out and back
    >>> fp = [np.array([x]) for x in c[:, 1]]                    # each cell senses itself only
    >>> cnt = np.bincount(np.concatenate(fp), minlength=6)
    >>> first, cells = open_parts(c, 2, fp, cnt)   # 0-1-2 and 5-4-3: the rest is sensed twice
    >>> cells.tolist(), sorted(int(c[f, 1]) for f in first)
    ([3, 3], [0, 5])
    """
    K = len(cycle)
    if n < 1 or K < max(n, 2):
        return None
    equal = -(-K // n) - 1  # moves of the equal cut's longest part

    def lay(M: int, s: int) -> list[tuple[int, int]] | None:
        cnt = counts.copy()
        parts: list[tuple[int, int]] = []
        i, end = s, s + K
        while i < end:
            if len(parts) == n:
                return None
            e = min(i + M, end - 1)
            parts.append((i % K, e - i + 1))
            i = e + 1
            while i < end:  # leave positions out while what they sense is sensed elsewhere
                seen = sensed[i % K]
                if len(seen) and cnt[seen].min() <= 1:
                    break
                cnt[seen] -= 1
                i += 1
        return parts

    best = None
    lo, hi = 0, equal - 1
    cand = sorted({int(x) for x in np.linspace(0, K, starts, endpoint=False)})
    while lo <= hi and (deadline is None or time.perf_counter() < deadline):
        M = (lo + hi) // 2
        found = next((p for p in (lay(M, s) for s in cand) if p is not None), None)
        if found is None:
            lo = M + 1
        else:
            best, hi = found, M - 1
    if best is None:
        return None
    while len(best) < n:  # the robots left over halve the longest parts
        j = max(range(len(best)), key=lambda x: best[x][1])
        f, c = best[j]
        if c < 2:
            break
        best[j: j + 1] = [(f, c // 2), ((f + c // 2) % K, c - c // 2)]
    if len(best) < n:  # every part is one cell: the others stand on cells left out (K >= n, so there are some)
        used = {f for f, _ in best}
        best += [(k, 1) for k in range(K) if k not in used][: n - len(best)]
    best.sort()
    return np.asarray([f for f, _ in best], dtype=np.int64), np.asarray([c for _, c in best], dtype=np.int64)


def open_part_cells(cycle: np.ndarray, first: np.ndarray, cells: np.ndarray) -> list[np.ndarray]:
    """The cells of each part of :func:`open_parts` (round the end of the walk)."""
    K = len(cycle)
    return [cycle[(int(f) + np.arange(int(c))) % K] for f, c in zip(first, cells)]
