"""The sweep methods behind ``sweep(instance, method=...)``, one adapter each, and the registry.

``heuristic``
    The paper's pipeline with the repair loop (:func:`.pipeline.heuristic_sweep`).
``milp``
    The solver layer: zone graph, robot-to-zone assignment MILP, stops and the line-keeping executor
    (:func:`.solver.sweep_milp`).
``best``
    Both of them, each judged by the checker: the secure plan with the smallest mission time (then
    the fewest robots) is kept, and both are listed side by side in ``meta["candidates"]``.

The registry is :data:`sweepopt.registry.SWEEP_METHODS`, filled in :mod:`sweepopt._assemble`.  Every
adapter takes the same keywords (``robots``, ``direction``, ``time_limit``, ``progress``, and
its own options), accepts ``direction="best"`` and returns a checked plan whose ``meta`` holds
``direction``, ``robots``, ``bounds`` (``row_scan``, ``assignment``, ``assignment_set_by``) and
``stopped`` under the same names whichever method made it.
"""

from __future__ import annotations

import time

from ..errors import SweepoptError, UnknownOptionError
from ..frame import DIRECTIONS
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from ..registry import SWEEP_METHODS
from .pipeline import heuristic_sweep
from .solver import better_plan, plan_bounds, sweep_milp
from .zones import min_robots

__all__ = ["METHODS", "BEST_CANDIDATES", "row_scan_direction", "heuristic_method", "milp_method", "best_method",
           "candidate_row", "check_sweep_direction"]

METHODS = SWEEP_METHODS
"""The sweep methods, filled where the package is assembled (:mod:`sweepopt._assemble`)."""

BEST_CANDIDATES = ("milp", "heuristic")
"""What ``best`` runs, in this order (the solver first: it is the one that usually wins)."""

MILP_SHARE = 0.5
"""Share of ``best``'s time limit the first candidate may use; the second gets what is left."""


def row_scan_counts(instance: Instance) -> dict[str, int]:
    """The row-scan count of each direction, in the order of ``DIRECTIONS``."""
    return {d: min_robots(instance.grid, instance.sensor, d).count for d in DIRECTIONS}


def row_scan_direction(instance: Instance) -> str:
    """The direction (of four) with the smallest row-scan count (ties: the order of ``DIRECTIONS``)."""
    counts = row_scan_counts(instance)
    return min(counts, key=counts.get)


def _with_meta(plan: Plan, **more) -> Plan:
    return Plan(kind=plan.kind, paths=plan.paths, sensor=plan.sensor, map_shape=plan.map_shape,
                map_source=plan.map_source, method=plan.method, sync=plan.sync, meta={**plan.meta, **more},
                report=plan.report)


def heuristic_method(instance: Instance, *, robots: int | None = None, direction: str | None = None,
                     time_limit: float | None = None, progress: Progress = no_progress,
                     max_rounds: int | None = None, spacing: int | None = None, lines_at: str = "zones",
                     batch: int = 1) -> Plan:
    """The paper's pipeline; ``direction="best"``: the directions with the smallest row-scan count, each
    planned while time is left, and the checker's best kept (secure, fewer robots, shorter mission;
    ``meta["directions_tried"]``).

    ``time_limit`` stops the repair loop from starting a new round (a round under way, and the first
    plan, run to their end), and ``direction="best"`` from starting another direction.
    """
    chosen_by, tried = None, None
    if direction == "best":
        t0 = time.perf_counter()
        counts = row_scan_counts(instance)
        tied = [d for d in DIRECTIONS if counts[d] == min(counts.values())]
        plan, tried = None, []
        for d in tied:
            spent = time.perf_counter() - t0
            if plan is not None and time_limit is not None and spent + spent / len(tried) > time_limit:
                break  # another direction would likely not end in time
            try:
                p = heuristic_sweep(instance, robots=robots, direction=d, max_rounds=max_rounds, spacing=spacing,
                                    lines_at=lines_at, batch=batch, progress=progress,
                                    time_limit=None if time_limit is None else max(time_limit - spent, 0.1))
            except SweepoptError as e:
                if plan is None and d == tied[-1]:
                    raise
                tried.append({"direction": d, "row_scan": counts[d], "error": str(e)})
                continue
            tried.append({"direction": d, "row_scan": counts[d], "secure": bool(p.report["secure"]),
                          "robots": p.report["robots"], "mission_time": p.report["mission_time"]})
            plan = p if plan is None else better_plan(plan, p)
        chosen_by = "row_scan" if len(tried) == 1 else "row_scan, then the checker"
    else:
        plan = heuristic_sweep(instance, robots=robots, direction=direction, max_rounds=max_rounds, spacing=spacing,
                               lines_at=lines_at, time_limit=time_limit, batch=batch, progress=progress)
    t = time.perf_counter()
    bounds = plan_bounds(instance, plan.meta["direction"], instance.starts)
    timings = {**plan.meta.get("timings", {}), "bounds": round(time.perf_counter() - t, 4)}
    more = {"bounds": {"row_scan": bounds.row_scan.count, "assignment": bounds.assignment,
                       "assignment_set_by": bounds.bound_line()},
            "timings": timings}
    if chosen_by:
        more["direction_chosen_by"] = chosen_by
        more["directions_tried"] = tried
    return _with_meta(plan, **more)


