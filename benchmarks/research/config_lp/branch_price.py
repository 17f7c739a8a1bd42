"""Depth-first branch-and-price at one level, on the package's configuration LP (twenty-sixth session).

    python branch_price.py INSTANCE.istc.json ROBOTS LEVEL SECONDS [FIRST]

Proves the levels FIRST .. LEVEL - 1 infeasible with the LP alone (their columns carry over), then branches at
LEVEL on one robot and one vertex: first "robot i holds v" (``ConfigLP.level(force=...)``), then "robot i does
not" (``forbid``).  The pair is the one whose share in the master's mix is most fractional, weighed by the
weight robot i can reach only through v (so cut vertices in front of large branches go first).  A node the
LP proves infeasible is closed; a node whose integer master finds a cover ends the search with it.  Prints
one line per node; at the end ``closed`` (every branch infeasible: no cover of makespan LEVEL) or what is
left open.  Not part of the package; nothing runs it in CI.
"""

from __future__ import annotations

import sys
import time

import networkx as nx
import numpy as np

import sweepopt
from sweepopt.coverage.configlp import ConfigLP
from sweepopt.coverage.tree_plans import tree_setup


def behind_weights(clp: ConfigLP) -> np.ndarray:
    """``B[i, a]``: the weight robot ``i`` can reach only through the cut vertex ``a`` (0 elsewhere)."""
    h, w = clp._h, clp.pricer.w
    out = np.zeros((clp.k, clp.pricer.n))
    for a in nx.articulation_points(h):
        for comp in nx.connected_components(h.subgraph([v for v in h if v != a])):
            wc = float(w[list(comp)].sum())
            for i, r in enumerate(clp.rid):
                if r not in comp:
                    out[i, a] += wc
    return out


def cover_from_mix(clp: ConfigLP, mix: np.ndarray, level: float) -> list | None:
    """Robot ``i``'s set: its root and the vertices where its share is above 1/2; the sets as graph nodes when
    they are a cover of makespan ``level`` (connected, within each room, every vertex held), else ``None``."""
    P, rooms = clp.pricer, clp.rooms(level)
    sets = [set(np.flatnonzero(mix[i] > 0.5).tolist()) | {clp.rid[i]} for i in range(clp.k)]
    ok = (set().union(*sets) == set(range(P.n))
          and all(float(P.w[list(s)].sum()) <= rooms[i] + 1e-9 and nx.is_connected(clp._h.subgraph(s))
                  for i, s in enumerate(sets)))
    print("  integral mix:", "a cover" if ok else "not a cover", [int(P.w[list(s)].sum()) for s in sets],
          "robots' shares", np.round(mix.max(axis=1), 3).tolist(), flush=True)
    return [{P.nodes[v] for v in s} for s in sets] if ok else None


def branch_and_price(clp: ConfigLP, level: float, seconds: float) -> dict:
    behind = behind_weights(clp)
    t0 = time.perf_counter()
    stack = [({}, {}, 0)]
    nodes = 0
    while stack:
        left = seconds - (time.perf_counter() - t0)
        if left <= 0:
            return {"status": "time", "nodes": nodes, "open": len(stack), "seconds": time.perf_counter() - t0}
        forbid, force, depth = stack.pop()
        r = clp.level(level, left, forbid=forbid, force=force, cover_seconds=1.0)
        nodes += 1
        print(f"node {nodes} depth {depth} {r.status} {r.reason} lb {r.lb:.4f} it {r.iterations} "
              f"{r.seconds:.1f}s open {len(stack)}", flush=True)
        if r.status == "infeasible":
            continue
        if r.status == "cover":
            return {"status": "cover", "nodes": nodes, "sets": r.sets, "seconds": time.perf_counter() - t0}
        if r.status in ("time", "error") or r.mix is None:
            return {"status": r.status, "nodes": nodes, "open": len(stack) + 1, "seconds": time.perf_counter() - t0}
        frac = np.minimum(r.mix, 1 - r.mix)
        for fixed in (force, forbid):
            for i, vs in fixed.items():
                frac[i, list(vs)] = 0.0
        score = frac * behind if (frac * behind).max() > 1e-6 else frac
        i, v = (int(x) for x in np.unravel_index(np.argmax(score), score.shape))
        if frac[i, v] < 1e-6:  # every free share is whole: read the cover off the mix, or say why not
            sets = cover_from_mix(clp, r.mix, level)
            if sets is not None:
                return {"status": "cover", "nodes": nodes, "sets": sets, "seconds": time.perf_counter() - t0}
            return {"status": "integral", "nodes": nodes, "open": len(stack), "seconds": time.perf_counter() - t0}
        no = {a: set(b) for a, b in forbid.items()}
        no.setdefault(i, set()).add(v)
        yes = {a: set(b) for a, b in force.items()}
        yes.setdefault(i, set()).add(v)
        stack.append((no, force, depth + 1))
        stack.append((forbid, yes, depth + 1))
    return {"status": "closed", "nodes": nodes, "seconds": time.perf_counter() - t0}


def main() -> None:
    path, robots, level, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
    first = int(sys.argv[5]) if len(sys.argv) > 5 else int(level) - 1
    inst = sweepopt.load_instance(path, robots=robots)
    decomp, roots, _ = tree_setup(inst, None)
    clp = ConfigLP(decomp.graph, roots)
    t0 = time.perf_counter()
    for lv in range(first, int(level)):
        r = clp.level(lv)
        print(f"level {lv}: {r.status} {r.reason} ({r.seconds:.1f} s)", flush=True)
    out = branch_and_price(clp, level, seconds)
    if out["status"] == "cover":
        print("cover weights", [int(sum(decomp.graph.nodes[v].get("weight", 1) for v in s)) for s in out["sets"]])
    print(f"level {level:g}: {out['status']} after {out['nodes']} nodes, {out.get('open', 0)} open, "
          f"{out['seconds']:.1f} s (all {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
