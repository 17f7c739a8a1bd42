"""A solver method's plan against the heuristic's, judged by the checker: the better one is returned.

A model's optimum is the optimum of the model.  On real maps the tree cover's and the split's costs are
estimates of the routes the robots walk, so ``milp`` and ``split-milp`` also run the paper's pipeline,
check both plans and return the heuristic's paths when they are shorter, labelled
(``meta["source"] == "heuristic"``, ``meta["model_vs_checked"]``), with the solver's result unchanged:
its objective and bound are the model's, and the report says so.
"""

from __future__ import annotations

import hashlib
import pickle
import time
from collections import OrderedDict
from dataclasses import replace

from ..check import check
from ..errors import SweepoptError
from ..instance import Instance
from ..io.mcpp import mcpp_summary
from ..plan import Plan

__all__ = ["judged_makespan", "keep_better", "Rival", "rival_plan"]


class Rival:
    """The heuristic's plan and its check, made before a solver runs so that the solver's time limit
    can leave room for what follows it (``seconds``: what making and checking it took)."""

    def __init__(self, plan: Plan | None, report, error: str | None, seconds: float) -> None:
        self.plan, self.report, self.error, self.seconds = plan, report, error, seconds


_RIVALS: "OrderedDict[bytes, Rival]" = OrderedDict()
"""The last few rivals by the content of their instance: ``best`` runs two solver methods on one
instance, and the heuristic's plan is the same for both."""


def _rival_key(instance: Instance, regions: str | int) -> bytes | None:
    try:  # the heuristic does not depend on the method asked for, the time limit or the gap
        same = replace(instance, method="heuristic", time_limit=1.0, gap=0.0)
        return hashlib.sha1(pickle.dumps((same, regions))).digest()
    except Exception:  # an instance that does not pickle is simply not remembered
        return None


def rival_plan(instance: Instance, regions: str | int = "all") -> Rival:
    """The paper's heuristic plan for ``instance``, checked (or the error that stopped it); made once
    per instance content (``seconds`` is what it took when it was made)."""
    from .stc import heuristic_cover  # the pipeline imports the methods' modules: import when used

    key = _rival_key(instance, regions)
    if key is not None and key in _RIVALS:
        _RIVALS.move_to_end(key)
        return _RIVALS[key]
    t = time.perf_counter()
    try:
        heur = heuristic_cover(instance, regions=regions)
        out = Rival(heur, check(heur, instance.grid), None, time.perf_counter() - t)
    except SweepoptError as e:  # e.g. fewer robots than regions: the heuristic has no plan to offer
        out = Rival(None, None, str(e), time.perf_counter() - t)
    if key is not None:
        _RIVALS[key] = out
        while len(_RIVALS) > 2:
            _RIVALS.popitem(last=False)
    return out


def reserve_after(rival: Rival | None, time_limit: float | None) -> float | None:
    """A solver's share of ``time_limit`` when the rival took ``rival.seconds`` so far: the model's
    plan must still be built and checked, which takes about what the heuristic's took; three times
    that is kept back (never more than nine tenths of the limit)."""
    if time_limit is None:
        return None
    spent = 0.0 if rival is None else rival.seconds
    return max(0.1 * time_limit, time_limit - 3.0 * spent)


def judged_makespan(instance: Instance, plan: Plan, report) -> tuple[float, str]:
    """The figure plans are compared on, and its name: the published closed makespan on a published
    MCPP instance (the unit its tables and the tree cover use), else the checker's makespan (its
    weighted makespan on a weighted map)."""
    pub = mcpp_summary(instance, plan)
    if pub is not None:
        return float(pub["makespan"]), f"makespan ({pub['unit']} unit, closed routes)"
    if instance.grid.weighted and report.get("weighted_makespan") is not None:
        return float(report["weighted_makespan"]), "weighted makespan"
    return float(report["makespan"]), "makespan"


