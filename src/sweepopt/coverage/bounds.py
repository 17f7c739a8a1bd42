"""The trivial lower bound of a tree cover: no cover of ``k`` trees is lighter than the total over ``k``."""

from __future__ import annotations

import math
import time

import networkx as nx
import numpy as np

__all__ = ["trivial_bound", "cover_lower_bound", "lower_weight_totals", "bottleneck_bound", "Bottleneck", "all_whole", "whole_bound", "WHOLE_TOL"]

WHOLE_TOL = 1e-6
"""How far below a whole number a solver's bound on a whole-valued objective may fall and still prove it
(HiGHS proved an optimum of 27 with the bound 26.999999 once)."""


def all_whole(*arrays) -> bool:
    """Every value of every array a whole number (to 1e-9): the objective then takes whole values only."""
    return all(bool(np.all(np.abs(np.asarray(a, dtype=float) - np.round(a)) < 1e-9)) for a in arrays)


def whole_bound(bound: float) -> float:
    """A solver's lower bound on a whole-valued objective, rounded up to the whole number it proves."""
    return float(math.ceil(bound - WHOLE_TOL))


def trivial_bound(graph: nx.Graph, k: int, objective: str = "makespan", *, integral: bool = False) -> float:
    """``W / k`` (total node ``weight`` over robots; unweighted ``n / k``); for ``tau``: ``(n / k - 1) * c_min``.

    ``integral=True`` rounds ``W / k`` up when every node weight is a whole number (a tree's weight
    then is one too).

    >>> g = nx.path_graph(5)
    >>> trivial_bound(g, 2), trivial_bound(g, 2, integral=True)
    (2.5, 3)
    """
    if objective == "tau":
        cmin = min((float(d.get("cost", 1.0)) for *_, d in graph.edges(data=True)), default=0.0)
        return max(0.0, (graph.number_of_nodes() / k - 1) * cmin)
    w = [float(graph.nodes[v].get("weight", 1.0)) for v in graph]
    bound = sum(w) / k
    if integral and all(x == round(x) for x in w):
        return math.ceil(bound - 1e-9)
    return bound


def cover_lower_bound(graph: nx.Graph, k: int, offsets=None) -> float:
    """:func:`trivial_bound` for graphs whose edges carry route terms (``extra``) and robots' offsets.

    Every vertex but a tree's root pays its parent edge's term, so a tree weighs at least the sum over its
    vertices of the lower weights ``w'_v = w_v + min(0, the most negative term at v)``.  The trees cover every
    vertex, so together they hold each positive ``w'_v`` at least once; a negative one (a cheap mega-cell
    beside a costly crossing) they may hold in every tree, so it counts ``k`` times.  The heaviest tree weighs
    at least that total over ``k`` (and nothing less than zero: the model's ``T`` is never negative), plus
    the smallest offset.  Without negative terms and offsets it is ``W / k``.

    >>> g = nx.path_graph(3)
    >>> nx.set_node_attributes(g, 2.0, "weight")
    >>> g.edges[0, 1]["extra"] = -1.0
    >>> cover_lower_bound(g, 2), cover_lower_bound(g, 2, [0.5, 1.0])
    (2.0, 2.5)
    >>> g.edges[0, 1]["extra"] = -1.5  # w' = 0.5, 0.5, 2: none negative yet
    >>> cover_lower_bound(g, 2)
    1.5
    >>> g.edges[0, 1]["extra"] = -2.5  # w' = -0.5, -0.5, 2: each negative one may be in both trees
    >>> cover_lower_bound(g, 2)
    0.0
    """
    positive, negative = lower_weight_totals(graph)
    return max(0.0, (positive + k * negative) / k) + (min(offsets) if offsets is not None and len(offsets) else 0.0)


def lower_weight_totals(graph: nx.Graph) -> tuple[float, float]:
    """The positive and the negative lower weights' totals (:func:`cover_lower_bound`): ``k`` trees that
    cover the graph weigh ``positive + k * negative`` or more together."""
    wl = _lower_weights(graph, list(graph.nodes))
    return float(np.maximum(wl, 0.0).sum()), float(np.minimum(wl, 0.0).sum())


def _lower_weights(graph: nx.Graph, nodes: list) -> np.ndarray:
    """Per vertex ``w_v + min(0, the most negative edge term at v)`` (see :func:`cover_lower_bound`)."""
    out = np.empty(len(nodes))
    for j, v in enumerate(nodes):
        m = min((float(e.get("extra", 0.0)) for *_, e in graph.edges(v, data=True)), default=0.0)
        out[j] = float(graph.nodes[v].get("weight", 1.0)) + min(0.0, m)
    return out


