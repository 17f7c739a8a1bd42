"""A solver method's plan against the heuristic's, judged by the checker: the better one is returned.

A model's optimum is the optimum of the model.  On real maps the tree cover's and the split's costs are
estimates of the routes the robots walk, so ``milp`` and ``split-milp`` also run the paper's pipeline,
check both plans and return the heuristic's paths when they are shorter, labelled
(``meta["source"] == "heuristic"``, ``meta["model_vs_checked"]``), with the solver's result unchanged:
its objective and bound are the model's, and the report says so.
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..check import check
from ..errors import SweepoptError
from ..instance import Instance
from ..io.mcpp import mcpp_summary
from ..plan import Plan

__all__ = ["judged_makespan", "keep_better"]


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


def keep_better(instance: Instance, plan: Plan, *, objective: float | None, unit: float, unit_name: str,
                bound_for: str, regions: str = "all") -> Plan:
    """``plan`` (a solver method's, unchecked) or the heuristic's paths, whichever the checker finds shorter.

    ``objective`` is the model's objective in its unit, ``unit`` the fine steps (or terrain cost) of one
    model unit, ``unit_name`` its name and ``bound_for`` what the solver's bound bounds.  Ties keep the
    model's plan.  ``meta["model_vs_checked"]`` gives both side by side.  ``regions`` is the heuristic's
    region policy (``"largest"``: as many of the largest regions as there are robots).
    """
    from .stc import heuristic_cover  # the pipeline imports the methods' modules: import when used

    t = time.perf_counter()
    info: dict = {"model_objective": objective, "model_unit": unit_name,
                  "model_estimate": None if objective is None else objective * unit, "bound_for": bound_for}
    rep = check(plan, instance.grid)
    mine, figure = judged_makespan(instance, plan, rep)
    info.update(figure=figure, checked=mine, kept="model")
    try:
        heur = heuristic_cover(instance, regions=regions)
    except SweepoptError as e:  # e.g. fewer robots than regions: the heuristic has no plan to offer
        info["heuristic"] = None
        info["heuristic_error"] = str(e)
        heur = None
    if heur is not None:
        hrep = check(heur, instance.grid)
        theirs, _ = judged_makespan(instance, heur, hrep)
        info["heuristic"] = theirs
        if hrep.valid and (not rep.valid or theirs < mine - 1e-9):
            info["kept"] = "heuristic"
    timings = dict(plan.meta.get("timings", {}))
    timings["compare"] = time.perf_counter() - t
    if info["kept"] == "model":
        return replace(plan, meta={**plan.meta, "timings": timings, "model_vs_checked": info})
    keep = {k: v for k, v in plan.meta.items() if k not in ("trees", "tree_nodes", "patrol", "timings")}
    meta = {**heur.meta, **keep, "timings": {**timings, **{f"heuristic_{k}": v for k, v in heur.meta["timings"].items()}},
            "source": "heuristic", "model_vs_checked": info,
            "model_plan": {"makespan": mine, "valid": bool(rep.valid), "coverage": rep["coverage"]}}
    return replace(heur, method=plan.method, meta=meta, solver=plan.solver)
