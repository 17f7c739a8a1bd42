"""Branch-and-price at one level, with a line per node (twenty-sixth session; the search is the package's
:func:`sweepopt.coverage.branch.branch_and_price`).

    python branch_price.py INSTANCE.istc.json ROBOTS LEVEL SECONDS [FIRST]

Proves the levels FIRST .. LEVEL - 1 infeasible with the configuration LP alone (their columns carry over),
then branches at LEVEL for at most SECONDS and says what came of it: ``infeasible`` (every branch closed: no
cover of makespan LEVEL), ``cover`` (with the trees' weights) or what is left open.  Not part of the package;
nothing runs it in CI.
"""

from __future__ import annotations

import sys
import time

import sweepopt
from sweepopt.coverage.branch import branch_and_price
from sweepopt.coverage.configlp import ConfigLP
from sweepopt.coverage.tree_plans import tree_setup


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
    count = iter(range(1, 1 << 30))

    def node(r, left: int) -> None:
        print(f"node {next(count)}: {r.status} {r.reason} lb {r.lb:.4f} it {r.iterations} {r.seconds:.1f} s, "
              f"{left} open", flush=True)

    out = branch_and_price(clp, level, seconds, progress=node)
    if out.status == "cover":
        g = decomp.graph
        print("cover weights", [int(sum(g.nodes[v].get("weight", 1) for v in s)) for s in out.sets])
    print(f"level {level:g}: {out.status} {out.reason} after {out.nodes} nodes (depth {out.depth}), {out.open} open, "
          f"{out.seconds:.1f} s (all {time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
