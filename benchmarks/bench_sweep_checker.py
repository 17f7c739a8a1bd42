"""Speed of the sweep checker: a 26-robot plan across den520d.map at R = 4, checked over its full length.

Usage: ``python benchmarks/bench_sweep_checker.py [MAPS_DIR] [--robots 26] [--range 4] [--repeat 3]``

MAPS_DIR defaults to ``../shared/benchmarks/maps`` relative to the repository.  The plan: the map is cut
into ``N`` vertical lanes; each robot starts on the first row of its lane that the largest free component
reaches and ends on the last, and cooperative A* plans them all conflict-free.  The script prints the
planning time, the plan's length, and the time of ``check()`` (contamination simulation included),
best of ``--repeat`` runs.  Target (issue 3): under 2 s.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

from sweepopt.check import check
from sweepopt.check.contamination import simulate
from sweepopt.io.maps import load_map
from sweepopt.paths.cooperative import plan_mapf
from sweepopt.plan import Plan
from sweepopt.sensor import Sensor

DEFAULT = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "maps"


def lane_ends(free: np.ndarray, n: int) -> tuple[list[tuple[int, int]], list[tuple[int, int]]]:
    """Per lane, the start (first row) and goal (last row) nearest the lane's centre column."""
    lab, k = ndimage.label(free)
    sizes = ndimage.sum(free, lab, index=range(1, k + 1))
    comp = lab == 1 + int(np.argmax(sizes))
    h, w = free.shape
    starts, goals = [], []
    for i in range(n):
        lo, hi = (i * w) // n, ((i + 1) * w) // n
        centre = (lo + hi - 1) / 2
        rr, cc = np.nonzero(comp[:, lo:hi])
        cc = cc + lo
        for pick, out in ((rr.min(), starts), (rr.max(), goals)):
            sel = rr == pick
            j = int(np.argmin(np.abs(cc[sel] - centre)))
            out.append((int(pick), int(cc[sel][j])))
    return starts, goals


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("maps", nargs="?", default=str(DEFAULT), help="folder with den520d.map")
    ap.add_argument("--map", default="den520d.map")
    ap.add_argument("--robots", type=int, default=26)
    ap.add_argument("--range", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--slow", type=int, default=1,
                    help="repeat every step this many times (a longer plan, same moves: scaling check)")
    args = ap.parse_args()
    grid = load_map(Path(args.maps) / args.map)
    sensor = Sensor(args.range)
    starts, goals = lane_ends(grid.free, args.robots)
    t0 = time.perf_counter()
    paths = plan_mapf(grid, starts, goals, order="shortest-first")
    t_plan = time.perf_counter() - t0
    paths = [np.repeat(p, args.slow, axis=0) for p in paths]
    plan = Plan("sweep", tuple(paths), sensor, grid.shape, map_source=str(Path(args.maps) / args.map))
    best, best_sim, report = float("inf"), float("inf"), None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        report = check(plan, grid)
        best = min(best, time.perf_counter() - t0)
        t0 = time.perf_counter()
        simulate(grid, sensor, plan.positions())
        best_sim = min(best_sim, time.perf_counter() - t0)
    print(f"{args.map} {grid.height}x{grid.width}, {args.robots} robots, R = {args.range}: "
          f"plan {plan.horizon} steps (cooperative A* {t_plan:.2f} s)")
    print(f"  check(): {best:.3f} s (best of {args.repeat}; target < 2 s); simulate() alone {best_sim:.3f} s")
    print(f"  valid {report.valid}, secure {report['secure']}, conflicts {report['conflicts']}, "
          f"recontaminations {report['recontaminations']}, contaminated at the end {report['contaminated_end']}")


if __name__ == "__main__":
    main()
