"""A shorter closed tour that senses the same cells: keypoints re-ordered, shadows repaired, extras dropped.

Used by the ``complete`` variant on a patrol cycle that several robots share (see
``models/coverage-complete.md``).  The cycle is reduced to **keypoints** (its reversals, where a
detour turns back, and every ``s``-th cell, ``s = 2R + 1``); between consecutive keypoints the robot
walks a shortest path (A*, remembered).
A second start is a tour through a greedy set cover of every cell the cycle must sense.  From each
start a local step, then from the best, while time and :data:`PATIENCE` last, alternately a ruin (a
stretch of keypoints removed, the local step builds it again) and iterated local search on the order
(:func:`~sweepopt.coverage.tsp.improve`, fast_tsp's search) followed by steps 2 and 3.  The local step:

1. **Re-order:** 2-opt and or-opt on neighbour lists (:func:`~sweepopt.coverage.tsp.local_search`).
2. **Repair:** the cells the walk no longer senses get viewpoints (greedy cover, cheaper nearer the
   tour), each put where it lengthens the tour least, until nothing is missed.
3. **Drop:** a keypoint goes when its two walks can be replaced by one with no needed cell losing its
   last sensing (exact counts over the walk), largest saving first.

The shortest covering walk found is returned; coverage is exact (counted on the walked cells with the
checker's footprint model), so a returned cycle senses every needed cell.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.sparse.csgraph import dijkstra, shortest_path
from scipy.spatial import cKDTree

from ..grid import GridMap
from ..paths.astar import astar, grid_graph
from ..sensor import Sensor, footprints
from .tsp import improve, local_search

__all__ = ["retour", "RETOUR_MAX_POINTS"]

RETOUR_MAX_POINTS = 1500
"""A cycle with more keypoints than this is left as it is (the distance matrix is keypoints squared)."""

FAR = 1 << 20
PATIENCE = 40
"""The search stops after this many tries in a row that found nothing shorter (or at the time limit)."""


class _Pool:
    """Cells a tour may stop at, with BFS distances between every two of them (grown on demand)."""

    def __init__(self, grid: GridMap, cells) -> None:
        self.grid, self.w, self.g = grid, grid.width, grid_graph(grid)
        self.cells: list[int] = []
        self.index: dict[int, int] = {}
        self.D = np.zeros((0, 0), dtype=np.int32)
        self._walks: dict[tuple[int, int], list[int]] = {}
        self.add(cells)

    def add(self, cells) -> list[int]:
        """Pool indices of ``cells`` (flat), adding the new ones."""
        new = list(dict.fromkeys(int(c) for c in cells if int(c) not in self.index))
        if new:
            d = shortest_path(self.g, unweighted=True, directed=False, indices=new)
            d = np.where(np.isfinite(d), d, FAR).astype(np.int32)
            for c in new:
                self.index[c] = len(self.cells)
                self.cells.append(c)
            cols = np.asarray(self.cells)
            n0 = self.D.shape[0]
            D = np.zeros((len(cols), len(cols)), dtype=np.int32)
            D[:n0, :n0] = self.D
            D[n0:, :] = d[:, cols]
            D[:, n0:] = D[n0:, :].T
            self.D = D
        return [self.index[int(c)] for c in cells]

    def walk(self, a: int, b: int) -> list[int]:
        """Flat cells after pool cell ``a`` up to pool cell ``b`` on a shortest path (remembered)."""
        key = (a, b)
        if key not in self._walks:
            path = astar(self.grid, divmod(self.cells[a], self.w), divmod(self.cells[b], self.w))
            self._walks[key] = [r * self.w + c for r, c in path[1:]]
        return self._walks[key]

    def expand(self, order: list[int]) -> list[int]:
        """The closed walk's cells, once round, starting at ``order[0]``."""
        out: list[int] = []
        for i in range(len(order)):
            out.extend(self.walk(order[i - 1], order[i]))
        return out[-1:] + out[:-1]

    def length(self, order: list[int]) -> int:
        o = np.asarray(order)
        return int(self.D[o, np.roll(o, -1)].sum())


