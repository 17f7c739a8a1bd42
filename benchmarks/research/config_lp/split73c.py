"""Second-level split of the open cases of split73b.py (T=73): in case E (exactly the robots of E reach S, the
109-vertex branch behind (12,14)), split on which robots reach S2, the 45-vertex rootless branch behind (14,4)
inside S (a tree reaches S2 iff it holds a2's only neighbour in S2).  Robots outside E hold nothing of S, so
nothing of S2; subsets E2 of E whose rooms at (14,4) cannot add to w(S2) are empty."""
import pickle, sys, itertools, time, json
import networkx as nx, numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
import cg2
from tdprice import TDPricer
from run_fast import voronoi_cols
T = 73
g, roots = pickle.load(open(sys.argv[1] if len(sys.argv) > 1 else 'ml.pkl', 'rb'))
P = TDPricer(g); rid = [P.idx[r] for r in roots]
G = nx.relabel_nodes(g, P.idx)
def branch(a):
    h = G.copy(); h.remove_node(a)
    S = max([c for c in nx.connected_components(h) if not any(r in c for r in rid)], key=len)
    nb = [x for x in G[a] if x in S]
    assert len(nb) == 1
    D = [nx.single_source_shortest_path_length(G, r)[a] + 1 for r in rid]
    return S, nb[0], [max(0, T - d) for d in D]
S, u, room = branch(P.idx[(12, 14)])
S2, u2, room2 = branch(P.idx[(14, 4)])
assert S2 <= S
print('w(S)', len(S), 'w(S2)', len(S2), 'rooms2', room2, flush=True)
Sidx, S2idx = np.array(sorted(S)), np.array(sorted(S2))
for E in json.loads(sys.argv[2]):
    for r in range(1, len(E) + 1):
        for E2 in itertools.combinations(E, r):
            if sum(room2[i] for i in E2) < len(S2):
                continue
            cg2.FORBID.clear(); cg2.FORCE.clear()
            for i in range(8):
                if i not in E:
                    cg2.FORBID[i] = Sidx
                elif i not in E2:
                    cg2.FORBID[i] = S2idx
            # robots of E2 must hold u2 (then u too, as u2 lies behind u); robots of E \ E2 must hold u
            for i in E:
                cg2.FORCE[i] = u2 if i in E2 else u
            t0 = time.time()
            res = cg2.config_lp_cuts(g, roots, T, pricer=P, time_limit=float(sys.argv[1]), stop_positive=True,
                                        alpha=0.9, init_cols=voronoi_cols(P, rid, T))
            print('case', E, 'S2 by', E2, 'LB %.4f' % res['lb'], 'rmp %.4f' % res['rmp'], 'it', res['it'],
                  '%.1fs' % (time.time() - t0), 'PROVEN EMPTY' if res['lb'] > 1e-6 else 'open', flush=True)
