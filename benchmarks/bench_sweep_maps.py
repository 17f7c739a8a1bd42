"""Sweep every map of a folder (up to a size) and print a table: team against both bounds, secure, times.

    python benchmarks/bench_sweep_maps.py ../shared/benchmarks/maps --ranges 2,4
    python benchmarks/bench_sweep_maps.py --method best --only room-32-32-4 maze-32-32-2 --ranges 2
    python benchmarks/bench_sweep_maps.py --method heuristic --max-side 64 --json rows.json

Each map is swept (``--direction``, default top-to-bottom; ``best`` lets each method pick) with the
method's own default team (``milp``: the assignment bound; ``heuristic``: the row scan) or
``--robots``, within ``--time-limit`` seconds per map and range, and judged by the one checker.  The
columns: ``robots``; ``scan`` and ``assign``, the row-scan and the assignment bound; ``secure``;
``T`` the mission time, ``dist`` the total distance, ``wait`` the total waiting; ``forced`` the moves the
milp executor had to force (``-`` for the heuristic); ``sec`` the wall time; ``stopped`` why the method
ended (``secure``, ``time``, ``forced``, ``stalled``, or the heuristic's ``rounds`` / ``no repair left``).
With ``--method best`` one line per candidate follows the chosen one.  ``--max-side`` bounds the maps
taken (both sides at most that many cells; default 256).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import sweepopt
from _maps import maps_in

DEFAULT_MAPS = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "maps"

COLUMNS = ["map", "size", "R", "method", "robots", "scan", "assign", "secure", "T", "dist", "wait", "forced", "sec",
           "stopped"]
WIDTHS = [26, 9, 2, 14, 6, 5, 6, 6, 6, 7, 7, 6, 7, 0]


def _line(values: list) -> str:
    out = []
    for v, w, name in zip(values, WIDTHS, COLUMNS):
        s = "-" if v is None else (f"{v:.1f}" if isinstance(v, float) else str(v))
        out.append(s.ljust(w) if name in ("map", "method", "stopped") else s.rjust(w))
    return " ".join(out).rstrip()


def row_of(name: str, size: str, radius: int, plan, seconds: float) -> dict:
    """One table row from a checked sweep plan."""
    rep, meta = plan.report, plan.meta
    bounds = meta.get("bounds") or {}
    ex = meta.get("executor") or {}
    return {"map": name, "size": size, "range": radius, "method": plan.method, "robots": plan.n_robots,
            "row_scan": bounds.get("row_scan", meta.get("min_robots")), "assignment": bounds.get("assignment"),
            "secure": bool(rep["valid"]), "mission_time": rep["mission_time"], "distance": rep["total_distance"],
            "waiting": rep["total_waiting"], "forced": ex.get("forced"), "contaminated_end": rep["contaminated_end"],
            "stopped": meta.get("stopped"), "direction": meta.get("direction"),
            "assignment_model": {k: meta["assignment"].get(k) for k in ("status", "columns", "rows", "time", "gap")}
            if meta.get("assignment") else None,
            "pacing": meta.get("pacing"), "lanes": meta.get("lanes"), "chain": meta.get("chain"),
            "links": meta.get("links"),
            "assignment_kind": (meta.get("assignment") or {}).get("kind"), "clearing_order": meta.get("clearing_order"),
            "paced": meta.get("paced"), "teams": meta.get("teams"),
            "candidates": meta.get("candidates"), "seconds": round(seconds, 2)}


def _print_row(row: dict) -> None:
    print(_line([row["map"], row["size"], row["range"], row["method"], row["robots"], row["row_scan"],
                 row["assignment"], "yes" if row["secure"] else "NO", row["mission_time"], row["distance"],
                 row["waiting"], row["forced"], row["seconds"], row["stopped"]]), flush=True)
    for c in row.get("candidates") or []:
        print(_line(["", "", "", f"  {c['method']}", c["robots"], None, None,
                     "yes" if c["secure"] else "NO", c["mission_time"], c["total_distance"], c["total_waiting"], None,
                     c["seconds"], c.get("stopped") or c.get("error")]), flush=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("maps", nargs="?", type=Path, default=DEFAULT_MAPS, help="folder of .map files")
    ap.add_argument("--method", "-m", default="milp", help="milp (default), heuristic or best")
    ap.add_argument("--ranges", default="4", help="comma-separated sensor ranges (default 4)")
    ap.add_argument("--range", "-r", type=int, help="one range (same as --ranges R)")
    ap.add_argument("--robots", type=int, help="team size (default: the method's bound)")
    ap.add_argument("--direction", default="top-to-bottom", help="one of the four directions, or best")
    ap.add_argument("--max-rounds", type=int, default=20, help="heuristic: repair rounds at most (default 20)")
    ap.add_argument("--max-side", type=int, default=256, help="skip maps with a side longer than this")
    ap.add_argument("--time-limit", type=float, default=120.0, help="seconds per map and range (default 120)")
    ap.add_argument("--only", nargs="*", help="map names (stems) to run, default all")
    ap.add_argument("--json", type=Path, help="also write the rows as JSON to this file")
    args = ap.parse_args(argv)
    sweepopt.registry.SWEEP_METHODS.check(args.method)
    ranges = [args.range] if args.range is not None else [int(x) for x in args.ranges.split(",") if x.strip()]

    maps = maps_in(args.maps, (lambda stem: stem in set(args.only)) if args.only else None, args.max_side)
    rows = []
    header = _line(COLUMNS)
    print(header)
    print("-" * len(header))
    for f, grid in maps:
        size = f"{grid.height}x{grid.width}"
        for radius in ranges:
            inst = sweepopt.Instance(grid=grid, sensor=sweepopt.Sensor(radius), max_rounds=args.max_rounds,
                                     name=f.stem, source=str(f))
            t0 = time.perf_counter()
            try:
                plan = sweepopt.sweep(inst, args.method, robots=args.robots, direction=args.direction,
                                      time_limit=args.time_limit)
            except sweepopt.SweepoptError as e:
                sec = time.perf_counter() - t0
                err = f"{type(e).__name__}: {e}"
                print(f"{f.stem:<26} {size:>9} {radius:>2}  error after {sec:.1f} s: {err[:120]}", flush=True)
                rows.append({"map": f.stem, "size": size, "range": radius, "method": args.method, "error": err,
                             "seconds": round(sec, 2)})
                continue
            row = row_of(f.stem, size, radius, plan, time.perf_counter() - t0)
            rows.append(row)
            _print_row(row)
    done = [r for r in rows if "error" not in r]
    ok = sum(1 for r in done if r["secure"])
    print(f"\n{ok} of {len(rows)} runs secure ({args.method}, R = {', '.join(map(str, ranges))})")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
