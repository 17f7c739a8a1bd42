"""Solo detours: a way for one robot that keeps the line whatever the contamination does meanwhile.

Where the executor stalls, the robot that must move is often the only one watching a gap, and the
next cell of its shortest way lets contamination through.  A short way round often keeps the gap in
sight (a step along the wall instead of away from it).  This module finds such a way for one robot
while the others stand still, with a test that does not depend on the way taken so far:

* ``protect`` are the cells that must stay clear (the guarded cells not contaminated now);
* ``K`` are the cells contamination could ever reach while the robot walks: the contaminated cells
  flooded through every free cell that the *other* robots do not see and that is not protected;
* a step ``p -> q`` is *sure* when, with the cells seen at both ends of it (the others' footprints and
  ``fp(p) ∩ fp(q)``) as walls, no component of the remaining free cells holds both a ``K`` cell and a
  ``protect`` cell.

By the checker's rule (:func:`sweepopt.check.contamination.spread`) contamination crosses a step only
through cells not seen at both of its ends, so along a way of sure steps it never leaves ``K``, which
holds no protected cell: each step of the way keeps the line, whatever came before.  Waiting is
always sure.  The search is a best-first search over sure steps near the robot; the test labels
only a window around it and joins the labels outside the window once (union-find over the window's
border), so one step costs a small labelling, not one of the whole map.
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from ..types import Cell
from .traffic import manhattan

__all__ = ["solo_detour", "SoloWalk"]

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


class SoloWalk:
    """The sure-step test for robot ``i`` of ``keeper`` within ``reach`` cells of where it stands."""

    def __init__(self, keeper, i: int, reach: int) -> None:
        self.keeper = keeper
        self.i = i
        h, w = keeper.shape
        self.shape = (h, w)
        fp = keeper.fp
        others = keeper.counts.copy()
        others[fp.footprint(keeper.pos[i])] -= 1
        seen_o = (others > 0).reshape(h, w)
        free = keeper.free.reshape(h, w)
        cont = keeper.contaminated.reshape(h, w)
        protect = keeper.behind().reshape(h, w) & free
        self.protect = protect
        # K: where contamination can get while only robot i moves
        passable = free & ~seen_o & ~protect
        lab, _ = ndimage.label(passable, structure=_CROSS)
        hit = np.unique(lab[cont & passable])
        hit = hit[hit > 0]
        self.K = np.isin(lab, hit) & passable if len(hit) else np.zeros_like(passable)
        r, c = keeper.pos[i]
        pad = reach + fp.sensor.range + 1
        self.r0, self.r1 = max(0, r - pad), min(h, r + pad + 1)
        self.c0, self.c1 = max(0, c - pad), min(w, c + pad + 1)
        open_ = free & ~seen_o
        inside = np.zeros((h, w), dtype=bool)
        inside[self.r0:self.r1, self.c0:self.c1] = True
        out_lab, n_out = ndimage.label(open_ & ~inside, structure=_CROSS)
        self.n_out = n_out
        flat = out_lab.ravel()
        self.out_k = np.zeros(n_out + 1, dtype=bool)
        self.out_p = np.zeros(n_out + 1, dtype=bool)
        self.out_k[flat[self.K.ravel() & (flat > 0)]] = True
        self.out_p[flat[protect.ravel() & (flat > 0)]] = True
        self.win_open = open_[self.r0:self.r1, self.c0:self.c1]
        self.win_k = self.K[self.r0:self.r1, self.c0:self.c1]
        self.win_p = protect[self.r0:self.r1, self.c0:self.c1]
        # pairs (window cell, outside label) across the window's border
        wh, ww = self.win_open.shape
        local = np.arange(wh * ww).reshape(wh, ww)
        sides = []
        if self.r0 > 0:
            sides.append((local[0, :], out_lab[self.r0 - 1, self.c0:self.c1]))
        if self.r1 < h:
            sides.append((local[-1, :], out_lab[self.r1, self.c0:self.c1]))
        if self.c0 > 0:
            sides.append((local[:, 0], out_lab[self.r0:self.r1, self.c0 - 1]))
        if self.c1 < w:
            sides.append((local[:, -1], out_lab[self.r0:self.r1, self.c1]))
        open_flat = self.win_open.ravel()
        pairs = []
        for cells_in, labs in sides:
            ok = (labs > 0) & open_flat[cells_in]
            pairs += list(zip(cells_in[ok].tolist(), labs[ok].tolist()))
        self.pairs = pairs
        self._fp_local: dict[Cell, np.ndarray] = {}

    def _local_fp(self, cell: Cell) -> np.ndarray:
        m = self._fp_local.get(cell)
        if m is None:
            h, w = self.shape
            m = np.zeros((h, w), dtype=bool)
            m.ravel()[self.keeper.fp.footprint(cell)] = True
            m = m[self.r0:self.r1, self.c0:self.c1].copy()
            self._fp_local[cell] = m
        return m

    def sure(self, p: Cell, q: Cell) -> bool:
        """Whether the step ``p -> q`` keeps the line whatever the contamination (see the module)."""
        both = self._local_fp(p) & self._local_fp(q)
        open_ = self.win_open & ~both
        lab, n = ndimage.label(open_, structure=_CROSS)
        flat = lab.ravel()
        has_k = np.zeros(n + 1, dtype=bool)
        has_p = np.zeros(n + 1, dtype=bool)
        has_k[flat[self.win_k.ravel() & open_.ravel()]] = True
        has_p[flat[self.win_p.ravel() & open_.ravel()]] = True
        if (has_k[1:] & has_p[1:]).any():
            return False
        if not self.pairs:
            return True
        # join window components with the outside ones they touch
        parent = list(range(n + 1 + self.n_out + 1))

        def find(x: int) -> int:
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        for cell, o in self.pairs:
            a = flat[cell]
            if a == 0:
                continue
            x, y = find(a), find(n + 1 + o)
            if x != y:
                parent[x] = y
        k_root: set[int] = set()
        p_root: set[int] = set()
        for a in range(1, n + 1):
            if has_k[a]:
                k_root.add(find(a))
            if has_p[a]:
                p_root.add(find(a))
        touched = {o for _, o in self.pairs}
        for o in touched:
            root = find(n + 1 + o)
            if self.out_k[o]:
                k_root.add(root)
            if self.out_p[o]:
                p_root.add(root)
        return not (k_root & p_root)


def solo_detour(keeper, i: int, goal: Cell, dist_to_goal, reach: int | None = None,
                max_nodes: int = 80) -> list[Cell] | None:
    """A way of sure steps for robot ``i`` (others standing) to ``goal``, or nearer to it, or None.

    ``dist_to_goal(cell)`` guides the search (best first: fewest steps plus distance left) and ranks
    the cells reached; the way returned ends on ``goal`` when a sure way reaches it within ``reach``
    cells (default ``2R + 4``) and ``max_nodes`` cells searched, else on the reached cell nearest to
    it, if that is nearer than where the robot stands.  The way starts with the robot's cell.
    """
    reach = reach if reach is not None else 2 * keeper.fp.sensor.range + 4
    walk = SoloWalk(keeper, i, reach)
    start = keeper.pos[i]
    free = keeper.free.reshape(keeper.shape)
    occupied = {c for j, c in enumerate(keeper.pos) if j != i}
    prev: dict[Cell, Cell | None] = {start: None}
    heap = [(dist_to_goal(start), 0, start)]
    best, best_d = start, dist_to_goal(start)
    h, w = keeper.shape
    while heap and len(prev) < max_nodes:
        _, k, p = heapq.heappop(heap)
        if p == goal:
            break
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            q = (p[0] + dr, p[1] + dc)
            if q in prev or not (0 <= q[0] < h and 0 <= q[1] < w) or not free[q]:
                continue
            if q in occupied or abs(q[0] - start[0]) > reach or abs(q[1] - start[1]) > reach:
                continue
            if not walk.sure(p, q):
                continue
            prev[q] = p
            d = dist_to_goal(q)
            if d < best_d:
                best, best_d = q, d
            heapq.heappush(heap, (k + 1 + d, k + 1, q))
    if best == start:
        return None
    way = [best]
    while prev[way[-1]] is not None:
        way.append(prev[way[-1]])
    return way[::-1]


class Detours:
    """Ways of sure steps the executor follows instead of the shortest one, per robot, until done.

    A way is bound to the goal it was found for: when a goal exchange gives the robot another goal,
    the way is dropped.
    """

    def __init__(self) -> None:
        self.ways: dict[int, tuple[Cell, deque]] = {}
        self.found = 0

    def next_cell(self, i: int, here: Cell, goal: Cell) -> Cell | None:
        way = self.ways.get(i)
        if way is None:
            return None
        g, cells = way
        while cells and cells[0] == here:
            cells.popleft()
        if g != goal or not cells or manhattan(cells[0], here) != 1:
            del self.ways[i]
            return None
        return cells[0]

    def find(self, keeper, goal, wanted: dict[int, Cell], tries: int = 6):
        """At a stall: the first robot of ``wanted`` (nearest its goal first) with a sure way on; its
        first move and trial state, or None.  The rest of the way is kept for the next steps."""
        for i in sorted(wanted, key=lambda j: (manhattan(keeper.pos[j], goal[j]), j))[:tries]:
            g = goal[i]
            way = solo_detour(keeper, i, g, lambda c, g=g: manhattan(c, g))
            if way is None or len(way) < 2:
                continue
            move = {i: way[1]}
            state = keeper.safe(move)
            if state is None:
                continue
            self.ways[i] = (g, deque(way[2:]))
            self.found += 1
            return move, state
        return None


def line_holds(keeper, without: set[int], add: Sequence[Cell] = ()) -> bool:
    """Whether the line holds for sure with the robots ``without`` gone and robots on ``add``.

    Sure in the sense of :class:`SoloWalk`: no component of the cells seen by nobody holds both a
    cell that contamination can reach and a protected cell.
    """
    h, w = keeper.shape
    counts = keeper.counts.copy()
    for j in without:
        counts[keeper.fp.footprint(keeper.pos[j])] -= 1
    for c in add:
        counts[keeper.fp.footprint(c)] += 1
    seen = (counts > 0).reshape(h, w)
    free = keeper.free.reshape(h, w)
    cont = keeper.contaminated.reshape(h, w) & ~seen
    protect = keeper.behind().reshape(h, w) & free & ~seen
    lab, _ = ndimage.label(free & ~seen, structure=_CROSS)
    hit = set(np.unique(lab[cont]).tolist()) & set(np.unique(lab[protect]).tolist())
    hit.discard(0)
    return not hit


def relief_post(keeper, i: int, helper: int, reach: int | None = None, tries: int = 60,
                taken: set[Cell] = frozenset()) -> Cell | None:
    """A cell from which robot ``helper`` keeps the line in robot ``i``'s stead, or None.

    Candidates are the free, clear cells near ``i`` (within ``reach``, default ``R + 2``), nearest the
    helper first; the first on which the line holds without ``i`` and ``helper`` where they stand.
    """
    reach = reach if reach is not None else keeper.fp.sensor.range + 2
    h, w = keeper.shape
    r, c = keeper.pos[i]
    free = keeper.free.reshape(h, w)
    clear = ~keeper.contaminated.reshape(h, w)
    taken = set(keeper.pos) | set(taken)
    hr, hc = keeper.pos[helper]
    cands = [(abs(a - hr) + abs(b - hc), (a, b))
             for a in range(max(0, r - reach), min(h, r + reach + 1))
             for b in range(max(0, c - reach), min(w, c + reach + 1))
             if free[a, b] and clear[a, b] and (a, b) not in taken]
    for _, x in sorted(cands)[:tries]:
        if line_holds(keeper, {i, helper}, [x]):
            return x
    return None


class Relief:
    """One robot called to stand in for another that cannot leave its post without breaking the line.

    At a stall where no sure detour exists, the stuck robot is the only one watching a gap.  A
    nearby robot that can leave its own place (the line holds without it) is sent to a post from which
    the line holds without the stuck one (:func:`relief_post`); once the stuck robot has reached its
    goal, the helper's goal is given back.  Goals are cells, so the bookkeeping survives goal
    exchanges: whoever holds the post's goal when the relief ends gets the helper's old goal.
    """

    def __init__(self) -> None:
        self.active: tuple[Cell, Cell, Cell, int] | None = None  # post, helper's goal, stuck goal, until
        self.tried: set[tuple[Cell, Cell]] = set()
        self.called = 0

    def waiting(self) -> bool:
        return self.active is not None

    def call(self, keeper, goal: list[Cell], wanted: dict[int, Cell], t: int,
             robots: int = 2, helpers: int = 3) -> bool:
        """Send a helper for one of the stuck robots of ``wanted``; True if one is on its way."""
        pos = keeper.pos
        for i in sorted(wanted, key=lambda j: (manhattan(pos[j], goal[j]), j))[:robots]:
            key = (pos[i], goal[i])
            if key in self.tried:
                continue
            self.tried.add(key)
            others = sorted((j for j in range(len(pos)) if j != i), key=lambda j: (manhattan(pos[j], pos[i]), j))
            free_to_go = (j for j in others if line_holds(keeper, {j}))
            for j in itertools.islice(free_to_go, helpers):
                post = relief_post(keeper, i, j, tries=30, taken=set(goal))
                if post is None:
                    continue
                until = t + 4 * (manhattan(pos[j], post) + manhattan(pos[i], goal[i])) + 20
                self.active = (post, goal[j], goal[i], until)
                goal[j] = post
                self.called += 1
                return True
        return False

    def update(self, keeper, goal: list[Cell], t: int) -> None:
        """End the relief once the stuck robot stands on its goal (or the time for it is up)."""
        if self.active is None:
            return
        post, back, stuck_goal, until = self.active
        done = any(p == stuck_goal and g == stuck_goal for p, g in zip(keeper.pos, goal))
        if done or t > until:
            for k, g in enumerate(goal):
                if g == post:
                    goal[k] = back
                    break
            self.active = None

    def forget(self) -> None:
        self.tried.clear()
