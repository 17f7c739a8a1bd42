"""Check the package's configuration-LP certificate (sweepopt.coverage.configlp) against proven optima.

For generated graphs (6-12 vertices, 2-3 robots, whole weights 1-3), every level from the optimum - 3 up to
the optimum: a level called infeasible must lie below the optimum, a cover must be a real one within the
level, and a level below the optimum the LP leaves open is counted (an integrality gap, not an error).

    python validate_package.py [trials]
"""
import random
import sys

import networkx as nx

from sweepopt.coverage.configlp import ConfigLP
from sweepopt.coverage.treecover import solve_treecover

if __name__ == "__main__":
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 400
    rng = random.Random(1)
    checked = wrong = left_open = 0
    for trial in range(trials):
        n, k = rng.randint(6, 12), rng.randint(2, 3)
        seed = rng.randint(0, 10**6)
        g = nx.random_labeled_tree(n, seed=seed) if rng.random() < 0.5 else \
            nx.connected_watts_strogatz_graph(n, 2, 0.3, seed=seed)
        for v in g:
            g.nodes[v]["weight"] = float(rng.randint(1, 3))
        roots = rng.sample(list(g), k)
        r = solve_treecover(g, roots, time_limit=10, probe=False, regroup=False)
        if r.solver.status != "optimal":
            continue
        opt = r.cover.makespan
        checked += 1
        c = ConfigLP(g, roots)
        for T in range(int(opt) - 3, int(opt) + 1):
            res = c.level(T)
            if res.status == "infeasible" and T >= opt - 1e-9:
                wrong += 1
                print("wrongly excluded:", trial, T, opt)
            if res.status == "cover":
                ms = max(sum(g.nodes[v]["weight"] for v in s) for s in res.sets)
                if ms > T + 1e-9 or set().union(*res.sets) != set(g) or T < opt - 1e-9:
                    wrong += 1
                    print("bad cover:", trial, T, opt)
            if res.status in ("lp-feasible", "stalled") and T < opt:
                left_open += 1
    print(f"graphs {checked}, wrong {wrong}, levels below the optimum left open {left_open}")
