"""Recompute the Lagrangian certificate LB = sum pi + sum m_c d_c - sum_i P_i(prize_i) from stored duals,
with a tree decomposition from another heuristic (min-degree), and cross-check P_i by a HiGHS MILP."""
import pickle, sys, time, numpy as np, networkx as nx, highspy
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
import tdprice
from networkx.algorithms.approximation import treewidth_min_degree
tdprice.treewidth_min_fill_in = treewidth_min_degree
from tdprice import TDPricer
from cg2 import side_cuts
g, roots = pickle.load(open(sys.argv[1], 'rb')); res = pickle.load(open(sys.argv[2], 'rb')); T = res['T']
milp_robots = [int(x) for x in sys.argv[3:]]
P = TDPricer(g); n, k = P.n, len(roots); rid = [P.idx[r] for r in roots]
pool = side_cuts(P, rid, T)
pi, d, active = res['best']
assert pi.min() >= 0 and pi.max() <= 1 and (len(d) == 0 or (d.min() >= 0 and d.max() <= 1))
prizes, vals = [], []
for i in range(k):
    pr = pi.copy()
    for j, c in enumerate(active):
        a, mask, m = pool[c]
        if (mask >> i) & 1: pr[a] += d[j]
    v, X = P.price(rid[i], pr, T)
    assert len(X) <= T and nx.is_connected(nx.relabel_nodes(g, P.idx).subgraph(X)) and rid[i] in X
    prizes.append(pr); vals.append(v)
lb = pi.sum() + sum(pool[c][2] * d[j] for j, c in enumerate(active)) - sum(vals)
print(f"T={T} width {P.width} recomputed LB {lb:.6f} (stored {res['lb']:.6f})")
for i in milp_robots:
    # max prize connected set with root, |X| <= T: single-commodity flow MILP
    h = highspy.Highs(); h.setOptionValue('output_flag', False); h.setOptionValue('threads', 1)
    h.setOptionValue('time_limit', 120.0); h.setOptionValue('mip_rel_gap', 0.0)
    inf = highspy.kHighsInf
    arcs = [(u, v) for u in range(n) for v in P.adj[u]]
    # vars: y (n), f (arcs)
    for v in range(n):
        h.addVar(1.0 if v == rid[i] else 0.0, 1.0)
    for _ in arcs: h.addVar(0.0, T - 1)
    h.changeColsIntegrality(n, np.arange(n, dtype=np.int32), np.array([highspy.HighsVarType.kInteger] * n))
    h.changeColsCost(n, np.arange(n, dtype=np.int32), -prizes[i])
    A = {}
    inn = [[] for _ in range(n)]; outa = [[] for _ in range(n)]
    for j, (u, v) in enumerate(arcs): outa[u].append(n + j); inn[v].append(n + j)
    # sum y <= T
    h.addRow(-inf, T, n, np.arange(n, dtype=np.int32), np.ones(n))
    for v in range(n):
        if v == rid[i]: continue
        idx = inn[v] + outa[v] + [v]; vals_ = [1.0] * len(inn[v]) + [-1.0] * len(outa[v]) + [-1.0]
        h.addRow(0.0, 0.0, len(idx), np.array(idx, dtype=np.int32), np.array(vals_))  # in - out = y_v
    for j, (u, v) in enumerate(arcs):
        h.addRow(-inf, 0.0, 2, np.array([n + j, v], dtype=np.int32), np.array([1.0, -(T - 1.0)]))
        h.addRow(-inf, 0.0, 2, np.array([n + j, u], dtype=np.int32), np.array([1.0, -(T - 1.0)]))
    t0 = time.time(); h.run()
    info = h.getInfo()
    print(f"robot {i}: DP {vals[i]:.6f}  MILP status {h.modelStatusToString(h.getModelStatus())} incumbent {-info.objective_function_value:.6f} "
          f"upper {-info.mip_dual_bound:.6f}  {time.time()-t0:.1f}s", flush=True)
