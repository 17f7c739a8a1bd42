"""Speed of the configuration LP's exact pricing (``coverage.tdprice``) on the published maze instances.

For each instance: its mega-cell graph's size and tree decomposition, then the column generation of one level
(``ConfigLP.level``) with every pricing call recorded, and those calls replayed: milliseconds per call, and
the share of the level's time the pricing took.  The level is the one just below the row's best published
makespan, where the LP has the most work (maze_large k = 8: 73).

    python benchmarks/bench_pricing.py [MCPP_DIR] [--rows maze_large maze_medium]

Before the compiled tables (the dictionaries of states of the twenty-eighth session) maze_large k = 8 took 36 ms
per call on this 2-core machine, 92 % of a branch-and-price node.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import sweepopt
from _maps import DEFAULT_MCPP, mcpp_instances
from sweepopt.coverage.configlp import ConfigLP, applicable
from sweepopt.coverage.tree_plans import tree_setup

#: (instance file, robots, level)
ROWS = [("maze_medium-20x20-k6.istc.json", 4, 63.0), ("maze_large-30x30-k8.istc.json", 8, 73.0)]


def run(path: Path, robots: int, level: float) -> dict:
    inst = sweepopt.load_instance(path, robots=robots)
    decomp, roots, _ = tree_setup(inst, None)
    ok, why = applicable(decomp.graph, roots)
    if not ok:
        return {"instance": path.name, "skipped": why}
    t = time.perf_counter()
    clp = ConfigLP(decomp.graph, roots)
    build = time.perf_counter() - t
    P = clp.pricer
    calls: list = []
    price = P.price

    def recorded(root, prize, room, trace=True, allowed=None):
        t0 = time.perf_counter()
        out = price(root, prize, room, trace=trace, allowed=allowed)
        calls.append((root, np.array(prize), room, None if allowed is None else np.array(allowed),
                      time.perf_counter() - t0))
        return out

    P.price = recorded
    r = clp.level(level)
    P.price = price
    spent = sum(c[-1] for c in calls)
    t = time.perf_counter()
    for root, prize, room, allowed, _s in calls:
        price(root, prize, room, allowed=allowed)
    replay = time.perf_counter() - t
    return {"instance": path.name, "k": robots, "vertices": P.n, "bags": len(P.bags), "width": P.width,
            "build_s": build, "level": level, "status": r.status, "level_s": r.seconds, "calls": len(calls),
            "ms_per_call": 1000 * replay / max(1, len(calls)), "pricing_share": spent / max(r.seconds, 1e-9)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mcpp", nargs="?", default=str(DEFAULT_MCPP))
    ap.add_argument("--rows", nargs="*", help="only instances whose name contains one of these")
    args = ap.parse_args()
    base = mcpp_instances(args.mcpp)
    head = (f"{'instance':<32} {'k':>2} {'n':>5} {'bags':>5} {'width':>5} {'build s':>7} {'level':>5} "
            f"{'status':>12} {'level s':>7} {'calls':>6} {'ms/call':>7} {'pricing':>7}")
    print(head)
    print("-" * len(head))
    for name, k, level in ROWS:
        if args.rows and not any(r in name for r in args.rows):
            continue
        out = run(base / name, k, level)
        if "skipped" in out:
            print(f"{name:<32} skipped: {out['skipped']}")
            continue
        print(f"{name:<32} {k:>2} {out['vertices']:>5} {out['bags']:>5} {out['width']:>5} {out['build_s']:>7.2f} "
              f"{level:>5g} {out['status']:>12} {out['level_s']:>7.2f} {out['calls']:>6} {out['ms_per_call']:>7.2f} "
              f"{100 * out['pricing_share']:>6.0f}%", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
