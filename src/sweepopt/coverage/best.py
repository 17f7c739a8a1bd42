"""Coverage method ``"best"``: run several methods, judge each plan with the checker, keep the best.

The methods optimise different things (the paper's split and ``split-milp``: the cover time of open
paths; ``milp``: the heaviest closed route of a tree cover), and a model's optimum is only as good as
its model: on terrain with many obstacles the tree model counts mega-cells, not the cells of the A*
detours.  So the choice is made on the checker's figures, like with like: valid plans first, then complete plans
(every visible free cell sensed), then higher coverage of the visible cells, then the shortest checked
makespan.  With ``variant="complete"`` every candidate is completed before it is judged, so the
candidates compare on makespan at equal (full) coverage.

The instance's ``time_limit`` is the budget of the whole run, as it is for a sweep: each candidate gets
a share of the time left when it starts, in proportion to its weight among the candidates still to
run (:data:`METHOD_WEIGHTS`, plus :data:`COMPLETE_WEIGHT` each for the completion), so what one leaves
unused goes to those after it.  Within a candidate's share the completion gets what the method left.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

from ..check import check
from ..errors import InstanceError, SweepoptError, UnknownOptionError
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from ..registry import COVER_METHODS
from .complete import complete_plan
from .options import method_options, run_method

__all__ = ["best_cover", "DEFAULT_CANDIDATES"]

DEFAULT_CANDIDATES = ("heuristic", "split-milp", "milp")

METHOD_WEIGHTS = {"heuristic": 0.0, "split-milp": 1.0, "milp": 2.0}
"""A method's weight in sharing out the time limit (one not listed: 1).  The heuristic takes no time
limit; the tree cover gains most from time (its regrouping and bound probe need 20 s or more)."""

COMPLETE_WEIGHT = 1.0
"""With ``variant="complete"``, each candidate's weight gains this much for its completion."""

MIN_SHARE = 1.0
"""Seconds a candidate gets at least, even when the candidates before it used up the time limit (so a
limit below about a second per candidate is overrun)."""


def _weight(name: str, complete: bool) -> float:
    return METHOD_WEIGHTS.get(name, 1.0) + (COMPLETE_WEIGHT if complete else 0.0)


def _run_candidate(name: str, instance: Instance, share: float, progress: Progress, opts: dict) -> Plan:
    """Method ``name`` within ``share`` seconds; with ``variant="complete"`` the method gets its part of
    the share and the completion the rest of it."""
    if instance.variant != "complete":
        return run_method(name, instance.replace(time_limit=share), progress, **opts)
    t = time.perf_counter()
    own = share * METHOD_WEIGHTS.get(name, 1.0) / _weight(name, True)
    plan = COVER_METHODS[name](instance.replace(variant="improved", time_limit=max(own, MIN_SHARE)),
                               progress=progress, **opts)
    return complete_plan(plan, instance, time_limit=max(share - (time.perf_counter() - t), MIN_SHARE))


def best_cover(instance: Instance, *, progress: Progress = no_progress,
               candidates: tuple[str, ...] = DEFAULT_CANDIDATES, **options: Any) -> Plan:
    """Run several methods, judge each plan with the checker and keep the best (valid, complete,
    coverage of the visible cells, makespan).

    Every candidate's figures are kept in ``meta["candidates"]`` and the winner's name in
    ``meta["chosen"]``; ``plan.solver`` is the winner's.  The instance-level options (gap, variant, ...)
    are the instance's, and its ``time_limit`` is shared out among the candidates (see the module; each
    row gives its ``budget``, and ``meta["budget"]`` the whole); any other option goes to the candidates
    that take it (an option no candidate takes is an error).  A candidate
    that fails with a :class:`~sweepopt.errors.SweepoptError` is recorded with its error and skipped;
    if all fail, the last error is raised.
    """
    for name in candidates:
        COVER_METHODS.check(name)
    takes = {name: method_options(COVER_METHODS[name]) for name in candidates}
    known = set().union(*(set(v or ()) for v in takes.values()))
    bad = sorted(k for k in options if k not in known and all(v is not None for v in takes.values()))
    if bad:
        raise UnknownOptionError(f"method 'best' has no option(s) {', '.join(bad)}: no candidate takes them; "
                                 f"valid: {', '.join(sorted(known | {'candidates'}))}")
    results = []
    last_error: SweepoptError | None = None
    t0 = time.perf_counter()
    complete = instance.variant == "complete"
    weights = [_weight(name, complete) for name in candidates]
    for i, name in enumerate(candidates):
        progress("candidates", i, len(candidates))
        t = time.perf_counter()
        left = instance.time_limit - (t - t0)
        rest = sum(weights[i:])
        share = max(left * weights[i] / rest if rest > 0 else left, MIN_SHARE)
        mine = {k: v for k, v in options.items() if takes[name] is None or k in takes[name]}
        try:
            plan = _run_candidate(name, instance, share, progress, mine)
        except SweepoptError as e:
            last_error = e
            results.append((None, {"method": name, "error": str(e), "budget": share if weights[i] else None,
                                   "seconds": time.perf_counter() - t}))
            continue
        rep = plan.report if plan.report is not None else check(plan, instance.grid)
        solver = plan.solver
        added = plan.meta.get("complete")
        row = {"method": name, "valid": rep.valid, "coverage": rep["coverage"] if rep.valid else None,
               "coverage_visible": rep.get("coverage_visible"), "complete": rep["complete_visible"],
               "makespan": rep["makespan"], "viewpoints": None if added is None else len(added["viewpoints"]),
               "status": solver and solver.status, "bound": solver and solver.bound,
               "gap": solver and solver.gap, "budget": share if weights[i] else None,  # none: it takes no limit
               "source": plan.meta.get("source"),  # whose paths a tree method's plan is ("heuristic": kept)
               "seconds": time.perf_counter() - t}
        key = (not rep.valid, not rep["complete_visible"], -(rep.get("coverage_visible") or 0.0), rep["makespan"])
        results.append(((key, i, plan), row))
    progress("candidates", len(candidates), len(candidates))
    scored = [r for r in results if r[0] is not None]
    if not scored:
        if last_error is None:  # pragma: no cover - candidates is never empty here
            raise InstanceError("best: no candidate methods given")
        raise last_error
    (_, _, plan), row = min(scored, key=lambda r: r[0][:2])
    seconds = time.perf_counter() - t0
    meta = {**plan.meta, "chosen": row["method"], "candidates": [r[1] for r in results],
            "budget": {"time_limit": instance.time_limit, "seconds": seconds}}
    meta.setdefault("timings", {})
    meta["timings"] = {**meta["timings"], "candidates": seconds}
    return replace(plan, method=f"best:{row['method']}", meta=meta, report=None)
