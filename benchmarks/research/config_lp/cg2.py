"""Configuration LP at fixed T with robust entry cuts (cut-vertex sides, with or without roots).

Master:  min sum_v s_v + sum_c t_c
   cover_v:  s_v + sum_{i, X ni v} lam_iX >= 1                        (dual pi_v in [0,1])
   conv_i:   sum_X lam_iX <= 1                                         (dual mu_i <= 0)
   cut_c:    t_c + sum_{i in I_c} sum_{X ni a_c} lam_iX >= m_c           (dual d_c in [0,1])
A cut (a, C, J): a a cut vertex, C a component of G - a with roots R_C, Out the robots rooted outside C
(a included, room T - D_i(a), D_i(a) the lightest root-a path, both ends).  Each tree holds at most T
vertices; one from Out that reaches into C holds a path to a outside C, so at most T - D_i(a) of C.
The robots of R_C cover at most T |R_C| of C, so those of Out that reach C have rooms adding up to
w(C) - T |R_C|; all of them hold a.  So for any J in Out, the robots of Out \ J holding a are at least
m = the fewest robots of Out \ J whose rooms add to w(C) - T|R_C| - rooms(J).
Every cover with max |T_i| <= T is a master solution of value 0; for any pi in [0,1]^V and d in [0,1]^cuts,
   LB = sum pi + sum_c m_c d_c - sum_i P_i(pi + sum_{c: i in I_c} d_c e_{a_c})
is at most the master's optimum (weak duality), so LB > 0 proves no cover of max <= T exists.
"""
from __future__ import annotations

import itertools
import sys
import time

import highspy
import networkx as nx
import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from tdprice import TDPricer  # noqa: E402
from cg import bfs_tree  # noqa: E402


FORBID = {}
"""Robot -> array of vertices its sets may not hold (the case split of split73c.py; empty: no split)."""
FORCE = {}
"""Robot -> a vertex its sets must hold (priced with a prize of M_FORCE, taken off again)."""
M_FORCE = 1000.0


def valid(i, X):
    """Whether robot i may take set X in the case FORBID and FORCE describe."""
    if i in FORBID and set(FORBID[i].tolist()) & set(X):
        return False
    if i in FORCE and FORCE[i] not in X:
        return False
    return True


def side_cuts(P, rid, T, extra_sides=True):
    """All (a, I-mask, m) entry cuts with m >= 1 that are not implied by covering (see module doc)."""
    n, k = P.n, len(rid)
    g = nx.Graph()
    g.add_nodes_from(range(n))
    for v in range(n):
        for u in P.adj[v]:
            g.add_edge(u, v)
    w = P.w
    dist = []
    for r in rid:
        d = nx.single_source_dijkstra_path_length(g, r, weight=lambda u, v, e: float(w[v]))
        dist.append(np.array([w[r] + d.get(j, np.inf) for j in range(n)]))
    dist = np.array(dist)
    cuts = {}
    for a in nx.articulation_points(g):
        h = g.copy()
        h.remove_node(a)
        for C in nx.connected_components(h):
            wc = float(w[list(C)].sum())
            RC = [i for i in range(k) if rid[i] in C]
            if not extra_sides and RC:
                continue
            out = [i for i in range(k) if rid[i] not in C]
            deficit = wc - T * len(RC)
            if deficit <= 0 or not out:
                continue
            rooms = {i: max(0.0, T - dist[i, a]) for i in out}
            for rsz in range(len(out) + 1):
                for J in itertools.combinations(out, rsz):
                    rest = [i for i in out if i not in J]
                    left = deficit - sum(rooms[i] for i in J)
                    if left <= 1e-9:
                        continue
                    rr = sorted((rooms[i] for i in rest), reverse=True)
                    cum = np.cumsum(rr) if rr else np.array([])
                    if not len(cum) or cum[-1] < left - 1e-9:
                        return None  # no cover at T at all
                    m = int(np.searchsorted(cum, left - 1e-9)) + 1
                    if RC == [] and m == 1 and rsz == 0:
                        continue  # implied by covering C
                    mask = sum(1 << i for i in rest)
                    key = (a, mask)
                    if cuts.get(key, 0) < m:
                        cuts[key] = m
    # drop dominated: same a, I subset-of with m >= ... keep all; separation picks violated ones
    return [(a, mask, m) for (a, mask), m in cuts.items()]


