"""Min-max tree cover on the published MCPP instances (issue 4): paper heuristic, local search, MILP.

For every row of ``REFERENCE.md`` (instance, k = first k roots) prints, in the MIP-MCPP unit (the cost
of the longest robot's path, one fine move = mean terrain weight of its two blocks / 4; unweighted: fine
moves / 4), the **checker's** makespan of the paper's heuristic (``method="heuristic"``), of the local
search (``"forest"``) and of the MILP (``"milp"``, HiGHS, warm-started from the local search), then the
MILP's bound (the best of HiGHS's and the bound probe's), gap, the local search's cover after regrouping
(``regroup``, the main MIP's warm start; ``-`` when it did not run), the LP relaxation, the bottleneck bound
(``bneck``) and the probe's (``probe``: levels it proved infeasible, plus one; ``-`` when it proved none
or did not run), status, HiGHS's solve time (``mip s``) and the whole ``cover(method="milp")`` call
(``wall s``: local search, LP bound, MIP and the check; the time limit bounds all but the check), and
the best published number of the row.  ``verdict`` is
``proved`` when the published optimum is matched and proven, ``<= best`` when the MILP's checked
makespan is no worse than the row's best published number, ``MISS`` otherwise.

    python benchmarks/bench_mcpp.py [MCPP_DIR] [--time-limit 60] [--time-limit-other 120] [--rows floor_small]
                                    [--gap-rows]

Weighted rows (terrain_*) minimise the checked makespan (sum of the tree's node weights); the
published MIP minimised tau (sum of the tree's edge weights), so its makespan is not the optimum of
ours; ``--tau`` also solves terrain_small k = 2 with the published objective to show its tau.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import sweepopt
from _maps import DEFAULT_MCPP, mcpp_instances

# instance, k, published best makespan of the row (the smallest of MFC, MSTC*, DARP, MIP, LS-MCPP),
# published proven MIP optimum (target: prove it within the time limit) or None
ROWS = [
    ("floor_small-5x10-k4", 2, 25.0, 25.0),
    ("floor_small-5x10-k4", 4, 16.0, 16.0),
    ("maze_small-10x10-k6", 2, 46.0, 46.0),
    ("maze_small-10x10-k6", 4, 21.75, 22.0),
    ("maze_small-10x10-k6", 6, 10.25, 11.0),
    ("maze_medium-20x20-k6", 2, 127.25, None),
    ("maze_medium-20x20-k6", 4, 84.5, None),
    ("maze_medium-20x20-k6", 6, 52.0, None),
    ("floor_medium-20x20-k12", 4, 81.0, None),
    ("floor_medium-20x20-k12", 8, 41.0, None),
    ("floor_medium-20x20-k12", 12, 27.0, None),
    ("floor_large-30x30-k4", 2, 380.0, None),
    ("floor_large-30x30-k4", 4, 190.0, None),
    ("maze_large-30x30-k8", 8, 91.0, None),
    ("terrain_small-10x10-k8", 2, 97.496, 97.496),
    ("terrain_small-10x10-k8", 4, 50.856, None),
    ("terrain_small-10x10-k8", 8, 28.407, None),
    ("terrain_medium-20x20-k4", 4, 246.707, None),
    ("terrain_large_1-32x32-k4", 4, 419.092, None),
    ("terrain_large_2-32x32-k4", 4, 454.402, None),
]


# the rows that stop at the time limit; issue 9's target is a gap of at most 2 % at 120 s
GAP_ROWS = {("maze_medium-20x20-k6", 4), ("maze_large-30x30-k8", 8), ("terrain_large_1-32x32-k4", 4)}


def mcpp_unit(report: dict) -> float:
    """The checker's makespan in the MIP-MCPP unit (sensor range 0: one coarse block = 2 x 2 cells)."""
    cost = report.get("weighted_makespan")
    return (cost if cost is not None else report["makespan"]) / 4.0


def fmt(x, width=8, digits=3) -> str:
    if x is None:
        return f"{'-':>{width}}"
    if isinstance(x, str):
        return f"{x:>{width}}"
    return f"{x:>{width}.{digits}f}"


