"""The entry point ``cover()``: options resolved once, the method run, the plan checked.

Options that every method shares (``variant``, ``prefer``, ``seed``, ``time_limit``, ``gap``) are
instance fields: ``cover`` writes them into the instance, so that a method reads each from one
place (``instance.variant``, ...).  What is left must be an option of the method itself (a keyword of
its function), else :class:`~sweepopt.errors.UnknownOptionError` names the valid ones.
"""

from __future__ import annotations

import inspect
from os import PathLike
import time
from dataclasses import replace
from typing import Any, Callable

from ..check import check
from .complete import complete_plan
from ..errors import UnknownOptionError
from ..instance import Instance, as_instance, require_team_fits
from ..plan import Plan
from ..progress import Progress, no_progress
from ..registry import COVER_METHODS

__all__ = ["cover", "resolve", "run_method", "method_options", "check_options", "INSTANCE_OPTIONS"]

INSTANCE_OPTIONS = ("variant", "prefer", "seed", "time_limit", "gap")
"""Options that every coverage method takes, resolved into the instance."""


def method_options(fn: Callable[..., Plan]) -> list[str] | None:
    """The keyword options of a method (``None``: it takes any, as ``best`` passes them on)."""
    params = inspect.signature(fn).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return None
    return sorted(k for k, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY and k != "progress")


def check_options(name: str, fn: Callable[..., Plan], opts: dict[str, Any]) -> None:
    valid = method_options(fn)
    if valid is None:
        return
    bad = sorted(set(opts) - set(valid))
    if bad:
        shown = sorted(set(valid) | set(INSTANCE_OPTIONS))
        raise UnknownOptionError(f"method {name!r} has no option(s) {', '.join(bad)}; valid: {', '.join(shown)}")


def resolve(instance: Instance, method: str | None = None, **opts: Any) -> tuple[str, Instance, dict[str, Any]]:
    """``(method name, instance with the shared options written in, the method's own options)``.

    ``None`` values mean "not given"; the method name defaults to the instance's.
    """
    opts = {k: v for k, v in opts.items() if v is not None}
    name = method or instance.method
    fn = COVER_METHODS[name]
    shared = {k: opts.pop(k) for k in INSTANCE_OPTIONS if k in opts}
    check_options(name, fn, opts)
    instance = instance.replace(method=name, **shared)
    require_team_fits(instance.grid, instance.robots, "coverage plan")
    return name, instance, opts


def run_method(name: str, instance: Instance, progress: Progress = no_progress, **opts: Any) -> Plan:
    """Run method ``name`` on ``instance`` (unchecked plan); with ``variant="complete"`` the method
    builds its routes with the improved decomposition and :func:`~sweepopt.coverage.complete.complete_plan`
    adds the viewpoints that sense what they miss (``best`` does so for each of its candidates)."""
    fn = COVER_METHODS[name]
    if instance.variant != "complete" or name == "best":
        return fn(instance, progress=progress, **opts)
    plan = fn(instance.replace(variant="improved"), progress=progress, **opts)
    return complete_plan(plan, instance)


def cover(instance: Instance | str | PathLike, method: str | None = None, *, progress: Progress | None = None, **opts: Any) -> Plan:
    """Plan surveillance coverage with ``method`` (default: the instance's) and check the plan;
    ``instance`` may be an instance file's (or a map's) path.

    ``variant``, ``prefer``, ``seed``, ``time_limit`` and ``gap`` override the instance's; any other
    option goes to the method.  The returned plan carries ``plan.report`` (the checker's
    :class:`~sweepopt.results.Report`), ``plan.solver`` (a :class:`~sweepopt.results.SolveResult` for
    the solver methods, ``None`` for heuristics) and ``plan.meta["timings"]`` (seconds per stage, the
    check included).

    >>> import sweepopt
    >>> inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"))
    >>> plan = sweepopt.cover(inst)
    >>> plan.report.valid, plan.report["coverage"], plan.report["makespan"], plan.solver
    (True, 1.0, 15, None)
    """
    instance = as_instance(instance, "cover")
    name, instance, opts = resolve(instance, method, **opts)
    plan = run_method(name, instance, progress or no_progress, **opts)
    t = time.perf_counter()
    # a method that compared plans by the checker (keep_better) hands over the kept plan's report
    report = plan.report if plan.report is not None else check(plan, instance.grid)
    timings = dict(plan.meta.get("timings", {}))
    timings["check"] = timings.get("check", 0.0) + time.perf_counter() - t
    return replace(plan, meta={**plan.meta, "timings": timings, "map_digest": instance.grid.digest}, report=report)
