"""Complete coverage against the improved variant (issue 9): every map up to 256 a side, per range and method.

For each map (both sides at most ``--max-side``), range and method, plans the improved variant and the
complete one (the same method, then viewpoints for the cells it misses), both checked, and prints one
row: coverage of the visible free cells, checked makespan, ratio to the checker's lower bound and
seconds, for each; the complete plan's viewpoints, its makespan over the improved one's and whether
the checker passed it.  A summary follows (maps at 100 %, worst ratio, worst seconds).  A map with more
separate regions than robots is planned with ``regions="largest"`` (method shown as ``heur/larg``): the
regions no robot reaches are unseeable, counted in the row and the summary.

    python benchmarks/bench_cover_complete.py MAPS_DIR [--ranges 1 2 3] [--methods heuristic] [--robots 20]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import sweepopt
from _maps import maps_in
from sweepopt.errors import SweepoptError, TooFewRobotsError


def _run(inst, method: str, variant: str, time_limit: float, **opts):
    t = time.perf_counter()
    plan = sweepopt.cover(inst, method=method, variant=variant, time_limit=time_limit, **opts)
    return plan, time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("maps", help="folder of MovingAI .map files")
    ap.add_argument("--ranges", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--methods", nargs="+", default=["heuristic"])
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--max-side", type=int, default=256)
    ap.add_argument("--time-limit", type=float, default=30.0, help="per plan, for the solver methods")
    ap.add_argument("--only", nargs="*", help="map names (without .map) to run, default all")
    args = ap.parse_args(argv)
    folder = Path(args.maps)
    maps = maps_in(folder, (lambda stem: stem in args.only) if args.only else None, args.max_side)
    head = (f"{'map':<24} {'method':<10} {'R':>1} | {'impr cov%':>9} {'mksp':>5} {'x lb':>5} {'s':>5} | "
            f"{'cmpl cov%':>9} {'mksp':>5} {'x lb':>5} {'s':>5} {'vps':>4} {'x impr':>6} {'check':>6}")
    print(head)
    print("-" * len(head))
    rows = []
    for f, g in maps:
        for method in args.methods:
            for r in args.ranges:
                inst = sweepopt.load_instance(f).replace(robots=args.robots, range=r)
                opts, label = {}, method
                try:
                    try:
                        imp, ti = _run(inst, method, "improved", args.time_limit)
                    except TooFewRobotsError:
                        if method != "heuristic":
                            raise
                        # more regions than robots: cover the largest; the others are named unseeable
                        opts, label = {"regions": "largest"}, "heur/larg"
                        imp, ti = _run(inst, method, "improved", args.time_limit, **opts)
                    com, tc = _run(inst, method, "complete", args.time_limit, **opts)
                except SweepoptError as e:
                    print(f"{f.stem:<24} {label:<10} {r:>1} | error: {e}")
                    continue
                a, b = imp.report, com.report
                ratio = b["makespan"] / a["makespan"] if a["makespan"] else 1.0
                row = dict(map=f.stem, method=label, R=r, imp_cov=a["coverage_visible"], imp_mk=a["makespan"],
                           imp_lb=a["ratio_to_bound"], imp_s=ti, cov=b["coverage_visible"], mk=b["makespan"],
                           lb=b["ratio_to_bound"], s=tc, vps=len(com.meta.get("complete", {}).get("viewpoints", [])),
                           ratio=ratio, valid=b.valid, unseeable=len(b["unseeable"]))
                rows.append(row)
                lb = (lambda x: f"{x:5.2f}" if x else "    -")
                print(f"{f.stem:<24} {label:<10} {r:>1} | {100 * row['imp_cov']:9.2f} {row['imp_mk']:5d} {lb(row['imp_lb'])} "
                      f"{ti:5.1f} | {100 * row['cov']:9.2f} {row['mk']:5d} {lb(row['lb'])} {tc:5.1f} {row['vps']:4d} "
                      f"{ratio:6.3f} {'PASSED' if row['valid'] else 'FAILED':>6}"
                      + (f"  ({row['unseeable']} cells in regions no robot reaches)" if row["unseeable"] else ""),
                      flush=True)
    if not rows:
        return 1
    full = sum(1 for x in rows if x["cov"] == 1.0 and x["valid"])
    worst = max(rows, key=lambda x: x["ratio"])
    slow = max(rows, key=lambda x: x["s"])
    within = sum(1 for x in rows if x["ratio"] <= 1.15)
    print("-" * len(head))
    print(f"{len(rows)} plans on {len(maps)} maps: {full} sense 100 % of the visible free cells and pass the checker; "
          f"{within} within 1.15 x the improved makespan")
    print(f"worst makespan ratio {worst['ratio']:.3f} ({worst['map']}, {worst['method']}, R = {worst['R']}); "
          f"slowest complete plan {slow['s']:.1f} s ({slow['map']}, {slow['method']}, R = {slow['R']}); "
          f"cells nothing can see: {sum(x['unseeable'] for x in rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
