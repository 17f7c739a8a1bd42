"""Exact pricing for the configuration LP of rooted min-max tree cover, by DP over a tree decomposition.

price(pi) = max over connected X with r in X and w(X) <= T (integer weights) of sum_{v in X} pi_v,
plus an optimal X (traceback).

Table of a TD node t: dict key -> np.array (len T+1).  key = canonical partition of the chosen bag
vertices into classes connected through chosen vertices of the subtree.  Value index c = weight of the
chosen vertices already forgotten (below t, not in B_t); value = their prize.  A class that loses its
last bag vertex at a forget is closed: it cannot reach r (r lies in the root bag), so the state is dropped.
"""
from __future__ import annotations

import networkx as nx
import numpy as np
from networkx.algorithms.approximation import treewidth_min_fill_in

NEG = -np.inf


def canon(classes):
    return tuple(sorted(tuple(sorted(c)) for c in classes if c))


def joined(key, v, nb):
    """The partition ``key`` once ``v`` is chosen: the classes that touch ``nb`` (v's chosen neighbours)
    merge with it, the others stay."""
    keep, merged = [], [v]
    for c in key:
        if any(x in nb for x in c):
            merged.extend(c)
        else:
            keep.append(c)
    return canon(keep + [merged])


def key_set(key):
    s = []
    for c in key:
        s.extend(c)
    return frozenset(s)


def merge_parts(k1, k2):
    """Union of two partitions over the same chosen set (union-find)."""
    parent = {}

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
    groups = {}
    for x in parent:
        groups.setdefault(find(x), []).append(x)
    return canon(groups.values())


def shift(a, s):
    if s == 0:
        return a
    out = np.full_like(a, NEG)
    if s < len(a):
        out[s:] = a[:-s]
    return out


def maxplus(A, B, L):
    """A (p,L), B (q,L) -> C (p,q,L): C[i,j,c] = max_{a+b=c} A[i,a]+B[j,b]."""
    p, q = A.shape[0], B.shape[0]
    C = np.full((p, q, L), NEG)
    ia = np.nonzero(np.isfinite(A).any(axis=0))[0]
    ib = np.nonzero(np.isfinite(B).any(axis=0))[0]
    if not len(ia) or not len(ib):
        return C
    bmin, bmax = int(ib[0]), int(ib[-1])
    for a in ia:
        lo = a + bmin
        if lo >= L:
            break
        hi = min(L, a + bmax + 1)
        np.maximum(C[:, :, lo:hi], A[:, a, None, None] + B[None, :, bmin:hi - a], out=C[:, :, lo:hi])
    return C


