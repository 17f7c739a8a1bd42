"""Initial tree covers: greedy balanced growth, a balanced Voronoi partition, and the paper's tour split.

* :func:`grow_forest` grows the sets from the roots, lightest first: a set takes its best uncovered
  neighbour, or, when none is left next to it, the cheapest path to the nearest uncovered vertex
  (through other sets: overlap, as in MFC-like covers);
* :func:`voronoi_sets`: a balanced additively weighted Voronoi partition (the idea of DARP);
* :func:`split_sets`: the paper's tour split mapped to trees.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

import networkx as nx
import numpy as np

from ..errors import InfeasibleError, InstanceError
from .tour import circumnavigate
from .trees import EPS, Index, Node, check_request

__all__ = ["grow_forest", "voronoi_sets", "split_sets", "path_to_uncovered"]


# -- greedy growth -----------------------------------------------------------------------------------
def _grow(ix: Index, roots: list[int], rng: np.random.Generator) -> list[set[int]]:
    k = len(roots)
    sets = [{r} for r in roots]
    W = [float(ix.w[r]) for r in roots]
    count = np.zeros(ix.n, dtype=np.int64)
    for r in roots:
        count[r] += 1
    n_unc = int((count == 0).sum())
    jitter = rng.random(ix.n) * 1e-6
    stuck = [False] * k
    while n_unc > 0:
        order = sorted((W[i], i) for i in range(k) if not stuck[i])
        if not order:  # pragma: no cover - check_request guarantees every component has a root
            raise InfeasibleError("some mega-cells cannot be reached from any root")
        i = order[0][1]
        s = sets[i]
        best, best_key = -1, None
        for v in s:
            for u in ix.adj[v]:
                if count[u] == 0:
                    inside = sum(1 for x in ix.adj[u] if x in s)
                    key = (ix.w[u], -inside, jitter[u])
                    if best_key is None or key < best_key:
                        best, best_key = u, key
        if best >= 0:
            s.add(best)
            W[i] += ix.w[best]
            count[best] += 1
            n_unc -= 1
            continue
        path = path_to_uncovered(ix, s, count)
        if path is None:
            stuck[i] = True
            continue
        for u in path:
            s.add(u)
            W[i] += ix.w[u]
            if count[u] == 0:
                n_unc -= 1
            count[u] += 1
    return sets


def path_to_uncovered(ix: Index, s: set[int], count: np.ndarray) -> list[int] | None:
    """Cheapest path (node weights of the new vertices) from set ``s`` to an uncovered vertex."""
    dist: dict[int, float] = {}
    prev: dict[int, int] = {}
    heap: list[tuple[float, int]] = []
    for v in s:
        for u in ix.adj[v]:
            if u in s:
                continue
            d = float(ix.w[u])
            if d < dist.get(u, math.inf):
                dist[u] = d
                prev[u] = -1
                heapq.heappush(heap, (d, u))
    done: set[int] = set()
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if count[u] == 0:
            path = [u]
            while prev[path[-1]] != -1:
                path.append(prev[path[-1]])
            return path[::-1]
        for x in ix.adj[u]:
            if x in s or x in done:
                continue
            nd = d + float(ix.w[x])
            if nd < dist.get(x, math.inf):
                dist[x] = nd
                prev[x] = u
                heapq.heappush(heap, (nd, x))
    return None


def _spread_roots(ix: Index, k: int, rng: np.random.Generator) -> list[int]:
    """Unrooted start: one seed per component first, then farthest-point sampling by hops."""
    g = nx.Graph()
    g.add_nodes_from(range(ix.n))
    g.add_edges_from((v, u) for v in range(ix.n) for u in ix.adj[v] if u > v)
    comps = sorted((sorted(c) for c in nx.connected_components(g)), key=len, reverse=True)
    seeds = [c[int(rng.integers(len(c)))] for c in comps]
    dist = np.full(ix.n, np.inf)
    for s in seeds:
        for v, d in nx.single_source_shortest_path_length(g, s).items():
            dist[v] = min(dist[v], d)
    while len(seeds) < k:
        far = np.flatnonzero(dist == dist.max())
        s = int(far[int(rng.integers(len(far)))])
        seeds.append(s)
        for v, d in nx.single_source_shortest_path_length(g, s).items():
            dist[v] = min(dist[v], d)
    return seeds[:k]



def voronoi_sets(graph: nx.Graph, roots: Sequence[Node], *, iters: int = 400) -> list[set] | None:
    """Balanced additively weighted Voronoi partition: vertex ``v`` goes to the robot minimising
    ``d_i(v) + b_i`` (ties to the lower index), with ``d_i`` the node-weighted distance from root ``i``
    and biases ``b_i`` adjusted until the regions weigh about the same (the idea of DARP).

    Every region is connected and holds its root (a shortest-path predecessor of a vertex of region
    ``i`` is in region ``i`` too), and regions do not overlap.  ``None`` for unrooted requests or
    shared roots.

    >>> g = nx.grid_2d_graph(3, 6)
    >>> [len(s) for s in voronoi_sets(g, [(0, 0), (2, 5)])]
    [9, 9]
    """
    if roots[0] is None or len(set(roots)) != len(roots):
        return None
    ix = Index(graph)
    k = len(roots)
    g = nx.Graph()
    g.add_nodes_from(range(ix.n))
    g.add_edges_from((v, u, {"c": 0.5 * (ix.w[v] + ix.w[u])}) for v in range(ix.n) for u in ix.adj[v] if u > v)
    D = np.full((k, ix.n), np.inf)
    for i, r in enumerate(roots):
        for v, d in nx.single_source_dijkstra_path_length(g, ix.id[r], weight="c").items():
            D[i, v] = d
    if not np.all(np.isfinite(D.min(axis=0))):
        return None
    reach = np.isfinite(D)
    big = float(D[reach].max()) + 1.0
    D = np.where(reach, D, 10 * big * k)
    target = float(ix.w.sum()) / k
    b = np.zeros(k)
    best, best_max = None, math.inf
    step = np.full(k, big / (2 * k))
    last = np.zeros(k)
    rid = np.array([ix.id[r] for r in roots])
    for _ in range(iters):
        owner = np.argmin(D + b[:, None], axis=0)
        W = np.bincount(owner, weights=ix.w, minlength=k)
        own = owner[rid] == np.arange(k)
        if own.all() and W.max() < best_max - EPS:
            best, best_max = owner.copy(), float(W.max())
        if own.all() and W.max() - W.min() <= float(ix.w.max()) + EPS:
            break
        e = np.sign(W - target)
        e[~own] = -1.0  # a robot that lost its own root must win it back
        flip = e * last < 0
        step = np.where(flip, 0.5 * step, np.where(e != 0, 1.2 * step, step))
        b += step * e
        last = e
    if best is None:
        return None
    return _repair_partition(ix, [int(v) for v in rid], best)


def _repair_partition(ix: Index, roots: list[int], owner: np.ndarray) -> list[set]:
    """Keep each region's component of its root; hand every other vertex to a neighbouring region
    (rounding can break the Voronoi ties that guarantee connected regions)."""
    k = len(roots)
    owner = owner.copy()
    while True:
        good = np.zeros(ix.n, dtype=bool)
        for i, r in enumerate(roots):
            stack, good[r] = [r], True
            while stack:
                x = stack.pop()
                for u in ix.adj[x]:
                    if not good[u] and owner[u] == i:
                        good[u] = True
                        stack.append(u)
        bad = np.flatnonzero(~good)
        if bad.size == 0:
            break
        moved = False
        for v in bad:
            for u in ix.adj[v]:
                if good[u]:
                    owner[v] = owner[u]
                    good[v] = moved = True
                    break
        if not moved:  # pragma: no cover - every vertex is connected to some root
            break
    return [{ix.nodes[v] for v in np.flatnonzero(owner == i)} for i in range(k)]


def split_sets(graph: nx.Graph, roots: Sequence[Node | None], *, tree: nx.Graph | None = None) -> list[set] | None:
    """The paper's tour split as a tree cover: cut the circumnavigation of one spanning tree into ``k``
    runs of equal sub-cell count; run ``j`` covers the mega-cells it visits (connected in the tree).

    Rooted: run ``j`` goes to the robot an assignment picks (least total added weight), and the set
    gains the cheapest path from that robot's root.  ``None`` when the graph is not connected (the
    split needs one tour).  Nodes must be mega-cells ``(I, J)``.

    A run usually visits a mega-cell on its way out and another run on the way back, so the sets
    overlap (the split covers half mega-cells, a tree cover whole ones):

    >>> g = nx.grid_2d_graph(2, 2)
    >>> [sorted(s) for s in split_sets(g, [(0, 0), (1, 0)])]
    [[(0, 0), (0, 1), (1, 1)], [(0, 0), (0, 1), (1, 0), (1, 1)]]
    """
    if not nx.is_connected(graph):
        return None
    from scipy.optimize import linear_sum_assignment

    tree = tree if tree is not None else nx.minimum_spanning_tree(graph, weight="weight", algorithm="prim")
    try:
        subs = circumnavigate(tree)
    except (InstanceError, TypeError, ValueError):  # not a graph of 4-adjacent mega-cells (I, J)
        return None
    k = len(roots)
    L = len(subs)
    first = min(range(L), key=lambda j: subs[j])
    subs = subs[first:] + subs[:first]
    cuts = [round(j * L / k) for j in range(k + 1)]
    parts = [{(a // 2, b // 2) for a, b in subs[cuts[j]:cuts[j + 1]]} for j in range(k)]
    parts = [p if p else {(subs[min(cuts[j], L - 1)][0] // 2, subs[min(cuts[j], L - 1)][1] // 2)}
             for j, p in enumerate(parts)]
    if roots[0] is None:
        return parts
    ix = Index(graph)
    paths: dict[tuple[int, int], list] = {}
    cost = np.zeros((k, k))
    for i, r in enumerate(roots):
        for j, part in enumerate(parts):
            if r in part:
                paths[(i, j)] = []
                cost[i, j] = 0.0
                continue
            path = path_to_uncovered(ix, {ix.id[r]}, np.array([0 if ix.nodes[v] in part else 1 for v in range(ix.n)]))
            path = [ix.nodes[v] for v in (path or [])][:-1]
            paths[(i, j)] = path
            cost[i, j] = sum(float(graph.nodes[v].get("weight", 1.0)) for v in path)
    base = np.array([sum(float(graph.nodes[v].get("weight", 1.0)) for v in p) for p in parts])
    rows, cols = linear_sum_assignment((cost + base[None, :]) ** 2)
    out: list[set] = [set() for _ in range(k)]
    for i, j in zip(rows, cols):
        out[i] = set(parts[j]) | set(paths[(i, j)]) | {roots[i]}
    return out


def grow_forest(graph: nx.Graph, roots: Sequence[Node | None], *, seed: int | None = 0) -> list[set]:
    """Greedy balanced growth from the roots (``None`` roots: spread seeds); returns vertex sets.

    >>> g = nx.path_graph([(0, j) for j in range(6)])
    >>> [sorted(s) for s in grow_forest(g, [(0, 0), (0, 5)])]
    [[(0, 0), (0, 1), (0, 2)], [(0, 3), (0, 4), (0, 5)]]
    """
    check_request(graph, roots)
    ix = Index(graph)
    rng = np.random.default_rng(seed)
    r = _spread_roots(ix, len(roots), rng) if roots[0] is None else [ix.id[v] for v in roots]
    return [{ix.nodes[v] for v in s} for s in _grow(ix, r, rng)]


