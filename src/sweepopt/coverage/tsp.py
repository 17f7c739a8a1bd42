"""Closed tours on a symmetric distance matrix: 2-opt and or-opt on neighbour lists, and fast_tsp's search.

A tour is an array of distinct node ids (rows of ``D``).  :func:`local_search` works through a queue of
nodes (all, at first): for node ``a`` it tries the 2-opt moves that give ``a`` one of its ``k`` nearest
nodes as a neighbour, then moves the segments of 1-3 nodes starting at ``a`` next to one of their
nearest nodes (either direction); after a move the nodes at the changed edges go back on the queue.
:func:`improve` hands the tour's nodes to ``fast_tsp`` (a compiled local search with kicks) for a time
budget and keeps its tour when it is shorter.

>>> import numpy as np
>>> pts = np.array([[0, 0], [0, 2], [1, 0], [1, 2], [0, 1], [1, 1]])
>>> D = np.abs(pts[:, None, :] - pts[None, :, :]).sum(axis=2)
>>> t = local_search(np.arange(6), D, deadline=float("inf"))
>>> int(tour_length(t, D))
6
"""

from __future__ import annotations

import time
from collections import deque

import numpy as np

__all__ = ["tour_length", "local_search", "improve", "NEIGHBOURS"]

NEIGHBOURS = 10
"""How many nearest nodes each node's moves look at."""


def tour_length(tour: np.ndarray, D: np.ndarray) -> int:
    """Sum of ``D`` over the closed tour's edges."""
    t = np.asarray(tour)
    return int(D[t, np.roll(t, -1)].sum())


def _neighbours(tour: np.ndarray, D: np.ndarray, k: int) -> dict[int, np.ndarray]:
    """Node -> its ``k`` nearest other nodes of the tour, nearest first."""
    sub = D[np.ix_(tour, tour)].astype(np.int64)
    np.fill_diagonal(sub, np.iinfo(np.int64).max)
    k = min(k, len(tour) - 1)
    part = np.argpartition(sub, k - 1, axis=1)[:, :k]
    order = np.take_along_axis(sub, part, axis=1).argsort(axis=1, kind="stable")
    near = tour[np.take_along_axis(part, order, axis=1)]
    return {int(a): near[i] for i, a in enumerate(tour)}


class _Tour:
    """The tour as an array with each node's position."""

    def __init__(self, tour: np.ndarray, size: int) -> None:
        self.t = np.array(tour, dtype=np.int64)
        self.n = len(self.t)
        self.pos = np.full(size, -1, dtype=np.int64)
        self.pos[self.t] = np.arange(self.n)

    def at(self, i: int) -> int:
        return int(self.t[i % self.n])

    def reverse(self, lo: int, hi: int) -> None:
        """Reverse the cyclic run of positions ``lo .. hi`` (or its complement, when shorter)."""
        m = (hi - lo) % self.n + 1
        if 2 * m > self.n:
            lo, hi, m = hi + 1, lo - 1, self.n - m
        idx = (lo + np.arange(m)) % self.n
        self.t[idx] = self.t[idx[::-1]]
        self.pos[self.t[idx]] = idx

    def move(self, i: int, length: int, after: int, flip: bool) -> None:
        """Move the segment at positions ``i .. i + length - 1`` to just after node ``after``."""
        idx = (i + np.arange(length)) % self.n
        seg = self.t[idx][::-1] if flip else self.t[idx]
        rest = np.delete(self.t, idx)
        k = int(np.flatnonzero(rest == after)[0])
        self.t = np.concatenate([rest[:k + 1], seg, rest[k + 1:]])
        self.pos[self.t] = np.arange(self.n)


