"""Rooted forest covers of the mega-cell graph: greedy balanced growth and a local search.

A *tree cover* of a graph ``G`` with node weights ``w`` is ``k`` connected vertex sets ``S_1..S_k``
(set ``i`` holding robot ``i``'s root when rooted) whose union is every vertex; a vertex may lie in
several sets.  The weight of a set is ``W_i = sum(w[v] for v in S_i)`` and the cover's makespan is
``max_i W_i``.  On whole mega-cells a tree of ``c`` mega-cells is circumnavigated in ``4 c`` sub-cell
steps and each step costs the mean terrain weight of the two cells it joins, so ``W_i`` is exactly the
robot's closed-tour cost divided by ``4 s`` (``s = 2R + 1``): the MIP-MCPP unit of the published
benchmarks.  The tree inside a set does not change that cost, so sets are the search space and a
spanning tree (minimum for the decomposition's edge ``weight``: fewest turns, no blocked crossings) is
chosen at the end.

Three initial covers (:func:`forest_cover` improves each and keeps the best):

* :func:`grow_forest` grows the sets from the roots, lightest first: a set takes its best uncovered
  neighbour, or, when none is left next to it, the cheapest path to the nearest uncovered vertex
  (through other sets: overlap, as in MFC-like covers);
* :func:`voronoi_sets`: a balanced additively weighted Voronoi partition (the idea of DARP);
* :func:`split_sets`: the paper's tour split mapped to trees.

:func:`improve_forest` is a descent on ``(max W, sum W, sum W^2)``: drop a vertex another set also
covers; move a boundary vertex to a lighter neighbouring set (``W_B + w_v < W_A``); ejection chains
that pass one vertex along a path of sets from the heaviest set to a light one; branch moves that hand
a cut vertex of a set with everything hanging from it to a set it touches (this resolves overlaps where
both sets need the shared vertex); steals, where a lighter set takes a branch of the heaviest set
through a cheapest connecting path, overlapping others on the way (robots boxed in by their neighbours
reach free regions this way).  Then seeded perturbations, each followed by the descent, keeping the
best cover, until the rounds are done or the trivial bound ``W / k`` is met.  Every move keeps each set
connected (a vertex leaves a set only when it is not an articulation point of it) and its root.

All of it is deterministic for a seed; ``time_limit`` is a safety cap (when it stops the search, the
result depends on the machine's speed, and the returned :class:`TreeCover` says so in ``stopped``).
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..errors import InfeasibleError, InstanceError, NoPathError
from ..instance import Instance
from ..paths.astar import astar, bfs_distances
from ..plan import Plan
from ..progress import Progress, no_progress
from .decompose import Decomposition, decompose
from .tour import circumnavigate, tour_cells

__all__ = [
    "TreeCover",
    "cover_from_sets",
    "cover_plan",
    "forest_cover",
    "forest_method",
    "prune_sets",
    "roots_of",
    "grow_forest",
    "improve_forest",
    "set_weights",
    "split_sets",
    "voronoi_sets",
]

Node = Hashable
_EPS = 1e-9


@dataclass(frozen=True, eq=False)
class TreeCover:
    """``k`` trees covering a graph: tree ``i`` holds ``roots[i]`` (``None`` when unrooted).

    ``weights[i]`` is the sum of the node weights of tree ``i``; ``makespan`` the largest of them.
    """

    trees: tuple[nx.Graph, ...]
    roots: tuple[Node | None, ...]
    weights: tuple[float, ...]
    method: str = ""
    stopped: str | None = None  # "time" when the time cap stopped the search
    info: dict = field(default_factory=dict)

    @property
    def makespan(self) -> float:
        return max(self.weights)

    @property
    def sets(self) -> list[set]:
        return [set(t.nodes) for t in self.trees]

    def edge_lists(self) -> list[list[list]]:
        """Each tree's edges as ``[[u, v], ...]`` with nodes as lists (JSON-ready)."""
        return [[[list(u) if isinstance(u, tuple) else u, list(v) if isinstance(v, tuple) else v]
                 for u, v in sorted(t.edges)] for t in self.trees]