class _Cover:
    """Sensing counts over a walk, for the cells it must sense."""

    def __init__(self, grid: GridMap, sensor: Sensor, need: np.ndarray, reach: np.ndarray) -> None:
        self.fp, self.w, self.grid, self.sensor = footprints(grid, sensor), grid.width, grid, sensor
        self.hw = grid.height * grid.width
        self.need, self.reach = need, reach
        self.needed = np.zeros(self.hw, bool)
        self.needed[need] = True

    def sensed(self, cells) -> np.ndarray:
        if not len(cells):
            return np.zeros(0, np.int64)
        arr = np.asarray(cells, dtype=np.int64)
        return self.fp.pairs(np.column_stack(np.divmod(arr, self.w)))[1]

    def counts(self, cells) -> np.ndarray:
        return np.bincount(self.sensed(cells), minlength=self.hw)

    def missing(self, cells) -> np.ndarray:
        return self.need[self.counts(cells)[self.need] == 0]


def _repair(pool: _Pool, cover: _Cover, order: list[int], rounds: int = 6) -> list[int] | None:
    """``order`` with viewpoints inserted until the walk senses every needed cell (``None``: it did not)."""
    from .complete import _cover_matrix, greedy_cover

    order = list(order)
    for _ in range(rounds):
        miss = cover.missing(pool.expand(order))
        if not len(miss):
            return order
        A, cand = _cover_matrix(cover.grid, cover.sensor, miss, cover.reach)
        src = np.asarray([pool.cells[x] for x in order])
        d = dijkstra(pool.g, unweighted=True, directed=False, indices=src, min_only=True)[cand]
        pick = cand[greedy_cover(A, np.maximum(np.where(np.isfinite(d), d, FAR), 1.0))]
        for v in pool.add(pick):
            o = np.asarray(order)
            nx = np.roll(o, -1)
            k = int(np.argmin(pool.D[o, v] + pool.D[v, nx] - pool.D[o, nx]))
            order.insert(k + 1, v)
    return order if not len(cover.missing(pool.expand(order))) else None


def _drop(pool: _Pool, cover: _Cover, order: list[int]) -> list[int]:
    """Take out keypoints whose walks no needed cell relies on, largest saving first (repeated)."""
    D = pool.D
    counts = cover.counts(pool.expand(order))
    alive = list(order)
    changed = True
    while changed and len(alive) > 3:
        changed = False
        o = np.asarray(alive)
        p, q = np.roll(o, 1), np.roll(o, -1)
        saving = D[p, o] + D[o, q] - D[p, q]
        dead: set[int] = set()
        n = len(alive)
        for i in np.argsort(-saving, kind="stable"):
            if saving[i] <= 0 or n - len(dead) <= 3:
                break
            i = int(i)
            if i in dead or (i - 1) % n in dead or (i + 1) % n in dead:
                continue
            a, v, b = alive[i - 1], alive[i], alive[(i + 1) % n]
            lost = cover.sensed(pool.walk(a, v) + pool.walk(v, b))
            got = cover.sensed(pool.walk(a, b))
            after = counts.copy()
            np.subtract.at(after, lost, 1)
            np.add.at(after, got, 1)
            touched = np.unique(lost)
            if np.any(after[touched[cover.needed[touched]]] <= 0):
                continue
            counts = after
            dead.add(i)
            changed = True
        alive = [v for i, v in enumerate(alive) if i not in dead]
    return alive


def _keypoints(cycle: np.ndarray, step: int) -> np.ndarray:
    """Indices of the cycle's reversals (where an out-and-back detour turns) and of every ``step``-th cell."""
    d_in = cycle - np.roll(cycle, 1, axis=0)
    d_out = np.roll(cycle, -1, axis=0) - cycle
    turn = np.all(d_in == -d_out, axis=1)
    turn[::step] = True
    return np.flatnonzero(turn)


