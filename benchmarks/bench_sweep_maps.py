"""Sweep every map of a folder (up to a size) and print a table: robots vs bound, secure, rounds, seconds.

    python benchmarks/bench_sweep_maps.py ../shared/benchmarks/maps --range 4

Each map is swept top-to-bottom with the row-scan minimum team (or ``--robots``), checked by the one
checker and repaired for at most ``--max-rounds`` rounds or ``--time-limit`` seconds.  ``left`` is the
number of cells still contaminated at the end, ``recont`` the steps with a recontamination (cells just
ahead of the line that flicker count too), ``stopped`` why the repair loop ended.  ``--max-side`` bounds the maps taken (both
sides at most that many cells; the default 256 takes every map up to 256 x 256).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import sweepopt
from sweepopt.io.maps import load_map

DEFAULT_MAPS = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "maps"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("maps", nargs="?", type=Path, default=DEFAULT_MAPS, help="folder of .map files")
    ap.add_argument("--range", "-r", type=int, default=4, help="sensor range R (default 4)")
    ap.add_argument("--robots", type=int, help="team size (default: the row-scan minimum)")
    ap.add_argument("--direction", default="top-to-bottom")
    ap.add_argument("--max-rounds", type=int, default=20, help="repair rounds at most (default 20)")
    ap.add_argument("--max-side", type=int, default=256, help="skip maps with a side longer than this")
    ap.add_argument("--lines-at", default="zones", choices=["zones", "needs"],
                    help="initial sync lines where zones move (default) or only where needs change")
    ap.add_argument("--time-limit", type=float, default=120.0,
                    help="seconds per map after which no repair round starts (default 120)")
    ap.add_argument("--only", nargs="*", help="map names (stems) to run, default all")
    ap.add_argument("--json", type=Path, help="also write the rows as JSON to this file")
    args = ap.parse_args(argv)

    files = sorted(args.maps.glob("*.map"))
    rows = []
    header = f"{'map':<28} {'size':>9} {'robots':>6} {'bound':>5} {'secure':>6} {'rounds':>6} {'recont':>6} " \
             f"{'left':>6} {'T':>6} {'dist':>7} {'wait':>7} {'sec':>7}  stopped"
    print(header)
    print("-" * len(header))
    for f in files:
        if args.only and f.stem not in args.only:
            continue
        grid = load_map(f)
        if max(grid.shape) > args.max_side:
            continue
        inst = sweepopt.Instance(grid=grid, sensor=sweepopt.Sensor(args.range), direction=args.direction,
                                 max_rounds=args.max_rounds, name=f.stem, source=str(f))
        t0 = time.perf_counter()
        try:
            plan = sweepopt.sweep(inst, robots=args.robots, lines_at=args.lines_at, time_limit=args.time_limit)
            err = None
        except sweepopt.SweepoptError as e:
            plan, err = None, f"{type(e).__name__}: {e}"
        sec = time.perf_counter() - t0
        size = f"{grid.height}x{grid.width}"
        if plan is None:
            print(f"{f.stem:<28} {size:>9}  error after {sec:.1f} s: {err[:120]}")
            rows.append({"map": f.stem, "size": size, "error": err, "seconds": sec})
            continue
        r = plan.report
        row = {"map": f.stem, "size": size, "robots": plan.n_robots, "bound": plan.meta["min_robots"],
               "secure": bool(r["valid"]), "rounds": len(plan.meta["rounds"]),
               "recontaminations": r["recontaminations"], "contaminated_end": r["contaminated_end"],
               "mission_time": r["mission_time"], "distance": r["total_distance"], "waiting": r["total_waiting"],
               "unreachable": plan.meta["unreachable_cells"], "stopped": plan.meta["stopped"],
               "seconds": round(sec, 2)}
        rows.append(row)
        print(f"{f.stem:<28} {size:>9} {row['robots']:>6} {row['bound']:>5} {'yes' if row['secure'] else 'NO':>6} "
              f"{row['rounds']:>6} {row['recontaminations']:>6} {row['contaminated_end']:>6} {row['mission_time']:>6} "
              f"{row['distance']:>7} {row['waiting']:>7} {sec:>7.1f}  {row['stopped']}", flush=True)
    ok = sum(1 for r in rows if r.get("secure"))
    print(f"\n{ok} of {len(rows)} maps secure at R = {args.range}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