def set_weights(graph: nx.Graph, sets: Sequence[set]) -> list[float]:
    """Sum of node ``weight`` (default 1) over each set."""
    return [float(sum(graph.nodes[v].get("weight", 1.0) for v in s)) for s in sets]


def cover_from_sets(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set], *,
                    method: str = "", stopped: str | None = None, info: dict | None = None) -> TreeCover:
    """Turn connected vertex sets into a :class:`TreeCover` (minimum spanning tree of each set by ``weight``)."""
    trees = []
    for i, s in enumerate(sets):
        sub = graph.subgraph(s)
        if len(s) == 0 or not nx.is_connected(sub):
            raise InstanceError(f"tree {i} is empty or not connected")
        if roots[i] is not None and roots[i] not in s:
            raise InstanceError(f"tree {i} does not hold its root {roots[i]}")
        t = nx.minimum_spanning_tree(sub, weight="weight")
        t.add_nodes_from(s)
        trees.append(t)
    return TreeCover(tuple(trees), tuple(roots), tuple(set_weights(graph, sets)), method, stopped, info or {})


# -- validation ------------------------------------------------------------------------------------
def check_request(graph: nx.Graph, roots: Sequence[Node | None]) -> None:
    """Raise unless every root is a node and every component of ``graph`` holds a root (when rooted)."""
    if graph.number_of_nodes() == 0:
        raise InstanceError("the mega-cell graph is empty: no mega-cell holds free space for this sensor range")
    if len(roots) < 1:
        raise InstanceError("robots must be at least 1")
    if any(r is None for r in roots):
        if not all(r is None for r in roots):
            raise InstanceError("roots: give a root for every robot or for none (unrooted)")
        n_comp = nx.number_connected_components(graph)
        if n_comp > len(roots):
            raise InfeasibleError(f"the mega-cell graph has {n_comp} components but there are only {len(roots)} "
                                  f"robots: each component needs its own robot (add robots)")
        return
    for i, r in enumerate(roots):
        if r not in graph:
            raise InstanceError(f"root of robot {i} {r} is not a mega-cell of the graph (start on a kept mega-cell)")
    rootset = set(roots)
    for comp in nx.connected_components(graph):
        if not comp & rootset:
            v = min(comp)
            raise InfeasibleError(f"no robot starts in the component of mega-cell {v} ({len(comp)} mega-cells): "
                                  f"a tree cannot leave its component; add a robot starting there")


# -- the index form used by the searches -------------------------------------------------------------
class _Index:
    def __init__(self, graph: nx.Graph) -> None:
        self.nodes = sorted(graph.nodes)
        self.id = {v: i for i, v in enumerate(self.nodes)}
        self.w = np.array([float(graph.nodes[v].get("weight", 1.0)) for v in self.nodes])
        self.adj = [sorted(self.id[u] for u in graph.adj[v]) for v in self.nodes]
        self.n = len(self.nodes)


def _articulation(adj: list[list[int]], s: set[int]) -> set[int]:
    """Articulation points of the subgraph induced by ``s`` (iterative Tarjan)."""
    out: set[int] = set()
    disc: dict[int, int] = {}
    low: dict[int, int] = {}
    t = 0
    for start in s:
        if start in disc:
            continue
        disc[start] = low[start] = t
        t += 1
        children = 0
        stack = [(start, -1, iter(adj[start]))]
        while stack:
            v, parent, it = stack[-1]
            advanced = False
            for u in it:
                if u not in s:
                    continue
                if u not in disc:
                    disc[u] = low[u] = t
                    t += 1
                    if v == start:
                        children += 1
                    stack.append((u, v, iter(adj[u])))
                    advanced = True
                    break
                if u != parent:
                    low[v] = min(low[v], disc[u])
            if advanced:
                continue
            stack.pop()
            if stack:
                p = stack[-1][0]
                low[p] = min(low[p], low[v])
                if p != start and low[v] >= disc[p]:
                    out.add(p)
        if children > 1:
            out.add(start)
    return out


# -- greedy growth -----------------------------------------------------------------------------------
def _grow(ix: _Index, roots: list[int], rng: np.random.Generator) -> list[set[int]]:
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
        path = _path_to_uncovered(ix, s, count)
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


