"""Configuration LP of rooted min-max tree cover at a fixed T, by column generation with exact TD pricing.

Master (min uncovered weight):  min sum_v s_v
   cover_v:  s_v + sum_{i, X ni v} lam_iX >= 1         (dual pi_v in [0, 1])
   conv_i:   sum_X lam_iX <= 1                          (dual mu_i <= 0)
Any pi in [0,1]^V gives the Lagrangian (dual) value  LB(pi) = sum_v pi_v - sum_i P_i(pi),
P_i(pi) = max prize of a connected X, r_i in X, |X| <= T (exact DP).  LB(pi) <= config LP value <= the
uncovered weight of every integral choice of trees; LB > 0 proves that no cover with max |T_i| <= T exists.
"""
from __future__ import annotations

import sys
import time

import highspy
import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from tdprice import TDPricer  # noqa: E402


def bfs_tree(P, r, T):
    seen, order = {r}, [r]
    for x in order:
        if len(order) >= T:
            break
        for y in sorted(P.adj[x]):
            if y not in seen and len(order) < T:
                seen.add(y)
                order.append(y)
    return set(order)


def config_lp(graph, roots, T, *, pricer=None, time_limit=60.0, alpha=0.5, verbose=False, tol=1e-7,
              init_cols=None, stop_positive=True):
    P = pricer or TDPricer(graph)
    n, k = P.n, len(roots)
    rid = [P.idx[r] for r in roots]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", 1)
    inf = highspy.kHighsInf
    # rows
    for v in range(n):
        h.addRow(1.0, inf, 0, np.array([], dtype=np.int32), np.array([], dtype=float))
    for i in range(k):
        h.addRow(-inf, 1.0, 0, np.array([], dtype=np.int32), np.array([], dtype=float))
    for v in range(n):
        h.addCol(1.0, 0.0, inf, 1, np.array([v], dtype=np.int32), np.array([1.0]))
    cols = []
    seen = set()

    def add(i, X):
        key = (i, frozenset(X))
        if key in seen:
            return False
        seen.add(key)
        idx = np.array(sorted(X) + [n + i], dtype=np.int32)
        h.addCol(0.0, 0.0, inf, len(idx), idx, np.ones(len(idx)))
        cols.append(key)
        return True

    for i in range(k):
        add(i, bfs_tree(P, rid[i], T))
    for i, X in (init_cols or []):
        add(i, X)
    t0 = time.perf_counter()
    best_lb, best_pi = -np.inf, None
    center = None
    it = 0
    lp = None
    hist = []
    while True:
        it += 1
        h.run()
        sol = h.getSolution()
        lp = h.getInfo().objective_function_value
        pi_rmp = np.clip(np.array(sol.row_dual[:n]), 0.0, 1.0)
        mu = np.array(sol.row_dual[n:])
        improved_any = False
        for attempt in range(2):
            pi = pi_rmp if center is None or attempt == 1 else alpha * center + (1 - alpha) * pi_rmp
            vals, sets = [], []
            for i in range(k):
                val, X = P.price(rid[i], pi, T)
                vals.append(val)
                sets.append(X)
            lb = float(pi.sum() - sum(vals))
            if lb > best_lb:
                best_lb, best_pi = lb, pi.copy()
            center = best_pi
            nadd = 0
            for i in range(k):
                red = vals[i] + mu[i] if attempt == 1 or center is None else float(pi_rmp[list(sets[i])].sum()) + mu[i]
                if red > tol and add(i, sets[i]):
                    nadd += 1
            if nadd:
                improved_any = True
                break
        el = time.perf_counter() - t0
        hist.append((it, el, lp, best_lb, len(cols)))
        if verbose and (it % 10 == 0 or not improved_any):
            print(f"T={T} it {it} t {el:.1f}s rmp {lp:.5f} bestLB {best_lb:.5f} cols {len(cols)}", flush=True)
        if not improved_any:
            break  # LP optimal: pricing at the RMP duals finds nothing
        if stop_positive and best_lb > 1e-6:
            break
        if lp < 1e-9:
            break
        if el > time_limit:
            break
    return dict(T=T, rmp=lp, lb=best_lb, pi=best_pi, it=it, cols=cols, seconds=time.perf_counter() - t0, hist=hist)


if __name__ == "__main__":
    import pickle
    g, roots = pickle.load(open(sys.argv[1], "rb"))
    T = int(sys.argv[2])
    tl = float(sys.argv[3]) if len(sys.argv) > 3 else 120
    res = config_lp(g, roots, T, time_limit=tl, verbose=True, stop_positive=False)
    print({k: v for k, v in res.items() if k not in ("pi", "cols", "hist")})
