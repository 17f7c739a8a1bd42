"""Does ``sweepopt sweep --time-limit T`` hold (issue 7, part 7)? The whole CLI command, timed.

For each map, range and limit, runs ``sweepopt sweep MAP --range R --direction D --time-limit T --json``
in a fresh process and prints its wall time against the limit (the target: within 10 % of it, plus
the start-up, measured as ``sweepopt --version``), whether the plan is secure, why it stopped, how many
steps it has and, for ``--direction best``, how many directions were ranked and whether the relay was
skipped.  Exit code 1 if a run went over.

    python benchmarks/bench_sweep_time_limit.py MAPS_DIR [--only orz900d] [--ranges 2 4] [--limits 60]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

from _maps import maps_in


def _timed(cmd: list[str]) -> tuple[float, subprocess.CompletedProcess]:
    t = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True)
    return time.perf_counter() - t, done


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("maps", help="folder of MovingAI .map files")
    ap.add_argument("--only", nargs="+", default=["orz900d"], help="map names (without .map); default orz900d")
    ap.add_argument("--ranges", type=int, nargs="+", default=[2, 4])
    ap.add_argument("--limits", type=float, nargs="+", default=[60.0], help="seconds")
    ap.add_argument("--direction", default="best")
    args = ap.parse_args(argv)
    maps = maps_in(args.maps, lambda stem: stem in args.only, max_side=1 << 30)
    startup, _ = _timed([sys.executable, "-m", "sweepopt", "--version"])
    print(f"start-up (sweepopt --version): {startup:.1f} s")
    head = (f"{'map':<16} {'R':>2} {'limit':>6} {'wall s':>7} {'held':>5} {'secure':>6} {'stopped':>8} "
            f"{'steps':>6} {'ranked':>6} relay")
    print(head)
    print("-" * len(head))
    over = 0
    for f, _grid in maps:
        for r in args.ranges:
            for limit in args.limits:
                wall, done = _timed([sys.executable, "-m", "sweepopt", "sweep", str(f), "--range", str(r),
                                     "--direction", args.direction, "--time-limit", str(limit), "--json"])
                if done.returncode not in (0, 1):
                    print(f"{f.stem:<16} {r:>2} {limit:>6.0f} error: {done.stderr.strip()[-200:]}")
                    over += 1
                    continue
                d = json.loads(done.stdout)
                held = wall <= 1.1 * limit + startup
                over += not held
                ranked = d.get("directions_ranked")
                print(f"{f.stem:<16} {r:>2} {limit:>6.0f} {wall:7.1f} {'yes' if held else 'NO':>5} "
                      f"{'yes' if d['secure'] else 'no':>6} {str(d.get('stopped')):>8} {d.get('mission_time'):>6} "
                      f"{'-' if ranked is None else len(ranked):>6} "
                      f"{'skipped' if d.get('relay_skipped') else d.get('pacing')}", flush=True)
    print("-" * len(head))
    print("every run within 10 % of its limit plus the start-up" if not over else f"{over} run(s) over the limit")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