def _branches(graph: nx.Graph, idx: dict, w: np.ndarray, root_ids: set) -> list[tuple[int, float]]:
    """``(a, weight)`` for every component of ``graph - a`` (``a`` a cut vertex) that holds no root, from the
    block-cut tree: subtree sums of vertex weights and of root counts."""
    bc = nx.Graph()
    cuts = {idx[a] for a in nx.articulation_points(graph)}
    if not cuts:
        return []
    own: dict = {}
    nroot: dict = {}
    for b, block in enumerate(nx.biconnected_components(graph)):
        members = [idx[v] for v in block]
        inner = [j for j in members if j not in cuts]
        own[("b", b)] = float(w[inner].sum())
        nroot[("b", b)] = sum(j in root_ids for j in inner)
        for j in members:
            if j in cuts:
                bc.add_edge(("b", b), ("c", j))
        bc.add_node(("b", b))
    for j in cuts:
        own[("c", j)] = float(w[j])
        nroot[("c", j)] = int(j in root_ids)
    out = []
    for comp in nx.connected_components(bc):  # one per component of the graph
        start = next(iter(comp))
        tree_edges = list(nx.dfs_edges(bc, start))
        order = [start] + [c for _, c in tree_edges]  # preorder
        parent = {start: None, **{c: p for p, c in tree_edges}}
        sub_w, sub_r = dict(own), dict(nroot)
        for x in reversed(order):
            p = parent[x]
            if p is not None:
                sub_w[p] += sub_w[x]
                sub_r[p] += sub_r[x]
        comp_w, comp_r = sub_w[start], sub_r[start]
        for x in order:
            if x[0] != "c":
                continue
            a = x[1]
            for nb in bc.neighbors(x):
                if parent.get(nb) == x:  # a child block: its subtree, less nothing (a is not in it)
                    bw, br = sub_w[nb], sub_r[nb]
                else:  # the parent side: the rest of the component
                    bw, br = comp_w - sub_w[x], comp_r - sub_r[x]
                if br == 0 and bw > 0:
                    out.append((a, bw))
    return out


class Bottleneck:
    """The rootless branches behind cut vertices of a rooted cover problem and what they force at a given
    ``T`` (see :func:`bottleneck_bound`): built once, evaluated at many ``T``.

    ``usable`` is false for unrooted covers and negative lower weights (then nothing is forced).
    """

    def __init__(self, graph: nx.Graph, roots, offsets=None):
        self.k = k = len(roots)
        self.nodes = nodes = list(graph.nodes)
        self.idx = idx = {v: j for j, v in enumerate(nodes)}
        n = len(nodes)
        self.w = w = _lower_weights(graph, nodes)
        self.off = np.zeros(k) if offsets is None else np.asarray(offsets, dtype=float)
        self.usable = bool(k and roots[0] is not None and not np.any(w < 0))
        self.branches: list[tuple[int, float]] = []
        if not self.usable:
            return
        rids = [idx[r] for r in roots]
        self.branches = _branches(graph, idx, w, set(rids))
        if not self.branches:
            return
        dg = nx.DiGraph()
        dg.add_nodes_from(range(n))
        for u, v in graph.edges:
            a, b = idx[u], idx[v]
            dg.add_edge(a, b, c=w[b])
            dg.add_edge(b, a, c=w[a])
        per_root: dict = {}
        for r in dict.fromkeys(rids):
            d = nx.single_source_dijkstra_path_length(dg, r, weight="c")
            # dominator tree: v dominates a from r exactly when v is an ancestor of a (Euler-tour intervals)
            idom = nx.immediate_dominators(dg, r)
            tree = nx.DiGraph((p, c) for c, p in idom.items() if c != p)
            tree.add_node(r)
            enter, leave, clock = np.full(n, -1), np.full(n, -1), 0
            for _x, y, kind in nx.dfs_labeled_edges(tree, r):
                if kind == "forward":
                    enter[y] = clock
                    clock += 1
                elif kind == "reverse":
                    leave[y] = clock
                    clock += 1
            per_root[r] = (np.array([w[r] + d.get(j, math.inf) for j in range(n)]), enter, leave, idom)
        self._D = np.array([per_root[r][0] for r in rids]) + self.off[:, None]
        self._E = np.array([per_root[r][1] for r in rids])
        self._L = np.array([per_root[r][2] for r in rids])
        self._idom0 = per_root[rids[0]][3]
        self._shared: dict[int, np.ndarray] = {}

    def common(self, a: int) -> np.ndarray:
        """Vertices on every root-``a`` path of every robot: dominators of ``a`` in every dominator tree."""
        if a not in self._shared:
            chain, x, first = [a], a, self._idom0
            while first.get(x, x) != x:  # the first root's dominators of a, then those all others share
                x = first[x]
                chain.append(x)
            c = np.array(chain)
            E, L = self._E, self._L
            keep = ((E[:, c] <= E[:, [a]]) & (L[:, c] >= L[:, [a]]) & (E[:, c] >= 0)).all(axis=0)
            self._shared[a] = c[keep]
        return self._shared[a]

    def forced(self, T: float) -> tuple[np.ndarray | None, list[tuple[int, int]]]:
        """At ``T``: how many trees hold each vertex at least (``None``: no cover is that light), and
        ``(a, m)`` for every branch behind ``a`` that needs ``m >= 2`` trees."""
        mult = np.ones(len(self.nodes))
        need = []
        for a, ws in self.branches:
            room = np.cumsum(np.sort(np.maximum(0.0, T - self._D[:, a]))[::-1])
            m = int(np.searchsorted(room, ws - 1e-9)) + 1
            if m > self.k:
                return None, need
            if m >= 2:
                need.append((a, m))
                P = self.common(a)
                mult[P] = np.maximum(mult[P], m)
        return mult, need

    def weight_needed(self, T: float) -> float:
        """The least total weight of ``k`` trees no heavier than ``T`` (offsets included)."""
        mult, _ = self.forced(T)
        return math.inf if mult is None else float(self.off.sum() + self.w @ mult)

    def holds(self, T: float) -> bool:
        return self.k * T >= self.weight_needed(T) - 1e-9