def _path_to_uncovered(ix: _Index, s: set[int], count: np.ndarray) -> list[int] | None:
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


def _spread_roots(ix: _Index, k: int, rng: np.random.Generator) -> list[int]:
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


# -- local search ------------------------------------------------------------------------------------
class _State:
    """Sets, their weights, cover counts and articulation points, updated move by move."""

    def __init__(self, ix: _Index, roots: list[int | None], sets: list[set[int]]) -> None:
        self.ix = ix
        self.roots = roots
        self.sets = [set(s) for s in sets]
        self.W = [float(ix.w[list(s)].sum()) for s in self.sets]
        self.count = np.zeros(ix.n, dtype=np.int64)
        for s in self.sets:
            self.count[list(s)] += 1
        self.art = [_articulation(ix.adj, s) for s in self.sets]

    def key(self) -> tuple[float, float, float]:
        """What the search lowers, in this order: the heaviest set, the total weight (overlap), ``sum W^2``."""
        return (round(max(self.W), 9), round(sum(self.W), 9), round(sum(x * x for x in self.W), 6))

    def removable(self, i: int, v: int) -> bool:
        s = self.sets[i]
        return v in s and len(s) > 1 and v != self.roots[i] and v not in self.art[i]

    def remove(self, i: int, v: int) -> None:
        self.sets[i].discard(v)
        self.W[i] -= self.ix.w[v]
        self.count[v] -= 1
        self.art[i] = _articulation(self.ix.adj, self.sets[i])

    def add(self, i: int, v: int) -> None:
        self.sets[i].add(v)
        self.W[i] += self.ix.w[v]
        self.count[v] += 1
        self.art[i] = _articulation(self.ix.adj, self.sets[i])

    def neighbours_of(self, v: int, j: int) -> bool:
        s = self.sets[j]
        return any(u in s for u in self.ix.adj[v])

    def snapshot(self) -> list[set[int]]:
        return [set(s) for s in self.sets]


def _drop_redundant(st: _State) -> bool:
    changed = False
    for i in sorted(range(len(st.sets)), key=lambda i: -st.W[i]):
        again = True
        while again:
            again = False
            for v in sorted(st.sets[i], key=lambda v: -st.ix.w[v]):
                if st.count[v] > 1 and st.removable(i, v):
                    st.remove(i, v)
                    changed = again = True
                    break
    return changed


def _best_move(st: _State, rng_order: np.ndarray) -> bool:
    """Apply the best single move out of the heaviest sets that lowers ``sum W^2``; True if one was made."""
    k = len(st.sets)
    for a in sorted(range(k), key=lambda i: (-st.W[i], rng_order[i])):
        best = None
        for v in st.sets[a]:
            if not st.removable(a, v):
                continue
            wv = st.ix.w[v]
            for b in range(k):
                if b == a or v in st.sets[b] or st.W[b] + wv >= st.W[a] - _EPS:
                    continue
                if not st.neighbours_of(v, b):
                    continue
                new_max = max(st.W[a] - wv, st.W[b] + wv)
                key = (new_max, -wv, v, b)
                if best is None or key < best:
                    best = key
        if best is not None:
            _, _, v, b = best
            st.remove(a, v)
            st.add(b, v)
            return True
    return False


