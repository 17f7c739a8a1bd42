"""Cooperative A* as a MAPF planner: the first 60 agents of den312d-random-1.scen.

Usage: ``python benchmarks/bench_mapf.py [MAPS_DIR] [--agents 60] [--orders given,longest-first,...]``

MAPS_DIR defaults to ``../shared/benchmarks/maps`` relative to the repository.  For each planning
order it prints the wall time, the sum of costs (sum over agents of the step at which each reaches its
goal for the last time) and the makespan, after checking the plan has no vertex or swap conflict.
Reference (issue 3): a widely used pure-Python prioritised planner takes 14.1 s, sum of costs 3542.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from sweepopt.check.moves import conflicts
from sweepopt.io.maps import load_map
from sweepopt.paths.astar import bfs_distances
from sweepopt.paths.cooperative import ORDERS, plan_mapf, sum_of_costs

DEFAULT = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "maps"


def read_scen(path: Path, agents: int) -> tuple[str, list[tuple[int, int]], list[tuple[int, int]]]:
    """Starts and goals as (row, col) from a MovingAI .scen file (x = column, y = row)."""
    starts, goals, name = [], [], ""
    for line in path.read_text().splitlines()[1:]:
        f = line.split("\t")
        if len(f) < 9:
            continue
        name = f[1]
        starts.append((int(f[5]), int(f[4])))
        goals.append((int(f[7]), int(f[6])))
        if len(starts) == agents:
            break
    return name, starts, goals


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("maps", nargs="?", default=str(DEFAULT), help="folder with the .map files and scen/")
    ap.add_argument("--agents", type=int, default=60)
    ap.add_argument("--scen", default="scen/den312d-random-1.scen")
    ap.add_argument("--orders", default=",".join(ORDERS.keys()))
    args = ap.parse_args()
    maps = Path(args.maps)
    name, starts, goals = read_scen(maps / args.scen, args.agents)
    grid = load_map(maps / name)
    d = bfs_distances(grid, goals)
    bound = int(sum(d[i][s] for i, s in enumerate(starts)))
    print(f"{name} {grid.height}x{grid.width}, {len(starts)} agents (reference: 14.1 s, sum of costs 3542); "
          f"sum of single-agent BFS lengths (lower bound) {bound}")
    for order in args.orders.split(","):
        t0 = time.perf_counter()
        paths = plan_mapf(grid, starts, goals, order=order)
        dt = time.perf_counter() - t0
        horizon = max(len(p) for p in paths)
        pos = np.stack([np.vstack([p, np.repeat(p[-1:], horizon - len(p), axis=0)]) for p in paths], axis=1)
        nv, ns, _ = conflicts(pos, grid.width)
        ok = all(tuple(p[0]) == s and tuple(p[-1]) == g for p, s, g in zip(paths, starts, goals))
        print(f"  order {order:15s} time {dt:6.2f} s  sum of costs {sum_of_costs(paths):5d}  "
              f"makespan {horizon - 1:4d}  conflicts {nv} swaps {ns}  ends right {ok}")


if __name__ == "__main__":
    main()
