"""Branch-and-price at one level of rooted tree cover, on the configuration LP (:mod:`~sweepopt.coverage.configlp`).

The configuration LP proves a level ``T`` infeasible when its Lagrangian bound is above 0; where the LP covers
everything but no integer cover is known, this module branches.  A branch fixes one robot and one vertex:
"robot ``i`` holds ``v``" (``ConfigLP.level(force=...)``), then "robot ``i`` does not" (``forbid``).  The pair
is the one whose share in the master's mix is the most fractional, weighed by the weight that robot can reach
only through ``v`` (so the cut vertices in front of large branches go first).  The search is depth first with
the forcing branch first, so it also dives toward a cover: a node whose master is a cover (whole shares, or
the integer master over its columns) ends the search with it.  Every closed node has its own certificate
(``LB > 0`` in that branch, or a forced vertex out of reach), and the two branches of a node cover all of
its covers, so **every node closed proves the level infeasible**.

maze_medium k = 4 (``T = 63``, where the LP alone is feasible): a cover of 63 in 62 nodes, so that row's
optimum is 63.  See ``models/treecover.md`` ("Configuration LP", Branch-and-price).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .configlp import ConfigLP

__all__ = ["BranchResult", "branch_and_price", "behind_weights"]

#: seconds the integer master looks for a cover at each node: where it finds one it does so at once, and at 1 s
#: it took a fifth of a neighbourhood's time on maze_large k = 8 (25 s of 120); with 0.3 s maze_medium k = 4's
#: cover of 63 comes by the same dive in 44 s instead of 61, and maze_large k = 8 finds 74 in three 120 s runs of
#: eight, none of fifteen before (models/treecover.md, "Thirtieth session")
NODE_COVER_SECONDS = 0.3


@dataclass
class BranchResult:
    """What the search at ``level`` came to: ``"infeasible"`` (every branch closed: no cover of makespan
    ``level``), ``"cover"`` (``sets``, node sets per robot), ``"time"`` (``open`` branches left) or ``"error"``
    (a node's master was not solved: nothing is claimed, ``reason`` says why)."""

    level: float
    status: str
    nodes: int = 0
    open: int = 0
    depth: int = 0
    seconds: float = 0.0
    sets: list | None = None
    reason: str = ""
    #: out of time: the open branches, to go on from (``branch_and_price(resume=...)``)
    pending: list | None = None

    def to_dict(self) -> dict:
        return {"level": self.level, "status": self.status, "nodes": self.nodes, "open": self.open,
                "depth": self.depth, "seconds": round(self.seconds, 3), "reason": self.reason}


def behind_weights(clp: ConfigLP) -> np.ndarray:
    """``B[i, a]``: the weight robot ``i`` can reach only through the cut vertex ``a`` (0 for the other vertices),
    by vertex index: the sides of ``a`` (``clp.sides``) that do not hold ``i``'s root."""
    out = np.zeros((clp.k, clp.pricer.n))
    for a, wc, inside in clp.sides:
        for i, r in enumerate(clp.rid):
            if i not in inside and r != a:  # forcing a robot's own root changes nothing
                out[i, a] += wc
    return out


def _pick(mix: np.ndarray, behind: np.ndarray, forbid: dict, force: dict) -> tuple[int, int] | None:
    """The robot and vertex to branch on, or ``None`` when every share not fixed yet is whole."""
    frac = np.minimum(mix, 1.0 - mix)
    for fixed in (force, forbid):
        for i, vs in fixed.items():
            frac[i, list(vs)] = 0.0
    if frac.max() <= 1e-6:
        return None
    score = frac * behind
    if score.max() <= 1e-6:
        score = frac
    i, v = np.unravel_index(int(np.argmax(score)), score.shape)
    return int(i), int(v)


def branch_and_price(clp: ConfigLP, level: float, seconds: float = math.inf, *, progress=None,
                     kept: dict[int, set] | None = None, barred: dict[int, set] | None = None,
                     stop=None, toward: dict[int, set] | None = None, resume: list | None = None) -> BranchResult:
    """Depth-first branch-and-price at ``level`` for at most ``seconds`` (see the module).  ``progress``, if
    given, is called with each node's :class:`~sweepopt.coverage.configlp.LevelResult` and the branches open.

    ``kept`` (robot -> vertex indices) allows those robots their kept set and nothing else (a cover may still
    leave one at its root, when the others hold the rest), so the search is over the other robots' sets (a
    large-neighbourhood step, :mod:`~sweepopt.coverage.price_lns`), and ``"infeasible"`` then means no cover of
    makespan ``level`` in which they keep them.  ``barred`` (robot -> vertex indices) keeps those vertices out
    of those robots' sets in every node (the neighbourhood's region).  ``stop``, if given, is asked before each
    node and within a node's column generation: when it says so the search ends as ``"time"``, with its open
    branches counted (a node cut off stays open).  ``toward`` (robot ->
    vertex indices, a cover's sets) changes which branch of a pair goes first: the one that agrees with it
    ("holds ``v``" where that set holds ``v``, else "does not"), so the dive follows that cover; another order
    than the default's, for a second search on the same neighbourhood.  ``resume``: the ``pending`` branches of
    an earlier search at the same level and in the same neighbourhood that ran out of time, to go on with
    instead of starting again at the root."""
    t0 = time.perf_counter()
    behind = behind_weights(clp)
    out = BranchResult(level=float(level), status="time")
    every = set(range(clp.pricer.n))
    root_force = {i: set(vs) for i, vs in (kept or {}).items()}
    root_forbid = {i: every - vs for i, vs in root_force.items()}
    for i, vs in (barred or {}).items():
        root_forbid[i] = root_forbid.get(i, set()) | set(vs)
    stack: list[tuple[dict, dict, int]] = list(resume) if resume else [(root_forbid, root_force, 0)]
    while stack:
        left = seconds - (time.perf_counter() - t0)
        if left <= 0 or (stop is not None and stop()):
            break
        forbid, force, depth = stack.pop()
        r = clp.level(level, left, forbid=forbid, force=force, cover_seconds=NODE_COVER_SECONDS, stop=stop)
        out.nodes += 1
        out.depth = max(out.depth, depth)
        if progress is not None:
            progress(r, len(stack))
        if r.status == "infeasible":
            continue
        if r.status == "cover":
            out.status, out.sets = "cover", r.sets
            break
        if r.status == "error":
            out.status, out.reason = "error", r.reason
            break
        if r.status == "time" or r.mix is None:
            stack.append((forbid, force, depth))  # not settled: still open
            break
        pair = _pick(r.mix, behind, forbid, force)
        if pair is None:  # whole free shares but no cover read off them: nothing left to branch on here
            out.status, out.reason = "error", "a whole mix that is not a cover"
            stack.append((forbid, force, depth))
            break
        i, v = pair
        no = {a: set(b) for a, b in forbid.items()}
        no.setdefault(i, set()).add(v)
        yes = {a: set(b) for a, b in force.items()}
        yes.setdefault(i, set()).add(v)
        if toward is not None and v not in toward.get(i, ()):
            stack.append((forbid, yes, depth + 1))
            stack.append((no, force, depth + 1))  # the dive leaves v out, as the cover does
        else:
            stack.append((no, force, depth + 1))
            stack.append((forbid, yes, depth + 1))
    else:
        out.status = "infeasible"
    out.open = len(stack) if out.status != "infeasible" else 0
    if out.status == "time":
        out.pending = stack
    out.seconds = time.perf_counter() - t0
    return out