class TDPricer:
    def __init__(self, graph: nx.Graph, weights=None):
        self.nodes = list(graph.nodes)
        self.idx = {v: i for i, v in enumerate(self.nodes)}
        n = self.n = len(self.nodes)
        self.adj = [set() for _ in range(n)]
        for u, v in graph.edges:
            a, b = self.idx[u], self.idx[v]
            self.adj[a].add(b)
            self.adj[b].add(a)
        if weights is None:
            weights = [graph.nodes[v].get("weight", 1.0) for v in self.nodes]
        w = np.asarray(weights, dtype=float)
        assert np.all(np.abs(w - np.round(w)) < 1e-9) and np.all(w >= 1), "integer weights >= 1 only"
        self.w = np.round(w).astype(int)
        h = nx.relabel_nodes(graph, self.idx)
        self.width, td = treewidth_min_fill_in(h)
        self.bags = [frozenset(b) for b in td.nodes]
        bid = {b: i for i, b in enumerate(td.nodes)}
        self.tadj = [[] for _ in self.bags]
        for a, b in td.edges:
            self.tadj[bid[a]].append(bid[b])
            self.tadj[bid[b]].append(bid[a])
        if len(self.bags) == 1:
            pass
        self.contains = [[] for _ in range(n)]
        for i, b in enumerate(self.bags):
            for v in b:
                self.contains[v].append(i)

    # ---------------------------------------------------------------- tables
    def _leaf(self, bag, L):
        bag = sorted(bag)
        tab = {(): self._zero(L)}
        for v in bag:
            tab = self._introduce(tab, v, set(bag))
        return tab

    def _zero(self, L):
        a = np.full(L, NEG)
        a[0] = 0.0
        return a

    def _introduce(self, tab, v, newbag):
        out = {}
        nb = self.adj[v] & newbag
        for key, arr in tab.items():
            self._put(out, key, arr)
            self._put(out, joined(key, v, nb), arr)
        return out

    def _forget(self, tab, v, pi):
        out = {}
        wv = int(self.w[v])
        for key, arr in tab.items():
            cls = None
            for c in key:
                if v in c:
                    cls = c
                    break
            if cls is None:
                self._put(out, key, arr)
            elif len(cls) == 1:
                continue
            else:
                nk = canon([c if c is not cls else tuple(x for x in c if x != v) for c in key])
                self._put(out, nk, shift(arr, wv) + pi[v])
        return out

    @staticmethod
    def _put(out, key, arr):
        if key in out:
            out[key] = np.maximum(out[key], arr)
        else:
            out[key] = arr

    def _join(self, t1, t2, L):
        groups1, groups2 = {}, {}
        for key in t1:
            groups1.setdefault(key_set(key), []).append(key)
        for key in t2:
            groups2.setdefault(key_set(key), []).append(key)
        out = {}
        for S, ks1 in groups1.items():
            ks2 = groups2.get(S)
            if not ks2:
                continue
            A = np.array([t1[k] for k in ks1])
            B = np.array([t2[k] for k in ks2])
            C = maxplus(A, B, L)
            for i, k1 in enumerate(ks1):
                for j, k2 in enumerate(ks2):
                    self._put(out, merge_parts(k1, k2) if len(S) > 1 else k1, C[i, j])
        return out

    # ---------------------------------------------------------------- pricing
    def price(self, root, pi, T, trace=True):
        """Max prize of a connected set holding ``root`` (vertex index) of weight <= T; and the set."""
        T = int(np.floor(T + 1e-9))
        L = T + 1
        pi = np.asarray(pi, dtype=float)
        rb = self.contains[root][0]
        order, parent = [rb], {rb: None}
        for x in order:
            for y in self.tadj[x]:
                if y not in parent:
                    parent[y] = x
                    order.append(y)
        children = {x: [] for x in order}
        for x in order[1:]:
            children[parent[x]].append(x)
        final = {}
        steps = {}  # node -> list of (kind, data, table-after)
        for t in reversed(order):
            bag = self.bags[t]
            hist = []
            cur = None
            for c in children[t]:
                tab = final[c]
                chist = [("start", c, tab)]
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
            # prune counts: forgotten weight + chosen bag weight <= T
            for key in list(cur):
                sw = int(sum(self.w[x] for x in key_set(key)))
                if sw > T:
                    del cur[key]
                elif sw > 0 and np.isfinite(cur[key][L - sw:]).any():
                    a = cur[key].copy()
                    a[L - sw:] = NEG
                    cur[key] = a
                    if not np.isfinite(cur[key]).any():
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
                    best, arg = arr[c] + add, (key, c, arr[c])
        if not trace:
            return best, None
        chosen = set(arg[0][0])
        self._trace(rb, arg[0], arg[1], arg[2], steps, children, chosen, pi, L)
        return best, chosen

    # ---------------------------------------------------------------- traceback
    def _trace(self, t, key, c, val, steps, children, chosen, pi, L):
        hist = steps[t]
        # walk back through joins
        todo = []
        for pos in range(len(hist) - 1, -1, -1):
            kind, chist, tab = hist[pos]
            if kind == "leaf":
                assert c == 0
                return
            if kind == "first":
                todo.append((chist, key, c, val))
                break
            prev = hist[pos - 1][2]
            ctab = chist[-1][2]
            S = key_set(key)
            found = None
            for k1, a1 in prev.items():
                if key_set(k1) != S:
                    continue
                for k2, a2 in ctab.items():
                    if key_set(k2) != S or merge_parts(k1, k2) != key:
                        continue
                    for c1 in range(c + 1):
                        v = a1[c1] + a2[c - c1]
                        if np.isfinite(v) and abs(v - val) <= 1e-9 * max(1.0, abs(val)):
                            found = (k1, c1, a1[c1], k2, c - c1, a2[c - c1])
                            break
                    if found:
                        break
                if found:
                    break
            assert found is not None, "join trace failed"
            key, c, val = found[0], found[1], found[2]
            todo.append((chist, found[3], found[4], found[5]))
        for chist, k, cc, vv in todo:
            self._trace_child(chist, k, cc, vv, steps, children, chosen, pi, L)

    def _trace_child(self, chist, key, c, val, steps, children, chosen, pi, L):
        for pos in range(len(chist) - 1, 0, -1):
            kind, v, tab = chist[pos]
            prev = chist[pos - 1][2]
            if kind == "introduce":
                S = key_set(key)
                if v not in S:
                    assert key in prev and abs(prev[key][c] - val) <= 1e-9 * max(1, abs(val))
                    continue
                found = None
                for k1, a1 in prev.items():
                    if key_set(k1) != S - {v}:
                        continue
                    if abs(a1[c] - val) > 1e-9 * max(1, abs(val)):
                        continue
                    # does introducing v into k1 give key?
                    nb = self.adj[v] & (S | set(self._present_after(chist, pos)))
                    if joined(k1, v, nb) == key:
                        found = k1
                        break
                assert found is not None, "introduce trace failed"
                key = found
            else:  # forget
                wv = int(self.w[v])
                found = None
                if key in prev and abs(prev[key][c] - val) <= 1e-9 * max(1, abs(val)):
                    found = (key, c, val, False)
                if found is None and c >= wv:
                    S = key_set(key)
                    for k1, a1 in prev.items():
                        if key_set(k1) != S | {v}:
                            continue
                        cls = [cl for cl in k1 if v in cl][0]
                        if len(cls) == 1:
                            continue
                        nk = canon([cl if cl is not cls else tuple(x for x in cl if x != v) for cl in k1])
                        if nk != key:
                            continue
                        vv = a1[c - wv] + pi[v]
                        if np.isfinite(vv) and abs(vv - val) <= 1e-9 * max(1, abs(val)):
                            found = (k1, c - wv, a1[c - wv], True)
                            break
                assert found is not None, "forget trace failed"
                key, c, val, took = found
                if took:
                    chosen.add(v)
        child = chist[0][1]
        self._trace(child, key, c, val, steps, children, chosen, pi, L)

    def _present_after(self, chist, pos):
        # bag vertices present after step pos: child's bag minus forgotten, plus introduced up to pos
        child = chist[0][1]
        present = set(self.bags[child])
        for p in range(1, pos + 1):
            kind, v, _ = chist[p]
            if kind == "forget":
                present.discard(v)
            else:
                present.add(v)
        return present
