"""Direct check of the entry cuts (cg2.side_cuts): every cover with max tree size <= T satisfies each cut
sum_{i in I} [a in X_i] >= m.  Small random graphs, all covers enumerated (connected sets of size <= T)."""
import random, sys, itertools, math
import networkx as nx, numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from tdprice import TDPricer
from cg2 import side_cuts

def conn_sets(P, r, T):
    out = {frozenset([r])}; stack = [frozenset([r])]
    while stack:
        X = stack.pop()
        if len(X) >= T: continue
        for u in set().union(*(P.adj[v] for v in X)) - X:
            Y = X | {u}
            if Y not in out: out.add(Y); stack.append(Y)
    return list(out)

rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 5)
N = int(sys.argv[1]) if len(sys.argv) > 1 else 200
checked = covers_total = viol = cuts_total = nontriv = 0
for it in range(N):
    n = rng.randint(6, 11); k = rng.choice([2, 3])
    while True:
        if rng.random() < 0.6:
            g = nx.random_labeled_tree(n, seed=rng.randint(0, 10**9))
            for _ in range(rng.randint(0, 3)):
                u, v = rng.sample(range(n), 2); g.add_edge(u, v)
        else:
            g = nx.gnm_random_graph(n, rng.randint(n - 1, int(1.3 * n)), seed=rng.randint(0, 10**9))
        if nx.is_connected(g): break
    nx.set_node_attributes(g, 1.0, 'weight')
    P = TDPricer(g)
    roots = [rng.randrange(n) for _ in range(k)]
    full = frozenset(range(n))
    for T in range(math.ceil(n / k), n + 1):
        S = [conn_sets(P, r, T) for r in roots]
        covers = [c for c in itertools.product(*S) if frozenset().union(*c) == full]
        if not covers: continue
        cuts = side_cuts(P, roots, T)
        assert cuts is not None, "side_cuts claims infeasible but a cover exists"
        cuts_total += len(cuts); nontriv += sum(1 for a, mask, m in cuts if m >= 2 or bin(mask).count('1') < k)
        for c in covers:
            covers_total += 1
            for a, mask, m in cuts:
                lhs = sum(1 for i in range(k) if (mask >> i) & 1 and a in c[i])
                if lhs < m:
                    viol += 1
                    if viol < 5: print("VIOL", list(g.edges), roots, T, (a, mask, m), [sorted(x) for x in c])
        checked += 1
        break_ = T >= math.ceil(n / k) + 3
        if break_: break
print(f"instances {N}, (instance,T) pairs {checked}, covers checked {covers_total}, cuts {cuts_total} (nontrivial {nontriv}), violations {viol}")
