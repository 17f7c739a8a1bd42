"""Cold run of the config LP + entry cuts at T, with Voronoi-cell starting columns and smoothing alpha."""
import pickle, sys, time
import networkx as nx
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from cg2 import config_lp_cuts
from tdprice import TDPricer

def voronoi_cols(P, rid, T):
    owner = {r: i for i, r in reversed(list(enumerate(rid)))}
    order = {i: [r] for i, r in enumerate(rid) if owner[r] == i}
    q = [r for r in rid if r in owner and owner[r] is not None]
    q = list(dict.fromkeys(rid))
    for x in q:
        for y in sorted(P.adj[x]):
            if y not in owner:
                owner[y] = owner[x]; order[owner[x]].append(y); q.append(y)
    cols = []
    for i, r in enumerate(rid):
        cell = order.get(i, [r])
        cols.append((i, set(cell[:T])))  # BFS order prefix of a cell: connected (parents come first)
    return cols

if __name__ == "__main__":
    g, roots = pickle.load(open(sys.argv[1], 'rb'))
    T = int(sys.argv[2]); alpha = float(sys.argv[3]); out = sys.argv[4]
    t0 = time.perf_counter()
    P = TDPricer(g)
    rid = [P.idx[r] for r in roots]
    init = voronoi_cols(P, rid, T)
    res = config_lp_cuts(g, roots, T, pricer=P, time_limit=400, verbose=True, stop_positive=True, alpha=alpha, init_cols=init)
    res['total_seconds'] = time.perf_counter() - t0
    pickle.dump(res, open(out, 'wb'))
    print({kk: v for kk, v in res.items() if kk not in ("best", "cols", "hist", "cuts")}, flush=True)
