"""Traffic among identical robots: conflict-free moves, cheapest legs, goal swapping, matching.

The sweep executors (:mod:`.executor`, :mod:`.timing`) move robots towards targets one cell a step.
This module keeps them out of each other's way: a move set with no shared cell and no swap
(:func:`conflict_free`), the cached next cell of a leg (:class:`Legs`), exchanges of targets where
robots would wait on each other for ever (:func:`swap_goals`, as in TSWAP for unlabelled robots), and
the matching of robots to a stage's cells (:func:`match`).
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Sequence

import numpy as np

from ..errors import NoPathError
from ..grid import GridMap
from ..paths.astar import astar
from ..types import Cell

__all__ = ["AHEAD_COST", "Legs", "WalkLengths", "conflict_free", "manhattan", "swap_goals", "match"]

AHEAD_COST = 1.0
"""Cost of a step onto a cell not yet cleared, against 1 behind the line (see :class:`Legs`)."""


def manhattan(a: Cell, b: Cell) -> int:
    """Moves between two cells with nothing in the way."""
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


def conflict_free(pos: Sequence[Cell], wanted: dict[int, Cell]) -> dict[int, Cell]:
    """The largest subset of ``wanted`` moves, found by holding robots, with no shared cell or swap."""
    moves = dict(wanted)
    where = {c: i for i, c in enumerate(pos)}
    while True:
        dest: dict[Cell, int] = {}
        bad: set[int] = set()
        for i, c in moves.items():
            if c in dest:
                bad.add(i)
            else:
                dest[c] = i
        for i, c in moves.items():
            if i in bad:
                continue
            j = where.get(c)
            if j is not None and j != i and (j not in moves or j in bad or moves[j] == pos[i]):
                bad.add(i)
        if not bad:
            return moves
        for i in bad:
            moves.pop(i, None)


class Legs:
    """Cheapest legs between cells, cached: every cell of a leg knows its next one towards the target.

    A step onto a cell of ``cleared`` (the area behind the line) costs 1, any other step
    ``AHEAD_COST``: robots go round behind the line rather than through what is still contaminated, so
    that they reach a post from the side the line holds.  Set :attr:`cleared` anew for each stage.
    """

    def __init__(self, grid: GridMap) -> None:
        self.grid = grid
        self.free = grid.free
        self.cleared: np.ndarray | None = None
        self._next: dict[tuple[Cell, Cell], Cell] = {}

    def set_cleared(self, mask: np.ndarray | None) -> None:
        self.cleared = None if mask is None else mask.reshape(self.grid.shape)
        if AHEAD_COST != 1.0:
            self._next.clear()  # the costs changed (at AHEAD_COST 1 every step costs 1 wherever it is)

    def next_cell(self, here: Cell, target: Cell) -> Cell:
        if here == target:
            return here
        step = self._next.get((here, target))
        if step is None:
            path = self._path(here, target)
            for u, v in zip(path, path[1:]):
                self._next[(u, target)] = v
            step = self._next[(here, target)]
        return step

    def _path(self, start: Cell, goal: Cell) -> list[Cell]:
        if self.cleared is None:
            return astar(self.grid, start, goal)
        h, w = self.grid.shape
        free, cleared = self.free, self.cleared
        gr, gc = goal
        dist = {start: 0.0}
        parent: dict[Cell, Cell] = {}
        heap = [(abs(start[0] - gr) + abs(start[1] - gc), 0.0, start)]
        while heap:
            _, d, u = heapq.heappop(heap)
            if u == goal:
                break
            if d > dist[u]:
                continue
            r, c = u
            for v in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
                if 0 <= v[0] < h and 0 <= v[1] < w and free[v]:
                    nd = d + (1.0 if cleared[v] else AHEAD_COST)
                    if nd < dist.get(v, 1e18):
                        dist[v] = nd
                        parent[v] = u
                        heapq.heappush(heap, (nd + abs(v[0] - gr) + abs(v[1] - gc), nd, v))
        if goal not in parent and goal != start:
            return astar(self.grid, start, goal)
        path = [goal]
        while path[-1] != start:
            path.append(parent[path[-1]])
        return path[::-1]


class WalkLengths:
    """Moves on a shortest 4-connected path between free cells of ``grid`` (what a leg really walks),
    cached.  A pair joined by a free straight line or L (one turn), or else by a staircase, is its
    Manhattan distance, found with two slices or a pass over their bounding box; :meth:`rows` gives
    whole rows of a matching's cost matrix at once (one multi-source Dijkstra of scipy's, in C); a
    single other pair is an A* search.  Unconnected pairs are ``inf``.

    >>> import numpy as np
    >>> free = np.ones((3, 5), bool); free[:2, 2] = False   # a wall with a gap in the bottom row
    >>> w = WalkLengths(GridMap(~free))
    >>> w((0, 0), (0, 4)), w((2, 0), (2, 4)), w.manhattan((0, 0), (0, 4))
    (8, 4, 4)
    >>> w.rows([(0, 0), (0, 4)], [(0, 4), (2, 2)], limit=None).tolist()
    [[8.0, 4.0], [0.0, 4.0]]
    """

    ROW_CELLS = 20_000_000
    """Most distances one Dijkstra call returns (rows times map cells; scipy gives whole rows): 160 MB."""

    def __init__(self, grid: GridMap, stop: float | None = None) -> None:
        self.grid = grid
        self.free = grid.free
        self.stop = stop
        self._known: dict[tuple[Cell, Cell], float] = {}

    @property
    def expired(self) -> bool:
        """Past ``stop`` (a ``time.perf_counter()`` reading): no more searches, an unknown walk is
        taken to be its Manhattan distance."""
        return self.stop is not None and time.perf_counter() > self.stop

    manhattan = staticmethod(manhattan)

    def straight(self, a: Cell, b: Cell) -> bool:
        """Whether an L-shaped path (along a row, then a column, or the other way) joins ``a`` and ``b``."""
        (r0, c0), (r1, c1) = a, b
        lo, hi = min(c0, c1), max(c0, c1)
        top, bot = min(r0, r1), max(r0, r1)
        f = self.free
        return bool((f[r0, lo: hi + 1].all() and f[top: bot + 1, c1].all())
                    or (f[top: bot + 1, c0].all() and f[r1, lo: hi + 1].all()))

    def monotone(self, a: Cell, b: Cell) -> bool:
        """Whether a staircase path (every move towards ``b``) joins ``a`` and ``b``: then the walk is the
        Manhattan distance.  Row by row over their bounding box: a cell is reached from the cell
        before it in its row or from the row before."""
        (r0, c0), (r1, c1) = a, b
        box = self.free[min(r0, r1): max(r0, r1) + 1, min(c0, c1): max(c0, c1) + 1]
        if r1 < r0:
            box = box[::-1]
        if c1 < c0:
            box = box[:, ::-1]
        idx = np.arange(box.shape[1])
        reach = np.zeros(box.shape[1], dtype=bool)
        reach[0] = True
        for row in box:
            seed = reach & row
            # along the row: a free cell is reached if a seed lies at or before it with no wall between
            last_wall = np.maximum.accumulate(np.where(~row, idx, -1))
            last_seed = np.maximum.accumulate(np.where(seed, idx, -1))
            reach = row & (last_seed > last_wall)
            if not reach.any():
                return False
        return bool(reach[-1])

    @staticmethod
    def _key(a: Cell, b: Cell) -> tuple[Cell, Cell]:
        return (a, b) if a <= b else (b, a)

    def known(self, a: Cell, b: Cell) -> float | None:
        """The walk if it is known without a search (cached, or a free straight line, L or staircase),
        else None."""
        m = self.manhattan(a, b)
        if m <= 1:
            return m
        d = self._known.get(self._key(a, b))
        if d is None and (self.straight(a, b) or self.monotone(a, b)):
            d = self._known[self._key(a, b)] = m
        return d

    def __call__(self, a: Cell, b: Cell) -> float:
        a, b = (int(a[0]), int(a[1])), (int(b[0]), int(b[1]))
        d = self.known(a, b)
        if d is None and self.expired:
            return self.manhattan(a, b)
        if d is None:
            try:
                d = len(astar(self.grid, a, b)) - 1
            except NoPathError:
                d = float("inf")
            self._known[self._key(a, b)] = d
        return d

    def rows(self, sources: Sequence[Cell], targets: Sequence[Cell], limit: float | None) -> np.ndarray:
        """``(len(sources), len(targets))`` walks from one multi-source Dijkstra, searched up to
        ``limit`` moves (None: the whole map); a pair farther than ``limit`` gets ``limit + 1``, a
        lower bound, and is not cached."""
        from scipy.sparse.csgraph import dijkstra

        from ..paths.astar import grid_graph

        w = self.grid.width
        src = [int(r) * w + int(c) for r, c in sources]
        tgt = [int(r) * w + int(c) for r, c in targets]
        graph = grid_graph(self.grid)  # symmetric: searched as directed, no copy
        chunk = max(1, self.ROW_CELLS // graph.shape[0])
        out = np.concatenate([
            np.asarray(dijkstra(graph, directed=True, unweighted=True, indices=src[k: k + chunk],
                                limit=np.inf if limit is None else float(limit)))[:, tgt]
            for k in range(0, len(src), chunk)])
        for i, a in enumerate(sources):
            for j, b in enumerate(targets):
                v = float(out[i, j])
                if np.isfinite(v) or limit is None:
                    self._known[self._key(tuple(a), tuple(b))] = v
        if limit is not None:
            out = np.where(np.isfinite(out), out, float(limit) + 1.0)
        return out


def swap_goals(pos: list[Cell], goal: list[Cell], legs: "Legs", tags: list | None = None,
                rank: list | None = None) -> int:
    """Goal swapping (TSWAP): exchange targets where robots would wait on each other for ever.

    A robot whose next cell holds a robot already on its target takes that target (the other one
    takes over the rest of its way); robots that wait on each other in a cycle (two head-on, or more
    round a block) pass their targets on along the cycle.  ``tags`` (one per robot, such as its role)
    are exchanged with the targets.  Where two robots head for one cell (roles of different stages)
    and one stands on it, the one standing takes the tag of lower ``rank`` (the earlier stage), so it
    is the one that arrives.  Returns the number of exchanges.
    """
    n = len(pos)
    where = {c: i for i, c in enumerate(pos)}
    swaps = 0
    for i in range(n):
        for _ in range(n):  # a robot may swap more than once, but never for ever
            if pos[i] == goal[i]:
                break
            j = where.get(legs.next_cell(pos[i], goal[i]))
            if j is None:
                break
            if pos[j] == goal[j] and goal[i] == goal[j]:
                if tags is not None and rank is not None and rank[i] < rank[j]:
                    tags[i], tags[j] = tags[j], tags[i]
                    rank[i], rank[j] = rank[j], rank[i]
                    swaps += 1
                break
            if pos[j] == goal[j]:
                goal[i], goal[j] = goal[j], goal[i]
                if rank is not None:
                    rank[i], rank[j] = rank[j], rank[i]
                if tags is not None:
                    tags[i], tags[j] = tags[j], tags[i]
                swaps += 1
                continue
            # follow the chain of robots each waiting on the next one's cell
            chain = [i, j]
            while True:
                a = chain[-1]
                if pos[a] == goal[a]:
                    break
                b = where.get(legs.next_cell(pos[a], goal[a]))
                if b is None or b in chain[1:]:
                    break
                if b == i:
                    chain.append(b)
                    break
                chain.append(b)
            if chain[-1] == i and len(chain) > 2:
                cyc = chain[:-1]
                goals = [goal[a] for a in cyc]
                for a, g in zip(cyc, goals[1:] + goals[:1]):
                    goal[a] = g
                for lst in (tags, rank):
                    if lst is not None:
                        rot = [lst[a] for a in cyc]
                        for a, tg in zip(cyc, rot[1:] + rot[:1]):
                            lst[a] = tg
                swaps += 1
                continue
            z = chain[-1]
            if len(chain) >= 3 and pos[z] == goal[z] and goal[chain[-2]] == goal[z]:
                # the chain queues behind two robots bound for one cell: the first of it takes over
                # the goal of the one it waits on, which goes the first one's way instead
                j = chain[1]
                if legs.next_cell(pos[j], goal[i]) != pos[i]:
                    goal[i], goal[j] = goal[j], goal[i]
                    for lst in (tags, rank):
                        if lst is not None:
                            lst[i], lst[j] = lst[j], lst[i]
                    swaps += 1
            break
    return swaps


def match(pos: Sequence[Cell], targets: Sequence[Cell], optional: frozenset = frozenset()) -> list[Cell]:
    """Target per robot: least total Manhattan distance (robots are identical).

    With ``optional`` cells among the targets, the others are matched first (to the robots nearest
    them, at least total distance), and the optional cells to the robots left.
    """
    from scipy.optimize import linear_sum_assignment

    goal: list = [None] * len(pos)
    free = list(range(len(pos)))
    for cells in ([c for c in targets if c not in optional], [c for c in targets if c in optional]):
        if not cells:
            continue
        p = np.asarray([pos[i] for i in free])
        q = np.asarray(cells)
        rows, cols = linear_sum_assignment(np.abs(p[:, None, :] - q[None, :, :]).sum(axis=2))
        for r, c in zip(rows, cols):
            goal[free[r]] = (int(q[c][0]), int(q[c][1]))
        free = [i for i in free if goal[i] is None]
    return goal
