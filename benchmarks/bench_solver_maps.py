"""The solver methods against the paper's heuristic on real maps (issue 9): ``milp`` and ``split-milp``
must never return a longer plan than ``heuristic``.

For every map of MAPS_DIR up to ``--max-side`` cells a side, 20 robots (no starts), improved variant, and
every range R, runs ``cover`` with the three methods and prints the **checked** makespans, which plan
each solver method kept (``model``: its own; ``heur``: the heuristic's paths, shorter), the model's
objective as an estimate in fine steps (tree cover: route cost of the heaviest tree; split: its makespan)
and the solver status.  ``ok`` when both solver makespans are at or below the heuristic's.  Maps with more
separate regions than robots are planned by every method with ``regions="largest"`` (marked ``*``), or
with the policy ``--regions`` gives (``1``: the whole team in the largest region).

    python benchmarks/bench_solver_maps.py MAPS_DIR [--ranges 1,2,3] [--robots 20] [--time-limit 20]
                                                    [--maps den312d,room] [--max-side 256] [--regions largest]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import sweepopt
from _maps import maps_in
from sweepopt.errors import SweepoptError, TooFewRobotsError


def run(path: Path, robots: int, r: int, limit: float, fallback: str | int = "largest") -> dict:
    inst = sweepopt.load_instance(path, robots=robots, range=r, variant="improved")
    out = {"regions": "all"}
    try:
        sweepopt.cover(inst, method="heuristic")
    except TooFewRobotsError:  # more separate regions than robots: every method covers the largest ones
        out["regions"] = fallback
    for m in ("heuristic", "split-milp", "milp"):
        t = time.perf_counter()
        plan = sweepopt.cover(inst, method=m, time_limit=limit, regions=out["regions"])
        rep = plan.report
        mvc = plan.meta.get("model_vs_checked", {})
        out[m] = {"makespan": rep["makespan"], "valid": rep.valid, "coverage": rep["coverage"],
                  "kept": {"model": "model", "heuristic": "heur"}.get(mvc.get("kept"), "-"),
                  "estimate": mvc.get("model_estimate"), "status": plan.solver.status if plan.solver else "-",
                  "seconds": time.perf_counter() - t}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("maps", help="folder of .map files (../shared/benchmarks/maps)")
    ap.add_argument("--ranges", default="1,2,3")
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=20.0, help="seconds for each solver method")
    ap.add_argument("--maps", dest="only", help="comma-separated name parts to keep")
    ap.add_argument("--max-side", type=int, default=256)
    ap.add_argument("--regions", default="largest",
                    help="region policy where the robots are fewer than the regions: largest, or a count M")
    args = ap.parse_args()
    fallback = int(args.regions) if args.regions.isdigit() else args.regions
    folder = Path(args.maps)
    parts = args.only.split(",") if args.only else None
    found = maps_in(folder, (lambda stem: any(s in stem for s in parts)) if parts else None, args.max_side)
    paths = sorted((g.n_free, p) for p, g in found)
    ranges = [int(x) for x in args.ranges.split(",")]
    head = (f"{'map':<24} {'R':>1} {'heur':>6} {'split':>6} {'kept':>5} {'est':>7} {'status':>11} {'milp':>6} {'kept':>5} "
            f"{'est':>7} {'status':>11} {'cov h/s/m %':>17} {'s/m s':>11} verdict")
    print(head)
    print("-" * len(head), flush=True)
    bad = 0
    for _, p in paths:
        for r in ranges:
            try:
                o = run(p, args.robots, r, args.time_limit, fallback)
            except SweepoptError as e:
                print(f"{p.stem:<24} {r:>1} error: {e}", flush=True)
                bad += 1
                continue
            h, s, m = o["heuristic"], o["split-milp"], o["milp"]
            ok = s["makespan"] <= h["makespan"] and m["makespan"] <= h["makespan"] and s["valid"] and m["valid"]
            bad += not ok

            def est(x):
                return f"{x['estimate']:7.1f}" if x["estimate"] is not None else f"{'-':>7}"
            cov = f"{100 * h['coverage']:.1f}/{100 * s['coverage']:.1f}/{100 * m['coverage']:.1f}"
            name = p.stem + ("*" if o["regions"] != "all" else "")
            print(f"{name:<24} {r:>1} {h['makespan']:>6} {s['makespan']:>6} {s['kept']:>5} {est(s)} {s['status']:>11} "
                  f"{m['makespan']:>6} {m['kept']:>5} {est(m)} {m['status']:>11} {cov:>17} "
                  f"{s['seconds']:5.1f}/{m['seconds']:5.1f} {'ok' if ok else 'ABOVE'}", flush=True)
    print(f"\n{bad} case(s) where a solver method's checked makespan is above the heuristic's (or failed)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