def _chain(st: _State) -> bool:
    """Ejection chain from the heaviest set: pass one vertex along sets ``H -> ... -> Z`` (BFS)."""
    k = len(st.sets)
    h = max(range(k), key=lambda i: st.W[i])
    before = st.key()
    # which sets can give a vertex to which: a -> b if a removable vertex of a touches b
    give: dict[tuple[int, int], int] = {}
    for a in range(k):
        for v in st.sets[a]:
            if not st.removable(a, v):
                continue
            for u in st.ix.adj[v]:
                for b in range(k):
                    if b != a and u in st.sets[b] and v not in st.sets[b] and (a, b) not in give:
                        give[(a, b)] = v
    prev = {h: -1}
    queue = [h]
    target = -1
    wmin = float(st.ix.w.min())
    for a in queue:
        for b in range(k):
            if (a, b) in give and b not in prev:
                prev[b] = a
                if st.W[b] + wmin < st.W[h] - _EPS:
                    target = b
                    break
                queue.append(b)
        if target >= 0:
            break
    if target < 0:
        return False
    path = [target]
    while prev[path[-1]] != -1:
        path.append(prev[path[-1]])
    path = path[::-1]  # h ... target
    saved = st.snapshot()
    saved_w = list(st.W)
    saved_art = [set(a) for a in st.art]
    saved_count = st.count.copy()
    ok = True
    for a, b in reversed(list(zip(path[:-1], path[1:]))):
        cands = [v for v in st.sets[a] if st.removable(a, v) and v not in st.sets[b] and st.neighbours_of(v, b)]
        if not cands:
            ok = False
            break
        v = min(cands, key=lambda v: (-st.ix.w[v] if a == h else st.ix.w[v], v))
        st.remove(a, v)
        st.add(b, v)
    if ok and st.key() < before:
        return True
    st.sets, st.W, st.art, st.count = saved, saved_w, saved_art, saved_count
    return False


def _branch(st: _State, i: int, v: int) -> set[int]:
    """``v`` with the parts of set ``i`` that hang from it (cut off from the root, or from the heaviest
    remaining part when unrooted) when ``v`` is removed."""
    s = st.sets[i]
    rest = s - {v}
    adj = st.ix.adj
    parts = []
    seen: set[int] = set()
    for a in rest:
        if a in seen:
            continue
        comp = {a}
        stack = [a]
        seen.add(a)
        while stack:
            x = stack.pop()
            for u in adj[x]:
                if u in rest and u not in seen:
                    seen.add(u)
                    comp.add(u)
                    stack.append(u)
        parts.append(comp)
    root = st.roots[i]
    if root is not None:
        keep = next(p for p in parts if root in p)
    else:
        keep = max(parts, key=lambda p: (float(st.ix.w[list(p)].sum()), -min(p)))
    return s - keep


def _branch_move(st: _State) -> bool:
    """Hand a branch (a cut vertex and what hangs from it) to a set it touches: from the heaviest set
    when that lowers it (or keeps it and removes overlap), from any set when it removes an overlap at
    the cut vertex without raising the heaviest set."""
    k = len(st.sets)
    h = max(range(k), key=lambda i: st.W[i])
    top = st.W[h]
    best = None
    for a in sorted(range(k), key=lambda i: -st.W[i]):
        if len(st.sets[a]) < 2:
            continue
        for v in sorted(st.art[a]):
            if v == st.roots[a] or (a != h and st.count[v] < 2):
                continue
            br = _branch(st, a, v)
            if len(br) == len(st.sets[a]):
                continue
            w_br = float(st.ix.w[list(br)].sum())
            touch = {b for x in br for u in st.ix.adj[x] for b in range(k) if b != a and u in st.sets[b]}
            for b in touch:
                gain_b = float(st.ix.w[list(br - st.sets[b])].sum())
                new_a, new_b = st.W[a] - w_br, st.W[b] + gain_b
                less_overlap = gain_b < w_br - _EPS
                if a == h:
                    ok = max(new_a, new_b) < top - _EPS or (max(new_a, new_b) <= top + _EPS and less_overlap)
                else:
                    ok = less_overlap and new_b <= top + _EPS
                if ok:
                    cand = (max(new_a, new_b) if a == h else top, gain_b - w_br, a, v, b)
                    if best is None or cand < best[:5]:
                        best = (*cand, br)
        if best is not None and best[2] == h:
            break
    if best is None:
        return False
    _, _, a, v, b, br = best
    for x in br:
        st.sets[a].discard(x)
        st.count[x] -= 1
        if x not in st.sets[b]:
            st.sets[b].add(x)
            st.count[x] += 1
    st.W[a] = float(st.ix.w[list(st.sets[a])].sum())
    st.W[b] = float(st.ix.w[list(st.sets[b])].sum())
    st.art[a] = _articulation(st.ix.adj, st.sets[a])
    st.art[b] = _articulation(st.ix.adj, st.sets[b])
    return True


