"""Min-max rooted tree cover as a MILP (single-commodity flow per tree), solved with HiGHS.

Given the mega-cell graph ``G = (V, E)`` with node weights ``w`` and ``k`` robots with root mega-cells
``r_1..r_k``, choose ``k`` trees, tree ``i`` holding ``r_i``, that together cover ``V`` (a vertex may be
in several trees) and minimise the heaviest tree.  ``objective="makespan"`` weighs a tree by the sum
of its node weights, which on whole mega-cells is exactly the closed circumnavigation tour's cost
divided by ``4 (2R + 1)`` (the MIP-MCPP unit; unweighted: the number of mega-cells); ``"tau"`` weighs
it by the sum of its edge costs (mean of the two node weights), the objective of Tang & Ma (RA-L 2023).
The unrooted variant lets each tree choose its root.  The full model is documented in
``models/treecover.md``; build, solve and decode are three steps:

* :func:`build_treecover` -> :class:`TreeCoverModel` (a :class:`~sweepopt.solve.LinearModel` plus the
  column maps, :meth:`TreeCoverModel.encode` for a warm start and :meth:`TreeCoverModel.decode`);
* :func:`solve_treecover`: local-search incumbent, model, LP relaxation bound, MIP with warm start,
  time limit and gap, decoded trees and the honest :class:`~sweepopt.solve.SolveResult`;
* :func:`milp_cover`: the coverage method ``"milp"`` (instance in, unchecked plan out).
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import networkx as nx
import numpy as np

from ..errors import InfeasibleError, InstanceError, NoPathError, SolverError
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from ..results import BOUND_NAMES, OPTIMAL_GAP, relative_gap
from ..solve import LinearModel, SolveResult, solve
from .bounds import (Bottleneck, all_whole, bottleneck_bound, cover_lower_bound, lower_weight_totals,
                     trivial_bound, whole_bound)
from .keep import judged_makespan, keep_better as _keep_better, reserve_after, rival_plan
from .realcost import model_value, route_graph
from .local_search import forest_cover, prune_sets
from .stc import check_regions, tree_options
from .tree_plans import by_region, cover_plan, kept_components, local_search_time, separate_regions, tree_setup
from .trees import TreeCover, check_request, cover_from_sets

__all__ = ["OBJECTIVES", "TreeCoverModel", "TreeCoverResult", "build_treecover", "solve_treecover",
           "milp_cover", "trivial_bound"]

OBJECTIVES = ("makespan", "tau")
COSTS = ("route", "mega-cells")
_TOL = 1e-6
#: regrouping (:mod:`~sweepopt.coverage.regroup`) before the MIP: at least this budget, this share of what is
#: left (at most the cap), seconds per sub-model, and sub-models cut off by their time limit since the cover last
#: got lighter before it stops
MIN_REGROUP_SECONDS = 20.0
REGROUP_SHARE = 0.95
REGROUP_MAX_SECONDS = 110.0
REGROUP_SUB_SECONDS = 20.0
REGROUP_PATIENCE = 4
#: when a bound probe runs beside the regrouping and the configuration LP applies (:mod:`.configlp`): once the
#: regrouping's makespan has not fallen for this many seconds, the rest of its budget goes to branch-and-price
#: on neighbourhoods of its cover (:mod:`.price_lns`), which shares the groups with the probe's own search; at
#: least this many seconds must be left for it (maze_large k = 8: the makespan stops at 75 after about 45 s of
#: 120, and only lexicographic ties follow)...
LNS_STALL_SECONDS = 12.0
LNS_MIN_SECONDS = 10.0
#: ... and only when its makespan is at most this many levels above the probe's bound: farther up the
#: configuration LP is loose and the branching's dives rarely end in a cover (maze_large k = 8 from 78: four
#: groups, 15 s each, none), while the regrouping still gains there
LNS_WITHIN = 2.0
#: passes over a level's groups the main process's search makes (15 s, then 30 s for the groups cut off) before
#: the regrouping goes on for another cover of the same makespan: some covers of 75 on maze_large k = 8 have
#: their 74s only in groups whose dives take 18-30 nodes, others in groups of 6-9
LNS_PASSES = 2
#: dual simplex seconds for the LP bound before it goes to a side process (when no probe has the spare core;
#: 0: at once)
LP_QUICK_SECONDS = 1.0
#: most seconds to wait for that side process when the MIP is done
LP_WAIT_SECONDS = 2.0
#: what a side process (:mod:`~sweepopt.coverage.probe`) takes to start: a regrouping there stops that much sooner
SIDE_START_SECONDS = 2.0
#: the vertex bound (:func:`vertex_bound`): one-tree MILPs for at most this many of the costliest vertices, in
#: at most this share of the budget (at least ``VERTEX_BOUND_MIN_SECONDS``)
VERTEX_BOUND_TOP = 5
VERTEX_BOUND_SHARE = 0.05
VERTEX_BOUND_MIN_SECONDS = 1.0


@dataclass(eq=False)
class TreeCoverModel:
    """The MILP of one tree-cover request and the maps from its columns back to trees.

    Column blocks per tree ``i``: ``y[i]`` (n vertex columns), ``z[i]`` (2|E| arc columns, arc ``a``
    from ``tail[a]`` to ``head[a]``; empty in the arc-free form), ``f[i]`` (arc flows); unrooted also ``q[i]`` (root choice),
    ``s[i]`` (supply at the root) and ``Q[i]`` (running sum of ``q``); ``T`` the objective column.
    """

    model: LinearModel
    nodes: list
    tail: np.ndarray
    head: np.ndarray
    roots: tuple
    objective: str
    y: list[np.ndarray]
    z: list[np.ndarray]
    f: list[np.ndarray]
    T: int
    q: list[np.ndarray] = field(default_factory=list)
    s: list[np.ndarray] = field(default_factory=list)
    Q: list[np.ndarray] = field(default_factory=list)
    weights: np.ndarray | None = None
    costs: np.ndarray | None = None
    upper: float | None = None
    info: dict = field(default_factory=dict)
    extra: np.ndarray | None = None
    offsets: np.ndarray | None = None

    @property
    def k(self) -> int:
        return len(self.y)

    @property
    def unrooted(self) -> bool:
        return bool(self.q)

    def encode(self, sets: Sequence[set], graph: nx.Graph) -> np.ndarray:
        """A column vector for connected vertex sets (each holding its root): the warm start.

        Arborescences come from a minimum spanning tree of each set (edge ``cost`` for ``tau``,
        else ``weight``), oriented away from the root; flows are subtree sizes.  Robots that share a root
        and an offset get their sets heaviest first, as the model's symmetry rows order them.
        """
        x = np.zeros(self.model.num_cols)
        idx = {v: j for j, v in enumerate(self.nodes)}
        if self.unrooted:  # the model orders unrooted trees by their smallest vertex
            sets = sorted(sets, key=lambda s: idx[min(s, key=idx.__getitem__)])
        else:  # robots with one root and one offset are interchangeable: the model orders them heaviest first
            sets = list(sets)
            for members in _alike(self.roots, self.offsets):
                heavy_first = sorted((sets[i] for i in members),
                                     key=lambda s: -float(sum(self.weights[idx[v]] for v in s)))
                for i, s in zip(members, heavy_first):
                    sets[i] = s
        arc = {(int(t), int(h)): a for a, (t, h) in enumerate(zip(self.tail, self.head))}
        worst = 0.0
        for i, s in enumerate(sets):
            root = self.roots[i] if not self.unrooted else min(s, key=idx.__getitem__)
            sub = graph.subgraph(s)
            tree = nx.minimum_spanning_tree(sub, weight="cost" if self.objective == "tau" else "weight")
            tree.add_nodes_from(s)
            for v in s:
                x[self.y[i][idx[v]]] = 1.0
            size = {}
            order = list(nx.dfs_postorder_nodes(tree, root))
            parent = {root: None}
            for u, v in nx.bfs_edges(tree, root):
                parent[v] = u
            for v in order:
                size[v] = 1 + sum(size[c] for c in tree.adj[v] if parent.get(c) == v)
            for v, p in parent.items():
                if p is None:
                    continue
                a = arc[(idx[p], idx[v])]
                if len(self.z[i]):
                    x[self.z[i][a]] = 1.0
                x[self.f[i][a]] = float(size[v])
            if self.unrooted:
                r = idx[root]
                x[self.q[i][r]] = 1.0
                x[self.s[i][r]] = float(len(s))
                x[self.Q[i]] = (np.arange(len(self.nodes)) >= r).astype(float)
            if self.objective == "tau":
                worst = max(worst, float(sum(self.costs[arc[(idx[p], idx[v])]] for v, p in parent.items()
                                             if p is not None)))
            else:
                tree_extra = 0.0 if self.extra is None else float(sum(
                    self.extra[arc[(idx[p], idx[v])]] for v, p in parent.items() if p is not None))
                off = 0.0 if self.offsets is None or self.unrooted else float(self.offsets[i])
                worst = max(worst, float(sum(self.weights[idx[v]] for v in s)) + tree_extra + off)
        x[self.T] = worst
        return x

    def decode(self, values: np.ndarray) -> list[set]:
        """Vertex sets of the trees in a solution vector."""
        return [{self.nodes[j] for j in np.flatnonzero(values[self.y[i]] > 0.5)} for i in range(self.k)]


def _vertex_cap(weights: np.ndarray, root_w: float, upper: float | None) -> int:
    """Most vertices a tree of weight <= upper can hold (the root and the lightest others)."""
    n = len(weights)
    if upper is None or not math.isfinite(upper):
        return n
    # c vertices weigh at least root_w + the c - 1 lightest weights (of all vertices: a safe bound)
    total = root_w + np.concatenate([[0.0], np.cumsum(np.sort(weights))])[:n]
    return int(max(1, np.searchsorted(total, upper + _TOL, side="right")))


def build_treecover(graph: nx.Graph, roots: Sequence, *, objective: str = "makespan",
                    upper: float | None = None, dominators: bool = True,
                    offsets: Sequence[float] | None = None, optional: set | frozenset | None = None,
                    arcs: bool | None = None) -> TreeCoverModel:
    """Build the tree-cover MILP (see ``models/treecover.md``).

    Parameters
    ----------
    graph : networkx.Graph
        Nodes with ``weight`` (default 1); edges with ``cost`` (default: mean of the node weights).
    roots : sequence
        Root node per robot, or all ``None`` (unrooted: each tree chooses its root).
    objective : {"makespan", "tau"}
        Sum of node weights, or sum of edge costs, of the heaviest tree.
    upper : float, optional
        A known cover's objective (the warm start's): trees are limited to it, which tightens the
        flow capacities and removes vertices too far from a root.
    dominators : bool
        Add ``y[i, v] <= y[i, d]`` for every cut vertex ``d`` that separates ``r_i`` from ``v``.
    offsets : sequence of float, optional
        A constant per tree added to its weight (``makespan``): the robot's travel to its root.  Edges may
        carry ``extra`` (default 0), added to the tree's weight for every tree edge: with the node weights,
        the fine-grid route costs of :func:`~sweepopt.coverage.realcost.route_graph`.
    optional : set, optional
        Vertices no tree needs to hold (others cover them): a tree may still pass through them.  The
        bounds on ``T`` then count only the other vertices, and the bottleneck bound is not used (its
        branches assume every vertex covered).  :mod:`~sweepopt.coverage.regroup` re-solves a few trees so.
    arcs : bool, optional
        Give each tree arc columns (``z``, an arborescence).  Only ``tau`` and edge terms (``extra``) need
        them; without, a tree is its vertex set, kept connected by the flows alone, which HiGHS searches
        faster (``models/treecover.md``, "Arc-free form").  Default: only where needed.

    >>> g = nx.path_graph([(0, j) for j in range(4)])
    >>> m = build_treecover(g, [(0, 0), (0, 3)])
    >>> m.model.num_cols, m.k, build_treecover(g, [(0, 0), (0, 3)], arcs=True).model.num_cols
    (21, 2, 33)
    """
    if objective not in OBJECTIVES:
        raise InstanceError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    check_request(graph, roots)
    nodes = sorted(graph.nodes)
    n = len(nodes)
    idx = {v: j for j, v in enumerate(nodes)}
    w = np.array([float(graph.nodes[v].get("weight", 1.0)) for v in nodes])
    edges = sorted((min(idx[u], idx[v]), max(idx[u], idx[v])) for u, v in graph.edges)
    ecost, eextra = [], []
    for a, b in edges:
        d = graph.edges[nodes[a], nodes[b]]
        ecost.append(float(d.get("cost", 0.5 * (w[a] + w[b]))))
        eextra.append(float(d.get("extra", 0.0)) if objective == "makespan" else 0.0)
    k = len(roots)
    off = np.zeros(k) if offsets is None or objective != "makespan" else np.asarray(offsets, dtype=float)
    if len(off) != k:
        raise InstanceError(f"offsets: {len(off)} values for {k} robots")
    # lower weights: every tree weighs at least these summed over its vertices (each vertex but the root pays
    # its parent edge's term), so the reach, capacity and bound computations below stay valid with edge terms
    wl = w.copy()
    for e, (a, b) in enumerate(edges):
        if eextra[e] < 0:
            wl[a] = min(wl[a], w[a] + eextra[e])
            wl[b] = min(wl[b], w[b] + eextra[e])
    E = len(edges)
    tail = np.array([a for a, b in edges] + [b for a, b in edges], dtype=np.int64)
    head = np.array([b for a, b in edges] + [a for a, b in edges], dtype=np.int64)
    cost = np.array(ecost + ecost)
    extra = np.array(eextra + eextra)
    m2 = 2 * E
    charges_edges = objective == "tau" or bool(np.any(extra))
    if arcs is None:
        arcs = charges_edges
    elif not arcs and charges_edges:
        raise InstanceError("arcs=False needs the makespan objective without edge terms (extra): "
                            "the tree's edges are what tau and extra charge")
    unrooted = roots[0] is None
    name = "treecover_unrooted" if unrooted else "treecover"
    M = LinearModel(name)
    weights_int = all_whole(w, extra, off) if objective == "makespan" else all_whole(cost)
    T = M.add_var("T", lb=0.0, ub=math.inf if upper is None else upper + _TOL, integer=weights_int, cost=1.0)
    if weights_int and upper is not None:
        M.set_bounds([T], ub=math.floor(upper + _TOL))
    adj_in = [[] for _ in range(n)]
    adj_out = [[] for _ in range(n)]
    for a in range(m2):
        adj_in[head[a]].append(a)
        adj_out[tail[a]].append(a)
    # a tree holding a root-v path weighs at least the path's positive lower weights plus every negative one
    # in the graph (route costs on thick walls give lower weights below zero, which Dijkstra cannot take)
    wpos = np.maximum(wl, 0.0)
    wneg = float(np.minimum(wl, 0.0).sum())
    g_idx = nx.Graph()
    g_idx.add_nodes_from(range(n))
    for e, (a, b) in enumerate(edges):
        # "c": the edge's share of a path's weight (makespan: mean node weight; tau: the edge cost)
        g_idx.add_edge(a, b, c=0.5 * (wpos[a] + wpos[b]) if objective == "makespan" else ecost[e])
    nearest = np.full(n, math.inf)
    ys, zs, fs, qs, ss, Qs = [], [], [], [], [], []
    info: dict = {"fixed_zero": 0, "dominator_rows": 0}
    need = np.ones(n, dtype=bool)  # vertices some tree must hold
    if optional:
        need[[idx[v] for v in optional if v in idx]] = False
    # the trees hold every required vertex's positive lower weight at least once and every negative one (any
    # vertex, as a tree may pass through optional ones) at most k times (coverage.bounds.cover_lower_bound)
    if optional and objective == "makespan":
        lower = float((wpos[need].sum() + k * wneg) / k)
    elif optional:  # tau: the trivial bound counts every vertex
        lower = 0.0
    else:
        lower = trivial_bound(graph, k, objective) if not np.any(extra) else float((wpos.sum() + k * wneg) / k)
    lower += float(off.min()) if k else 0.0
    for i in range(k):
        y = M.add_vars(f"y{i}", [nodes[j] for j in range(n)], ub=1.0, integer=True)
        yub = np.ones(n)
        if unrooted:
            cap_v = _vertex_cap(wl, float(wl.min()), upper if objective == "makespan" and wl.min() > 0 else None)
            fcap = np.full(m2, float(max(cap_v - 1, 0)))
        else:
            r = idx[roots[i]]
            hop = nx.single_source_shortest_path_length(g_idx, r)
            cap_v = _vertex_cap(wl, float(wl[r]), upper - off[i] if objective == "makespan" and wl.min() > 0
                                and upper is not None else None)
            dist = nx.single_source_dijkstra_path_length(g_idx, r, weight="c")
            far = np.array([dist.get(j, math.inf) for j in range(n)])
            if objective == "makespan":  # a path's node weights: its edge form plus half of both ends
                far = far + 0.5 * (wpos[r] + wpos) + wneg + off[i]
            nearest = np.minimum(nearest, far)
            if upper is not None:
                yub[far > upper + _TOL] = 0.0
            hops = np.array([hop.get(j, n) for j in range(n)], dtype=float)
            fcap = np.maximum(cap_v - hops[head], 0.0)
        M.set_bounds(y, ub=yub)
        info["fixed_zero"] += int((yub == 0).sum())
        zub = yub[head] * yub[tail] * (fcap > 0)
        if not unrooted:
            zub[head == idx[roots[i]]] = 0.0
            M.set_bounds([y[idx[roots[i]]]], lb=1.0)
        z = (M.add_vars(f"z{i}", [(nodes[tail[a]], nodes[head[a]]) for a in range(m2)], ub=zub, integer=True)
             if arcs else np.zeros(0, dtype=np.int64))
        f = M.add_vars(f"f{i}", [(nodes[tail[a]], nodes[head[a]]) for a in range(m2)], ub=fcap * (zub > 0))
        ys.append(y)
        zs.append(z)
        fs.append(f)
        rows, cols, vals, lb, ub = [], [], [], [], []

        def row(entries, lo, hi):
            rr = len(lb)
            for c, v in entries:
                rows.append(rr)
                cols.append(c)
                vals.append(v)
            lb.append(lo)
            ub.append(hi)

        if unrooted:
            q = M.add_vars(f"q{i}", [nodes[j] for j in range(n)], ub=1.0, integer=True)
            s_ = M.add_vars(f"s{i}", [nodes[j] for j in range(n)], ub=float(cap_v))
            Q = M.add_vars(f"Q{i}", [nodes[j] for j in range(n)], ub=1.0)
            qs.append(q)
            ss.append(s_)
            Qs.append(Q)
            row([(int(c), 1.0) for c in q], 1.0, 1.0)  # one root
            for j in range(n):
                if arcs:  # in-degree: y - q (the root has none)
                    row([(int(z[a]), 1.0) for a in adj_in[j]] + [(int(y[j]), -1.0), (int(q[j]), 1.0)], 0.0, 0.0)
                # flow: in - out + supply = y
                row([(int(f[a]), 1.0) for a in adj_in[j]] + [(int(f[a]), -1.0) for a in adj_out[j]]
                    + [(int(s_[j]), 1.0), (int(y[j]), -1.0)], 0.0, 0.0)
                row([(int(s_[j]), 1.0), (int(q[j]), -float(cap_v))], -math.inf, 0.0)
                row([(int(q[j]), 1.0), (int(y[j]), -1.0)], -math.inf, 0.0)
                # Q[j] = sum_{u <= j} q[u]; y[j] <= Q[j]: the root is the tree's smallest vertex
                row([(int(Q[j]), 1.0), (int(q[j]), -1.0)] + ([(int(Q[j - 1]), -1.0)] if j else []), 0.0, 0.0)
                row([(int(y[j]), 1.0), (int(Q[j]), -1.0)], -math.inf, 0.0)
        else:
            r = idx[roots[i]]
            for j in range(n):
                if j == r:
                    continue
                if arcs:  # in-degree: one parent
                    row([(int(z[a]), 1.0) for a in adj_in[j]] + [(int(y[j]), -1.0)], 0.0, 0.0)
                row([(int(f[a]), 1.0) for a in adj_in[j]] + [(int(f[a]), -1.0) for a in adj_out[j]]
                    + [(int(y[j]), -1.0)], 0.0, 0.0)
            if dominators:
                dom = nx.immediate_dominators(g_idx.to_directed(), r)
                for j, d in dom.items():
                    if j != r and d != r and yub[j] > 0:
                        row([(int(y[j]), 1.0), (int(y[d]), -1.0)], -math.inf, 0.0)
                        info["dominator_rows"] += 1
        if arcs:  # an edge used in either direction needs both ends
            for e, (a, b) in enumerate(edges):
                for end in (a, b):
                    row([(int(z[e]), 1.0), (int(z[e + E]), 1.0), (int(y[end]), -1.0)], -math.inf, 0.0)
        for a in np.flatnonzero(zub > 0):
            if arcs:  # flow only on the tree's arcs
                row([(int(f[a]), 1.0), (int(z[a]), -float(fcap[a]))], -math.inf, 0.0)
                row([(int(f[a]), 1.0), (int(z[a]), -1.0)], 0.0, math.inf)
            else:  # flow only between vertices of the tree: every vertex is reached from the root through them
                row([(int(f[a]), 1.0), (int(y[tail[a]]), -float(fcap[a]))], -math.inf, 0.0)
                row([(int(f[a]), 1.0), (int(y[head[a]]), -float(fcap[a]))], -math.inf, 0.0)
        if objective == "makespan":
            row([(int(y[j]), float(w[j])) for j in range(n)]
                + [(int(z[a]), float(extra[a])) for a in range(m2) if extra[a] != 0 and zub[a] > 0]
                + [(T, -1.0)], -math.inf, -float(off[i]))
        else:
            row([(int(z[a]), float(cost[a])) for a in range(m2)] + [(T, -1.0)], -math.inf, 0.0)
        M.add_rows_coo(rows, cols, vals, lb, ub, prefix=f"t{i}")
        if unrooted and i > 0:
            # trees ordered by their root's index: Q[i-1] >= Q[i]
            M.add_rows_coo(
                np.repeat(np.arange(n), 2), np.ravel(np.column_stack([Qs[i - 1], Qs[i]])),
                np.tile([1.0, -1.0], n), np.zeros(n), np.full(n, math.inf), prefix=f"order{i}")
    if not unrooted:
        # robots that share a root are interchangeable: order their trees by weight
        for i in range(k):
            j = next((j for j in range(i + 1, k) if roots[j] == roots[i] and off[j] == off[i]), None)
            if j is not None:
                M.add_row((np.concatenate([ys[i], ys[j]]), np.concatenate([w, -w])), lb=0.0, name=f"same_root_{i}_{j}")
                info["symmetry_rows"] = info.get("symmetry_rows", 0) + 1
    # cover: every vertex (but the optional ones) in some tree
    req = np.flatnonzero(need)
    cover_rows = np.repeat(np.arange(len(req)), k)
    cover_cols = np.ravel(np.column_stack([y[req] for y in ys]))
    M.add_rows_coo(cover_rows, cover_cols, np.ones(len(req) * k), np.ones(len(req)), np.full(len(req), math.inf),
                   prefix="cover", index=[nodes[j] for j in req])
    # valid lower bounds on T: total weight / k, and the farthest vertex from every root
    if objective == "makespan":
        M.add_row(([c for y in ys for c in y[req]], np.tile(w[req], k)), lb=float(w[req].sum()), name="total_weight")
    if not unrooted and np.all(np.isfinite(nearest[need])) and need.any():
        lower = max(lower, float(nearest[need].max()))
    if not unrooted and objective == "makespan" and not optional:
        # what the trees must share to reach rootless branches behind cut vertices (coverage.bounds)
        t_bn = time.perf_counter()
        bn = Bottleneck(graph, list(roots), off)
        bneck, binfo = bottleneck_bound(graph, list(roots), off, whole=weights_int, bottleneck=bn)
        info["bottleneck"] = {"bound": bneck, **binfo, "cuts": 0, "seconds": time.perf_counter() - t_bn}
        lower = max(lower, bneck)
        if upper is not None and bn.usable:
            _bottleneck_rows(M, bn, ys, idx, upper, info["bottleneck"])
    if upper is not None:
        lower = min(lower, math.floor(upper + _TOL) if weights_int else upper + _TOL)
    M.set_bounds([T], lb=lower)
    info.update(columns=M.num_cols, rows=M.num_rows, n=n, edges=E, k=k, lower=float(lower), whole=bool(weights_int),
                arcs=bool(arcs))
    return TreeCoverModel(model=M, nodes=nodes, tail=tail, head=head, roots=tuple(roots), objective=objective,
                          y=ys, z=zs, f=fs, T=T, q=qs, s=ss, Q=Qs, weights=w, costs=cost, upper=upper, info=info,
                          extra=extra, offsets=off)


def _bottleneck_rows(M: LinearModel, bn: Bottleneck, ys: list, idx: dict, upper: float, info: dict) -> None:
    """Rows valid for every cover no heavier than ``upper``: a branch that needs ``m`` trees at ``upper``
    has its cut vertex in ``m`` trees, and the trees together weigh what the shared vertices force
    (``models/treecover.md``, "Bottleneck bound and cuts")."""
    mult, need = bn.forced(upper)
    if mult is None:  # the incumbent itself would be too light: nothing sound to add
        return
    k = len(ys)
    col = np.array([idx[v] for v in bn.nodes])  # bn's vertex order -> the model's
    for a, m in need:
        M.add_row((np.array([ys[i][col[a]] for i in range(k)]), np.ones(k)), lb=float(m), name=f"branch_{a}")
    shared = float(bn.w @ (mult - 1.0))
    if shared > 1e-9:
        wl = np.zeros(len(col))
        wl[col] = bn.w
        M.add_row((np.concatenate(ys), np.tile(wl, k)), lb=float(bn.w @ mult), name="total_shared")
    info.update(cuts=len(need), shared_at_upper=shared)


@dataclass(frozen=True, eq=False)
class TreeCoverResult:
    """Outcome of :func:`solve_treecover`: the best cover found and how good it is proven to be.

    ``cover`` is the MILP's cover when it has one at least as good as its warm start and not the warm start
    itself, else the warm start (``source`` says which: ``"milp"``, ``"local-search"``, ``"regroup"`` when
    regrouping lowered the local search's cover, ``"probe"`` when a bound probe found a lighter one);
    ``heuristic`` is the local search's cover.  ``solver`` is HiGHS's result (status, objective, bound, gap,
    time, nodes; the bound raised to the best one known without HiGHS when that is higher); ``bounds`` holds
    the LP relaxation, the trivial bound and the others of ``BOUND_NAMES`` that were computed.
    """

    cover: TreeCover | None
    solver: SolveResult
    bounds: dict
    source: str
    heuristic: TreeCover | None = None
    timings: dict = field(default_factory=dict)
    model_info: dict = field(default_factory=dict)


def _lp_cap(time_limit: float | None, t_start: float) -> float:
    """Seconds for the LP bound when it runs before the MIP: at most 30, a quarter of the budget and half of
    what is left."""
    if time_limit is None:
        return 30.0
    return max(0.05, min(30.0, 0.25 * time_limit, 0.5 * (time_limit - (time.perf_counter() - t_start))))


def lp_relaxation_bound(model: LinearModel, seconds: float) -> tuple[float | None, str]:
    """The LP relaxation's optimum within ``seconds``: dual simplex for up to 3 s, then PDLP (first-order,
    much faster on the large degenerate relaxations; its value is within its 1e-6 relative tolerance, and
    the bound reported is lowered by that tolerance so that it stays a lower bound).  Returns the bound
    (``None`` when neither finished) and which solver gave it, or why there is none."""
    lp = model.relax()
    t0 = time.perf_counter()
    res = solve(lp, time_limit=min(seconds, 3.0))
    if res.status == "optimal":
        return res.objective, "simplex"
    left = seconds - (time.perf_counter() - t0)
    if left <= 0.05:
        return None, f"not solved within {seconds:.0f} s"
    res = solve(lp, time_limit=left, options={"solver": "pdlp", "pdlp_optimality_tolerance": 1e-6})
    if res.status == "optimal" and res.objective is not None:
        return res.objective - 1e-6 * max(1.0, abs(res.objective)), "pdlp"
    return None, f"not solved within {seconds:.0f} s"


def solve_treecover(graph: nx.Graph, roots: Sequence, *, objective: str = "makespan",
                    time_limit: float | None = 60.0, gap: float | None = 1e-4, seed: int | None = 0,
                    ls_rounds: int = 200, ls_time: float | None = None, warm_start: bool = True,
                    lp_bound: bool = True, threads: int | None = None, offsets: Sequence[float] | None = None,
                    max_columns: int | None = None, probe: bool | None = None, regroup: bool | None = None,
                    progress: Progress = no_progress) -> TreeCoverResult:
    """Local search, then the MILP warm-started from it; never raises for an infeasible request.

    ``max_columns``: when the model would have more columns, it is not built and the local search's cover
    is returned with status ``no-solution`` (building and relaxing a model of that size takes longer than
    any sensible time limit).  ``time_limit`` is the whole budget: the local search (``ls_time``, default ``min(10, 0.2 *
    time_limit)``), the LP bound (at most a quarter) and the MIP share it.

    An infeasible request (a component of the graph with no root) gives ``solver.status ==
    "infeasible"`` and ``cover=None``, with the reason in ``solver.message``.

    ``probe`` runs bound probes on a second core beside the MIP (:mod:`~sweepopt.coverage.probe`):
    ``None`` (default) when the cover is rooted, its weights whole, the budget at least
    ``probe.MIN_PROBE_SECONDS``, two cores are free to this process and the environment variable
    ``SWEEPOPT_PROBE`` is not ``0`` (bench workers set it: they run a case per core).  What they prove is in
    ``bounds["probe"]`` and in the solver's bound and gap; a cover they find is used when it is lighter.

    ``regroup`` re-solves groups of the local search's trees with small MILPs before the main MIP
    (:mod:`~sweepopt.coverage.regroup`), for ``REGROUP_SHARE`` of the budget at most; ``None`` (default) when
    the objective is ``makespan``, the budget is at least ``MIN_REGROUP_SECONDS`` and the local search's cover
    is above the lower bound.  The main model is then built for the lighter cover.

    >>> g = nx.grid_2d_graph(2, 3)
    >>> res = solve_treecover(g, [(0, 0), (1, 2)], time_limit=10)
    >>> res.solver.status, res.cover.makespan, res.bounds["trivial"]
    ('optimal', 3.0, 3.0)
    """
    timings: dict[str, float] = {}
    try:
        check_request(graph, roots)
    except InfeasibleError as e:
        return TreeCoverResult(None, SolveResult("infeasible", backend="highs", model="treecover", message=str(e)),
                               {"lp": None, "trivial": None}, "none")
    if objective not in OBJECTIVES:
        raise InstanceError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    k = len(roots)
    t = t_start = time.perf_counter()
    heur = forest_cover(graph, roots, seed=seed, rounds=ls_rounds, time_limit=local_search_time(time_limit, ls_time, 0.2),
                        progress=progress)
    timings["local_search"] = time.perf_counter() - t
    heur = _with_model_weights(graph, heur, offsets)
    size = k * (graph.number_of_nodes() + 4 * graph.number_of_edges()) + (3 * k * graph.number_of_nodes()
                                                                           if roots[0] is None else 0)
    if max_columns is not None and size > max_columns:
        msg = (f"model of about {size} columns not built (max_columns {max_columns}): the local search's cover "
               "is returned, without a MILP bound")
        trivial = trivial_bound(graph, k, objective) if objective == "tau" else cover_lower_bound(
            graph, k, offsets if roots[0] is not None else None)
        res = SolveResult("no-solution", objective=None, backend="highs", model="treecover", message=msg,
                          columns=size, bounds={"trivial": trivial})
        return TreeCoverResult(heur, res, {"trivial": trivial, "lp": None}, "local-search", heur, timings,
                               {"columns": size, "skipped": msg})
    t = time.perf_counter()
    upper = heur.makespan if objective == "makespan" and warm_start else None
    tcm = build_treecover(graph, roots, objective=objective, upper=upper, offsets=offsets)
    x0 = tcm.encode(heur.sets, graph) if warm_start else None
    if objective == "tau" and warm_start:
        tcm.model.set_bounds([tcm.T], ub=float(x0[tcm.T]) + _TOL)
    timings["build"] = time.perf_counter() - t
    bounds = {"trivial": trivial_bound(graph, k, objective) if objective == "tau"
              else cover_lower_bound(graph, k, offsets if not tcm.unrooted else None), "lp": None}
    bneck = tcm.info.get("bottleneck", {}).get("bound")
    if bneck is not None and math.isfinite(bneck):
        bounds["bottleneck"] = bneck
    vbound = None
    if objective == "makespan":
        t = time.perf_counter()
        vbound = vertex_bound(graph, offsets if not tcm.unrooted else None, seconds=max(
            VERTEX_BOUND_MIN_SECONDS, VERTEX_BOUND_SHARE * (time_limit if time_limit is not None else 20.0)))
        timings["vertex_bound"] = time.perf_counter() - t
        if vbound is not None:
            bounds["vertex"] = vbound
            _raise_lower(tcm, vbound)
    prober = _start_probe(graph, roots, offsets, tcm, upper, probe, time_limit, t_start)
    if prober is not None:
        prober.offer(heur.sets)  # its incumbent, until the regrouping offers lighter ones
    start = heur
    if _regroup_wanted(regroup, tcm, upper, time_limit):
        t = time.perf_counter()
        start, tcm, x0 = _regrouped(graph, roots, offsets, heur, tcm, time_limit, t_start, seed,
                                    1 if prober is not None else threads, progress, beside=prober is None,
                                    prober=prober)
        upper = start.makespan
        if vbound is not None:  # the model may have been rebuilt for the lighter cover
            _raise_lower(tcm, vbound)
        timings["regroup"] = time.perf_counter() - t
    lp_side = None
    if lp_bound:
        t = time.perf_counter()
        lp_side = _lp_phase(tcm, bounds, time_limit, t_start, beside=prober is None)
        timings["lp"] = time.perf_counter() - t
    progress("milp", 0, 1)
    t = time.perf_counter()
    # the MIP gets what is left of the budget (local search, build and LP count against it)
    left = None if time_limit is None else max(0.01, time_limit - (time.perf_counter() - t_start))
    # leave the probe its core; an LP side process is not given one: it is done in seconds, and HiGHS's MIP
    # runs much faster on two threads than on one (terrain_small k = 2, tau: 28 s against 48 s)
    if prober is not None and threads is None:
        from .probe import usable_cores

        threads = max(1, usable_cores() - 1)
    # a probe that has proven the optimum stops the MIP (the incumbent, or the probe's cover, is optimal)
    res = solve(tcm.model, time_limit=left, gap=gap, threads=threads, seed=seed, initial=x0,
                stop=(lambda: prober.settled(start.makespan)) if prober is not None else None)
    timings["milp"] = time.perf_counter() - t
    progress("milp", 1, 1)
    if lp_side is not None:
        wait = LP_WAIT_SECONDS if time_limit is None else min(LP_WAIT_SECONDS, max(
            0.2, time_limit - (time.perf_counter() - t_start)))
        bounds["lp"], how = lp_side.collect(wait=wait)
        tcm.info["lp_solver"] = how if bounds["lp"] is None else f"{how}, beside the MIP"
    source = "local-search" if start is heur else (
        "neighbourhood-search" if tcm.info.get("regroup", {}).get("lns_makespan") is not None else "regroup")
    best = start
    heur_obj = float(x0[tcm.T]) if x0 is not None else math.inf
    if res.values is not None:
        sets = tcm.decode(res.values)
        if all(sets) and (res.objective is None or res.objective <= heur_obj + _TOL or not warm_start):
            cand = _cover_of(graph, roots, sets, offsets)
            # the MIP handing back its warm start (a run stopped at once, or nothing better found) leaves the
            # cover's source where it came from
            same = warm_start and _same_trees(cand.sets, start.sets, roots, offsets)
            if (cand.makespan <= start.makespan + _TOL or not warm_start) and not same:
                best = cand
                source = "milp"
    if prober is not None:
        best, source, res = _use_probe(prober.collect(wait=0.5), graph, roots, offsets, tcm, best, source, res,
                                       bounds, gap)
    res = _with_known_bound(res, bounds, float(tcm.info["lower"]), gap, whole=bool(tcm.info["whole"]))
    res = replace(res, bounds={**res.bounds, **{k: v for k, v in bounds.items() if v is not None}})
    return TreeCoverResult(best, res, bounds, source, heur, timings, tcm.info)


def vertex_bound(graph: nx.Graph, offsets: Sequence[float] | None = None, *, seconds: float = 1.0,
                 top: int = VERTEX_BOUND_TOP) -> float | None:
    """A lower bound on the makespan objective: the lightest tree holding the costliest vertex.

    Some tree holds each vertex ``v``, so the heaviest tree weighs at least ``L(v)``, the least weight (node
    weights and edge terms, as the model counts them) of a connected set holding ``v``, plus the smallest
    offset.  Without edge terms ``L(v)`` is ``v``'s own weight.  With them (route costs) a neighbour can make a
    tree lighter than ``v`` alone, so ``L(v)`` comes from a one-tree MILP rooted at ``v`` (its component, every
    other vertex optional; HiGHS's bound, valid when time-limited), for the ``top`` heaviest vertices until one
    weighs no more than the bound so far (``L(v) <= w_v``), within ``seconds`` in all.  On den312d R = 1 (20
    robots) a mega-cell whose ring walks a long detour gives 15.125 where ``W / k`` is 5.16.  ``None`` for an
    empty graph or when no MILP gave a bound.

    >>> g = nx.path_graph(["a", "b", "c"])
    >>> nx.set_node_attributes(g, {"a": 1.0, "b": 10.0, "c": 1.0}, "weight")
    >>> nx.set_edge_attributes(g, -4.0, "extra")
    >>> vertex_bound(g), vertex_bound(g, [0.5, 2.0])
    (4.0, 4.5)
    """
    if graph.number_of_nodes() == 0:
        return None
    w = {v: float(graph.nodes[v].get("weight", 1.0)) for v in graph}
    if not all(map(math.isfinite, w.values())):  # a ring that cannot be walked: the caller falls back
        return None
    base = float(min(offsets)) if offsets is not None and len(offsets) else 0.0
    if not any(d.get("extra", 0.0) for *_, d in graph.edges(data=True)):
        return max(w.values()) + base
    end = time.perf_counter() + seconds
    best = -math.inf
    for v in sorted(graph, key=lambda u: -w[u])[:top]:
        left = end - time.perf_counter()
        if w[v] <= best or left <= 0.05:
            break
        part = graph.subgraph(nx.node_connected_component(graph, v))
        try:
            res = solve(build_treecover(part, [v], optional=set(part) - {v}).model, time_limit=left, gap=1e-9,
                        threads=1)
        except SolverError:  # no bound from this vertex; the others may still give one
            continue
        if res.bound is not None:
            best = max(best, min(res.bound, w[v]))
    return best + base if math.isfinite(best) else None


def _raise_lower(tcm: TreeCoverModel, bound: float) -> None:
    """Raise the model's lower bound on ``T`` (and ``info["lower"]``) to ``bound``, never above ``T``'s upper
    bound (the incumbent)."""
    lb, ub = tcm.model.col_bounds(tcm.T)
    new = min(bound, ub)
    if new > lb + _TOL:
        tcm.model.set_bounds([tcm.T], lb=new)
        tcm.info["lower"] = max(float(tcm.info["lower"]), new)


def _alike(roots: Sequence, offsets: Sequence[float] | None) -> list[list[int]]:
    """The robots grouped by root and offset: within a group they are interchangeable."""
    off = [0.0] * len(roots) if offsets is None else [float(o) for o in offsets]
    groups: dict = {}
    for i, key in enumerate(zip(roots, off)):
        groups.setdefault(key, []).append(i)
    return list(groups.values())


def _same_trees(a: Sequence[set], b: Sequence[set], roots: Sequence, offsets: Sequence[float] | None) -> bool:
    """Whether two covers give every robot the same set, up to swaps between robots with one root and one
    offset (the warm start orders those, see :meth:`TreeCoverModel.encode`)."""
    return all(Counter(frozenset(a[i]) for i in members) == Counter(frozenset(b[i]) for i in members)
               for members in _alike(roots, offsets))


def _with_known_bound(res: SolveResult, bounds: dict, lower: float, gap: float | None, *, whole: bool) -> SolveResult:
    """The solver's bound raised to the best bound known without it: the model's lower bound on ``T``
    (trivial, farthest vertex, bottleneck) and the LP relaxation's.  HiGHS stopped before its root LP has
    none (den312d, R = 1, 20 robots, 30 s), and a plan whose solver result has no bound says nothing of how
    good it is."""
    if res.objective is None:
        return res
    known = {"model": lower, **{k: v for k, v in bounds.items()
                                if k in ("lp", "bottleneck", "trivial", "vertex") and v is not None}}
    name, best = max(known.items(), key=lambda kv: kv[1])
    # capped at the incumbent: a bound above it could only be rounding
    best = min(whole_bound(best) if whole else best, res.objective)
    if res.bound is not None and res.bound >= best - _TOL:
        return res
    g = relative_gap(res.objective, best)
    status, limit = res.status, res.limit
    how = f"bound from the {'model lower bound' if name == 'model' else name + ' bound'} (HiGHS's " + (
        "was lower)" if res.bound is not None else "had none)")
    # proven only within HiGHS's own tolerance: a looser gap target stops a run, it proves nothing
    if g <= min(gap if gap is not None else 1e-4, OPTIMAL_GAP) + 1e-12 and res.status in ("feasible", "no-solution"):
        status, limit = "optimal", None
        how = "optimality proven with the " + how[len("bound from the "):]
    return replace(res, status=status, limit=limit, bound=best, gap=g,
                   message=(res.message + "; " if res.message else "") + how)


def _regroup_wanted(regroup, tcm: TreeCoverModel, upper, time_limit) -> bool:
    """Regroup (automatic: a budget of at least ``MIN_REGROUP_SECONDS``) a makespan cover above its bound."""
    if regroup is None:
        regroup = time_limit is not None and time_limit >= MIN_REGROUP_SECONDS
    if not regroup or upper is None or tcm.objective != "makespan" or tcm.k < 3:  # a group leaves a tree out
        tcm.info["regroup"] = {"run": False}
        return False
    if upper <= tcm.info["lower"] + _TOL:
        tcm.info["regroup"] = {"run": False, "reason": "the local search's cover meets the lower bound"}
        return False
    return True


def _regrouped(graph, roots, offsets, heur: TreeCover, tcm: TreeCoverModel, time_limit, t_start, seed, threads,
               progress, *, beside: bool = False, prober=None) -> tuple[TreeCover, TreeCoverModel, np.ndarray]:
    """Regroup the local search's cover (:mod:`~sweepopt.coverage.regroup`) for a share of the budget; when
    it gets lighter, the model is rebuilt for the new incumbent (tighter reach fixings and capacities).

    ``prober``, the bound probe beside it, if any: the search stops when its cover meets the probe's bound, and
    each cover it accepts is offered to the probe (:meth:`~sweepopt.coverage.probe.BoundProbe.offer`).  Where
    the configuration LP applies, the regrouping hands the rest of its budget to branch-and-price on
    neighbourhoods (:func:`_neighbourhoods`) once its makespan stalls (``LNS_STALL_SECONDS``) or it has tried
    every group (:func:`_stuck`); when that search
    has settled every group, the regrouping goes on from its cover until it stalls again, and so on.

    ``beside`` (no probe has the spare core): a second regrouping with the next seed runs there
    (:class:`~sweepopt.coverage.probe.RegroupBeside`), and the lighter of the two is kept."""
    from .probe import RegroupBeside, side_core_free
    from .regroup import _lighter, regroup

    left = math.inf if time_limit is None else time_limit - (time.perf_counter() - t_start)
    budget = min(REGROUP_SHARE * left, REGROUP_MAX_SECONDS)
    sub_time = min(REGROUP_SUB_SECONDS, max(1.0, budget / 3))
    options = {"offsets": offsets, "time_limit": budget, "sub_time": sub_time, "lower": tcm.info["lower"],
               "patience": REGROUP_PATIENCE}
    bound = prober.bound_now if prober is not None else None
    improved = prober.offer if prober is not None else None
    lns = prober is not None and budget >= LNS_STALL_SECONDS + LNS_MIN_SECONDS and _config_lp_applies(
        graph, roots, offsets)
    if lns:
        options["stall"], options["stall_within"] = LNS_STALL_SECONDS, LNS_WITHIN
    side = None
    if beside and side_core_free(time_limit):
        try:
            # its interpreter takes a second or two to start: it stops that much sooner
            side_options = {**options, "seed": (seed or 0) + 1, "threads": 1,
                            "time_limit": max(1.0, budget - SIDE_START_SECONDS)}
            side = RegroupBeside(graph, roots, heur.sets, side_options).start()
            threads = 1
        except OSError:  # no process to spare: one regrouping, as on one core
            side = None
    t0 = time.perf_counter()
    rg = regroup(graph, roots, heur.sets, **options, seed=seed, threads=threads, progress=progress, bound=bound,
                 improved=improved)
    info = {"run": True, **rg.to_dict()}
    cover = rg.cover  # weighed as heur is (the model's weights)
    stalled = lns and _stuck(rg)
    # the search is not held to the regrouping's cap when there is a time limit: where it runs the MIP has
    # nothing to add
    reach = REGROUP_SHARE * left if math.isfinite(left) else budget
    last = rg
    while stalled and cover is not None and reach - (time.perf_counter() - t0) >= LNS_MIN_SECONDS:
        found, info["lns"] = _neighbourhoods(graph, roots, offsets, cover, reach - (time.perf_counter() - t0),
                                             tcm.info["lower"], prober, progress)
        info["lns_rounds"] = info.get("lns_rounds", 0) + 1
        moved = found is not None and _lighter(found.weights, cover.weights)
        if moved:
            cover, info["lns_makespan"] = found, found.makespan
        left_over = reach - (time.perf_counter() - t0)
        if info["lns"].get("stopped") not in ("no group left", "passes done") or \
                left_over < LNS_STALL_SECONDS + LNS_MIN_SECONDS:
            break
        if last.stopped == "no group left" and not moved:
            break  # the regrouping has tried every group of this very cover: it would only try them again
        # every group settled, or tried twice, without a lighter cover: regroup on for another cover of this
        # makespan (the lexicographically lighter ones differ where the groups did not look), then search again
        more = regroup(graph, roots, cover.sets, **{**options, "time_limit": left_over}, seed=seed, threads=threads,
                       progress=progress, bound=bound, improved=improved)
        if more.cover is None or not _lighter(more.cover.weights, cover.weights):
            break
        if more.cover.makespan < cover.makespan - _TOL:
            info.pop("lns_makespan", None)  # the regrouping's own makespan now
        cover, last = more.cover, more
        stalled = _stuck(more)
    if side is not None:
        # the side search has the same budget; it stops sooner when it runs out of groups
        wait = 0.0 if rg.stopped == "lower bound met" else max(0.0, budget - (time.perf_counter() - t0)) + 3.0
        sets, other = side.collect(wait=wait)
        info["beside"] = other
        if sets is not None and all(sets):
            cand = _cover_of(graph, roots, sets, offsets)
            info["kept"] = "main"
            if cover is None or _lighter(cand.weights, cover.weights):
                info["main_makespan"] = info["makespan"]
                cover, info["makespan"], info["kept"] = cand, cand.makespan, "beside"
    if cover is None or cover.makespan >= heur.makespan - _TOL:
        tcm.info["regroup"] = info
        return heur, tcm, tcm.encode(heur.sets, graph)
    t = time.perf_counter()
    new = build_treecover(graph, roots, objective=tcm.objective, upper=cover.makespan, offsets=offsets)
    info["rebuild_seconds"] = time.perf_counter() - t
    new.info["regroup"] = info
    new.info["probe"] = tcm.info.get("probe", {})
    return cover, new, new.encode(cover.sets, graph)


def _stuck(rg) -> bool:
    """Whether a regrouping ended where the neighbourhood search should take over: its makespan stalled near the
    bound, or every group of its size was tried without a lighter cover (a local optimum of the small groups,
    wherever the bound is: maze_large k = 8 with seed 1 stops at 79 with a minute left)."""
    return rg.stopped.startswith("its makespan") or rg.stopped == "no group left"


def _config_lp_applies(graph, roots, offsets) -> bool:
    from .configlp import applicable

    try:
        return applicable(graph, roots, offsets)[0]
    except Exception:  # noqa: BLE001 - a graph the test cannot read: no neighbourhood search, nothing lost
        return False


def _neighbourhoods(graph, roots, offsets, cover: TreeCover, seconds: float, lower: float, prober,
                    progress) -> tuple[TreeCover | None, dict]:
    """Branch-and-price on neighbourhoods of ``cover`` (:func:`~sweepopt.coverage.price_lns.price_lns`) for
    ``seconds``, on the groups of odd place while the probe takes the even ones
    (:meth:`~sweepopt.coverage.probe.BoundProbe.share`), with dives that follow the cover (the probe's do not,
    so a group both try is not searched the same way twice); the probe's lighter covers replace the one
    searched from, and each cover found is offered to it.  Returns the lightest cover found (``None``: none lighter)
    and the search's summary."""
    from .configlp import ConfigLP
    from .price_lns import price_lns

    t0 = time.perf_counter()
    try:
        clp = ConfigLP(graph, roots, offsets)
    except Exception as e:  # noqa: BLE001 - the search is an extra: without it the regrouping's cover stands
        return None, {"run": False, "reason": f"{type(e).__name__}: {e}"}
    prober.share(0, 2)
    total = max(1, int(seconds))

    def tried(_rec: dict) -> None:
        progress("neighbourhoods", min(int(time.perf_counter() - t0), total - 1), total)

    try:
        r = price_lns(clp, cover.sets, seconds=seconds - (time.perf_counter() - t0), lower=lower,
                      bound=prober.bound_now, better=prober.lighter, share=lambda: (1, 2), progress=tried,
                      toward=True, passes=LNS_PASSES)
    except Exception as e:  # noqa: BLE001 - the search is an extra (a pricing too large, a master not solved)
        return None, {"run": False, "reason": f"{type(e).__name__}: {e}"}
    finally:
        prober.share(0, 1)
    progress("neighbourhoods", total, total)
    info = {"run": True, **r.to_dict()}
    if r.sets is None or not all(r.sets):
        return None, info
    found = _cover_of(graph, roots, r.sets, offsets)
    prober.offer(found.sets)
    return found, info


def _lp_phase(tcm: TreeCoverModel, bounds: dict, time_limit, t_start, *, beside: bool):
    """The LP bound (only reported): dual simplex for up to ``LP_QUICK_SECONDS``; when that does not solve it
    and ``beside`` (no probe has the spare core), the relaxation goes to a side process that solves it while
    the MIP runs (returned, to collect); otherwise it is solved here within :func:`_lp_cap`."""
    from .probe import LPBound, side_core_free

    if not (beside and side_core_free(time_limit)):
        bounds["lp"], tcm.info["lp_solver"] = lp_relaxation_bound(tcm.model, _lp_cap(time_limit, t_start))
        return None
    t = time.perf_counter()
    if LP_QUICK_SECONDS > 0:  # 0: straight to the side process
        value, how = lp_relaxation_bound(tcm.model, LP_QUICK_SECONDS)
        if value is not None:
            bounds["lp"], tcm.info["lp_solver"] = value, how
            return None
    try:
        return LPBound(tcm.model, seconds=time_limit - (time.perf_counter() - t_start)).start()
    except OSError:  # no process to spare: solved here, as on one core
        cap = max(0.05, _lp_cap(time_limit, t_start) - (time.perf_counter() - t))
        bounds["lp"], tcm.info["lp_solver"] = lp_relaxation_bound(tcm.model, cap)
        return None


def _start_probe(graph, roots, offsets, tcm: TreeCoverModel, upper, probe, time_limit, t_start):
    """A :class:`~sweepopt.coverage.probe.BoundProbe` over the whole levels between the model's lower
    bound on ``T`` and the incumbent, or ``None`` when no probe is asked for or worth running."""
    from .probe import BoundProbe, probe_levels, side_core_free

    if probe is None:
        probe = side_core_free(time_limit)
    if not probe or upper is None or tcm.unrooted or tcm.objective != "makespan" or not tcm.info.get("whole"):
        tcm.info["probe"] = {"run": False}
        return None
    levels = probe_levels(tcm.info["lower"], upper)
    left = math.inf if time_limit is None else time_limit - (time.perf_counter() - t_start)
    if not levels or left < 1.0:
        tcm.info["probe"] = {"run": False}
        return None
    try:
        prober = BoundProbe(graph, roots, offsets, levels, seconds=left if math.isfinite(left) else 1e9).start()
    except OSError as e:  # no process to spare (a sandbox, a process limit)
        tcm.info["probe"] = {"run": False, "reason": f"{type(e).__name__}: {e}"}
        return None
    tcm.info["probe"] = {"run": True, "levels": [levels[0], levels[-1]]}
    return prober


def _use_probe(pr, graph, roots, offsets, tcm, best, source, res: SolveResult, bounds: dict, gap):
    """Fold a probe's result into the cover, its source and the solver's result."""
    tcm.info["probe"] = {**tcm.info.get("probe", {}), **pr.to_dict()}
    objective = best.makespan if res.objective is None else res.objective
    if pr.cover_sets is not None and all(pr.cover_sets):
        cand = _cover_of(graph, roots, pr.cover_sets, offsets)
        if cand.makespan < best.makespan - _TOL:
            best, source = cand, "probe"
            objective = min(objective, cand.makespan)
    if pr.bound is None:
        return best, source, replace(res, objective=objective) if source == "probe" else res
    bounds["probe"] = pr.bound
    bound = max(pr.bound, res.bound if res.bound is not None else -math.inf)
    g = relative_gap(objective, bound)
    status, limit, message = res.status, res.limit, res.message
    # proven only within HiGHS's own tolerance: a looser gap target stops a run, it proves nothing
    if g <= min(gap if gap is not None else 1e-4, OPTIMAL_GAP) + 1e-12 and res.status in ("feasible", "no-solution"):
        status, limit = "optimal", None
        message = (message + "; " if message else "") + "optimality proven with the bound probe's bound"
    return best, source, replace(res, status=status, limit=limit, objective=objective, bound=bound, gap=g,
                                 message=message)


def _cover_of(graph: nx.Graph, roots: Sequence, sets: Sequence[set], offsets: Sequence[float] | None) -> TreeCover:
    """A solver's vertex sets as a cover (pruned of vertices another tree holds, weighed as the model weighs
    them); unrooted covers have ``roots`` all ``None``.

    A tree keeps its pruned vertices where pruning would make it heavier: with negative edge terms (route
    costs on thick walls) a shared vertex can be what makes a tree light, and dropping it turned a proven
    2.5 cover into a 4.5 one.  Any mix of pruned and unpruned trees still covers, since each pruned set is
    within its unpruned one and the pruned sets cover.
    """
    full = _with_model_weights(graph, cover_from_sets(graph, list(roots), [set(s) for s in sets], method="milp"),
                               offsets)
    pruned = _with_model_weights(graph, cover_from_sets(graph, list(roots), prune_sets(graph, roots, sets),
                                                        method="milp"), offsets)
    if all(p <= f + _TOL for p, f in zip(pruned.weights, full.weights)):
        return pruned
    mixed = [set(p) if wp <= wf + _TOL else set(f)
             for p, f, wp, wf in zip(pruned.sets, full.sets, pruned.weights, full.weights)]
    return _with_model_weights(graph, cover_from_sets(graph, list(roots), mixed, method="milp"), offsets)


def _with_model_weights(graph: nx.Graph, cover: TreeCover, offsets: Sequence[float] | None) -> TreeCover:
    """The cover with each tree's weight as the model counts it: node weights, the edge terms of its edges
    (``extra``, see :mod:`~sweepopt.coverage.realcost`) and the robot's offset."""
    if offsets is None and not any("extra" in d for *_, d in graph.edges(data=True)):
        return cover
    off = [0.0] * len(cover.trees) if offsets is None or cover.roots[0] is None else list(offsets)
    weights = tuple(model_value(graph, t, o) for t, o in zip(cover.trees, off))
    return replace(cover, weights=weights)


# -- the coverage method ---------------------------------------------------------------------------------
def milp_cover(instance: Instance, *, progress: Progress = no_progress, rooted: bool | None = None,
               objective: str = "makespan", ls_rounds: int = 200, ls_time: float | None = None,
               warm_start: bool = True, threads: int | None = None, costs: str = "route",
               keep_better: bool = True, max_columns: int | None = 150_000, regions: str | int = "all",
               probe: bool | None = None, regroup: bool | None = None) -> Plan:
    """Min-max tree cover of the mega-cell graph (MILP, warm start from ``forest``), one closed tour per robot.

    ``rooted`` (default: when the instance gives starts) roots tree ``i`` at the mega-cell of robot
    ``i``'s start; unrooted trees are handed to the robots in order and each robot starts on its tour.
    Time limit and gap are the instance's.

    ``costs="route"`` (default) builds the model on the fine-grid cost of each tree's route (ring moves,
    crossings, A* detours, partial mega-cells, each robot's travel to its root:
    :mod:`~sweepopt.coverage.realcost`); ``"mega-cells"`` on the node weights alone (the MIP-MCPP model).
    Both are in the MIP-MCPP unit (one whole free mega-cell = 1; the checker's steps are ``4 (2R + 1)``
    times that), and on whole free mega-cells they are the same model.  ``plan.solver`` is HiGHS's result:
    its objective and bound are the model's.  With ``keep_better`` the paper's heuristic is run too and
    its paths are returned when the checker finds them shorter (``meta["source"] == "heuristic"``);
    ``meta["model_vs_checked"]`` gives the model's objective beside the checked figures.
    ``max_columns`` caps the model's size; a larger model is not built and the local search's cover is
    used (status ``no-solution``; the published instances need at most about 40 000 columns).
    ``regions="largest"`` (unrooted) covers only as many of the mega-cell graph's largest components as
    there are robots, for maps with more separate regions than robots (the heuristic's policy); a whole
    number ``m`` the ``m`` largest, with every robot shared among them (``regions=1``: all in the largest).
    ``probe`` (default: when it can help, see :func:`solve_treecover`) proves lower bounds on a second core;
    ``regroup`` (default: budgets of 20 s or more) re-solves groups of trees exactly before the main MIP.

    Raises
    ------
    InfeasibleError
        When the request has no cover (a component of the graph without a robot).
    """
    if costs not in COSTS:
        raise InstanceError(f"costs must be one of {', '.join(COSTS)}, got {costs!r}")
    if costs == "route" and objective != "makespan":
        raise InstanceError("costs 'route' needs objective 'makespan' (tau counts tree edges, not steps)")
    for name, value in (("probe", probe), ("regroup", regroup)):
        if value is not None and not isinstance(value, bool):
            raise InstanceError(f"{name} must be true, false or None (automatic), got {value!r}")
    regions = check_regions(regions)
    if separate_regions(instance):
        return _milp_by_region(instance, keep_better=keep_better, regions=regions, progress=progress, rooted=rooted,
                               objective=objective, ls_rounds=ls_rounds, ls_time=ls_time, warm_start=warm_start,
                               threads=threads, costs=costs, max_columns=max_columns, probe=probe, regroup=regroup)
    t_begin = time.perf_counter()
    decomp, roots, timings = tree_setup(instance, rooted)
    decomp = kept_components(decomp, roots, regions)
    t = time.perf_counter()
    graph, offsets, note = decomp.graph, None, None
    if costs == "route":
        route, offsets, rc = route_graph(decomp, starts=list(instance.starts) if instance.starts else None, roots=roots)
        bad = [v for v, d in route.nodes(data=True) if not math.isfinite(d["weight"])]
        if bad or nx.number_connected_components(route) != nx.number_connected_components(decomp.graph):
            note = (f"route costs not used: {len(bad)} mega-cell(s) hold free cells that are not connected to each "
                    "other (separate regions); the model counts mega-cells")
            offsets = None
        elif (all(d["extra"] == 0.0 for *_, d in route.edges(data=True)) and not any(offsets or [])
              and all(route.nodes[v]["weight"] == decomp.graph.nodes[v].get("weight", 1.0) for v in route)):
            offsets = None  # whole free mega-cells: the route costs are the node weights, the same model
        else:
            graph = route
        timings["route_costs"] = time.perf_counter() - t
    # the heuristic's plan first (the comparison needs it): the model then gets what its own plan leaves
    rival = rival_plan(instance, regions) if keep_better else None
    limit = instance.time_limit
    if limit is not None:
        limit = reserve_after(rival, limit - (time.perf_counter() - t_begin))
    t = time.perf_counter()
    res = solve_treecover(graph, roots, objective=objective, time_limit=limit, gap=instance.gap,
                          seed=instance.seed, ls_rounds=ls_rounds, ls_time=ls_time, warm_start=warm_start,
                          threads=threads, offsets=offsets, max_columns=max_columns, probe=probe, regroup=regroup,
                          progress=progress)
    if res.cover is None:
        raise InfeasibleError(res.solver.message)
    timings["trees"] = time.perf_counter() - t
    timings.update({f"trees_{key}": v for key, v in res.timings.items()})
    cover = res.cover
    used = "route" if costs == "route" and note is None else "mega-cells"
    meta: dict = {
        **tree_options(instance), "objective": objective, "rooted": roots[0] is not None,
        "source": res.source, "model": res.model_info, "costs": used,
        "local_search_makespan": res.heuristic.makespan if res.heuristic is not None else None,
        "tree_weights": list(cover.weights), "makespan_mcpp": cover.makespan, "timings": timings,
        "lower_weights": dict(zip(("positive", "negative"), lower_weight_totals(graph))),  # a region's, joined
    }
    if note:
        meta["costs_note"] = note
    solver = res.solver
    try:
        plan = cover_plan(instance, decomp, cover, "milp", meta)
    except NoPathError as e:  # a tree whose tour cannot be walked (mega-cells across separate regions)
        if not keep_better:
            raise
        plan = None
        meta["plan_error"] = str(e)
    unit = 4.0 * decomp.side
    bound_for = ("the model objective: the heaviest tree's route cost estimate (fine-grid steps / "
                 f"{unit:g}), not the checked makespan" if used == "route" else
                 f"the model objective: the heaviest tree's mega-cells (x {unit:g} steps on whole free mega-cells)")
    unit_name = f"route cost / {unit:g}" if used == "route" else "mega-cells"
    if plan is None:  # the model's cover has no plan: the heuristic's, labelled, with the reason
        rival = rival if rival is not None and rival.plan is not None else rival_plan(instance, regions)
        if rival.plan is None:
            raise NoPathError(f"{meta['plan_error']}; the heuristic has no plan either: {rival.error}")
        heur = rival.plan
        theirs, figure = judged_makespan(instance, heur, rival.report)
        info = {"model_objective": cover.makespan, "model_unit": unit_name, "model_estimate": cover.makespan * unit,
                "bound_for": bound_for, "figure": figure, "checked": None, "heuristic": theirs, "kept": "heuristic",
                "reason": meta["plan_error"]}
        return replace(heur, method="milp", solver=solver,
                       meta={**heur.meta, **{k: v for k, v in meta.items() if k != "timings"},
                             "source": "heuristic", "model_vs_checked": info})
    plan = replace(plan, solver=solver)
    if keep_better:
        plan = _keep_better(instance, plan, objective=cover.makespan, unit=unit,
                            unit_name=unit_name, bound_for=bound_for,
                            regions=regions, rival=rival)
    return plan


def _milp_by_region(instance: Instance, *, keep_better: bool, regions: str | int, **options) -> Plan:
    """:func:`milp_cover` on free space in several regions: each region's tree cover on its own map, the
    robots shared as the heuristic shares them (:func:`~sweepopt.coverage.tree_plans.by_region`).

    The joined objective is the heaviest region's.  With starts the sharing is forced (a robot cannot
    leave the region it starts in), so the regions' bounds hold for every plan and the largest is the
    joined bound.  Without starts they hold for the heuristic's sharing only: the joined bound is then
    the largest vertex bound (a region's heaviest mega-cell needs a tree whatever the sharing), and the
    sharing's bounds are in ``meta["regions"]`` and the message.
    """
    t_begin = time.perf_counter()
    rival = rival_plan(instance, regions) if keep_better else None
    limit = instance.time_limit
    if limit is not None:
        limit = reserve_after(rival, limit - (time.perf_counter() - t_begin))
    plan, subs = by_region(instance, lambda sub: milp_cover(sub, keep_better=False, **options), regions=regions,
                           time_limit=limit, heuristic=None if rival is None else rival.plan)
    results = [p.solver for _, p in subs]
    rooted = plan.meta.get("rooted", False)
    objective = max(p.meta["makespan_mcpp"] for _, p in subs)  # every region has a cover, solved or not
    valid = BOUND_NAMES if rooted else ("vertex",)  # the names whose figures hold for every sharing
    named = {name: max(vals) for name in valid
             if (vals := [r.bounds[name] for r in results if r.bounds.get(name) is not None])}
    if not rooted and options.get("objective", "makespan") == "makespan":
        # whatever the sharing, region r holds at most n - R + 1 of the n robots' trees, which weigh
        # positive_r + (their number) * negative_r or more there: the heaviest tree is at least the total / n
        n, far = instance.require_robots(), len(subs) - 1
        lw = [p.meta["lower_weights"] for _, p in subs]
        named["trivial"] = max(0.0, sum(w["positive"] + (n - far) * w["negative"] for w in lw) / n)
    bounds = [r.bound for r in results if r.bound is not None] if rooted else list(named.values())
    bound = min(max(bounds), objective) if bounds else None
    tol = min(instance.gap if instance.gap is not None else 1e-4, OPTIMAL_GAP)
    proven = bound is not None and relative_gap(objective, bound) <= tol + 1e-12
    status = ("optimal" if proven else "feasible" if any(r.has_solution for r in results)
              else next(r.status for r in results))
    costs = {p.meta.get("costs") for _, p in subs}
    used = costs.pop() if len(costs) == 1 else "mixed"
    scope = ("the bound holds for every plan: a robot stays in the region it starts in" if rooted else
             "each region's bound holds for that sharing of the robots, the joined bound (vertex, or the total "
             "over the robots) for any")
    shared = "" if rooted else f" (for that sharing: {', '.join(_fmt_bound(r.bound) for r in results)})"
    solver = SolveResult(status, objective=objective, bound=bound, time=float(sum(r.time for r in results)),
                         backend="highs", model=results[0].model,
                         limit=None if proven else next((r.limit for r in results if r.limit), None),
                         message=f"{len(subs)} region(s) solved one by one, robots shared among them as the heuristic "
                                 f"shares them; {scope}; region statuses: {', '.join(r.status for r in results)}"
                                 + shared,
                         bounds=named)
    for row, r in zip(plan.meta["regions"], results):
        row.update(status=r.status, objective=r.objective, bound=r.bound)
    sources = [p.meta.get("source") for _, p in subs]
    source = next((x for x in ("milp", "regroup") if x in sources), sources[0])
    unit = 4.0 * (2 * instance.sensor.range + 1)
    meta = {**plan.meta, "costs": used, "source": source}
    plan = replace(plan, method="milp", solver=solver, meta=meta)
    if not keep_better:
        return plan
    bound_for = (f"the model objective: the heaviest tree's route cost estimate (fine-grid steps / {unit:g}), "
                 "not the checked makespan" if used == "route" else
                 f"the model objective: the heaviest tree's mega-cells (x {unit:g} steps on whole free mega-cells)")
    bound_for += f"; {len(subs)} regions one by one, {scope}"
    return _keep_better(instance, plan, objective=objective, unit=unit,
                        unit_name=f"route cost / {unit:g}" if used == "route" else "mega-cells", bound_for=bound_for,
                        regions=regions, rival=rival)


def _fmt_bound(b: float | None) -> str:
    return "-" if b is None else f"{b:.6g}"
