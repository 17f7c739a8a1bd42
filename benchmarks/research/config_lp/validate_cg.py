"""Validate the configuration-LP bound (cg.config_lp) against brute-force optima on small random graphs."""
import random, sys, time, math
import networkx as nx, numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from tdprice import TDPricer
from cg import config_lp

def conn_masks(g, idx, r, T):
    n = len(idx); start = 1 << idx[r]; out = {start}; stack = [start]
    nbm = [0]*n
    for u, v in g.edges: nbm[idx[u]] |= 1 << idx[v]; nbm[idx[v]] |= 1 << idx[u]
    while stack:
        X = stack.pop()
        if bin(X).count('1') >= T: continue
        nb = 0; y = X
        while y:
            b = y & -y; nb |= nbm[b.bit_length()-1]; y ^= b
        nb &= ~X
        while nb:
            b = nb & -nb; nb ^= b; Y = X | b
            if Y not in out: out.add(Y); stack.append(Y)
    return [m for m in out if bin(m).count('1') == min(T, n)]

def feasible(g, idx, roots, T):
    n = len(idx); full = (1 << n) - 1
    M = [np.array(conn_masks(g, idx, r, T), dtype=np.int64) for r in roots]
    if len(roots) == 2:
        s = set(M[1].tolist())
        sup = np.zeros(1 << n, dtype=bool); sup[M[1]] = True
        for b in range(n):
            m = np.arange(1 << n); has = (m >> b) & 1 == 1
            sup[m[has] ^ (1 << b)] |= sup[m[has]]
        return bool(sup[full & ~M[0]].any())
    sup = np.zeros(1 << n, dtype=bool); sup[M[-1]] = True
    ar = np.arange(1 << n)
    for b in range(n):
        has = (ar >> b) & 1 == 1
        sup[ar[has] ^ (1 << b)] |= sup[ar[has]]
    for x in M[0]:
        U = x | M[1]
        if sup[full & ~U].any(): return True
    return False

def opt(g, roots):
    idx = {v: i for i, v in enumerate(g.nodes)}; n = len(idx); k = len(roots)
    T = math.ceil(n / k)
    while not feasible(g, idx, roots, T): T += 1
    return T

def cfg_bound(g, roots, P):
    n = g.number_of_nodes(); k = len(roots)
    T = math.ceil(n / k); proven = []
    while True:
        res = config_lp(g, roots, T, pricer=P, time_limit=1e9, stop_positive=True)
        if res['lb'] > 1e-6: proven.append(T); T += 1
        else: return T, proven

if __name__ == "__main__":
    N = int(sys.argv[1]) if len(sys.argv) > 1 else 300
    rng = random.Random(int(sys.argv[2]) if len(sys.argv) > 2 else 7)
    viol = 0; gains = 0; t0 = time.time(); stats = {}
    for it in range(N):
        n = rng.randint(8, 16); k = rng.choice([2, 3])
        kind = rng.random()
        while True:
            if kind < 0.4:
                g = nx.gnm_random_graph(n, rng.randint(n - 1, int(1.4 * n)), seed=rng.randint(0, 10**9))
            elif kind < 0.7:  # tree-like: random tree plus few edges
                g = nx.random_labeled_tree(n, seed=rng.randint(0, 10**9)) if hasattr(nx, 'random_labeled_tree') else nx.random_tree(n, seed=rng.randint(0, 10**9))
                for _ in range(rng.randint(0, 3)):
                    u, v = rng.sample(range(n), 2); g.add_edge(u, v)
            else:  # grid subgraph
                a = rng.randint(3, 5); G = nx.convert_node_labels_to_integers(nx.grid_2d_graph(a, 4))
                nodes = list(G.nodes); rng.shuffle(nodes)
                g = G.subgraph(nodes[:n]).copy()
                g = nx.convert_node_labels_to_integers(g)
            if g.number_of_nodes() >= 3 and nx.is_connected(g): break
        n = g.number_of_nodes()
        nx.set_node_attributes(g, 1.0, 'weight')
        roots = rng.sample(list(g.nodes), k) if rng.random() < 0.7 else [rng.choice(list(g.nodes))] * k
        if rng.random() < 0.3:  # clustered roots
            r0 = rng.choice(list(g.nodes)); near = sorted(nx.single_source_shortest_path_length(g, r0).items(), key=lambda t: t[1])[:k+1]
            roots = [x for x, _ in rng.sample(near, k)]
        P = TDPricer(g)
        b, proven = cfg_bound(g, roots, P)
        o = opt(g, roots)
        triv = math.ceil(n / k)
        if b > o: viol += 1; print("VIOLATION", it, n, k, roots, b, o, list(g.edges))
        if b > triv: gains += 1
        stats[(b - triv, o - b)] = stats.get((b - triv, o - b), 0) + 1
    print(f"cases {N} violations {viol} cases-above-trivial {gains} time {time.time()-t0:.1f}s")
    print("(bound-trivial, opt-bound): count", sorted(stats.items()))