def _dijkstra_from(ix: _Index, s: set[int]) -> tuple[np.ndarray, np.ndarray]:
    """Cheapest cost (weights of the vertices outside ``s`` on the way, the end included) from ``s``."""
    dist = np.full(ix.n, np.inf)
    prev = np.full(ix.n, -1, dtype=np.int64)
    heap = []
    for v in s:
        dist[v] = 0.0
        heap.append((0.0, v))
    heapq.heapify(heap)
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for x in ix.adj[u]:
            nd = d + (0.0 if x in s else float(ix.w[x]))
            if nd < dist[x] - 1e-12:
                dist[x] = nd
                prev[x] = u
                heapq.heappush(heap, (nd, x))
    return dist, prev


def _steal(st: _State) -> bool:
    """A lighter set takes a branch of the heaviest set, reaching it through a cheapest path (which may
    run through other sets: overlap), when that lowers the heaviest weight."""
    k = len(st.sets)
    h = max(range(k), key=lambda i: st.W[i])
    top = st.W[h]
    sh = st.sets[h]
    if len(sh) < 2:
        return False
    branches: dict[frozenset, float] = {}
    for v in sorted(sh):
        if v == st.roots[h]:
            continue
        br = frozenset(_branch(st, h, v)) if v in st.art[h] else frozenset([v])
        if len(br) < len(sh) and br not in branches:
            branches[br] = float(st.ix.w[list(br)].sum())
    best = None
    for b in sorted(range(k), key=lambda i: st.W[i]):
        if b == h or st.W[b] >= top - _EPS:
            continue
        dist, prev = _dijkstra_from(st.ix, st.sets[b])
        for br, w_br in branches.items():
            xs = list(br)
            j = xs[int(np.argmin(dist[xs]))]
            added = float(dist[j]) + float(st.ix.w[[x for x in xs if x != j and x not in st.sets[b]]].sum())
            new_max = max(top - w_br, st.W[b] + added)
            if new_max < top - _EPS:
                cand = (new_max, added, b, min(br))
                if best is None or cand < best[:4]:
                    best = (*cand, br, j, prev)
    if best is None:
        return False
    _, _, b, _, br, j, prev = best
    path = []
    x = int(prev[j])
    while x >= 0 and x not in st.sets[b]:
        path.append(x)
        x = int(prev[x])
    for x in br:
        sh.discard(x)
        st.count[x] -= 1
    for x in set(br) | set(path):
        if x not in st.sets[b]:
            st.sets[b].add(x)
            st.count[x] += 1
    st.W[h] = float(st.ix.w[list(sh)].sum())
    st.W[b] = float(st.ix.w[list(st.sets[b])].sum())
    st.art[h] = _articulation(st.ix.adj, sh)
    st.art[b] = _articulation(st.ix.adj, st.sets[b])
    return True


def _descend(st: _State, rng: np.random.Generator, deadline: float) -> None:
    order = rng.permutation(len(st.sets))
    while time.perf_counter() < deadline:
        if _drop_redundant(st):
            continue
        if _best_move(st, order):
            continue
        if _chain(st):
            continue
        if _branch_move(st):
            continue
        if _steal(st):
            continue
        break


def _kick(st: _State, rng: np.random.Generator, strength: int) -> None:
    """Random boundary moves (any direction), keeping every set connected and rooted."""
    k = len(st.sets)
    for _ in range(strength):
        a = int(rng.integers(k))
        cand = [v for v in sorted(st.sets[a]) if st.removable(a, v)]
        if not cand:
            continue
        v = cand[int(rng.integers(len(cand)))]
        targets = [b for b in range(k) if b != a and v not in st.sets[b] and st.neighbours_of(v, b)]
        if not targets:
            continue
        b = targets[int(rng.integers(len(targets)))]
        st.remove(a, v)
        st.add(b, v)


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
    ix = _Index(graph)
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
        if own.all() and W.max() < best_max - _EPS:
            best, best_max = owner.copy(), float(W.max())
        if own.all() and W.max() - W.min() <= float(ix.w.max()) + _EPS:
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


