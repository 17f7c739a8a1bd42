"""Large-neighbourhood search by branch-and-price: keep the trees far from the heaviest ones exactly, and look
for a cover one lighter over the others with the configuration LP's branch-and-price (:mod:`.branch`).

Regrouping (:mod:`.regroup`) re-solves groups of at most three trees with MILPs, which is what HiGHS solves in
seconds.  Some covers need more trees to change at once: on maze_large k = 8 every cover of 74 found changes
five trees of the 75 cover the regrouping ends with (``models/treecover.md``, "Configuration LP"), a
neighbourhood whose MILP HiGHS did not solve in 180 s.  Branch-and-price on the configuration LP, whose columns
are whole trees, found covers of 74 there in 41-155 s (how long is luck: which branches the dive takes).

A *group* is grown from the trees heavier than the level (they must change) through the touching relation (two
trees touch when they share a vertex or an edge joins them): the trees within ``d`` steps of them, for
``d = 0, 1, 2, ...``, while at least one tree is kept, and only groups of at least ``SMALLEST_GROUP`` trees.
Each group's trees are free (within ``BAND`` steps of the vertices they hold: the neighbourhood's region), the
others kept, and branch-and-price at ``level = U - 1`` (``U`` the cover's makespan) runs for at most
``try_seconds``, the largest group first (its neighbourhood holds the smaller ones').  A cover found is the new
incumbent, and the search goes on one level lower; it stops when every group of a level has been tried, at the
lower bound, or when its time is up.  Whatever it returns is a cover: the branch's covers
are whole master solutions, each robot's set connected, rooted and within its room.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .branch import branch_and_price
from .configlp import ConfigLP

__all__ = ["PriceLNSResult", "price_lns", "groups"]

#: most seconds one group's branch-and-price may take
TRY_SECONDS = 60.0
#: fewest free trees in a group: smaller groups are the regrouping's (its MILPs re-solve up to three trees)
SMALLEST_GROUP = 4
#: the free trees may take the vertices within this many steps of what they hold, no farther (maze_large k = 8:
#: the covers of 74 found from the 75 cover kept within one step of it; the branching's tables shrink with it)
BAND = 2


@dataclass
class PriceLNSResult:
    """What the search came to: ``sets`` (node sets per robot) of the lightest cover found, ``None`` when none
    was lighter than the start; ``makespan`` its makespan (the start's when none); ``tries``, a dict per group
    tried (level, free robots, status, nodes, seconds); ``stopped``: ``"time"``, ``"no group left"`` or
    ``"lower bound met"``."""

    start: float
    makespan: float
    sets: list | None = None
    tries: list = field(default_factory=list)
    stopped: str = ""
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {"start": self.start, "makespan": self.makespan, "improved": self.sets is not None,
                "tried": len(self.tries), "stopped": self.stopped, "seconds": round(self.seconds, 3),
                "tries": self.tries}


def groups(clp: ConfigLP, sets: Sequence[set], level: float) -> list[list[int]]:
    """The free robots of each group at ``level`` (see the module), smallest first: the robots whose trees
    weigh more than their room must change; then the trees within 1, 2, ... steps of them in the touching
    relation, while at least one tree is kept; groups of fewer than ``SMALLEST_GROUP`` trees are left out.  Empty
    when no tree is over its room."""
    P = clp.pricer
    over = [int(i) for i in np.flatnonzero(clp.costs(sets) > level + 1e-9)]  # a tree over its room
    idx = [np.fromiter((P.idx[v] for v in s), dtype=int, count=len(s)) for s in sets]
    if not over:
        return []
    near = []  # each tree's vertices and their neighbours
    for ix in idx:
        mark = np.zeros(P.n, dtype=bool)
        mark[ix] = True
        for v in ix:
            mark[list(P.adj[v])] = True
        near.append(mark)
    held = [np.isin(np.arange(P.n), ix) for ix in idx]
    touch = [[j for j in range(clp.k) if j != i and bool((near[i] & held[j]).any())] for i in range(clp.k)]
    out: list[list[int]] = []
    free = set(over)
    while len(free) < clp.k:
        if len(free) >= SMALLEST_GROUP:
            out.append(sorted(free))
        grown = free | {j for i in free for j in touch[i]}
        if grown == free:
            break
        free = grown
    return out


def _far(clp: ConfigLP, held: Sequence[set], band: int) -> set[int]:
    """The vertex indices more than ``band`` steps from every vertex the free trees ``held`` (node sets)."""
    P = clp.pricer
    seen = {P.idx[v] for s in held for v in s}
    ring = set(seen)
    for _ in range(band):
        ring = {u for v in ring for u in P.adj[v]} - seen
        seen |= ring
    return set(range(P.n)) - seen


def price_lns(clp: ConfigLP, sets: Sequence[set], *, seconds: float, try_seconds: float = TRY_SECONDS,
              lower: float = -math.inf, bound: Callable[[], float] | None = None, band: int = BAND,
              progress: Callable[[dict], None] | None = None) -> PriceLNSResult:
    """The search (see the module) from the cover ``sets`` (node sets per robot, whole vertex weights) for at
    most ``seconds``.  ``band``: the free trees' region (:data:`BAND`).  ``lower``: a lower bound on the makespan, and ``bound()``, if given, one that may rise
    while the search runs (the bound probe's); the search stops when the cover meets either.  ``progress``, if
    given, is called with each try's record."""
    t0 = time.perf_counter()
    P = clp.pricer
    cur = [set(s) for s in sets]
    top = float(clp.costs(cur).max())
    res = PriceLNSResult(start=top, makespan=top)
    while True:
        level = math.ceil(res.makespan - 1e-9) - 1.0  # whole weights: the next lighter makespan
        floor_now = max(lower, bound() if bound is not None else -math.inf)
        if level < floor_now - 1e-9:
            res.stopped = "lower bound met"
            break
        found = None
        out_of_time = False
        for free in reversed(groups(clp, cur, level)):  # the largest first: it holds the smaller ones
            left = seconds - (time.perf_counter() - t0)
            if left <= 0.5:
                out_of_time = True
                break
            kept = {i: {P.idx[v] for v in cur[i]} for i in range(clp.k) if i not in free}
            far = _far(clp, [cur[i] for i in free], band)
            b = branch_and_price(clp, level, min(left, try_seconds), kept=kept, barred={i: far for i in free})
            rec = {"level": level, "free": free, "status": b.status, "nodes": b.nodes,
                   "seconds": round(b.seconds, 3)}
            res.tries.append(rec)
            if progress is not None:
                progress(rec)
            if b.status == "cover" and b.sets is not None:
                found = [set(s) for s in b.sets]
                break
            if b.status == "error":
                res.stopped = f"error: {b.reason}"
                res.seconds = time.perf_counter() - t0
                return res
        if found is not None:
            cur = found
            res.sets, res.makespan = cur, float(clp.costs(cur).max())
            continue
        res.stopped = "time" if out_of_time or seconds - (time.perf_counter() - t0) <= 0.5 else "no group left"
        break
    res.seconds = time.perf_counter() - t0
    return res
