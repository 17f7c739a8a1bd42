"""Exact pricing for the configuration LP of rooted tree cover, by dynamic programming over a tree decomposition.

``price(root, prize, room)`` is the largest prize of a connected vertex set that holds ``root`` and weighs
at most ``room`` (whole vertex weights of at least 1), with such a set.  It is the pricing problem of the
configuration LP (:mod:`~sweepopt.coverage.configlp`); its bound is valid only if the pricing is exact, so it
is solved exactly, over a tree decomposition of the mega-cell graph (treewidth 3 on the published mazes,
where the MILP of the same problem takes seconds).

The table of a decomposition node maps a *state* to an array over the weight already forgotten (chosen
vertices below the node and no longer in its bag): ``state`` is the partition of the chosen bag vertices into
classes connected through chosen vertices of the subtree, the value the prize of the forgotten chosen
vertices.  A class that loses its last bag vertex can never reach the root (which lies in the root bag), so
that state is dropped.  The set is recovered by walking the recorded tables back from the best final state.
See ``models/treecover.md`` ("Configuration LP").
"""

from __future__ import annotations

from functools import lru_cache

import networkx as nx
import numpy as np
from networkx.algorithms.approximation import treewidth_min_fill_in

from ..errors import InstanceError, SolverError

__all__ = ["TreeDecompositionPricer", "decomposition_width"]

NEG = -np.inf
_EQ = 1e-9


def decomposition_width(graph: nx.Graph) -> int:
    """The width of the min-fill-in tree decomposition of ``graph`` (an upper bound on its treewidth)."""
    return treewidth_min_fill_in(graph)[0] if graph.number_of_nodes() else 0


def _canon(classes) -> tuple:
    return tuple(sorted(tuple(sorted(c)) for c in classes if c))


# The state transforms below are pure functions of small tuples of ints, called millions of times over a level
# with the same arguments: cached.
@lru_cache(maxsize=1 << 18)
def _joined(key: tuple, v: int, nb: frozenset) -> tuple:
    """The partition ``key`` once ``v`` is chosen: the classes that touch ``nb`` (``v``'s neighbours) merge with it."""
    keep, merged = [], [v]
    for c in key:
        if any(x in nb for x in c):
            merged.extend(c)
        else:
            keep.append(c)
    return _canon(keep + [merged])


@lru_cache(maxsize=1 << 18)
def _key_set(key: tuple) -> frozenset:
    return frozenset(x for c in key for x in c)


@lru_cache(maxsize=1 << 18)
def _merge_parts(k1: tuple, k2: tuple) -> tuple:
    """The union of two partitions of the same chosen set (their classes joined where they meet)."""
    parent: dict = {}

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for key in (k1, k2):
        for c in key:
            for x in c:
                parent.setdefault(x, x)
            r0 = find(c[0])
            for x in c[1:]:
                rx = find(x)
                if rx != r0:
                    parent[rx] = r0
    groups: dict = {}
    for x in parent:
        groups.setdefault(find(x), []).append(x)
    return _canon(groups.values())


@lru_cache(maxsize=1 << 18)
def _dropped(key: tuple, v: int) -> tuple[bool, tuple | None]:
    """The partition ``key`` once ``v`` leaves the bag, and whether ``v`` was chosen: ``(False, key)`` when it
    was not, ``(True, None)`` when ``v``'s class holds nothing else (cut off from the root), else ``(True, key
    without v)``."""
    cls = next((c for c in key if v in c), None)
    if cls is None:
        return False, key
    if len(cls) == 1:
        return True, None
    return True, _canon([c if c is not cls else tuple(x for x in c if x != v) for c in key])


def _shift(a: np.ndarray, s: int) -> np.ndarray:
    if s == 0:
        return a
    out = np.full_like(a, NEG)
    if s < len(a):
        out[s:] = a[:-s]
    return out


