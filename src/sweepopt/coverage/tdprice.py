"""Exact pricing for the configuration LP of rooted tree cover, by dynamic programming over a tree decomposition.

``price(root, prize, room)`` is the largest prize of a connected vertex set that holds ``root`` and weighs at
most ``room`` (whole vertex weights of at least 1), with such a set.  It is the pricing problem of the
configuration LP (:mod:`~sweepopt.coverage.configlp`); its bound is valid only if the pricing is exact, so it is
solved exactly, over a tree decomposition of the mega-cell graph (treewidth 3 on the published mazes, where the
MILP of the same problem takes seconds).

The table of a decomposition node (a *bag*) holds, per *state*, an array over the weight already forgotten
(chosen vertices below the bag and no longer in it): the state is the partition of the chosen bag vertices into
classes connected through chosen vertices of the subtree, the value the prize of the forgotten chosen vertices.
A class that loses its last bag vertex can never reach the root (which lies in the root bag), so that state is
dropped.  The set is recovered by walking the tables back from the best final state.

Everything that depends on the graph alone is worked out once, in Python, when the pricer is built: each bag's
states (every partition of every subset of the bag), and for each edge of the decomposition, in both
directions, the *chain* from a child's states to its parent's (the child's vertices the parent lacks forgotten,
the parent's the child lacks introduced, chosen or not), and for each bag the pairs of states a join combines.
A pricing call runs those tables through compiled loops (numba): 20-30 times faster than the dictionaries of
states this module used before, on maze_large's 553 mega-cells (``benchmarks/bench_pricing.py``).
See ``models/treecover.md`` ("Configuration LP").
"""

from __future__ import annotations

import itertools
from functools import lru_cache

import networkx as nx
import numpy as np
from networkx.algorithms.approximation import treewidth_min_fill_in
from numba import njit

from ..errors import InstanceError, SolverError

__all__ = ["TreeDecompositionPricer", "decomposition_width"]

NEG = -np.inf
#: most entries (states x weights) of the tables of one pricing call: 8 bytes each (maze_large: about 0.7 million)
MAX_TABLE_ENTRIES = 30_000_000


def decomposition_width(graph: nx.Graph) -> int:
    """The width of the min-fill-in tree decomposition of ``graph`` (an upper bound on its treewidth)."""
    return treewidth_min_fill_in(graph)[0] if graph.number_of_nodes() else 0


# ---------------------------------------------------------------------------- states (built once, in Python)
def _canon(classes) -> tuple:
    return tuple(sorted(tuple(sorted(c)) for c in classes if c))


def _partitions(items: tuple):
    """Every partition of ``items`` into classes."""
    if not items:
        yield []
        return
    first, rest = items[0], items[1:]
    for part in _partitions(rest):
        for i in range(len(part)):
            yield part[:i] + [(first,) + part[i]] + part[i + 1:]
        yield [(first,)] + part


@lru_cache(maxsize=1 << 16)
def _states(bag: tuple) -> tuple:
    """Every state of a bag (sorted vertices): the partitions of its subsets, canonical."""
    out = []
    for size in range(len(bag) + 1):
        for sub in itertools.combinations(bag, size):
            out.extend(_canon(p) for p in _partitions(sub))
    return tuple(out)


def _joined(key: tuple, v: int, nb) -> tuple:
    """The partition ``key`` once ``v`` is chosen: the classes that touch ``nb`` (``v``'s neighbours) merge with it."""
    keep, merged = [], [v]
    for c in key:
        if any(x in nb for x in c):
            merged.extend(c)
        else:
            keep.append(c)
    return _canon(keep + [merged])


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


# ---------------------------------------------------------------------------- compiled loops
@njit(cache=True)
def _forgotten_prize(e_fv, e, pi):
    """The prize of the chosen vertices chain entry ``e`` forgets."""
    add = 0.0
    for q in range(e_fv.shape[1]):
        v = e_fv[e, q]
        if v < 0:
            break
        add += pi[v]
    return add