def milp_method(instance: Instance, *, robots: int | None = None, direction: str | None = None,
                time_limit: float | None = None, progress: Progress = no_progress, pacing: str = "auto",
                compact: bool = True) -> Plan:
    """The solver layer; ``direction="best"`` takes the direction with the smallest assignment bound.

    ``pacing``: ``auto`` (default), ``relay``, ``stages`` or ``ahead`` (:data:`.solver.PACINGS`);
    ``compact``: pull the secure plan's moves as early as the line allows (:mod:`.compact`).
    """
    plan = sweep_milp(instance, robots=robots, direction=direction, time_limit=time_limit, progress=progress,
                      pacing=pacing, compact=compact)
    return _with_meta(plan, direction_chosen_by="assignment") if direction == "best" else plan


def candidate_row(name: str, plan: Plan | None, seconds: float, error: Exception | None = None) -> dict:
    """One line of ``meta["candidates"]``: the checker's figures of a candidate's plan (or its error)."""
    if plan is None:
        return {"method": name, "secure": False, "robots": None, "direction": None, "mission_time": None,
                "total_distance": None, "total_waiting": None, "stopped": None, "seconds": round(seconds, 3),
                "error": f"{type(error).__name__}: {error}"}
    rep = plan.report
    return {"method": name, "secure": bool(rep["valid"]), "robots": plan.n_robots,
            "direction": plan.meta.get("direction"), "mission_time": rep.get("mission_time"),
            "total_distance": rep.get("total_distance"), "total_waiting": rep.get("total_waiting"),
            "contaminated_end": rep.get("contaminated_end"), "stopped": plan.meta.get("stopped"),
            "seconds": round(seconds, 3), "error": None}


def _rank(row: dict) -> tuple:
    """Secure first, then the smallest mission time, then the fewest robots; insecure plans by what
    they leave contaminated."""
    if row["secure"]:
        return (0, row["mission_time"], row["robots"])
    return (1, row.get("contaminated_end") or 0, row["mission_time"], row["robots"])


def best_method(instance: Instance, *, robots: int | None = None, direction: str | None = None,
                time_limit: float | None = None, progress: Progress = no_progress,
                max_rounds: int | None = None) -> Plan:
    """Run every method of :data:`BEST_CANDIDATES`, judge each by its checker's report, keep the best.

    With ``time_limit``, the first candidate gets :data:`MILP_SHARE` of it and the second what is left.
    Each candidate picks its own direction for ``direction="best"`` (the solver by its assignment
    bound, the heuristic by the row scan).  A candidate that fails with a
    :class:`~sweepopt.errors.SweepoptError` is listed with its error; when all fail, the first error is
    raised.  The plan's method is ``best:<winner>``; ``meta["chosen"]`` names the winner.
    """
    t0 = time.perf_counter()
    rows: list[dict] = []
    plans: list[Plan | None] = []
    errors: list[SweepoptError] = []
    for i, name in enumerate(BEST_CANDIDATES):
        progress("sweep candidates", i, len(BEST_CANDIDATES))
        budget = None
        if time_limit is not None:
            left = time_limit - (time.perf_counter() - t0)
            budget = max(0.05 * time_limit, MILP_SHARE * time_limit if i == 0 else left)
        opts = {"max_rounds": max_rounds} if name == "heuristic" else {}
        t = time.perf_counter()
        try:
            plan = METHODS[name](instance, robots=robots, direction=direction, time_limit=budget,
                                 progress=progress, **opts)
        except SweepoptError as e:
            errors.append(e)
            plans.append(None)
            rows.append(candidate_row(name, None, time.perf_counter() - t, e))
            continue
        plans.append(plan)
        rows.append(candidate_row(name, plan, time.perf_counter() - t))
    progress("sweep candidates", len(BEST_CANDIDATES), len(BEST_CANDIDATES))
    ok = [i for i, p in enumerate(plans) if p is not None]
    if not ok:
        raise errors[0]
    win = min(ok, key=lambda i: (_rank(rows[i]), i))
    plan = plans[win]
    timings = {**plan.meta.get("timings", {}), "candidates": round(time.perf_counter() - t0, 4)}
    meta = {**plan.meta, "chosen": rows[win]["method"], "candidates": rows, "timings": timings}
    return Plan(kind=plan.kind, paths=plan.paths, sensor=plan.sensor, map_shape=plan.map_shape,
                map_source=plan.map_source, method=f"best:{rows[win]['method']}", sync=plan.sync, meta=meta,
                report=plan.report)


def check_sweep_direction(direction: str | None) -> str | None:
    """``None``, ``best`` or one of the four directions (else :class:`UnknownOptionError`)."""
    if direction is None or direction == "best":
        return direction
    if not isinstance(direction, str) or direction not in DIRECTIONS:
        raise UnknownOptionError(f"unknown direction {direction!r}; valid: {', '.join(DIRECTIONS)}, best")
    return direction