def run_row(path: Path, k: int, limit: float, seed: int) -> dict:
    inst = sweepopt.load_instance(path, robots=k)
    out: dict = {}
    t = time.perf_counter()
    h = sweepopt.cover(inst, method="heuristic")
    out["heuristic"] = mcpp_unit(h.report) if h.report["coverage"] == 1.0 else None
    out["heuristic_time"] = time.perf_counter() - t
    t = time.perf_counter()
    f = sweepopt.cover(inst, method="forest", seed=seed, time_limit=min(10.0, limit / 4))
    out["forest"] = mcpp_unit(f.report) if f.report["coverage"] == 1.0 else None
    out["forest_time"] = time.perf_counter() - t
    t = time.perf_counter()
    m = sweepopt.cover(inst, method="milp", time_limit=limit, gap=1e-4, seed=seed)
    out["wall"] = time.perf_counter() - t
    rep = m.report
    out["valid"] = bool(rep["valid"] and rep["coverage"] == 1.0)
    out["milp"] = mcpp_unit(rep)
    out["predicted"] = m.meta["makespan_mcpp"]
    s = m.solver
    out.update(status=s.status, bound=s.bound, gap=s.gap, time=s.time, nodes=s.nodes,
               lp=s.bounds.get("lp"), trivial=s.bounds.get("trivial"), bneck=s.bounds.get("bottleneck"),
               probe=s.bounds.get("probe"), source=m.meta["source"])
    rg = (m.meta.get("model") or {}).get("regroup") or {}
    out["regroup"] = rg.get("makespan") if rg.get("run") else None
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mcpp", nargs="?", default=str(DEFAULT_MCPP))
    ap.add_argument("--time-limit", type=float, default=60.0, help="MILP seconds on the rows with a published optimum")
    ap.add_argument("--time-limit-other", type=float, default=120.0, help="MILP seconds on the other rows")
    ap.add_argument("--rows", nargs="*", help="only instances whose name contains one of these")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tau", action="store_true", help="also solve terrain_small k=2 with the published tau objective")
    ap.add_argument("--gap-rows", action="store_true",
                    help="only the rows that stop at the time limit (issue 9 target: gap <= 2 %% at 120 s)")
    args = ap.parse_args()
    base = mcpp_instances(args.mcpp)
    head = (f"{'instance':<26} {'k':>2} {'heur':>8} {'forest':>8} {'milp':>8} {'bound':>8} {'gap%':>6} "
            f"{'regroup':>8} {'lp':>8} {'bneck':>8} {'probe':>8} {'status':>9} {'mip s':>6} {'wall s':>6} {'best':>8} {'verdict':>8} "
            "checked")
    print(head)
    print("-" * len(head))
    misses = 0
    gaps = []
    for name, k, best, optimum in ROWS:
        if args.rows and not any(r in name for r in args.rows):
            continue
        if args.gap_rows and (name, k) not in GAP_ROWS:
            continue
        limit = args.time_limit if optimum is not None else args.time_limit_other
        r = run_row(base / f"{name}.istc.json", k, limit, args.seed)
        ms = r["milp"]
        if optimum is not None and r["status"] == "optimal" and ms <= optimum + 1e-3:
            verdict = "proved"
        elif ms <= best + 1e-3:
            verdict = "<= best"
        else:
            verdict = "MISS"
            misses += 1
        gap = None if r["gap"] is None else 100 * r["gap"]
        gaps.append((name, k, gap))
        print(f"{name:<26} {k:>2} {fmt(r['heuristic'])} {fmt(r['forest'])} {fmt(ms)} {fmt(r['bound'])} "
              f"{fmt(gap, 6, 2)} {fmt(r['regroup'])} {fmt(r['lp'])} {fmt(r['bneck'])} {fmt(r['probe'])} {r['status']:>9} {r['time']:>6.1f} "
              f"{r['wall']:>6.1f} {best:>8.3f} {verdict:>8} "
              f"{'yes' if r['valid'] else 'NO'}", flush=True)
    if args.tau:
        from sweepopt.coverage.decompose import decompose
        from sweepopt.coverage.forest import roots_of
        from sweepopt.coverage.treecover import solve_treecover

        inst = sweepopt.load_instance(base / "terrain_small-10x10-k8.istc.json", robots=2)
        d = decompose(inst.grid, inst.sensor, "basic")
        res = solve_treecover(d.graph, roots_of(inst, d, True), objective="tau", time_limit=args.time_limit)
        s = res.solver
        print(f"\nterrain_small k=2, objective tau: tau {s.objective:.3f} (published 91.647), bound {s.bound:.3f}, "
              f"{s.status}, {s.time:.1f} s; makespan of that cover {res.cover.makespan:.3f}")
    print(f"\n{misses} row(s) missed")
    if args.gap_rows:
        over = [(n, k, g) for n, k, g in gaps if g is None or g > 2.0 + 1e-9]
        print("gap target (<= 2 % at the time limit): " + ", ".join(
            f"{n} k={k} {'-' if g is None else f'{g:.2f} %'}" for n, k, g in gaps)
              + f"; {len(over)} row(s) above it")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
