"""Rooted tree cover at one level ``T`` as an exact MILP on the block-cut structure (twenty-seventh session).

    python block_flow.py INSTANCE.istc.json ROBOTS T SECONDS [--cuts] [--fix PLAN.json --free 2,4,5,6,7]

Robot ``i`` holds ``x[i, v]``.  Every vertex is held; each robot holds its root and at most ``T`` vertices (unit
weights only) and nothing farther than ``T - 1`` steps.  Connectivity is split by blocks:

* ``x[i, v] <= x[i, idom_i(v)]``: the cut vertices on every root-``v`` path (immediate dominators from the root);
  on a bridge this is the whole connectivity condition;
* in each block ``B`` of more than two vertices, a flow from robot ``i``'s entry ``e`` (the vertex of ``B``
  nearest its root), capacity ``|B| - 1`` on the arcs between held vertices, each held vertex but ``e`` taking
  one unit: a set's part in a block is connected in that block and holds the entry.

Exact: a connected rooted set meets each block in a connected part holding the entry, and the parts chain up the
block-cut tree.  ``--cuts`` adds the configuration LP's entry cuts at ``T``.  ``--fix`` keeps the trees of a plan
(``sweepopt cover ... --out PLAN.json``) for the robots not in ``--free`` and solves only those (a large-neighbourhood
step: the free robots must cover what the kept trees leave).  Prints HiGHS's status; a solution is checked.
Not part of the package; nothing runs it in CI.
"""

from __future__ import annotations

import argparse
import json
import time

import highspy
import networkx as nx

import sweepopt
from sweepopt.coverage.tree_plans import tree_setup


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("instance"); ap.add_argument("robots", type=int); ap.add_argument("T", type=int)
    ap.add_argument("seconds", type=float)
    ap.add_argument("--cuts", action="store_true"); ap.add_argument("--fix"); ap.add_argument("--free")
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    decomp, roots, _ = tree_setup(sweepopt.load_instance(a.instance, robots=a.robots), None)
    g, T, k = decomp.graph, a.T, len(roots)
    kept: dict[int, set] = {}
    if a.fix:
        trees = [{tuple(v) for v in t} for t in json.load(open(a.fix))["meta"]["tree_nodes"]]
        free = {int(c) for c in a.free.split(",")} if a.free else set(range(k))
        kept = {j: trees[j] for j in range(k) if j not in free}
    free = [i for i in range(k) if i not in kept]
    held = set().union(*kept.values()) if kept else set()
    nodes = list(g)
    dist = {i: nx.single_source_shortest_path_length(g, roots[i]) for i in free}
    blocks = [set(b) for b in nx.biconnected_components(g) if len(b) > 2]
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", a.threads)
    h.setOptionValue("time_limit", a.seconds)
    x = {(i, v): h.addBinary() for i in free for v in nodes if dist[i].get(v, T) + 1 <= T}
    for v in nodes:
        if v not in held:
            h.addConstr(sum(x[i, v] for i in free if (i, v) in x) >= 1)
    directed = g.to_directed()
    for i in free:
        r = roots[i]
        dom = nx.immediate_dominators(directed, r)
        h.addConstr(x[i, r] == 1)
        h.addConstr(sum(x[i, v] for v in nodes if (i, v) in x) <= T)
        for v in nodes:
            if (i, v) in x and v != r and (i, dom[v]) in x:
                h.addConstr(x[i, v] <= x[i, dom[v]])
        for B in blocks:
            e = min(B, key=lambda v: dist[i].get(v, T))
            if (i, e) not in x:
                continue
            f = {}
            for u in B:
                for w in g[u]:
                    if w in B and w != e and (i, u) in x and (i, w) in x:
                        f[u, w] = h.addVariable(lb=0, ub=len(B) - 1)
                        h.addConstr(f[u, w] <= (len(B) - 1) * x[i, u])
                        h.addConstr(f[u, w] <= (len(B) - 1) * x[i, w])
            for v in B:
                if v != e and (i, v) in x:
                    h.addConstr(sum(f[u, v] for u in g[v] if (u, v) in f)
                                - sum(f[v, w] for w in g[v] if (v, w) in f) == x[i, v])
    if a.cuts:
        from sweepopt.coverage.configlp import ConfigLP

        clp = ConfigLP(g, roots)
        added = 0
        for c in clp.entry_cuts(T) or []:
            v = clp.pricer.nodes[c.a]
            members = [i for i in free if c.members[i] and (i, v) in x]
            if members and not kept:  # with kept trees the cuts' counts would have to be reduced: skipped
                h.addConstr(sum(x[i, v] for i in members) >= float(c.m))
                added += 1
        print(f"entry cuts: {added}")
    h.setObjective(sum(x.values()))  # the fewest vertices held: the least overlap
    t0 = time.perf_counter()
    h.run()
    print(f"T = {T}, free robots {free}: {h.modelStatusToString(h.getModelStatus())} in {time.perf_counter() - t0:.1f} s")
    if h.getInfo().primal_solution_status == 2:
        val = h.getSolution().col_value
        sets = [kept.get(i) or {v for v in nodes if (i, v) in x and val[x[i, v].index] > 0.5} for i in range(k)]
        ok = all(roots[i] in s and nx.is_connected(g.subgraph(s)) for i, s in enumerate(sets))
        print("sizes", [len(s) for s in sets], "connected and rooted:", ok,
              "covers:", set().union(*sets) == set(nodes))


if __name__ == "__main__":
    main()