def _smallest_holding(holds, start: float, whole: bool) -> float:
    """The smallest ``T >= start`` with ``holds(T)`` (``holds`` grows monotone in ``T``): steps that
    double, then bisection, on whole numbers; otherwise the largest ``T`` shown to fail (every lighter
    ``T`` fails too), to 60 halvings."""
    if holds(start):
        return start
    lo, step = start, 1.0
    hi = lo + step
    while not holds(hi):
        lo, step = hi, 2 * step
        hi = lo + step
    if whole:
        while hi - lo > 1:
            mid = math.floor((lo + hi) / 2)
            lo, hi = (lo, mid) if holds(mid) else (mid, hi)
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if holds(mid) else (mid, hi)
    return lo


def bottleneck_bound(graph: nx.Graph, roots, offsets=None, *, whole: bool | None = None,
                     bottleneck: Bottleneck | None = None) -> tuple[float, dict]:
    """A lower bound on the heaviest of ``k`` rooted trees that cover ``graph``, from what the trees must share.

    Let ``S`` be a component of ``graph - a`` (``a`` a cut vertex) without a root.  A tree that reaches
    into ``S`` holds a path from its root to ``a``, so at most ``T - o_i - D_i(a)`` of its weight lies in
    ``S`` (``D_i(a)``: the lightest root-``a`` path, both ends counted; ``o_i``: the robot's offset), and
    at least ``m_S(T)`` trees reach into ``S`` (the fewest whose room adds up to ``S``'s weight).  Each of
    them holds every vertex that lies on all root-``a`` paths of every robot (``a`` and the cut vertices
    before it that all robots share), so such a vertex ``v`` is in ``mult_v(T) = max_S m_S(T)`` trees.
    The trees together weigh at most ``k T`` and at least ``sum_i o_i + sum_v w_v mult_v(T)``; the bound
    is the smallest ``T`` that satisfies this (whole when every weight is: ``whole=None`` decides from the
    weights).  Vertex weights are the lower weights of :func:`cover_lower_bound` (edge terms), so the
    bound holds for route costs; it is ``W / k``-like (``trivial``) when no branch needs two trees, and it
    is not computed (``-inf``) for unrooted covers or negative lower weights.

    ``bottleneck``: a :class:`Bottleneck` of the same arguments, built already.

    Returns ``(bound, info)``: ``info`` has ``branches`` (rootless components behind a cut vertex),
    ``shared`` (the weight counted more than once at the bound) and ``seconds``.

    Two robots at 1 and 2 beside a hub 0, behind it a junction 3 with six leaves: ten vertices, so
    ``W / k = 5``; but a tree has room for ``T - 2`` of the 7 vertices behind 0, so two trees need
    ``T >= 5.5`` (and both hold 0):

    >>> g = nx.Graph([(1, 0), (2, 0), (0, 3)] + [(3, leaf) for leaf in range(4, 10)])
    >>> bottleneck_bound(g, [1, 2])[0]
    6.0
    """
    t0 = time.perf_counter()
    info: dict = {"branches": 0, "shared": 0.0, "seconds": 0.0}
    bn = Bottleneck(graph, roots, offsets) if bottleneck is None else bottleneck
    if not bn.usable:
        return -math.inf, info
    w, off, k = bn.w, bn.off, bn.k
    if whole is None:
        whole = all_whole(w, off, [float(d.get("extra", 0.0)) for *_, d in graph.edges(data=True)])
    info["branches"] = len(bn.branches)
    base = (float(off.sum()) + float(w.sum())) / k
    bound = _smallest_holding(bn.holds, float(math.ceil(base - 1e-9)) if whole else base, whole)
    needed = bn.weight_needed(bound)
    info["shared"] = float(needed - off.sum() - w.sum()) if math.isfinite(needed) else math.inf
    info["seconds"] = time.perf_counter() - t0
    return float(bound), info
