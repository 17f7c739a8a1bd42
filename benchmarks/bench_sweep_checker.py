"""Speed of the sweep checker on den520d.map at R = 4: short, long and broken plans, figures per step.

Usage: ``python benchmarks/bench_sweep_checker.py [MAPS_DIR] [--robots 26] [--range 4] [--repeat 3]
[--walk-steps 3000] [--plan FILE] [--heuristic FILE]``

MAPS_DIR defaults to ``../shared/benchmarks/maps`` relative to the repository.  With ``--plan FILE`` the
whole ``sweepopt check FILE`` command is timed as well (fresh interpreters, best and worst of
``--repeat``).  The plans:

* ``lanes``: the map cut into ``N`` vertical lanes, each robot from the first to the last row of its lane
  that the largest free component reaches, all planned conflict-free by cooperative A* (``--slow k``
  repeats every step ``k`` times: a longer plan, same moves);
* ``random walks``: ``N`` robots on random 4-moves for ``--walk-steps`` steps (seeded): a long, broken
  plan with a recontamination at nearly every step;
* ``heuristic``: ``sweepopt.sweep(instance, robots=N, max_rounds=0)`` on the map (the paper's pipeline
  without repair, thousands of steps); with ``--heuristic FILE`` it is made once (minutes) and stored in
  FILE, then read back; ``--plan FILE`` checks any stored plan instead.

For each the script prints the plan's length, ``check()`` (contamination simulation and report) and
``simulate()`` alone, best of ``--repeat`` runs, in seconds and ms per step, and the counts of
recontaminations, breaches and flickers.  Targets (issue 7): about 1 ms per step; ``check()`` of the
heuristic den520d R = 4 plan under 2 s.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy import ndimage

from sweepopt import load_instance, sweep
from sweepopt.check import check
from sweepopt.check.contamination import simulate
from sweepopt.io.maps import load_map
from sweepopt.paths.cooperative import plan_mapf
from sweepopt.plan import Plan, read_plan, write_plan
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


def random_walks(free: np.ndarray, n: int, steps: int, seed: int = 0) -> list[np.ndarray]:
    """``n`` robots on seeded random 4-moves (or waits) over free cells: a long, broken plan."""
    rng = np.random.default_rng(seed)
    cells = np.argwhere(free)
    pos = np.empty((steps + 1, n, 2), np.int64)
    pos[0] = cells[rng.choice(len(cells), n, replace=False)]
    moves = np.array([(0, 0), (-1, 0), (1, 0), (0, -1), (0, 1)])
    h, w = free.shape
    for t in range(steps):
        nxt = pos[t] + moves[rng.integers(len(moves), size=n)]
        ok = (nxt[:, 0] >= 0) & (nxt[:, 0] < h) & (nxt[:, 1] >= 0) & (nxt[:, 1] < w)
        ok[ok] = free[nxt[ok, 0], nxt[ok, 1]]
        pos[t + 1] = np.where(ok[:, None], nxt, pos[t])
    return [pos[:, i] for i in range(n)]


def heuristic_plan(grid_path: Path, robots: int, radius: int, store: Path | None) -> Plan:
    """The paper's pipeline without repair rounds, made once and stored in ``store`` when given."""
    if store is not None and store.exists():
        return read_plan(store)
    inst = replace(load_instance(grid_path), sensor=Sensor(radius))
    plan = sweep(inst, robots=robots, max_rounds=0)
    if store is not None:
        write_plan(plan, store)
    return plan


def measure(name: str, plan: Plan, grid, repeat: int) -> None:
    best, best_sim, report = float("inf"), float("inf"), None
    pos = plan.positions()
    for _ in range(repeat):
        t0 = time.perf_counter()
        report = check(plan, grid)
        best = min(best, time.perf_counter() - t0)
        t0 = time.perf_counter()
        simulate(grid, plan.sensor, pos, max_events=0)
        best_sim = min(best_sim, time.perf_counter() - t0)
    steps = len(pos)
    print(f"{name:<14} {steps:>6} {plan.n_robots:>6} {best:>9.3f} {1000 * best / steps:>8.3f} {best_sim:>9.3f} "
          f"{1000 * best_sim / steps:>8.3f} {report['recontaminations']!s:>7} {report['breaches']!s:>7} "
          f"{report['flickers']!s:>7} {report['secure']!s:>6}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("maps", nargs="?", default=str(DEFAULT), help="folder with den520d.map")
    ap.add_argument("--map", default="den520d.map")
    ap.add_argument("--robots", type=int, default=26)
    ap.add_argument("--range", type=int, default=4)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--slow", type=int, default=1,
                    help="repeat every step of the lanes plan this many times (a longer plan, same moves)")
    ap.add_argument("--walk-steps", type=int, default=3000, help="length of the random-walk plan (0: skip it)")
    ap.add_argument("--plan", type=Path, help="also check this stored plan file")
    ap.add_argument("--heuristic", type=Path,
                    help="make the heuristic sweep plan (minutes) and store it here, or read it if it exists")
    args = ap.parse_args()
    map_path = Path(args.maps) / args.map
    grid = load_map(map_path)
    sensor = Sensor(args.range)
    print(f"{args.map} {grid.height}x{grid.width}, R = {args.range}; seconds best of {args.repeat}")
    print(f"{'plan':<14} {'steps':>6} {'robots':>6} {'check s':>9} {'ms/step':>8} {'sim s':>9} {'ms/step':>8} "
          f"{'recont':>7} {'breach':>7} {'flicker':>7} {'secure':>6}")
    starts, goals = lane_ends(grid.free, args.robots)
    paths = plan_mapf(grid, starts, goals, order="shortest-first")
    paths = [np.repeat(p, args.slow, axis=0) for p in paths]
    measure("lanes", Plan("sweep", tuple(paths), sensor, grid.shape, map_source=str(map_path)), grid, args.repeat)
    if args.walk_steps:
        walks = random_walks(grid.free, args.robots, args.walk_steps)
        measure("random walks", Plan("sweep", tuple(walks), sensor, grid.shape, map_source=str(map_path)), grid,
                args.repeat)
    if args.heuristic is not None:
        measure("heuristic", heuristic_plan(map_path, args.robots, args.range, args.heuristic), grid, args.repeat)
    if args.plan is not None:
        measure(args.plan.name[:14], read_plan(args.plan), grid, args.repeat)
        command(args.plan, args.repeat)


def command(plan: Path, repeat: int) -> None:
    """The whole ``sweepopt check PLAN`` command, a fresh interpreter each time (start-up and imports
    included): what the issue's target (2 s for the den520d R = 4 plan) is about."""
    cmd = [sys.executable, "-m", "sweepopt", "check", str(plan)]
    times, code = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        code = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
        times.append(time.perf_counter() - t)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import sweepopt"], check=True)
    start = time.perf_counter() - t
    print(f"command: sweepopt check {plan.name}: {min(times):.2f}-{max(times):.2f} s over {repeat} runs "
          f"(exit code {code}; python -c 'import sweepopt' alone {start:.2f} s)")


if __name__ == "__main__":
    main()