def _why_not(mine: float, theirs: float, covered: int, their_covered: int, figure: str) -> str:
    """Why the model's valid plan gave way: every figure it is worse on, and what it was better on."""
    worse, better = [], []
    if mine > theirs + 1e-9:
        worse.append(f"its {figure} is longer by {mine - theirs:.6g}")
    if covered < their_covered:
        worse.append(f"it senses {their_covered - covered} fewer free cells")
    if covered > their_covered:
        better.append(f"it senses {covered - their_covered} more")
    if mine < theirs - 1e-9:
        better.append(f"it is shorter by {theirs - mine:.6g}")
    text = "the model's plan: " + " and ".join(worse)
    if better:
        text += f" ({' and '.join(better)}; it replaces the heuristic's only when no worse on both)"
    return text


def keep_better(instance: Instance, plan: Plan, *, objective: float | None, unit: float, unit_name: str,
                bound_for: str, regions: str | int = "all", rival: Rival | None = None) -> Plan:
    """``plan`` (a solver method's, unchecked) or the heuristic's paths, whichever the checker finds better.

    The model's plan is kept when it is valid, senses at least as many free cells as the heuristic's and
    its checked makespan is no longer (ties keep it); otherwise the heuristic's, so the result is never
    worse than the heuristic's on either figure.  Where neither plan is better on both (shorter but
    sensing fewer cells, or sensing more but longer) the heuristic's, the baseline, is kept, and
    ``meta["model_vs_checked"]["reason"]`` says on what the model's lost and on what it was better;
    method ``best`` ranks candidates lexicographically instead (coverage, then makespan).

    ``objective`` is the model's objective in its unit, ``unit`` the fine steps (or terrain cost) of one
    model unit, ``unit_name`` its name and ``bound_for`` what the solver's bound bounds;
    ``meta["model_vs_checked"]`` gives both side by side.  ``regions`` is the heuristic's region policy
    (``"largest"``: as many of the largest regions as there are robots; ``m``: the ``m`` largest);
    ``rival`` the heuristic's plan when it was made already (:func:`rival_plan`).
    """
    t = time.perf_counter()
    info: dict = {"model_objective": objective, "model_unit": unit_name,
                  "model_estimate": None if objective is None else objective * unit, "bound_for": bound_for}
    rep = check(plan, instance.grid)
    mine, figure = judged_makespan(instance, plan, rep)
    info.update(figure=figure, checked=mine, kept="model")
    rival = rival if rival is not None else rival_plan(instance, regions)
    heur, hrep = rival.plan, rival.report
    if heur is None:
        info["heuristic"] = None
        info["heuristic_error"] = rival.error
    else:
        theirs, _ = judged_makespan(instance, heur, hrep)
        info["heuristic"] = theirs
        if rep.valid:
            info["covered"], info["heuristic_covered"] = rep["covered_cells"], hrep["covered_cells"]
        if hrep.valid and (not rep.valid or theirs < mine - 1e-9 or hrep["covered_cells"] > rep["covered_cells"]):
            info["kept"] = "heuristic"
            if rep.valid:
                info["reason"] = _why_not(mine, theirs, rep["covered_cells"], hrep["covered_cells"], figure)
    timings = dict(plan.meta.get("timings", {}))
    timings["compare"] = time.perf_counter() - t
    if info["kept"] == "model":
        return replace(plan, meta={**plan.meta, "timings": timings, "model_vs_checked": info}, report=rep)
    # what describes the model's paths goes; the heuristic's own (its regions, its patrol) stays
    keep = {k: v for k, v in plan.meta.items() if k not in ("trees", "tree_nodes", "patrol", "timings", "regions")}
    meta = {**heur.meta, **keep, "timings": {**timings, **{f"heuristic_{k}": v for k, v in heur.meta["timings"].items()}},
            "source": "heuristic", "model_vs_checked": info,
            "model_plan": {"makespan": mine, "valid": bool(rep.valid), "coverage": rep["coverage"]}}
    return replace(heur, method=plan.method, meta=meta, solver=plan.solver, report=hrep)