def _repair_partition(ix: _Index, roots: list[int], owner: np.ndarray) -> list[set]:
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
    except InstanceError:  # not a graph of 4-adjacent mega-cells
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
    ix = _Index(graph)
    paths: dict[tuple[int, int], list] = {}
    cost = np.zeros((k, k))
    for i, r in enumerate(roots):
        for j, part in enumerate(parts):
            if r in part:
                paths[(i, j)] = []
                cost[i, j] = 0.0
                continue
            path = _path_to_uncovered(ix, {ix.id[r]}, np.array([0 if ix.nodes[v] in part else 1 for v in range(ix.n)]))
            path = [ix.nodes[v] for v in (path or [])][:-1]
            paths[(i, j)] = path
            cost[i, j] = sum(float(graph.nodes[v].get("weight", 1.0)) for v in path)
    base = np.array([sum(float(graph.nodes[v].get("weight", 1.0)) for v in p) for p in parts])
    rows, cols = linear_sum_assignment((cost + base[None, :]) ** 2)
    out: list[set] = [set() for _ in range(k)]
    for i, j in zip(rows, cols):
        out[i] = set(parts[j]) | set(paths[(i, j)]) | {roots[i]}
    return out


# -- public entry points -----------------------------------------------------------------------------
def grow_forest(graph: nx.Graph, roots: Sequence[Node | None], *, seed: int | None = 0) -> list[set]:
    """Greedy balanced growth from the roots (``None`` roots: spread seeds); returns vertex sets.

    >>> g = nx.path_graph([(0, j) for j in range(6)])
    >>> [sorted(s) for s in grow_forest(g, [(0, 0), (0, 5)])]
    [[(0, 0), (0, 1), (0, 2)], [(0, 3), (0, 4), (0, 5)]]
    """
    check_request(graph, roots)
    ix = _Index(graph)
    rng = np.random.default_rng(seed)
    r = _spread_roots(ix, len(roots), rng) if roots[0] is None else [ix.id[v] for v in roots]
    return [{ix.nodes[v] for v in s} for s in _grow(ix, r, rng)]


def improve_forest(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set], *, seed: int | None = 0,
                   rounds: int = 200, time_limit: float = 10.0, target: float | None = None,
                   progress: Progress = no_progress) -> tuple[list[set], str | None]:
    """Local search from a cover: descent, then ``rounds`` seeded perturbations each followed by descent.

    Stops early once the heaviest set weighs no more than ``target`` (a lower bound: nothing is left
    to gain).  Returns the best sets found and ``"time"`` if the time cap stopped the search.
    """
    ix = _Index(graph)
    rng = np.random.default_rng(seed)
    r = [None if v is None else ix.id[v] for v in roots]
    start = [{ix.id[v] for v in s} for s in sets]
    deadline = time.perf_counter() + time_limit
    st = _State(ix, r, start)
    _descend(st, rng, deadline)
    best, best_key = st.snapshot(), st.key()
    stopped = None
    strength = max(2, len(roots))
    for done in range(rounds):
        if target is not None and best_key[0] <= target + 1e-9:
            break
        if time.perf_counter() >= deadline:
            stopped = "time"
            break
        progress("local search", done, rounds)
        st = _State(ix, r, best)
        _kick(st, rng, strength + int(rng.integers(2 * strength)))
        _descend(st, rng, deadline)
        if st.key() < best_key:
            best, best_key = st.snapshot(), st.key()
    progress("local search", rounds, rounds)
    return [{ix.nodes[v] for v in s} for s in best], stopped


