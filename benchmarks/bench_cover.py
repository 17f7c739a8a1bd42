"""Speed of ``sweepopt cover`` (issue 2): den520d at R = 0 and R = 2, orz900d at R = 0; 20 robots, improved.

Prints, per case, the wall time of the whole CLI command (a fresh process: start-up, load, plan, check,
write the plan) and, in-process, the split between decomposition, tree, tour, split and check.

    python benchmarks/bench_cover.py [MAPS_DIR] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import sweepopt

CASES = [("den520d.map", 0, 2.0), ("den520d.map", 2, 2.0), ("orz900d.map", 0, 20.0), ("orz900d.map", 2, 20.0)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("maps", nargs="?", default=str(Path(__file__).resolve().parents[1].parent / "shared/benchmarks/maps"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--robots", type=int, default=20)
    args = ap.parse_args()
    maps = Path(args.maps)
    print(f"{'map':<12} {'R':>2} {'cli s':>7} {'target':>6}  {'decomp':>7} {'tree':>6} {'tour':>6} {'split':>6} {'check':>6}"
          f"  {'coverage':>8} {'makespan':>8} {'bound':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, r, target in CASES:
            path = maps / name
            cli = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                subprocess.run([sys.executable, "-m", "sweepopt", "cover", str(path), "--robots", str(args.robots),
                                "--range", str(r), "--variant", "improved", "--out", f"{tmp}/p.json", "-q"],
                               check=True, capture_output=True)
                cli.append(time.perf_counter() - t)
            stages = []
            for _ in range(args.repeat):
                inst = sweepopt.load_instance(path, robots=args.robots, range=r, variant="improved")
                plan = sweepopt.cover(inst)
                stages.append(plan.meta["timings"])
            med = {k: statistics.median(s[k] for s in stages) for k in stages[0]}
            rep = plan.report
            print(f"{name[:-4]:<12} {r:>2} {statistics.median(cli):7.2f} {target:6.1f}  {med['decompose']:7.3f} "
                  f"{med['tree']:6.3f} {med['tour']:6.3f} {med['split']:6.3f} {med['check']:6.3f}  "
                  f"{100 * rep['coverage']:7.2f}% {rep['makespan']:8d} {rep['lower_bound']:6d}"
                  f"  checker {'PASSED' if rep['valid'] else 'FAILED'}")


if __name__ == "__main__":
    main()
