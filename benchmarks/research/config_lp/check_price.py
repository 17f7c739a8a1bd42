import itertools, random, sys
import networkx as nx, numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from tdprice import TDPricer

def connected_sets(g, r, T):
    # all connected sets containing r with |X| <= T (unit weights)
    out = set(); start = frozenset([r]); stack=[start]; out.add(start)
    while stack:
        X = stack.pop()
        if len(X) >= T: continue
        nb = set().union(*(g[v] for v in X)) - X
        for u in nb:
            Y = X | {u}
            if Y not in out:
                out.add(Y); stack.append(Y)
    return out

rng = random.Random(1)
bad = 0
for it in range(300):
    n = rng.randint(5, 13)
    while True:
        g = nx.gnm_random_graph(n, rng.randint(n-1, min(n*(n-1)//2, 2*n)), seed=rng.randint(0,10**9))
        if nx.is_connected(g): break
    P = TDPricer(g)
    pi = np.array([rng.choice([0, 0.3, 1.0, rng.random(), -0.5]) for _ in range(n)])
    r = rng.randrange(n); T = rng.randint(1, n)
    best, X = P.price(r, pi, T)
    sets = connected_sets(g, r, T)
    bf = max(sum(pi[v] for v in S) for S in sets)
    ok = abs(best-bf) < 1e-9 and frozenset(X) in sets and abs(sum(pi[v] for v in X)-best) < 1e-9
    if not ok:
        bad += 1; print("BAD", it, n, T, best, bf, X)
print("bad", bad, "width ex", P.width)