def config_lp_cuts(graph, roots, T, *, pricer=None, time_limit=60.0, alpha=0.5, verbose=False, tol=1e-7,
                   init_cols=None, stop_positive=True, use_cuts=True, max_cuts_per_round=50):
    P = pricer or TDPricer(graph)
    n, k = P.n, len(roots)
    rid = [P.idx[r] for r in roots]
    T = int(np.floor(T + 1e-9))
    pool = side_cuts(P, rid, T) if use_cuts else []
    if pool is None:
        return dict(T=T, lb=np.inf, rmp=np.inf, it=0, cols=[], seconds=0.0, note="side deficit unreachable")
    pool_a = np.array([c[0] for c in pool], dtype=int)
    pool_I = np.array([[(c[1] >> i) & 1 for i in range(k)] for c in pool], dtype=float).reshape(len(pool), k)
    pool_m = np.array([c[2] for c in pool], dtype=float)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    inf = highspy.kHighsInf
    E32, EF = np.array([], dtype=np.int32), np.array([], dtype=float)
    for v in range(n):
        h.addRow(1.0, inf, 0, E32, EF)
    for i in range(k):
        h.addRow(-inf, 1.0, 0, E32, EF)
    for v in range(n):
        h.addCol(1.0, 0.0, inf, 1, np.array([v], dtype=np.int32), np.array([1.0]))
    ncols0 = n
    cols, seen = [], set()
    active = []  # pool indices of cut rows, row n + k + j

    def add(i, X):
        key = (i, frozenset(X))
        if key in seen:
            return False
        seen.add(key)
        rows = sorted(X) + [n + i] + [n + k + j for j, c in enumerate(active) if pool_I[c, i] and pool_a[c] in X]
        idx = np.array(rows, dtype=np.int32)
        h.addCol(0.0, 0.0, inf, len(idx), idx, np.ones(len(idx)))
        cols.append(key)
        return True

    def add_cut(c):
        a, I = pool_a[c], pool_I[c]
        members = [ncols0 + j for j, (i, X) in enumerate(cols) if I[i] and a in X]
        # slack column
        h.addRow(pool_m[c], inf, len(members), np.array(members, dtype=np.int32), np.ones(len(members)))
        active.append(c)
        h.addCol(1.0, 0.0, inf, 1, np.array([n + k + len(active) - 1], dtype=np.int32), np.array([1.0]))
        # the slack column sits after the lambda columns added so far; keep a map
        slack_cols.append(h.getNumCol() - 1)

    slack_cols = []
    # column indices: lambda columns and slack columns interleave; keep explicit index list
    lam_index = []

    def add_col_tracked(i, X):
        if valid(i, X) and add(i, X):
            lam_index.append(h.getNumCol() - 1)
            return True
        return False

    # rewrite add_cut's members with lam_index
    def add_cut2(c):
        a, I = pool_a[c], pool_I[c]
        members = [lam_index[j] for j, (i, X) in enumerate(cols) if I[i] and a in X]
        h.addRow(pool_m[c], inf, len(members), np.array(members, dtype=np.int32), np.ones(len(members)))
        active.append(c)
        h.addCol(1.0, 0.0, inf, 1, np.array([n + k + len(active) - 1], dtype=np.int32), np.array([1.0]))

    for i in range(k):
        add_col_tracked(i, bfs_tree(P, rid[i], T))
    for i, X in (init_cols or []):
        if len(X) <= T:
            add_col_tracked(i, X)
    t0 = time.perf_counter()
    best_lb, best = -np.inf, None
    center = None
    it = 0
    hist = []
    lp = None
    while True:
        it += 1
        h.run()
        sol = h.getSolution()
        lp = h.getInfo().objective_function_value
        rd = np.array(sol.row_dual)
        pi_rmp = np.clip(rd[:n], 0.0, 1.0)
        mu = rd[n:n + k]
        d_rmp = np.clip(rd[n + k:], 0.0, 1.0)
        # separation of cuts at the RMP primal
        ncut = 0
        if use_cuts and len(pool):
            x = np.array(sol.col_value)
            y = np.zeros((k, n))
            for j, (i, X) in enumerate(cols):
                val = x[lam_index[j]]
                if val > 1e-12:
                    y[i, list(X)] += val
            lhs = (pool_I * y[:, pool_a].T).sum(axis=1)
            viol = pool_m - lhs
            act = set(active)
            cand = [c for c in np.argsort(-viol) if viol[c] > 1e-6 and c not in act][:max_cuts_per_round]
            for c in cand:
                add_cut2(int(c))
                ncut += 1
            if ncut:
                center = None if center is None else np.concatenate([center, np.zeros(ncut)]) if False else center
                hist.append((it, time.perf_counter() - t0, lp, best_lb, len(cols), len(active)))
                continue
        improved_any = False
        dual_rmp = np.concatenate([pi_rmp, d_rmp])
        for attempt in range(2):
            if center is None or attempt == 1 or len(center) != len(dual_rmp):
                dual = dual_rmp
            else:
                dual = alpha * center + (1 - alpha) * dual_rmp
            pi, d = dual[:n], dual[n:]
            vals, sets = [], []
            for i in range(k):
                prize = pi.copy()
                for j, c in enumerate(active):
                    if pool_I[c, i] and d[j] > 0:
                        prize[pool_a[c]] += d[j]
                if i in FORBID: prize[FORBID[i]] = -1e4
                if i in FORCE: prize[FORCE[i]] += M_FORCE
                val, X = P.price(rid[i], prize, T)
                if i in FORCE:
                    assert FORCE[i] in X
                    val -= M_FORCE
                vals.append(val)
                sets.append(X)
            lb = float(pi.sum() + sum(pool_m[c] * d[j] for j, c in enumerate(active)) - sum(vals))
            if lb > best_lb:
                best_lb, best = lb, (pi.copy(), d.copy(), list(active))
            center = np.concatenate([best[0], best[1], np.zeros(len(active) - len(best[1]))])
            nadd = 0
            for i in range(k):
                X = sets[i]
                # reduced cost at the RMP duals
                red = float(pi_rmp[list(X)].sum()) + mu[i] + sum(d_rmp[j] for j, c in enumerate(active)
                                                                  if pool_I[c, i] and pool_a[c] in X)
                if red > tol and add_col_tracked(i, X):
                    nadd += 1
            if nadd:
                improved_any = True
                break
        el = time.perf_counter() - t0
        hist.append((it, el, lp, best_lb, len(cols), len(active)))
        if verbose and (it % 10 == 0 or not improved_any):
            print(f"T={T} it {it} t {el:.1f}s rmp {lp:.5f} bestLB {best_lb:.5f} cols {len(cols)} cuts {len(active)}",
                  flush=True)
        if not improved_any:
            break
        if stop_positive and best_lb > 1e-6:
            break
        if lp < 1e-9:
            break
        if el > time_limit:
            break
    return dict(T=T, rmp=lp, lb=best_lb, best=best, it=it, cols=cols, cuts=[pool[c] for c in active],
                seconds=time.perf_counter() - t0, hist=hist)


if __name__ == "__main__":
    import pickle
    g, roots = pickle.load(open(sys.argv[1], "rb"))
    T = int(sys.argv[2])
    tl = float(sys.argv[3])
    out = sys.argv[4]
    init = []
    for f in sys.argv[5:]:
        init += [(i, set(X)) for i, X in pickle.load(open(f, "rb"))["cols"]]
    res = config_lp_cuts(g, roots, T, time_limit=tl, verbose=True, stop_positive=True, init_cols=init)
    pickle.dump(res, open(out, "wb"))
    print({kk: v for kk, v in res.items() if kk not in ("best", "cols", "hist", "cuts")}, "ncuts", len(res["cuts"]),
          flush=True)