def _maxplus(A: np.ndarray, B: np.ndarray, L: int) -> np.ndarray:
    """``C[i, j, c] = max over a + b = c of A[i, a] + B[j, b]`` for ``A`` (p, L) and ``B`` (q, L): a loop over
    the finite weights of the sparser side."""
    ia = np.flatnonzero(np.isfinite(A).any(axis=0))
    ib = np.flatnonzero(np.isfinite(B).any(axis=0))
    if len(ia) > len(ib):
        return _maxplus(B, A, L).transpose(1, 0, 2)
    C = np.full((A.shape[0], B.shape[0], L), NEG)
    if not len(ia) or not len(ib):
        return C
    bmin, bmax = int(ib[0]), int(ib[-1])
    Bs = B[None, :, bmin:bmax + 1]
    for a in ia:
        lo = a + bmin
        if lo >= L:
            break
        hi = min(L, a + bmax + 1)
        np.maximum(C[:, :, lo:hi], A[:, a, None, None] + Bs[:, :, :hi - lo], out=C[:, :, lo:hi])
    return C


def _pareto(arr: np.ndarray) -> np.ndarray:
    """``arr`` with the entries no better than one at a smaller weight dropped (set to ``-inf``): a state that
    has forgotten more weight for no more prize can never do better, so the tables stay exact and sparser."""
    best = np.maximum.accumulate(arr)
    keep = np.empty(len(arr), dtype=bool)
    keep[0] = True
    keep[1:] = arr[1:] > best[:-1]
    return np.where(keep, arr, NEG)


def _pareto_all(tab: dict) -> dict:
    """:func:`_pareto` on every array of a table at once."""
    if not tab:
        return tab
    keys = list(tab)
    M = np.array([tab[k] for k in keys])
    best = np.maximum.accumulate(M, axis=1)
    M[:, 1:] = np.where(M[:, 1:] > best[:, :-1], M[:, 1:], NEG)
    return dict(zip(keys, M))


def _put(out: dict, key: tuple, arr: np.ndarray) -> None:
    out[key] = np.maximum(out[key], arr) if key in out else arr


def _close(a: float, b: float) -> bool:
    return bool(np.isfinite(a)) and abs(a - b) <= _EQ * max(1.0, abs(b))