@njit(cache=True)
def _run_chain(src_tab, out, e0, e1, e_src, e_tgt, e_shift, e_fv, pi, valid, base, row_any):
    """``out[tgt] = max(out[tgt], src_tab[src] shifted by the forgotten weight + their prize)`` over the chain's
    entries ``e0 .. e1``; targets whose chosen vertices are not all allowed stay empty."""
    L = out.shape[1]
    for e in range(e0, e1):
        s = e_src[e]
        t = e_tgt[e]
        if not row_any[s] or not valid[base + t]:
            continue
        add = _forgotten_prize(e_fv, e, pi)
        sh = e_shift[e]
        for x in range(L - sh):
            a = src_tab[s, x]
            if a > -np.inf:
                a += add
                if a > out[t, x + sh]:
                    out[t, x + sh] = a


@njit(cache=True)
def _run_join(A, B, out, p0, p1, j_i, j_j, j_m):
    """``out[m] = max(out[m], A[i] (max, +) B[j])`` over the bag's pairs ``p0 .. p1``."""
    L = out.shape[1]
    for p in range(p0, p1):
        i = j_i[p]
        j = j_j[p]
        m = j_m[p]
        for a in range(L):
            x = A[i, a]
            if x == -np.inf:
                continue
            for b in range(L - a):
                y = B[j, b]
                if y > -np.inf and x + y > out[m, a + b]:
                    out[m, a + b] = x + y


@njit(cache=True)
def _finish(tab, r0, r1, st_w, g0, T, row_any):
    """A bag's table done: the entries no better than one at a smaller weight dropped (a state that has
    forgotten more weight for no more prize never does better), and those whose forgotten plus chosen bag weight
    is over ``T``."""
    L = tab.shape[1]
    for r in range(r0, r1):
        sw = st_w[g0 + r - r0]
        best = -np.inf
        anyf = False
        for x in range(L):
            a = tab[r, x]
            if x + sw > T or a <= best:
                tab[r, x] = -np.inf
            else:
                best = a
                anyf = True
        row_any[g0 + r - r0] = anyf


@njit(cache=True)
def _dp(T, pi, allowed, st_w, st_mem, bag_off, bag_cnt, order, ch_ptr, ch_node, ch_edge, cum_row,
        e_ptr, e_src, e_tgt, e_shift, e_fv, j_ptr, j_i, j_j, j_m, lf_ptr, lf_st, tab, scratch, row_any):
    """Every bag's table, children before parents (``order``); ``tab`` holds each bag's final table at its
    state rows and, for a bag of three or more children, its joins but the last at ``cum_row``."""
    L = T + 1
    ns = st_w.shape[0]
    valid = np.ones(ns, dtype=np.bool_)
    for g in range(ns):
        for q in range(st_mem.shape[1]):
            v = st_mem[g, q]
            if v < 0:
                break
            if not allowed[v]:
                valid[g] = False
                break
    for t in order:
        g0 = bag_off[t]
        n_t = bag_cnt[t]
        fin = tab[g0:g0 + n_t]
        fin[:, :] = -np.inf
        m = ch_ptr[t + 1] - ch_ptr[t]
        if m == 0:
            for q in range(lf_ptr[t], lf_ptr[t + 1]):
                s = lf_st[q]
                if valid[g0 + s]:
                    fin[s, 0] = 0.0
        elif m == 1:
            c = ch_node[ch_ptr[t]]
            e = ch_edge[ch_ptr[t]]
            c0 = bag_off[c]
            _run_chain(tab[c0:c0 + bag_cnt[c]], fin, e_ptr[e], e_ptr[e + 1], e_src, e_tgt, e_shift, e_fv, pi,
                       valid, g0, row_any[c0:c0 + bag_cnt[c]])
        else:
            cur = scratch[0, :n_t]
            cur[:, :] = -np.inf
            c = ch_node[ch_ptr[t]]
            e = ch_edge[ch_ptr[t]]
            c0 = bag_off[c]
            _run_chain(tab[c0:c0 + bag_cnt[c]], cur, e_ptr[e], e_ptr[e + 1], e_src, e_tgt, e_shift, e_fv, pi,
                       valid, g0, row_any[c0:c0 + bag_cnt[c]])
            for k in range(1, m):
                nxt = scratch[1, :n_t]
                nxt[:, :] = -np.inf
                c = ch_node[ch_ptr[t] + k]
                e = ch_edge[ch_ptr[t] + k]
                c0 = bag_off[c]
                _run_chain(tab[c0:c0 + bag_cnt[c]], nxt, e_ptr[e], e_ptr[e + 1], e_src, e_tgt, e_shift, e_fv,
                           pi, valid, g0, row_any[c0:c0 + bag_cnt[c]])
                if k == m - 1:
                    res = fin
                else:
                    r = cum_row[ch_ptr[t] + k]
                    res = tab[r:r + n_t]
                    res[:, :] = -np.inf
                _run_join(cur, nxt, res, j_ptr[t], j_ptr[t + 1], j_i, j_j, j_m)
                if k < m - 1:
                    cur[:, :] = res
        _finish(tab, g0, g0 + n_t, st_w, g0, T, row_any)


