"""Local search over tree covers: a descent on ``(max W, sum W, sum W^2)`` and seeded perturbations.

:func:`improve_forest` drops a vertex another set also covers; moves a boundary vertex to a lighter
neighbouring set (``W_B + w_v < W_A``); runs ejection chains that pass one vertex along a path of sets
from the heaviest set to a light one; branch moves that hand a cut vertex of a set with everything
hanging from it to a set it touches (this resolves overlaps where both sets need the shared vertex);
steals, where a lighter set takes a branch of the heaviest set through a cheapest connecting path,
overlapping others on the way.  Then seeded perturbations, each followed by the descent, keeping the
best cover, until the rounds are done or the trivial bound ``W / k`` is met.  Every move keeps each set
connected (a vertex leaves a set only when it is not an articulation point of it) and its root.

:func:`forest_cover` improves each initial cover of :mod:`~sweepopt.coverage.initial` and keeps the best.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Sequence

import networkx as nx
import numpy as np

from ..errors import InstanceError
from ..progress import Progress, no_progress
from .bounds import trivial_bound
from .initial import grow_forest, split_sets, voronoi_sets
from .trees import EPS, Index, Node, TreeCover, articulation, check_request, cover_from_sets, cover_key, set_weights

__all__ = ["improve_forest", "forest_cover", "prune_sets"]


# -- local search ------------------------------------------------------------------------------------
class _State:
    """Sets, their weights, cover counts and articulation points, updated move by move."""

    def __init__(self, ix: Index, roots: list[int | None], sets: list[set[int]]) -> None:
        self.ix = ix
        self.roots = roots
        self.sets = [set(s) for s in sets]
        self.W = [float(ix.w[list(s)].sum()) for s in self.sets]
        self.count = np.zeros(ix.n, dtype=np.int64)
        for s in self.sets:
            self.count[list(s)] += 1
        self.art = [articulation(ix.adj, s) for s in self.sets]

    def key(self) -> tuple[float, float, float]:
        return cover_key(self.W)

    def removable(self, i: int, v: int) -> bool:
        s = self.sets[i]
        return v in s and len(s) > 1 and v != self.roots[i] and v not in self.art[i]

    def remove(self, i: int, v: int) -> None:
        self.sets[i].discard(v)
        self.W[i] -= self.ix.w[v]
        self.count[v] -= 1
        self.art[i] = articulation(self.ix.adj, self.sets[i])

    def add(self, i: int, v: int) -> None:
        self.sets[i].add(v)
        self.W[i] += self.ix.w[v]
        self.count[v] += 1
        self.art[i] = articulation(self.ix.adj, self.sets[i])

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
                if b == a or v in st.sets[b] or st.W[b] + wv >= st.W[a] - EPS:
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
                if st.W[b] + wmin < st.W[h] - EPS:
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
                less_overlap = gain_b < w_br - EPS
                if a == h:
                    ok = max(new_a, new_b) < top - EPS or (max(new_a, new_b) <= top + EPS and less_overlap)
                else:
                    ok = less_overlap and new_b <= top + EPS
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
    st.art[a] = articulation(st.ix.adj, st.sets[a])
    st.art[b] = articulation(st.ix.adj, st.sets[b])
    return True


def _dijkstra_from(ix: Index, s: set[int]) -> tuple[np.ndarray, np.ndarray]:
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
        if b == h or st.W[b] >= top - EPS:
            continue
        dist, prev = _dijkstra_from(st.ix, st.sets[b])
        for br, w_br in branches.items():
            xs = list(br)
            j = xs[int(np.argmin(dist[xs]))]
            added = float(dist[j]) + float(st.ix.w[[x for x in xs if x != j and x not in st.sets[b]]].sum())
            new_max = max(top - w_br, st.W[b] + added)
            if new_max < top - EPS:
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
    st.art[h] = articulation(st.ix.adj, sh)
    st.art[b] = articulation(st.ix.adj, st.sets[b])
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


def improve_forest(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set], *, seed: int | None = 0,
                   rounds: int = 200, time_limit: float = 10.0, target: float | None = None,
                   progress: Progress = no_progress) -> tuple[list[set], str | None]:
    """Local search from a cover: descent, then ``rounds`` seeded perturbations each followed by descent.

    Stops early once the heaviest set weighs no more than ``target`` (a lower bound: nothing is left
    to gain).  Returns the best sets found and ``"time"`` if the time cap stopped the search.
    """
    ix = Index(graph)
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
        if "split" in starts:  # split_sets needs a connected graph: it gave a start, so it is
            # the tour of a spanning tree that ignores the edge preferences: another start, often a better one
            # on weighted maps (terrain_large_1 k = 4: 409.9 after 8 s against 414.6 from the preferred tree)
            plain = nx.minimum_spanning_tree(nx.Graph(graph.edges()), algorithm="prim")
            sets = split_sets(graph, roots, tree=plain)
            if sets is not None and sets != starts["split"]:
                starts["split-plain"] = sets
    info: dict = {"initial": {name: max(set_weights(graph, s)) for name, s in starts.items()}}
    target = trivial_bound(graph, len(roots), integral=True)  # no cover is lighter
    best, best_key, stopped = None, None, None
    for j, (name, sets) in enumerate(starts.items()):
        if best_key is not None and best_key[0] <= target + 1e-9:
            break
        left = time_limit - (time.perf_counter() - t0)
        share = left / (len(starts) - j)
        sets, why = improve_forest(graph, roots, sets, seed=seed, rounds=rounds, time_limit=max(0.0, share),
                                   target=target, progress=progress)
        stopped = stopped or why
        key = cover_key(set_weights(graph, sets))
        if best_key is None or key < best_key:
            best, best_key, info["start"] = sets, key, name
    info["initial_makespan"] = min(info["initial"].values())
    info["time"] = time.perf_counter() - t0
    return cover_from_sets(graph, roots, best, method="forest", stopped=stopped, info=info)


def prune_sets(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set]) -> list[set]:
    """Drop vertices that another set also covers, heaviest sets first, keeping sets connected and rooted."""
    ix = Index(graph)
    st = _State(ix, [None if v is None else ix.id[v] for v in roots], [{ix.id[v] for v in s} for s in sets])
    _drop_redundant(st)
    return [{ix.nodes[v] for v in s} for s in st.sets]


