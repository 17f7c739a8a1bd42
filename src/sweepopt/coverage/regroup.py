"""Regrouping: a large-neighbourhood search that re-solves a few trees of a cover exactly with the MILP.

The local search of :mod:`~sweepopt.coverage.local_search` moves a vertex, a chain or a branch at a time;
where the heaviest tree is hemmed in by its neighbours it stops (maze_large k = 8: 79 after 10 s, and the
full MILP still holds 78 after 900 s).  A *group* is the heaviest tree with the trees next to it (sharing
or touching a vertex), connected in that touching relation: pairs first, and when every pair has been
tried, groups of three, up to ``group`` trees and never all of them (that is the main MIP).  Its trees are
re-solved together with :func:`~sweepopt.coverage.treecover.build_treecover` on the vertices they hold,
one ring of neighbours more; vertices that a tree outside the group holds are *optional* there (the
group may pass through them, nobody has to cover them twice).  The group's current trees are the warm
start and its heaviest the upper bound, so the sub-model is small and tight: a few hundred vertices
and two or three trees, solved or improved in seconds.

A new grouping is taken when the cover's weights, sorted heaviest first, fall lexicographically (so
the search cannot cycle); a group is not re-solved again while its trees, and what the others hold of
them, stay as they were.  It
stops at its time limit, when no group is left, or when the heaviest tree meets the lower bound.  The
cover stays valid throughout (every vertex held, each tree connected and rooted), so it can be stopped
at any time.  See ``models/treecover.md`` ("Regrouping").
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import networkx as nx

from ..errors import InstanceError
from ..progress import Progress, no_progress
from ..solve import solve
from .trees import Node, TreeCover, cover_from_sets

__all__ = ["regroup", "RegroupResult"]

_TOL = 1e-6
NEAR_TOP = 0.001  # trees within this share of the heaviest count as heaviest when a group is chosen


@dataclass
class RegroupResult:
    """The improved sets, their model weights (as :class:`TreeCover` ``cover``, weighed as the tree-cover model
    weighs it) and what the search did (``tried``: sub-models solved, ``accepted``: of them, the ones that
    lowered the cover; ``stopped``: why it ended)."""

    sets: list[set]
    weights: list[float]
    start: float
    cover: TreeCover | None = None
    tried: int = 0
    accepted: int = 0
    proven: int = 0
    stopped: str = ""
    seconds: float = 0.0
    history: list = field(default_factory=list)  # (seconds, makespan, group) after each accepted group

    @property
    def makespan(self) -> float:
        return max(self.weights)

    def to_dict(self) -> dict:
        return {"start": self.start, "makespan": self.makespan, "tried": self.tried, "accepted": self.accepted,
                "proven": self.proven, "stopped": self.stopped, "seconds": round(self.seconds, 3)}


def _lighter(a: Sequence[float], b: Sequence[float]) -> bool:
    """``a``'s weights, heaviest first, lexicographically below ``b``'s (to ``_TOL``)."""
    for x, y in zip(sorted(a, reverse=True), sorted(b, reverse=True)):
        if x < y - _TOL:
            return True
        if x > y + _TOL:
            return False
    return False


def _touching(graph: nx.Graph, sets: Sequence[set]) -> list[set[int]]:
    """For each set, the other sets it shares a vertex with or lies next to."""
    owner: dict = {}
    for i, s in enumerate(sets):
        for v in s:
            owner.setdefault(v, set()).add(i)
    out = [set() for _ in sets]
    for i, s in enumerate(sets):
        for v in s:
            out[i] |= owner[v]
            for u in graph.adj[v]:
                out[i] |= owner.get(u, set())
        out[i].discard(i)
    return out


def _signature(group: frozenset, sets: Sequence[set]) -> int:
    """The group's trees and the vertices the others hold: a group re-solved on the same ones is not tried again."""
    mine = tuple(frozenset(sets[i]) for i in sorted(group))
    theirs = frozenset().union(*(sets[j] for j in range(len(sets)) if j not in group))
    return hash((mine, theirs & frozenset().union(*mine)))


def _groups(start: int, touch: list[set[int]], size: int) -> set[frozenset]:
    """Every set of ``size`` trees that holds ``start`` and is connected in the touching relation."""
    out = {frozenset([start])}
    for _ in range(size - 1):
        out = {g | {j} for g in out for i in g for j in touch[i] if j not in g}
    return out