def _cover_start(pool: _Pool, cover: _Cover, cycle: np.ndarray) -> list[int]:
    """A tour through a greedy set cover of the needed cells, in the order of their nearest cycle cell."""
    from .complete import _cover_matrix, greedy_cover

    A, cand = _cover_matrix(cover.grid, cover.sensor, cover.need, cover.reach)
    pick = cand[greedy_cover(A, np.ones(len(cand)))]
    pos = np.column_stack(np.divmod(pick, pool.w))
    _, near = cKDTree(cycle).query(pos)
    return pool.add(pick[np.argsort(near, kind="stable")])


def retour(grid: GridMap, sensor: Sensor, cycle: np.ndarray, need: np.ndarray, *, time_limit: float,
           seed: int = 0) -> tuple[np.ndarray | None, dict]:
    """A closed walk (cells, ``(K, 2)``) shorter than ``cycle`` that senses every flat cell of ``need``,
    or ``None`` when none was found in ``time_limit`` seconds (or the cycle has too many keypoints);
    and figures (keypoints, starts' and best lengths, iterations)."""
    t0 = time.perf_counter()
    deadline = t0 + time_limit
    cycle = np.asarray(cycle, dtype=np.int64).reshape(-1, 2)
    w = grid.width
    key = _keypoints(cycle, 2 * sensor.range + 1)
    info = {"keypoints": int(len(key)), "moves_before": int(len(cycle)), "iterations": 0}
    if len(key) > RETOUR_MAX_POINTS or len(cycle) < 4:
        info["skipped"] = f"more than {RETOUR_MAX_POINTS} keypoints" if len(key) > RETOUR_MAX_POINTS else "short"
        return None, info
    from .complete import _reach

    cover = _Cover(grid, sensor, np.asarray(need, dtype=np.int64), _reach(grid, [cycle]))
    flat = cycle[key, 0] * w + cycle[key, 1]
    pool = _Pool(grid, flat)
    starts = [pool.add(flat)]
    if len(cover.need):
        starts.append(_cover_start(pool, cover, cycle))
    best: tuple[int, list[int]] | None = None
    found = []
    for order in starts:
        order = _local(pool, cover, order, deadline)
        if order is not None:
            L = pool.length(order)
            found.append(L)
            if best is None or L < best[0]:
                best = (L, order)
    info["starts"] = found
    rng = np.random.default_rng(seed)
    stale = 0
    while best is not None and time.perf_counter() < deadline and len(best[1]) >= 8 and stale < PATIENCE:
        if info["iterations"] % 2:  # ruin a stretch of the tour and let the repair build it again
            o = best[1]
            n = len(o)
            m = int(rng.integers(3, max(4, min(16, n // 4))))
            s = int(rng.integers(n))
            order = _local(pool, cover, [o[(s + m + x) % n] for x in range(n - m)], deadline)
        else:
            burst = min(deadline, time.perf_counter() + max(0.1, time_limit / 20))
            order = improve(np.asarray(best[1]), pool.D, deadline=burst)
            order = _cover_again(pool, cover, [int(x) for x in order])
        info["iterations"] += 1
        stale += 1
        if order is not None and pool.length(order) < best[0]:
            best, stale = (pool.length(order), order), 0
    info["seconds"] = time.perf_counter() - t0
    if best is None or best[0] >= len(cycle):
        return None, info
    cells = np.asarray(pool.expand(best[1]), dtype=np.int64)
    info["moves_after"] = int(len(cells))
    return np.column_stack(np.divmod(cells, w)), info


def _local(pool: _Pool, cover: _Cover, order: list[int], deadline: float) -> list[int] | None:
    """Re-order, repair, drop (see the module); ``None`` if the repair did not sense everything."""
    order = local_search(np.asarray(list(dict.fromkeys(order))), pool.D, deadline=deadline)
    return _cover_again(pool, cover, [int(x) for x in order])


def _cover_again(pool: _Pool, cover: _Cover, order: list[int]) -> list[int] | None:
    """Repair, then drop; ``None`` if the repair did not sense everything."""
    order = _repair(pool, cover, order)
    return None if order is None else _drop(pool, cover, order)
