"""``sweepopt bench``: instances x robots x ranges x methods to a CSV table, in parallel."""

from __future__ import annotations

import argparse

from ..bench import COLUMNS, JOBS, cases, run_cases, write_csv
from ..errors import InstanceError
from .common import emit


def _ints(text: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from None


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run a batch of cases to a CSV table, in parallel",
                       description="Cross instances (files or folders) with robot counts, ranges and methods; run "
                                   "every case (each checked) on local cores or a Dask cluster; write a CSV.")
    p.add_argument("instances", nargs="+", help="instance or map files, or folders of them")
    p.add_argument("--job", choices=JOBS, default="cover")
    p.add_argument("--methods", default="heuristic", help="comma-separated coverage methods (default: heuristic)")
    p.add_argument("--robots", type=_ints, help="comma-separated team sizes (default: the instance's)")
    p.add_argument("--ranges", type=_ints, help="comma-separated sensor ranges (default: the instance's)")
    p.add_argument("--time-limit", type=float, help="solver time limit per case (s)")
    p.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port) instead of local processes")
    p.add_argument("--out", "-o", default="bench.csv", help="CSV file to write (default: bench.csv)")
    p.add_argument("--json", action="store_true", help="print the rows as one JSON object on stdout")
    p.add_argument("--quiet", "-q", action="store_true")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise InstanceError(f"--workers must be at least 1, got {args.workers}")
    todo = cases(args.instances, job=args.job, methods=[m.strip() for m in args.methods.split(",") if m.strip()],
                 robots=args.robots or [None], ranges=args.ranges or [None], time_limit=args.time_limit)
    from .common import progress_bar

    bar = progress_bar(args)
    try:
        rows = run_cases(todo, workers=args.workers, scheduler=args.scheduler, progress=bar)
    finally:
        bar.close()
    write_csv(rows, args.out)
    failed = sum(1 for r in rows if r["error"] or not r["valid"])
    lines = [f"{len(rows)} cases -> {args.out} ({failed} failed or invalid)"]
    cols = ["instance", "method", "robots", "range", "valid", "makespan", "coverage", "status", "gap", "seconds", "error"]
    lines.append("  ".join(f"{c:>10}" for c in cols))
    for r in rows:
        cells = []
        for c in cols:
            v = r.get(c)
            if isinstance(v, float):
                v = f"{v:.4g}"
            cells.append(f"{str(v)[:24]:>10}")
        lines.append("  ".join(cells))
    emit(args, {"rows": rows, "columns": COLUMNS, "out": args.out}, "\n".join(lines))
    return 0 if failed == 0 else 1
