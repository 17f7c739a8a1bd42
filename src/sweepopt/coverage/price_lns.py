"""Large-neighbourhood search by branch-and-price: keep the trees far from the heaviest ones exactly, and look
for a cover one lighter over the others with the configuration LP's branch-and-price (:mod:`.branch`).

Regrouping (:mod:`.regroup`) re-solves groups of at most three trees with MILPs, which is what HiGHS solves in
seconds.  Some covers need more trees to change at once: on maze_large k = 8 every cover of 74 found changes
five trees of the 75 cover the regrouping ends with (``models/treecover.md``, "Configuration LP"), a
neighbourhood whose MILP HiGHS did not solve in 180 s.  Branch-and-price on the configuration LP, whose columns
are whole trees, finds covers of 74 there in 7-31 s (6-18 nodes; which branches the dive takes is luck).

A *group* is grown from the trees heavier than the level (they must change) through the touching relation (two
trees touch when they share a vertex or an edge joins them): ring ``d`` is the trees ``d`` touching steps from
them; the groups are the trees within ``d`` steps, then those with each subset of ring ``d + 1``, for
``d = 0, 1, ...``, while at least one tree is kept, and only groups of at least ``SMALLEST_GROUP`` trees
(:func:`groups`).  Each group's trees are free (within ``BAND`` steps of the vertices they hold: the
neighbourhood's region), the others kept, and branch-and-price at ``level = U - 1`` (``U`` the cover's makespan)
runs for at most ``try_seconds``, the smallest groups first: most groups have no such cover and their branching
closes at its first node in a second or two.  The groups that run out of time come back with twice as long, and
so on, their branching going on from the branches it left open.  A cover found is the new incumbent, and the search goes on one level lower; it stops when every group
of a level is settled, at the lower bound, or when its time is up.  Whatever it returns is a cover: the
branch's covers are whole master solutions, each robot's set connected, rooted and within its room.

Two searches can share the work (``share``: the bound probe's and the main process's, each on the groups of its
parity on the first pass), and a lighter cover found elsewhere (``better``) replaces the one searched from.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .branch import branch_and_price
from .configlp import ConfigLP

__all__ = ["PriceLNSResult", "price_lns", "groups"]

#: seconds one group's branch-and-price may take on the first pass over a level's groups; the groups that run out
#: of time get twice as long on the next pass, and so on (maze_large k = 8: the covers of 74 came in 7-31 s, 6-18
#: nodes, the groups without one mostly closed at their first node in 0.2-3 s)
TRY_SECONDS = 15.0
#: most groups tried at one level
MOST_GROUPS = 64
#: fewest free trees in a group: smaller groups are the regrouping's (its MILPs re-solve up to three trees)
SMALLEST_GROUP = 4
#: the free trees may take the vertices within this many steps of what they hold, no farther (maze_large k = 8:
#: the covers of 74 found from the 75 cover kept within one step of it; the branching's tables shrink with it)
BAND = 2


@dataclass
class PriceLNSResult:
    """What the search came to: ``sets`` (node sets per robot) of the lightest cover found, ``None`` when none
    was lighter than the start (or than the last cover taken from ``better``); ``makespan`` the makespan of the
    search's incumbent; ``tries``, a dict per group tried (level, free robots, status, nodes, seconds, and
    ``ended``: seconds into the search when the try ended);
    ``stopped``: ``"time"``, ``"no group left"``, ``"passes done"`` or ``"lower bound met"``; ``taken``: how many covers it took
    from ``better``."""

    start: float
    makespan: float
    sets: list | None = None
    tries: list = field(default_factory=list)
    stopped: str = ""
    seconds: float = 0.0
    taken: int = 0

    def to_dict(self) -> dict:
        return {"start": self.start, "makespan": self.makespan, "improved": self.sets is not None,
                "tried": len(self.tries), "offers_taken": self.taken, "stopped": self.stopped,
                "seconds": round(self.seconds, 3), "tries": self.tries}


def groups(clp: ConfigLP, sets: Sequence[set], level: float, most: int = MOST_GROUPS) -> list[list[int]]:
    """The free robots of each group at ``level`` (see the module), in the order they are tried: the robots
    whose trees weigh more than their room must change; ring ``d`` is the trees ``d`` touching steps from them.
    For ``d = 0, 1, ...`` the trees within ``d`` steps, then those with each subset of ring ``d + 1`` (fewest
    first); groups of fewer than ``SMALLEST_GROUP`` trees or of the whole team are left out, and at most
    ``most`` are given.  Empty when no tree is over its room."""
    P = clp.pricer
    over = [int(i) for i in np.flatnonzero(clp.costs(sets) > level + 1e-9)]  # a tree over its room
    if not over:
        return []
    idx = [np.fromiter((P.idx[v] for v in s), dtype=int, count=len(s)) for s in sets]
    near = []  # each tree's vertices and their neighbours
    for ix in idx:
        mark = np.zeros(P.n, dtype=bool)
        mark[ix] = True
        for v in ix:
            mark[list(P.adj[v])] = True
        near.append(mark)
    held = [np.isin(np.arange(P.n), ix) for ix in idx]
    touch = [{j for j in range(clp.k) if j != i and bool((near[i] & held[j]).any())} for i in range(clp.k)]
    rings = [sorted(over)]
    seen = set(over)
    while True:
        ring = sorted({j for i in rings[-1] for j in touch[i]} - seen)
        if not ring:
            break
        rings.append(ring)
        seen |= set(ring)
    out: list[list[int]] = []
    base: set[int] = set()
    for d, ring in enumerate(rings):
        base |= set(ring)
        tried = [sorted(base)]
        if d + 1 < len(rings):
            nxt = rings[d + 1]
            tried += [sorted(base | set(S)) for size in range(1, len(nxt))
                      for S in itertools.combinations(nxt, size)]
        for g in tried:
            if SMALLEST_GROUP <= len(g) < clp.k and g not in out:
                out.append(g)
                if len(out) >= most:
                    return out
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
              progress: Callable[[dict], None] | None = None,
              better: Callable[[float], Sequence[set] | None] | None = None,
              share: Callable[[], tuple[int, int]] | None = None, toward: bool = False,
              passes: int | None = None) -> PriceLNSResult:
    """The search (see the module) from the cover ``sets`` (node sets per robot, whole vertex weights) for at
    most ``seconds``.  ``band``: the free trees' region (:data:`BAND`).  ``lower``: a lower bound on the
    makespan, and ``bound()``, if given, one that may rise while the search runs (the bound probe's); the search
    stops when the cover meets either.  ``progress``, if given, is called with each try's record.

    ``better(makespan)``, if given, is asked before each branching node: a cover lighter than ``makespan`` found
    elsewhere since it was last asked (the main search's, in the bound probe), or ``None``.  The search then
    drops its try and goes on from that cover: a neighbourhood of the lightest cover known is the one worth
    searching.  ``share()``, if given, says which groups are this search's when another searches beside it:
    ``(j, m)``, the groups whose place in the list (:func:`groups`) is ``j`` modulo ``m``; asked before each.
    ``toward``: the branching's dives follow the cover searched from (``branch_and_price(toward=...)``), so that
    a second search that tries the same group later does not repeat the first one's dive.  ``passes``: most
    passes over a level's groups (``None``: until the time is up); when they are done without a cover the search
    stops (``"passes done"``), so that its caller can try another cover of the same makespan."""
    t0 = time.perf_counter()
    P = clp.pricer
    cur = [set(s) for s in sets]
    top = float(clp.costs(cur).max())
    res = PriceLNSResult(start=top, makespan=top)
    pending: list = []

    def offered() -> bool:
        if better is not None and not pending:
            got = better(res.makespan)
            if got is not None and float(clp.costs(got).max()) < res.makespan - 1e-9:
                pending.append([set(s) for s in got])
        return bool(pending)

    while True:
        if offered():
            cur = pending.pop()
            res.sets, res.makespan, res.taken = None, float(clp.costs(cur).max()), res.taken + 1
            continue
        level = math.ceil(res.makespan - 1e-9) - 1.0  # whole weights: the next lighter makespan
        floor_now = max(lower, bound() if bound is not None else -math.inf)
        if level < floor_now - 1e-9:
            res.stopped = "lower bound met"
            break
        found = None
        out_of_time = False
        todo, limit = [(place, free, None) for place, free in enumerate(groups(clp, cur, level))], try_seconds
        first, done = True, 0
        while todo and found is None and not out_of_time and not pending:
            if passes is not None and done >= passes:
                res.stopped = "passes done"
                break
            done += 1
            timed = []  # the groups whose branching ran out of its time: on from there, with twice as long
            for place, free, resume in todo:
                j, m = share() if share is not None else (0, 1)
                if first and place % m != j:  # the other search's, on the first pass: later, ours too
                    timed.append((place, free, None))
                    continue
                left = seconds - (time.perf_counter() - t0)
                if left <= 0.5:
                    out_of_time = True
                    break
                kept = {i: {P.idx[v] for v in cur[i]} for i in range(clp.k) if i not in free}
                far = _far(clp, [cur[i] for i in free], band)
                b = branch_and_price(clp, level, min(left, limit), kept=kept, barred={i: far for i in free},
                                     stop=offered, resume=resume,
                                     toward={i: {P.idx[v] for v in cur[i]} for i in free} if toward else None)
                rec = {"level": level, "free": free, "status": b.status, "nodes": b.nodes,
                       "seconds": round(b.seconds, 3), "ended": round(time.perf_counter() - t0, 3)}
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
                if pending:
                    break
                if b.status == "time":
                    timed.append((place, free, b.pending))
            todo, limit, first = sorted(timed, key=lambda t: t[0]), 2 * limit, False
        if found is not None:
            cur = found
            res.sets, res.makespan = cur, float(clp.costs(cur).max())
            continue
        if pending:  # the try gave way to a lighter cover found elsewhere
            continue
        if res.stopped == "passes done":
            break
        res.stopped = "time" if out_of_time or seconds - (time.perf_counter() - t0) <= 0.5 else "no group left"
        break
    res.seconds = time.perf_counter() - t0
    return res
