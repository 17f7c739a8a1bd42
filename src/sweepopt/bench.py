"""Batch runs: instances x robot counts x ranges x methods to a table, in parallel.

Each case runs in a worker process (local cores by default, or a Dask cluster); a case that fails
with a :class:`~sweepopt.errors.SweepoptError` becomes a row with its ``error`` filled in, so one bad
case never loses the batch.
"""

from __future__ import annotations

import csv
import itertools
import os
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InstanceError, SweepoptError

__all__ = ["Case", "cases", "run_case", "run_cases", "write_csv", "COLUMNS", "JOBS"]

JOBS = ("cover", "sweep")
COLUMNS = [
    "instance", "job", "method", "robots", "range", "valid", "makespan", "coverage", "secure", "lower_bound",
    "ratio_to_bound", "weighted_makespan", "status", "objective", "bound", "gap", "solve_time", "seconds", "error",
]


@dataclass(frozen=True)
class Case:
    instance: str
    job: str = "cover"
    method: str = "heuristic"
    robots: int | None = None
    range: int | None = None
    time_limit: float | None = None


def cases(instances: Sequence[str | Path], *, job: str = "cover", methods: Sequence[str] = ("heuristic",),
          robots: Sequence[int | None] = (None,), ranges: Sequence[int | None] = (None,),
          time_limit: float | None = None) -> list[Case]:
    """The cross product of the options, as cases."""
    if job not in JOBS:
        raise InstanceError(f"unknown job {job!r}; valid: {', '.join(JOBS)}")
    expanded: list[str] = []
    for p in instances:
        p = Path(p)
        if p.is_dir():
            expanded += sorted(str(q) for q in p.iterdir() if q.suffix in (".toml", ".map", ".png", ".txt", ".mcpp")
                               or q.name.endswith(".istc.json"))
        elif not p.exists():
            raise InstanceError(f"{p}: file not found")
        else:
            expanded.append(str(p))
    return [Case(i, job, m, n, r, time_limit) for i, m, n, r in itertools.product(expanded, methods, robots, ranges)]


def run_case(case: Case) -> dict[str, Any]:
    """Run one case and return its row (never raises for a user error: the row says it)."""
    from .coverage import cover
    from .instance import load_instance

    row: dict[str, Any] = {k: None for k in COLUMNS}
    row.update(instance=Path(case.instance).name, job=case.job, method=case.method, robots=case.robots,
               range=case.range)
    t = time.perf_counter()
    try:
        inst = load_instance(case.instance, robots=case.robots, range=case.range, time_limit=case.time_limit)
        row.update(robots=inst.robots, range=inst.sensor.range)
        if case.job == "cover":
            plan = cover(inst, case.method)
        else:
            from .sweep import sweep

            plan = sweep(inst, case.method, robots=case.robots)
        rep = plan.report or {}
        row.update(valid=rep.get("valid"), makespan=rep.get("makespan", rep.get("mission_time")),
                   coverage=rep.get("coverage"), secure=rep.get("secure"), lower_bound=rep.get("lower_bound"),
                   ratio_to_bound=rep.get("ratio_to_bound"), weighted_makespan=rep.get("weighted_makespan"),
                   robots=plan.n_robots)
        if plan.solver is not None:
            s = plan.solver
            row.update(status=s.status, objective=s.objective, bound=s.bound, gap=s.gap, solve_time=s.time)
    except SweepoptError as e:
        row["error"] = str(e)
    row["seconds"] = round(time.perf_counter() - t, 4)
    return row


def run_cases(todo: Iterable[Case], *, workers: int | None = None, scheduler: str | None = None,
              progress: Callable[[str, int, int], None] | None = None) -> list[dict[str, Any]]:
    """Run ``todo`` in parallel: ``workers`` local processes (default: all cores), or on the Dask
    scheduler at ``scheduler`` (``tcp://host:port``); rows come back in case order."""
    todo = list(todo)
    rows: list[dict[str, Any] | None] = [None] * len(todo)

    def collect(futs: dict, completed: Callable) -> list[dict[str, Any]]:
        for done, fut in enumerate(completed(futs), start=1):
            rows[futs[fut]] = fut.result()
            if progress:
                progress("cases", done, len(todo))
        return rows  # type: ignore[return-value]

    if scheduler:
        try:
            from dask.distributed import Client, as_completed as dask_completed
        except ImportError:
            raise InstanceError("--scheduler needs dask.distributed: pip install 'sweepopt[bench]'") from None
        with Client(scheduler) as client:
            return collect({client.submit(run_case, c, pure=False): i for i, c in enumerate(todo)}, dask_completed)
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(todo) == 1:
        for i, c in enumerate(todo):
            rows[i] = run_case(c)
            if progress:
                progress("cases", i + 1, len(todo))
        return rows  # type: ignore[return-value]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return collect({pool.submit(run_case, c): i for i, c in enumerate(todo)}, as_completed)


def write_csv(rows: Sequence[dict[str, Any]], path: str | Path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k) for k in COLUMNS})