def _two_opt_at(T: _Tour, D: np.ndarray, near: np.ndarray, a: int) -> tuple[int, ...] | None:
    """An improving 2-opt move that makes ``a`` and one of ``near`` neighbours (the nodes touched)."""
    i = int(T.pos[a])
    for step in (1, -1):
        b = T.at(i + step)
        dab = D[a, b]
        for c in near:
            c = int(c)
            g1 = dab - D[a, c]
            if g1 <= 0:
                break
            j = int(T.pos[c])
            d = T.at(j + step)
            if c == b or d == a:
                continue
            if g1 + D[c, d] - D[b, d] > 0:
                if step == 1:
                    T.reverse(i + 1, j)
                else:
                    T.reverse(j, i - 1)
                return a, b, c, d
    return None


def _or_opt_at(T: _Tour, D: np.ndarray, nb: dict, a: int) -> tuple[int, ...] | None:
    """An improving move of the segment of 1-3 nodes that starts at ``a`` (the nodes touched)."""
    i = int(T.pos[a])
    for length in (1, 2, 3):
        if T.n < length + 3:
            break
        seg = [T.at(i + x) for x in range(length)]
        p, q = T.at(i - 1), T.at(i + length)
        s1, s2 = seg[0], seg[-1]
        saved = D[p, s1] + D[s2, q] - D[p, q]
        if saved <= 0:
            continue
        inside = set(seg)
        best = None
        for c in np.concatenate([nb[s1], nb[s2]]):
            c = int(c)
            if c in inside:
                continue
            j = int(T.pos[c])
            for x, y in ((c, T.at(j + 1)), (T.at(j - 1), c)):
                if y in inside or x in inside:
                    continue
                base = D[x, y]
                for cost, flip in ((D[x, s1] + D[s2, y] - base, False), (D[x, s2] + D[s1, y] - base, True)):
                    if cost < saved and (best is None or cost < best[0]):
                        best = (cost, x, y, flip)
        if best is not None:
            _, x, y, flip = best
            T.move(i, length, x, flip)
            return p, q, s1, s2, x, y
    return None


def local_search(tour, D: np.ndarray, *, deadline: float, queue=None, k: int = NEIGHBOURS) -> np.ndarray:
    """A 2-opt / or-opt local optimum from ``tour`` (nodes on ``queue`` first looked at: all by default)."""
    tour = np.asarray(tour, dtype=np.int64)
    if len(tour) < 5:
        return tour
    nb = _neighbours(tour, D, k)
    T = _Tour(tour, D.shape[0])
    todo = deque(int(x) for x in (tour if queue is None else queue))
    waiting = set(todo)
    looked = 0
    while todo:
        looked += 1
        if looked % 256 == 0 and time.perf_counter() >= deadline:
            break
        a = todo.popleft()
        waiting.discard(a)
        touched = _two_opt_at(T, D, nb[a], a) or _or_opt_at(T, D, nb, a)
        if touched:
            for x in touched:
                if x not in waiting:
                    waiting.add(x)
                    todo.append(x)
            if a not in waiting:
                waiting.add(a)
                todo.append(a)
    return T.t


def improve(tour, D: np.ndarray, *, deadline: float) -> np.ndarray:
    """A closed tour through the nodes of ``tour`` at most as long as it: the local search of
    :func:`fast_tsp.find_tour` (Or-opt and 2-opt moves on candidate lists, with kicks) until
    ``deadline``, or ``tour`` when that is not shorter.  ``D`` must be a metric (BFS distances are);
    entries above ``65535`` (fast_tsp's limit) are cut to it, which keeps it a metric.

    It took the place of a double-bridge iterated local search of this module's own: on the three
    complete-coverage rows above 1.15 (warehouse-10-20-10-2-1, -2-2 and random-64-64-20 at R = 3) the
    re-tour's walks came out 1-3 % shorter in the same time (``models/coverage-complete.md``).
    """
    import fast_tsp

    t = np.asarray(tour, dtype=np.int64)
    if len(t) <= 3:
        return t
    sub = np.minimum(D[np.ix_(t, t)], 65535).astype(np.int64)
    seconds = max(0.05, deadline - time.perf_counter())
    found = t[np.asarray(fast_tsp.find_tour(sub.tolist(), duration_seconds=seconds, stop_when_converged=True),
                         dtype=np.int64)]
    return found if tour_length(found, D) < tour_length(t, D) else t