def forest_cover(graph: nx.Graph, roots: Sequence[Node | None], *, seed: int | None = 0, rounds: int = 200,
                 time_limit: float = 10.0, initial: Sequence[set] | None = None,
                 progress: Progress = no_progress) -> TreeCover:
    """Greedy growth (or ``initial`` sets) improved by the local search, as a :class:`TreeCover`.

    Parameters
    ----------
    graph : networkx.Graph
        Mega-cell graph with node attribute ``weight`` (default 1) and edge attribute ``weight``
        (tree preference).
    roots : sequence
        Robot ``i``'s root node, or all ``None`` for the unrooted cover.
    seed : int
        Tie-breaks and perturbations; the same seed gives the same cover (unless the time cap hits).
    rounds, time_limit : int, float
        Perturbation rounds of the local search, and a cap on its seconds.
    initial : sequence of sets, optional
        Start from these connected vertex sets (for example a split tour) instead of greedy growth.

    >>> g = nx.grid_2d_graph(2, 4)
    >>> c = forest_cover(g, [(0, 0), (1, 3)], rounds=5)
    >>> c.makespan, c.weights
    (4.0, (4.0, 4.0))
    """
    check_request(graph, roots)
    t0 = time.perf_counter()
    if roots[0] is None:
        roots = [None] * len(roots)
    if initial is not None:
        starts = {"given": [set(s) for s in initial]}
        if len(starts["given"]) != len(roots):
            raise InstanceError(f"initial: {len(starts['given'])} sets given for {len(roots)} robots")
    else:
        starts = {"greedy": grow_forest(graph, roots, seed=seed)}
        for name, fn in (("voronoi", voronoi_sets), ("split", split_sets)):
            sets = fn(graph, roots)
            if sets is not None:
                starts[name] = sets
    info: dict = {"initial": {name: max(set_weights(graph, s)) for name, s in starts.items()}}
    w_all = np.array([float(graph.nodes[v].get("weight", 1.0)) for v in graph])
    target = float(w_all.sum()) / len(roots)  # no cover is lighter
    if np.all(w_all == np.round(w_all)):
        target = math.ceil(target - 1e-9)
    best, best_key, stopped = None, None, None
    for j, (name, sets) in enumerate(starts.items()):
        if best_key is not None and best_key[0] <= target + 1e-9:
            break
        left = time_limit - (time.perf_counter() - t0)
        share = left / (len(starts) - j)
        sets, why = improve_forest(graph, roots, sets, seed=seed, rounds=rounds, time_limit=max(0.0, share),
                                   target=target, progress=progress)
        stopped = stopped or why
        w = set_weights(graph, sets)
        key = (round(max(w), 9), round(sum(w), 9), round(sum(x * x for x in w), 6))
        if best_key is None or key < best_key:
            best, best_key, info["start"] = sets, key, name
    info["initial_makespan"] = min(info["initial"].values())
    info["time"] = time.perf_counter() - t0
    return cover_from_sets(graph, roots, best, method="forest", stopped=stopped, info=info)


def prune_sets(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set]) -> list[set]:
    """Drop vertices that another set also covers, heaviest sets first, keeping sets connected and rooted."""
    ix = _Index(graph)
    st = _State(ix, [None if v is None else ix.id[v] for v in roots], [{ix.id[v] for v in s} for s in sets])
    _drop_redundant(st)
    return [{ix.nodes[v] for v in s} for s in st.sets]


# -- from trees to a plan ----------------------------------------------------------------------------
def tree_setup(instance: Instance, variant: str | None, prefer: str | None, seed: int | None,
               rooted: bool | None) -> tuple[str, str, int, Decomposition, list, dict[str, float]]:
    """What both tree methods start from: the options (instance defaults filled in), the decomposition,
    the roots and the timings dict with the decomposition's time."""
    variant = variant or instance.variant
    prefer = prefer or instance.prefer
    seed = instance.seed if seed is None else seed
    t = time.perf_counter()
    decomp = decompose(instance.grid, instance.sensor, variant, prefer, seed)
    timings = {"decompose": time.perf_counter() - t}
    return variant, prefer, seed, decomp, roots_of(instance, decomp, rooted), timings


def roots_of(instance: Instance, decomp: Decomposition, rooted: bool | None) -> list:
    """Root mega-cell per robot (its start's), or ``[None] * k`` for the unrooted cover.

    ``rooted=None`` means rooted exactly when the instance gives start cells.
    """
    k = instance.require_robots()
    if rooted is None:
        rooted = instance.starts is not None
    if not rooted:
        return [None] * k
    if instance.starts is None:
        raise InstanceError("a rooted tree cover needs start cells: give starts in the instance, "
                            "or use rooted=False (each tree chooses its root)")
    roots = []
    for i, s in enumerate(instance.starts):
        m = decomp.mega_of(s)
        if m not in decomp.graph:
            raise InfeasibleError(
                f"start of robot {i} {list(s)} lies in mega-cell {list(m)}, which the {decomp.variant} "
                f"decomposition does not keep (it holds obstacles): move the start or use variant 'improved'")
        roots.append(m)
    return roots


