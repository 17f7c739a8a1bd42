"""``sweepopt bench``: instances x methods x variants x robots x ranges x seeds to a CSV table that grows as
cases end, each case under its own wall limit; ``--resume`` runs only what is missing."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from ..bench import COLUMNS, JOBS, cases, pending, run_cases, summary, summary_text
from ..errors import InstanceError
from .cover_cmd import region_policy


def _ints(text: str) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        out = []
    if not out:  # ",," gives no value at all: a usage error, not a batch of failing cases
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}")
    return out


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="run a batch of cases to a CSV table, in parallel, resumable",
                       description="Cross instances (files or folders) with methods, variants, robot counts, ranges "
                                   "and seeds; run every case (each plan checked) in a worker process on local cores or a Dask "
                                   "cluster; append each row to the CSV as its case ends.")
    p.add_argument("instances", nargs="+", help="instance or map files, or folders of them")
    p.add_argument("--job", choices=JOBS, default="cover")
    p.add_argument("--methods", default="heuristic", help="comma-separated methods of the job (default: heuristic)")
    p.add_argument("--robots", type=_ints, help="comma-separated team sizes (default: the instance's, or the method's)")
    p.add_argument("--ranges", type=_ints, help="comma-separated sensor ranges (default: the instance's)")
    p.add_argument("--seeds", type=_ints, help="comma-separated seeds (default: the instance's)")
    p.add_argument("--variants", help="cover job: comma-separated decompositions, of basic, improved, complete "
                                      "(default: the instance's)")
    p.add_argument("--regions", type=region_policy, metavar="all|largest|M",
                   help="cover job: the region policy for maps whose free space falls into separate regions "
                        "(see sweepopt cover --help; default: all)")
    p.add_argument("--direction", help="sweep direction: top-to-bottom, ..., or best (default: the instance's)")
    p.add_argument("--time-limit", type=float, help="the method's own time limit per case (s)")
    p.add_argument("--case-limit", type=float,
                   help="wall-clock limit per case (s): a case still running then is killed and written as 'timeout'")
    p.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port) instead of local processes")
    p.add_argument("--out", "-o", default="bench.csv", help="CSV file the rows are appended to (default: bench.csv)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true", help="keep the rows in --out and run only the missing cases")
    mode.add_argument("--overwrite", action="store_true", help="start --out again from nothing")
    p.add_argument("--json", action="store_true", help="print the rows and the summary as one JSON object on stdout")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    p.set_defaults(run=run)


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class _Reporter:
    """Progress on stderr: a bar with the time left on a terminal, one line per finished case elsewhere."""

    def __init__(self, enabled: bool, total: int, already: int) -> None:
        self.enabled, self.total, self.already = enabled, total, already
        self.start = time.monotonic()
        self.done = already
        self.bar = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=already, desc="cases", unit="case", file=sys.stderr, leave=False)
        elif enabled and already:
            print(f"resuming: {already} of {total} cases already in the table", file=sys.stderr)

    def __call__(self, row: dict[str, Any]) -> None:
        self.done += 1
        if not self.enabled:
            return
        what = row["status"]
        if what == "ok":
            what = ("secure" if row.get("secure") else "NOT secure") if row["job"] == "sweep" else \
                ("valid" if row.get("valid") else "INVALID")
        if self.bar is not None:
            variant = f" {row['variant']}" if row.get("variant") else ""
            self.bar.set_postfix_str(f"{row['instance']} {row['method']}{variant}: {what}", refresh=False)
            self.bar.update(1)
            return
        elapsed = time.monotonic() - self.start
        ran = self.done - self.already
        left = elapsed / ran * (self.total - self.done)
        variant = f" {row['variant']}" if row.get("variant") else ""
        print(f"[{self.done}/{self.total}] {row['instance']} {row['job']} {row['method']}{variant} "
              f"robots={row.get('robots')} R={row.get('range')} seed={row.get('seed')}: {what}, {row.get('seconds') or 0:.1f} s | "
              f"{_clock(elapsed)} elapsed, about {_clock(left)} left", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _shown(v: Any) -> str:
    import pandas as pd

    return "-" if v is None or pd.isna(v) else str(v)


def run(args: argparse.Namespace) -> int:
    if args.workers is not None and args.workers < 1:
        raise InstanceError(f"--workers must be at least 1, got {args.workers}")
    for name in ("time_limit", "case_limit"):
        v = getattr(args, name)
        if v is not None and not v > 0:
            raise InstanceError(f"--{name.replace('_', '-')} must be a positive number of seconds, got {v:g}")
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    variants = [v.strip() for v in (args.variants or "").split(",") if v.strip()]
    if args.variants is not None and not variants:
        raise InstanceError("--variants names no variant; give some of basic, improved, complete, or leave it out")
    todo = cases(args.instances, job=args.job, methods=methods, robots=args.robots or [None],
                 ranges=args.ranges or [None], seeds=args.seeds or [None], direction=args.direction,
                 time_limit=args.time_limit, case_limit=args.case_limit, variants=variants or [None],
                 regions=args.regions)
    already = len(todo) - len(pending(todo, args.out)) if args.resume else 0
    report = _Reporter(not args.quiet and not args.json, len(todo), already)
    try:
        df = run_cases(todo, workers=args.workers, scheduler=args.scheduler, out=args.out, resume=args.resume,
                       overwrite=args.overwrite, on_row=report)
    except KeyboardInterrupt:
        report.close()
        print(f"sweepopt bench: interrupted; {report.done} of {len(todo)} cases are in {args.out} "
              f"(--resume runs the rest)", file=sys.stderr)
        return 130
    finally:
        report.close()
    bad = df[(df["status"] != "ok") | ~df["valid"].fillna(False).astype(bool)]
    ran = len(todo) - already
    text = [f"{len(df)} cases in {args.out} ({ran} run now, {already} from before); "
            f"{len(bad)} not ok or not passed by the checker", "", summary_text(df)]
    for r in bad.head(10).to_dict(orient="records"):
        err = r["error"] if isinstance(r["error"], str) else ""
        what = r["status"]
        if what == "ok":  # a plan came back, and the checker did not pass it
            what = "not secure" if r["job"] == "sweep" and _shown(r["secure"]) != "True" else "not passed by the checker"
        asked = " ".join(f"{k}={_shown(r[k])}" for k in ("variant", "robots", "range", "seed")
                         if k != "variant" or _shown(r.get(k)) != "-")
        text.append(f"  {r['instance']} {r['method']} {asked}: {what}" + (f": {err[:120]}" if err else ""))
    if len(bad) > 10:
        text.append(f"  ... and {len(bad) - 10} more (see {args.out})")
    from .common import emit

    records = df.astype(object).where(df.notna(), None).to_dict(orient="records")
    summ = summary(df).astype(object)
    emit(args, {"rows": records, "columns": COLUMNS, "out": args.out,
                "summary": summ.where(summ.notna(), None).to_dict(orient="records")}, "\n".join(text))
    return 0 if len(bad) == 0 else 1
