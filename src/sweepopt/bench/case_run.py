"""One case, in this process: load, plan (the planners check every plan), and the row of figures.

:func:`run_case` never raises for a case that goes wrong: a sweepopt error is a row with status
``error``, any other exception a row with status ``crash``; both carry the message in ``error``.
The per-case wall limit is not here: :mod:`sweepopt.bench.isolate` runs this in a worker process
that it can kill.
"""

from __future__ import annotations

import resource
import sys
import time
from collections.abc import Callable
from typing import Any

from ..errors import SweepoptError
from .cases import Case
from .table import COLUMNS

__all__ = ["run_case", "blank_row", "memory_mb", "reset_peak_memory"]


def blank_row(case: Case) -> dict[str, Any]:
    """The row of ``case`` before it runs: what was asked, every figure empty."""
    row: dict[str, Any] = {k: None for k in COLUMNS}
    row.update(case=case.key, instance=case.name, job=case.job, method=case.method, robots=case.robots,
               range=case.range, seed=case.seed, direction=case.direction, time_limit=case.time_limit,
               case_limit=case.case_limit, variant=case.variant,
               regions=None if case.regions is None else str(case.regions))
    return row


def _status_kb(pid: int | str, field: str) -> float | None:
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return float(line.split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return None


def memory_mb(pid: int | str = "self") -> tuple[float | None, float | None]:
    """``(resident, peak resident)`` of a process in MiB (Linux ``/proc``; elsewhere ``getrusage``'s
    peak for this process, and no current figure)."""
    rss, hwm = _status_kb(pid, "VmRSS"), _status_kb(pid, "VmHWM")
    if hwm is None and pid == "self":
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        hwm = peak / 1024 if sys.platform == "darwin" else float(peak)  # bytes on macOS, KiB on Linux
    return (None if rss is None else round(rss / 1024, 2)), (None if hwm is None else round(hwm / 1024, 2))


def reset_peak_memory() -> bool:
    """Start this process's peak-memory mark again from its current size (Linux); ``False`` where the
    system has no such reset (the peak then covers the process's whole life)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _cover_figures(plan: Any, rep: Any) -> dict[str, Any]:
    return dict(coverage=rep.get("coverage"), coverage_visible=rep.get("coverage_visible"),
                makespan=rep.get("makespan"), lower_bound=rep.get("lower_bound"),
                ratio_to_bound=rep.get("ratio_to_bound"), weighted_makespan=rep.get("weighted_makespan"),
                plan_source=plan_source(plan))


def plan_source(plan: Any) -> str | None:
    """Whose paths a solver method's plan is: ``meta["source"]`` (tree methods: ``milp``, ``heuristic``,
    ``local-search``, ...), else the method's own name or ``heuristic`` as ``model_vs_checked`` says
    (split-milp); ``None`` for a method that solves no model."""
    meta = plan.meta
    if meta.get("source") is not None:
        return meta["source"]
    mvc = meta.get("model_vs_checked")
    if not mvc:
        return None
    return "heuristic" if mvc.get("kept") == "heuristic" else plan.method.split(":")[-1]


def _sweep_figures(plan: Any, rep: Any) -> dict[str, Any]:
    bounds = plan.meta.get("bounds") or {}
    row_scan, assignment = bounds.get("row_scan"), bounds.get("assignment")
    # the paper's count is the sweep's lower bound of record; like the assignment bound, it is an
    # estimate, not a proof (DESIGN: what keeps a line), so a ratio below 1 can happen and is news
    return dict(secure=rep.get("secure"), mission_time=rep.get("mission_time"), waiting=rep.get("total_waiting"),
                distance=rep.get("total_distance"), row_scan_bound=row_scan, assignment_bound=assignment,
                lower_bound=row_scan, ratio_to_bound=plan.n_robots / row_scan if row_scan else None,
                direction=plan.meta.get("direction", rep.get("direction")))


def _plan(case: Case, inst: Any) -> Any:
    if case.job == "cover":
        from ..coverage import cover

        return cover(inst, case.method) if case.regions is None else cover(inst, case.method, regions=case.regions)
    from ..sweep import sweep

    return sweep(inst, case.method, robots=case.robots, direction=case.direction, time_limit=case.time_limit)


def run_case(case: Case, *, loaded: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run ``case`` here and return its row (see :data:`~sweepopt.bench.table.COLUMNS`).

    ``loaded(sizes)`` is called once the instance is read, with its ``height``, ``width``,
    ``free_cells`` and (cover) ``variant`` (a worker sends them ahead, so that a case killed later still has them).
    """
    from ..instance import load_instance

    row = blank_row(case)
    reset_peak_memory()
    row["base_memory_mb"] = memory_mb()[0]
    t = time.perf_counter()
    try:
        over: dict[str, Any] = dict(range=case.range, seed=case.seed)
        if case.job == "cover":  # the sweep takes its team and limit as arguments, not from the instance
            over.update(robots=case.robots, time_limit=case.time_limit, variant=case.variant)
        inst = load_instance(case.instance, **over)
        sizes = dict(height=inst.grid.height, width=inst.grid.width, free_cells=int(inst.grid.n_free))
        if case.job == "cover":  # sent ahead with the sizes, so a case killed later is labelled the same
            sizes["variant"] = inst.variant
        row.update(sizes, range=inst.sensor.range, seed=inst.seed)
        if loaded is not None:
            loaded(sizes)
        plan = _plan(case, inst)
        rep = plan.report or {}
        row.update(status="ok", valid=rep.get("valid"), robots=plan.n_robots)
        row.update(_cover_figures(plan, rep) if case.job == "cover" else _sweep_figures(plan, rep))
        if plan.solver is not None:
            s = plan.solver
            row.update(solver_status=s.status, objective=s.objective, bound=s.bound, gap=s.gap, solve_time=s.time)
    except SweepoptError as e:
        row.update(status="error", error=str(e))
    except Exception as e:  # noqa: BLE001 - a batch outlives any one case's failure; the row says what it was
        row.update(status="crash", error=f"{type(e).__name__}: {e}")
    row["seconds"] = round(time.perf_counter() - t, 4)
    row["peak_memory_mb"] = memory_mb()[1]
    return row