def cover_plan(instance: Instance, decomp: Decomposition, cover: TreeCover, method: str, meta: dict) -> Plan:
    """One closed circumnavigation tour per tree; robot ``i`` joins tree ``i``'s tour at the tour cell
    nearest to its start (by moves), follows it once round and ends where it joined.

    Unrooted covers with start cells give each robot the tree whose tour is nearest (an assignment
    that minimises the total travel).  ``meta`` gains ``trees``, ``patrol`` and ``tours``.
    """
    grid = instance.grid
    tours = [tour_cells(decomp, circumnavigate(t)) for t in cover.trees]
    starts = list(instance.starts) if instance.starts is not None else None
    order = list(range(len(tours)))
    dist = None
    if starts is not None:
        dist = bfs_distances(grid, starts)  # (k, H, W)
        if cover.roots[0] is None and len(tours) > 1:
            from scipy.optimize import linear_sum_assignment

            cost = np.array([[dist[r][c[:, 0], c[:, 1]].min() for c in tours] for r in range(len(starts))])
            cost = np.where(np.isfinite(cost), cost, 1e9)
            _, order = linear_sum_assignment(cost)
            order = [int(j) for j in order]
    paths, cycles, patrol = [], [], []
    for r, j in enumerate(order):
        cells = tours[j]
        if starts is None:
            join, travel = 0, np.asarray(cells[:1])
        else:
            d = dist[r][cells[:, 0], cells[:, 1]]
            join = int(np.argmin(d))
            if not np.isfinite(d[join]):
                raise NoPathError(f"robot {r} at {list(starts[r])} cannot reach its tour")
            travel = np.asarray(astar(grid, starts[r], (int(cells[join, 0]), int(cells[join, 1]))), dtype=np.int64)
        loop = np.roll(cells, -join, axis=0)
        paths.append(np.vstack([travel[:-1], loop, loop[:1]]))
        cycles.append(cells.tolist())
        patrol.append([r, join])
    # one cycle per robot, in robot order
    meta = dict(meta)
    meta["trees"] = [cover.edge_lists()[j] for j in order]
    meta["tree_nodes"] = [[list(v) for v in sorted(cover.trees[j].nodes)] for j in order]
    meta["patrol"] = {"cycles": cycles, "robots": patrol}
    return Plan(kind="coverage", paths=tuple(paths), sensor=instance.sensor, map_shape=grid.shape,
                map_source=grid.source, method=method, meta=meta)


def forest_method(instance: Instance, *, progress: Progress = no_progress, rooted: bool | None = None,
                  variant: str | None = None, prefer: str | None = None, seed: int | None = None,
                  rounds: int = 200, time_limit: float = 10.0) -> Plan:
    """Coverage method ``"forest"``: greedy rooted forest and local search, one closed tour per robot.

    ``rooted`` (default: when the instance gives starts) roots tree ``i`` at robot ``i``'s start
    mega-cell.  ``meta["makespan_mcpp"]`` is the heaviest tree's node weight (MIP-MCPP unit).
    """
    variant, prefer, seed, decomp, roots, timings = tree_setup(instance, variant, prefer, seed, rooted)
    t = time.perf_counter()
    cover = forest_cover(decomp.graph, roots, seed=seed, rounds=rounds, time_limit=time_limit, progress=progress)
    timings["trees"] = time.perf_counter() - t
    k = len(roots)
    meta = {
        "variant": variant, "prefer": prefer, "seed": seed, "rooted": roots[0] is not None,
        "bounds": {"trivial": sum(float(d.get("weight", 1.0)) for _, d in decomp.graph.nodes(data=True)) / k},
        "initial_makespan": cover.info.get("initial_makespan"), "stopped": cover.stopped,
        "tree_weights": list(cover.weights), "makespan_mcpp": cover.makespan, "timings": timings,
    }
    return cover_plan(instance, decomp, cover, "forest", meta)