class TreeDecompositionPricer:
    """Exact prize-collecting connected-set pricing on one graph (vertices are indexed ``0 .. n - 1`` in
    ``nodes`` order; ``idx`` maps a node to its index).

    >>> g = nx.path_graph(5)
    >>> p = TreeDecompositionPricer(g)
    >>> value, chosen = p.price(p.idx[2], [1.0, 0.0, 0.0, 0.0, 5.0], 3)
    >>> value, sorted(chosen)
    (5.0, [2, 3, 4])
    """

    def __init__(self, graph: nx.Graph, weights=None):
        self.nodes = list(graph.nodes)
        self.idx = {v: i for i, v in enumerate(self.nodes)}
        n = self.n = len(self.nodes)
        self.adj: list[set] = [set() for _ in range(n)]
        for u, v in graph.edges:
            a, b = self.idx[u], self.idx[v]
            if a != b:
                self.adj[a].add(b)
                self.adj[b].add(a)
        if weights is None:
            weights = [graph.nodes[v].get("weight", 1.0) for v in self.nodes]
        w = np.asarray(weights, dtype=float)
        if n and (np.any(np.abs(w - np.round(w)) > 1e-9) or np.any(w < 1 - 1e-9)):
            raise InstanceError("tree-decomposition pricing needs whole vertex weights of at least 1")
        self.w = np.round(w).astype(int)
        h = nx.relabel_nodes(graph, self.idx)
        h.remove_edges_from(nx.selfloop_edges(h))
        self.width, td = treewidth_min_fill_in(h)
        self.bags = [frozenset(b) for b in td.nodes]
        bid = {b: i for i, b in enumerate(td.nodes)}
        self.tadj: list[list[int]] = [[] for _ in self.bags]
        for a, b in td.edges:
            self.tadj[bid[a]].append(bid[b])
            self.tadj[bid[b]].append(bid[a])
        self._allowed = None  # set by price() for the length of one call
        self._weights: dict = {}  # state -> weight of its chosen bag vertices
        self.contains: list[list[int]] = [[] for _ in range(n)]
        for i, b in enumerate(self.bags):
            for v in b:
                self.contains[v].append(i)

    def _key_weight(self, key: tuple) -> int:
        sw = self._weights.get(key)
        if sw is None:
            sw = self._weights[key] = int(sum(int(self.w[x]) for c in key for x in c))
        return sw

    # ---------------------------------------------------------------- tables
    def _leaf(self, bag, L: int) -> dict:
        zero = np.full(L, NEG)
        zero[0] = 0.0
        tab = {(): zero}
        for v in sorted(bag):
            tab = self._introduce(tab, v, set(bag))
        return tab

    def _introduce(self, tab: dict, v: int, present: set) -> dict:
        out: dict = {}
        if self._allowed is not None and not self._allowed[v]:  # v may not be chosen: every state leaves it out
            for key, arr in tab.items():
                _put(out, key, arr)
            return out
        nb = frozenset(self.adj[v] & present)
        for key, arr in tab.items():
            _put(out, key, arr)
            _put(out, _joined(key, v, nb), arr)
        return out

    def _forget(self, tab: dict, v: int, pi: np.ndarray) -> dict:
        out: dict = {}
        wv = int(self.w[v])
        for key, arr in tab.items():
            chosen, nk = _dropped(key, v)
            if not chosen:
                _put(out, key, arr)
            elif nk is not None:  # a class that keeps a bag vertex; a lone one is cut off from the root
                _put(out, nk, _shift(arr, wv) + pi[v])
        return _pareto_all(out)

    def _join(self, t1: dict, t2: dict, L: int) -> dict:
        groups1: dict = {}
        groups2: dict = {}
        for key in t1:
            groups1.setdefault(_key_set(key), []).append(key)
        for key in t2:
            groups2.setdefault(_key_set(key), []).append(key)
        out: dict = {}
        for S, ks1 in groups1.items():
            ks2 = groups2.get(S)
            if not ks2:
                continue
            C = _maxplus(np.array([t1[k] for k in ks1]), np.array([t2[k] for k in ks2]), L)
            for i, k1 in enumerate(ks1):
                for j, k2 in enumerate(ks2):
                    _put(out, _merge_parts(k1, k2) if len(S) > 1 else k1, C[i, j])
        return out

    # ---------------------------------------------------------------- pricing
    def price(self, root: int, prize, room: float, trace: bool = True, allowed=None) -> tuple[float, set | None]:
        """The largest ``sum(prize[v])`` over connected sets that hold ``root`` (an index) and weigh at most
        ``room``, and such a set (``None`` without ``trace``, or ``-inf, None`` when even ``root`` is too heavy).

        ``allowed`` (booleans by index) leaves the vertices it marks false out of every set; the caller passes
        the vertices out of reach of ``root`` within ``room``, which no such set can hold anyway, and the tables
        of the bags that hold only those shrink to the empty state."""
        T = int(np.floor(room + 1e-9))
        if T < self.w[root]:
            return NEG, None
        if allowed is not None:
            allowed = np.asarray(allowed, dtype=bool)
            if len(allowed) != self.n or not allowed[root]:
                raise InstanceError("allowed must mark every vertex, the root among the allowed ones")
        self._allowed = allowed
        try:
            return self._price(root, prize, T, trace)
        finally:
            self._allowed = None

    def _price(self, root: int, prize, T: int, trace: bool) -> tuple[float, set | None]:
        L = T + 1
        pi = np.asarray(prize, dtype=float)
        rb = self.contains[root][0]
        order, parent = [rb], {rb: None}
        for x in order:
            for y in self.tadj[x]:
                if y not in parent:
                    parent[y] = x
                    order.append(y)
        children: dict = {x: [] for x in order}
        for x in order[1:]:
            children[parent[x]].append(x)
        final: dict = {}
        steps: dict = {}  # node -> [(kind, child steps, table after)]
        for t in reversed(order):
            bag = self.bags[t]
            hist: list = []
            cur = None
            for c in children[t]:
                tab = final[c]
                chist: list = [("start", c, tab)]
                for v in sorted(self.bags[c] - bag):
                    tab = self._forget(tab, v, pi)
                    chist.append(("forget", v, tab))
                present = set(self.bags[c] & bag)
                for v in sorted(bag - self.bags[c]):
                    present.add(v)
                    tab = self._introduce(tab, v, present)
                    chist.append(("introduce", v, tab))
                if cur is None:
                    cur = tab
                    hist.append(("first", chist, cur))
                else:
                    cur = self._join(cur, tab, L)
                    hist.append(("join", chist, cur))
            if cur is None:
                cur = self._leaf(bag, L)
                hist.append(("leaf", None, cur))
            pruned = _pareto_all(cur)
            for key in list(cur):  # forgotten weight + chosen bag weight <= T
                sw = self._key_weight(key)
                a = pruned[key]
                if sw > 0:
                    a[L - sw:] = NEG
                if sw <= T and np.isfinite(a).any():
                    cur[key] = a
                else:
                    del cur[key]
            final[t] = cur
            steps[t] = hist
        best, arg = NEG, None
        for key, arr in final[rb].items():
            if len(key) != 1 or root not in key[0]:
                continue
            sw = int(sum(self.w[x] for x in key[0]))
            add = float(pi[list(key[0])].sum())
            for c in range(0, L - sw):
                if arr[c] + add > best:
                    best, arg = float(arr[c] + add), (key, c, arr[c])
        if not trace or arg is None:
            return best, None
        chosen = set(arg[0][0])
        stack = [(rb, arg[0], arg[1], arg[2])]  # a stack, not recursion: decompositions can be hundreds deep
        while stack:
            t, key, c, val = stack.pop()
            for chist, k, cc, vv in self._trace_joins(steps[t], key, c, val):
                stack.append(self._trace_child(chist, k, cc, vv, chosen, pi))
        return best, chosen

    # ---------------------------------------------------------------- traceback
    @staticmethod
    def _trace_joins(hist, key, c, val) -> list:
        """Walk a node's joins back from state ``key`` at weight ``c`` and value ``val``: what each child's walk
        up to the node (its steps, state, weight and value) contributed."""
        todo: list = []
        for pos in range(len(hist) - 1, -1, -1):
            kind, chist, _tab = hist[pos]
            if kind == "leaf":
                return todo
            if kind == "first":
                todo.append((chist, key, c, val))
                break
            prev, ctab = hist[pos - 1][2], chist[-1][2]
            S = _key_set(key)
            found = None
            for k1, a1 in prev.items():
                if _key_set(k1) != S:
                    continue
                for k2, a2 in ctab.items():
                    if _key_set(k2) != S or _merge_parts(k1, k2) != key:
                        continue
                    c1 = next((c1 for c1 in range(c + 1) if _close(a1[c1] + a2[c - c1], val)), None)
                    if c1 is not None:
                        found = (k1, c1, a1[c1], k2, c - c1, a2[c - c1])
                        break
                if found:
                    break
            if found is None:  # pragma: no cover - a table inconsistent with its own maximum
                raise SolverError("tree-decomposition traceback failed at a join")
            key, c, val = found[0], found[1], found[2]
            todo.append((chist, found[3], found[4], found[5]))
        return todo

    def _trace_child(self, chist, key, c, val, chosen, pi) -> tuple:
        """Walk a child's forgets and introduces back, adding the forgotten chosen vertices to ``chosen``; the
        child node and its state, weight and value where the walk started."""
        for pos in range(len(chist) - 1, 0, -1):
            kind, v, _tab = chist[pos]
            prev = chist[pos - 1][2]
            S = _key_set(key)
            if kind == "introduce":
                if v not in S:
                    continue
                nb = frozenset(self.adj[v] & (S | self._present_after(chist, pos)))
                found = next((k1 for k1, a1 in prev.items()
                              if _key_set(k1) == S - {v} and _close(a1[c], val) and _joined(k1, v, nb) == key), None)
                if found is None:  # pragma: no cover
                    raise SolverError("tree-decomposition traceback failed at an introduce")
                key = found
                continue
            wv = int(self.w[v])
            if key in prev and _close(prev[key][c], val):
                continue  # v was not chosen
            found = None
            if c >= wv:
                for k1, a1 in prev.items():
                    if _key_set(k1) != S | {v}:
                        continue
                    cls = next(cl for cl in k1 if v in cl)
                    if len(cls) == 1:
                        continue
                    nk = _canon([cl if cl is not cls else tuple(x for x in cl if x != v) for cl in k1])
                    if nk == key and _close(a1[c - wv] + pi[v], val):
                        found = (k1, c - wv, a1[c - wv])
                        break
            if found is None:  # pragma: no cover
                raise SolverError("tree-decomposition traceback failed at a forget")
            key, c, val = found
            chosen.add(v)
        return chist[0][1], key, c, val

    def _present_after(self, chist, pos) -> set:
        """The bag vertices present after step ``pos`` of a child's walk up to its parent."""
        present = set(self.bags[chist[0][1]])
        for p in range(1, pos + 1):
            kind, v, _ = chist[p]
            if kind == "forget":
                present.discard(v)
            else:
                present.add(v)
        return present