@njit(cache=True)
def _close(a, b):
    return a > -np.inf and abs(a - b) <= 1e-9 * max(1.0, abs(b))


@njit(cache=True)
def _trace_chain(tab, g0, e0, e1, e_src, e_tgt, e_shift, e_fv, pi, s, x, val, chosen):
    """The child state behind state ``s`` at forgotten weight ``x`` and value ``val`` of a chain, the child's
    forgotten chosen vertices marked in ``chosen``: ``(state, weight, value)``, state -1 when none is."""
    for q in range(e0, e1):
        sh = e_shift[q]
        if e_tgt[q] != s or x < sh:
            continue
        a = tab[g0 + e_src[q], x - sh]
        if a == -np.inf:
            continue
        add = _forgotten_prize(e_fv, q, pi)
        if _close(a + add, val):
            for r in range(e_fv.shape[1]):
                v = e_fv[q, r]
                if v < 0:
                    break
                chosen[v] = True
            return e_src[q], x - sh, a
    return -1, 0, 0.0


@njit(cache=True)
def _trace(rb, s0, x0, v0, pi, tab, scratch, bag_off, ch_ptr, ch_node, ch_edge, cum_row, e_ptr, e_src, e_tgt,
           e_shift, e_fv, j_ptr, j_i, j_j, j_m, chosen):
    """Walk the tables back from the root bag's best state (``s0`` at weight ``x0``, value ``v0``), marking the
    chosen vertices; False if a step finds no predecessor.  A join's chains are computed again (only the joins
    of three or more children are kept): every target state, since the pairs looked at share the chosen set
    of a state the walk reached, which is allowed."""
    nb = bag_off.shape[0]
    st_t = np.empty(nb + 1, dtype=np.int64)
    st_s = np.empty(nb + 1, dtype=np.int64)
    st_x = np.empty(nb + 1, dtype=np.int64)
    st_v = np.empty(nb + 1)
    st_t[0], st_s[0], st_x[0], st_v[0] = rb, s0, x0, v0
    ok = np.ones(tab.shape[0], dtype=np.bool_)  # the chains again: every state, every row (their values only)
    sp = 1
    while sp > 0:
        sp -= 1
        t, s, x, val = st_t[sp], st_s[sp], st_x[sp], st_v[sp]
        m = ch_ptr[t + 1] - ch_ptr[t]
        if m == 0:
            continue
        base = bag_off[t]
        for k in range(m - 1, 0, -1):  # joins, the last first
            A = scratch[0]
            B = scratch[1]
            c0, e0 = ch_node[ch_ptr[t]], ch_edge[ch_ptr[t]]
            ck, ek = ch_node[ch_ptr[t] + k], ch_edge[ch_ptr[t] + k]
            B[:, :] = -np.inf
            _run_chain(tab[bag_off[ck]:], B, e_ptr[ek], e_ptr[ek + 1], e_src, e_tgt, e_shift, e_fv, pi, ok, base,
                       ok)
            if k - 1 == 0:
                A[:, :] = -np.inf
                _run_chain(tab[bag_off[c0]:], A, e_ptr[e0], e_ptr[e0 + 1], e_src, e_tgt, e_shift, e_fv, pi, ok,
                           base, ok)
            found = False
            fi, fx, fa, fj, fb = 0, 0, 0.0, 0, 0.0
            for p in range(j_ptr[t], j_ptr[t + 1]):
                if j_m[p] != s:
                    continue
                i, j = j_i[p], j_j[p]
                for x1 in range(x + 1):
                    a = A[i, x1] if k - 1 == 0 else tab[cum_row[ch_ptr[t] + k - 1] + i, x1]
                    b = B[j, x - x1]
                    if a > -np.inf and b > -np.inf and _close(a + b, val):
                        found = True
                        fi, fx, fa, fj, fb = i, x1, a, j, b
                        break
                if found:
                    break
            if not found:
                return False
            cs, cx, cv = _trace_chain(tab, bag_off[ck], e_ptr[ek], e_ptr[ek + 1], e_src, e_tgt, e_shift, e_fv, pi,
                                      fj, x - fx, fb, chosen)
            if cs < 0:
                return False
            st_t[sp], st_s[sp], st_x[sp], st_v[sp] = ck, cs, cx, cv
            sp += 1
            s, x, val = fi, fx, fa
        c0, e0 = ch_node[ch_ptr[t]], ch_edge[ch_ptr[t]]
        cs, cx, cv = _trace_chain(tab, bag_off[c0], e_ptr[e0], e_ptr[e0 + 1], e_src, e_tgt, e_shift, e_fv, pi,
                                  s, x, val, chosen)
        if cs < 0:
            return False
        st_t[sp], st_s[sp], st_x[sp], st_v[sp] = c0, cs, cx, cv
        sp += 1
    return True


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
        self.w = np.round(w).astype(np.int64)
        h = nx.relabel_nodes(graph, self.idx)
        h.remove_edges_from(nx.selfloop_edges(h))
        self.width, td = treewidth_min_fill_in(h)
        self.bags = [frozenset(b) for b in td.nodes]
        bid = {b: i for i, b in enumerate(td.nodes)}
        self.tadj: list[list[int]] = [[] for _ in self.bags]
        for a, b in td.edges:
            self.tadj[bid[a]].append(bid[b])
            self.tadj[bid[b]].append(bid[a])
        self.contains: list[list[int]] = [[] for _ in range(n)]
        for i, b in enumerate(self.bags):
            for v in b:
                self.contains[v].append(i)
        self._build_tables()
        self._rootings: dict = {}
        self._tab = np.zeros((0, 0))

    # ---------------------------------------------------------------- built once
    def _build_tables(self) -> None:
        """Each bag's states; each directed decomposition edge's chain; each bag's join pairs and leaf states."""
        w, adj = self.w, self.adj
        nb = len(self.bags)
        self._keys: list[tuple] = []
        self._index: list[dict] = []
        width = max((len(b) for b in self.bags), default=1)
        mem, sw, off, cnt = [], [], [], []
        for b in self.bags:
            keys = _states(tuple(sorted(b)))
            off.append(len(sw))
            cnt.append(len(keys))
            self._keys.append(keys)
            self._index.append({k: i for i, k in enumerate(keys)})
            for k in keys:
                chosen = [x for c in k for x in c]
                mem.append(chosen + [-1] * (width - len(chosen)))
                sw.append(int(sum(int(w[x]) for x in chosen)))
        self._st_w = np.array(sw, dtype=np.int64)
        self._st_mem = np.array(mem, dtype=np.int64).reshape(len(sw), width)
        self._bag_off = np.array(off, dtype=np.int64)
        self._bag_cnt = np.array(cnt, dtype=np.int64)
        self._edge: dict = {}
        e_ptr, e_src, e_tgt, e_shift, e_fv = [0], [], [], [], []
        for c in range(nb):
            for t in self.tadj[c]:
                self._edge[(c, t)] = len(e_ptr) - 1
                bc, bt = self.bags[c], self.bags[t]
                forget, intro = sorted(bc - bt), sorted(bt - bc)
                tindex = self._index[t]
                for s, key in enumerate(self._keys[c]):
                    shift, fv, k = 0, [], key
                    for v in forget:
                        chosen, k = _dropped(k, v)
                        if chosen and k is None:
                            break
                        if chosen:
                            shift += int(w[v])
                            fv.append(v)
                    else:
                        present = set(bc & bt)
                        keys = [k]
                        for v in intro:
                            near = frozenset(adj[v] & present)
                            keys = [x for kk in keys for x in (kk, _joined(kk, v, near))]
                            present.add(v)
                        for kk in keys:
                            e_src.append(s)
                            e_tgt.append(tindex[kk])
                            e_shift.append(shift)
                            e_fv.append(fv + [-1] * (width - len(fv)))
                e_ptr.append(len(e_src))
        self._e_ptr = np.array(e_ptr, dtype=np.int64)
        self._e_src = np.array(e_src, dtype=np.int64)
        self._e_tgt = np.array(e_tgt, dtype=np.int64)
        self._e_shift = np.array(e_shift, dtype=np.int64)
        self._e_fv = np.array(e_fv, dtype=np.int64).reshape(len(e_src), width)
        j_ptr, j_i, j_j, j_m, lf_ptr, lf_st = [0], [], [], [], [0], []
        for t, b in enumerate(self.bags):
            keys, index = self._keys[t], self._index[t]
            if len(self.tadj[t]) >= 2:  # a join in some rooting
                by_set: dict = {}
                for i, k in enumerate(keys):
                    by_set.setdefault(frozenset(x for c in k for x in c), []).append(i)
                for S, ks in by_set.items():
                    for i in ks:
                        for j in ks:
                            j_i.append(i)
                            j_j.append(j)
                            j_m.append(index[_merge_parts(keys[i], keys[j])] if len(S) > 1 else i)
            j_ptr.append(len(j_i))
            bag = sorted(b)
            for size in range(len(bag) + 1):
                for sub in itertools.combinations(bag, size):
                    comps = nx.connected_components(nx.Graph([(u, v) for u in sub for v in adj[u] if v in sub] +
                                                             [(u, u) for u in sub]))
                    lf_st.append(index[_canon(comps)])
            lf_ptr.append(len(lf_st))
        self._j_ptr = np.array(j_ptr, dtype=np.int64)
        self._j = tuple(np.array(x, dtype=np.int64) for x in (j_i, j_j, j_m))
        self._lf_ptr = np.array(lf_ptr, dtype=np.int64)
        self._lf_st = np.array(lf_st, dtype=np.int64)

    def _rooting(self, rb: int) -> tuple:
        """The decomposition rooted at bag ``rb``: bags children first, each bag's children and chains, and where
        the joins of bags with three or more children are kept (rows after the bags' own)."""
        got = self._rootings.get(rb)
        if got is not None:
            return got
        nb = len(self.bags)
        order, parent = [rb], {rb: None}
        for x in order:
            for y in self.tadj[x]:
                if y not in parent:
                    parent[y] = x
                    order.append(y)
        children: list[list[int]] = [[] for _ in range(nb)]
        for x in order[1:]:
            children[parent[x]].append(x)
        ch_ptr, ch_node, ch_edge, cum_row = [0], [], [], []
        rows = int(self._st_w.shape[0])
        for t in range(nb):
            for k, c in enumerate(children[t]):
                ch_node.append(c)
                ch_edge.append(self._edge[(c, t)])
                if 1 <= k < len(children[t]) - 1:
                    cum_row.append(rows)
                    rows += int(self._bag_cnt[t])
                else:
                    cum_row.append(-1)
            ch_ptr.append(len(ch_node))
        got = (np.array(order[::-1], dtype=np.int64), np.array(ch_ptr, dtype=np.int64),
               np.array(ch_node, dtype=np.int64), np.array(ch_edge, dtype=np.int64),
               np.array(cum_row, dtype=np.int64), rows)
        self._rootings[rb] = got
        return got

    # ---------------------------------------------------------------- pricing
    def price(self, root: int, prize, room: float, trace: bool = True, allowed=None) -> tuple[float, set | None]:
        """The largest ``sum(prize[v])`` over connected sets that hold ``root`` (an index) and weigh at most
        ``room``, and such a set (``None`` without ``trace``, or ``-inf, None`` when even ``root`` is too heavy).

        ``allowed`` (booleans by index) leaves the vertices it marks false out of every set; the caller passes
        the vertices out of reach of ``root`` within ``room``, which no such set can hold anyway."""
        T = int(np.floor(room + 1e-9))
        if T < self.w[root]:
            return NEG, None
        if allowed is not None:
            allowed = np.asarray(allowed, dtype=bool)
            if len(allowed) != self.n or not allowed[root]:
                raise InstanceError("allowed must mark every vertex, the root among the allowed ones")
        else:
            allowed = np.ones(self.n, dtype=bool)
        pi = np.ascontiguousarray(prize, dtype=float)
        rb = self.contains[root][0]
        order, ch_ptr, ch_node, ch_edge, cum_row, rows = self._rooting(rb)
        L = T + 1
        if rows * L > MAX_TABLE_ENTRIES:
            raise SolverError(f"tree-decomposition pricing: tables of {rows} states x {L} weights are more than "
                              f"{MAX_TABLE_ENTRIES} entries (a room of {T} on {self.n} vertices)")
        if self._tab.shape[0] < rows or self._tab.shape[1] != L:
            self._tab = np.empty((rows, L))
            self._scratch = np.empty((2, int(self._bag_cnt.max()), L))
        tab = self._tab
        row_any = np.zeros(int(self._st_w.shape[0]), dtype=bool)
        _dp(T, pi, allowed, self._st_w, self._st_mem, self._bag_off, self._bag_cnt, order, ch_ptr, ch_node,
            ch_edge, cum_row, self._e_ptr, self._e_src, self._e_tgt, self._e_shift, self._e_fv, self._j_ptr,
            *self._j, self._lf_ptr, self._lf_st, tab, self._scratch, row_any)
        g0 = int(self._bag_off[rb])
        best, arg = NEG, None
        for s, key in enumerate(self._keys[rb]):
            if len(key) != 1 or root not in key[0] or not row_any[g0 + s]:
                continue
            add = float(pi[list(key[0])].sum())
            row = tab[g0 + s]
            c = int(np.argmax(row))
            if row[c] + add > best:
                best, arg = float(row[c] + add), (s, c, float(row[c]))
        if not trace or arg is None:
            return best, None
        mask = np.zeros(self.n, dtype=bool)
        mask[list(self._keys[rb][arg[0]][0])] = True
        if not _trace(rb, arg[0], arg[1], arg[2], pi, tab, self._scratch, self._bag_off, ch_ptr, ch_node, ch_edge,
                      cum_row, self._e_ptr, self._e_src, self._e_tgt, self._e_shift, self._e_fv, self._j_ptr,
                      *self._j, mask):  # pragma: no cover - a table inconsistent with its own maximum
            raise SolverError("tree-decomposition traceback failed")
        return best, set(np.flatnonzero(mask).tolist())