def _fix_cores(model, sub: nx.Graph, sets: Sequence[set], depth: int) -> None:
    """Fix each tree's vertices farther than ``depth`` steps from the region outside it into that tree."""
    col = {v: j for j, v in enumerate(model.nodes)}
    for t, s in enumerate(sets):
        outside = [v for v in sub if v not in s]
        if not outside:
            continue
        near = nx.multi_source_dijkstra_path_length(sub, outside, cutoff=depth, weight=lambda u, v, d: 1)
        core = [col[v] for v in s if v not in near]
        if core:
            model.model.set_bounds([int(model.y[t][j]) for j in core], lb=1.0)


def regroup(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set], *,
            offsets: Sequence[float] | None = None, group: int = 3, ring: int = 1, sub_time: float = 15.0,
            time_limit: float = 60.0, lower: float = -math.inf, patience: int | None = None,
            core_above: int = 300, core_depth: int = 1, bound: Callable[[], float] | None = None,
            improved: Callable[[list], None] | None = None, seed: int | None = 0, threads: int | None = 1,
            stall: float | None = None, stall_within: float = math.inf,
            progress: Progress = no_progress) -> RegroupResult:
    """Lower a tree cover by re-solving groups of its trees with the MILP (module docstring).

    Parameters
    ----------
    graph, roots, offsets
        As for :func:`~sweepopt.coverage.treecover.build_treecover` (``makespan`` objective).
    sets : sequence of sets
        A cover: connected vertex sets, set ``i`` holding ``roots[i]``, together holding every vertex.
    group : int
        Most trees re-solved together (at least 2, at most ``k - 1``): pairs first, larger groups when every
        pair is tried.  With two trees there is no group: the cover is returned as it is.
    ring : int
        Rings of neighbouring vertices the group may use besides its own.
    sub_time, time_limit : float
        Seconds per sub-model, and for the whole search.
    lower : float
        A lower bound on the makespan: the search stops when the cover meets it.
    bound : callable, optional
        A lower bound that may rise while the search runs (a bound probe's), asked before each sub-model.
    improved : callable, optional
        Called with the sets (node sets per robot) of each cover the search accepts (the bound probe takes
        them as its incumbent: :meth:`~sweepopt.coverage.probe.BoundProbe.offer`).
    core_above, core_depth : int
        In a region of more than ``core_above`` vertices, each tree keeps the vertices farther than
        ``core_depth`` steps from every vertex of the region it does not hold (its core): only the band
        between the trees is re-solved (terrain_large_1 k = 4: pairs of about 450 vertices that HiGHS does
        not improve in 20 s; with their cores fixed, 409.88 -> 408.04 in 60 s).
    patience : int, optional
        Stop after this many sub-models that ran to their time limit since the cover last got lighter
        (default: only when no group is left).
    stall, stall_within : float, optional
        Stop when the makespan has not fallen for ``stall`` seconds (lexicographically lighter covers of the
        same makespan do not count) and is at most ``stall_within`` above the lower bound: the caller has a
        search for larger neighbourhoods near the bound to hand the time to.

    >>> g = nx.path_graph(9)
    >>> r = regroup(g, [0, 4, 8], [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}], time_limit=10)
    >>> r.start, r.makespan, r.accepted > 0
    (4.0, 3.0, True)
    """
    if group < 2:
        raise InstanceError(f"regroup: group must be at least 2 trees, got {group}")
    if patience is not None and patience < 1:
        raise InstanceError(f"regroup: patience must be at least 1, got {patience}")
    if time_limit < 1:  # whole seconds for the progress bar; less is no search anyway
        raise InstanceError(f"regroup: time_limit must be at least 1 s, got {time_limit}")
    if stall is not None and not stall > 0:
        raise InstanceError(f"regroup: stall must be > 0 seconds, got {stall}")
    if ring < 0 or sub_time <= 0:
        raise InstanceError(f"regroup: ring must be >= 0 and sub_time > 0, got {ring} and {sub_time}")
    from .treecover import _cover_of, _with_model_weights, build_treecover  # treecover imports this module

    t0 = time.perf_counter()
    k = len(roots)
    cover = _with_model_weights(graph, cover_from_sets(graph, list(roots), sets, method="milp"), offsets)
    sets, weights = cover.sets, list(cover.weights)
    res = RegroupResult(sets, weights, start=max(weights))
    rng = random.Random(seed)
    tried: dict[frozenset, int] = {}  # group -> its sets when it was last re-solved
    off = [0.0] * k if offsets is None or roots[0] is None else list(offsets)
    idle, size = 0, 2
    fell = t0  # when the makespan last fell
    while True:
        left = time_limit - (time.perf_counter() - t0)
        if bound is not None:
            lower = max(lower, bound())
        if max(weights) <= lower + _TOL:
            res.stopped = "lower bound met"
            break
        if left < 0.2:
            res.stopped = "time"
            break
        if patience is not None and idle >= patience:
            res.stopped = f"{idle} sub-models at their time limit without a lighter cover"
            break
        quiet = time.perf_counter() - fell
        near = not math.isfinite(stall_within) or max(weights) <= lower + stall_within + _TOL
        if stall is not None and quiet >= stall and near:
            res.stopped = f"its makespan did not fall in {quiet:.0f} s"
            break
        touch = _touching(graph, sets)
        top = max(weights)
        heaviest = [i for i in range(k) if weights[i] >= top - _TOL]
        cands: dict[frozenset, int] = {}  # untried groups and their signatures
        while not cands and size <= min(group, k - 1):  # all k trees at once is the main MIP's job
            sigs = {g: _signature(g, sets) for h in heaviest for g in _groups(h, touch, size)}
            cands = {g: sig for g, sig in sigs.items() if tried.get(g) != sig}
            if not cands:
                size += 1  # every group of this size tried: larger ones
        if not cands:
            res.stopped = "no group left"
            break
        # the groups that hold the most of the near-heaviest trees first (all of them must get lighter for the
        # makespan to fall), at random among those
        near = {i for i in range(k) if weights[i] >= top * (1.0 - NEAR_TOP) - _TOL}
        most = max(len(g & near) for g in cands)
        chosen = rng.choice(sorted((g for g in cands if len(g & near) == most), key=sorted))
        tried[chosen] = cands[chosen]
        grp = sorted(chosen)
        region = set().union(*(sets[i] for i in grp))
        for _ in range(ring):
            region |= {u for v in region for u in graph.adj[v]}
        others = set().union(*(sets[j] for j in range(k) if j not in grp))
        sub = graph.subgraph(region)
        up = max(weights[i] for i in grp)
        # with arc columns: HiGHS proves the arc-free form faster, but which of a sub-model's equal optima it
        # returns steers the search, and the arc form's led lower (models/treecover.md, "Arc-free form")
        model = build_treecover(sub, [roots[i] for i in grp], upper=up, offsets=[off[i] for i in grp],
                                optional=region & others, arcs=True)
        if len(region) > core_above:
            _fix_cores(model, sub, [sets[i] for i in grp], core_depth)
        x0 = model.encode([sets[i] for i in grp], sub)
        out = solve(model.model, time_limit=min(sub_time, left), gap=1e-4, threads=threads, seed=seed, initial=x0)
        res.tried += 1
        res.proven += out.status == "optimal"
        idle += out.status != "optimal"  # a proven sub-model cost little: only the ones cut off count
        if math.isfinite(time_limit):  # a bar in seconds of the budget
            progress("regroup", min(int(time.perf_counter() - t0), int(time_limit) - 1), int(time_limit))
        if out.values is None or out.objective is None or out.objective >= up - _TOL:
            continue
        new = [set(s) for s in sets]
        for i, s in zip(grp, model.decode(out.values)):
            new[i] = s
        if not all(new[i] for i in grp):
            continue
        cand = _cover_of(graph, roots, new, offsets)
        if _lighter(cand.weights, weights):
            if max(cand.weights) < max(weights) - _TOL:
                fell = time.perf_counter()
            cover, sets, weights = cand, cand.sets, list(cand.weights)
            res.accepted += 1
            res.history.append((time.perf_counter() - t0, max(weights), tuple(grp)))
            idle, size = 0, 2
            if improved is not None:
                improved([set(x) for x in sets])
    res.sets, res.weights, res.cover = sets, weights, cover
    res.seconds = time.perf_counter() - t0
    if math.isfinite(time_limit):
        progress("regroup", int(time_limit), int(time_limit))
    return res
