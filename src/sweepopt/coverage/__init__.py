"""Surveillance by spanning-tree coverage: the paper's pipeline and the methods that improve on it.

``cover(instance, method=...)`` runs a registered method and then the checker; every method returns
an unchecked :class:`~sweepopt.plan.Plan` and ``cover`` attaches the checker's report.
"""

from __future__ import annotations

import inspect
import time
from dataclasses import replace
from typing import Any, Callable

from ..check import check
from ..errors import UnknownOptionError
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from ..registry import Registry
from .decompose import Decomposition, decompose
from .stc import Tour, heuristic_cover, stc_tour, stc_tours
from .tour import circumnavigate, tour_cells

__all__ = ["cover", "METHODS", "Decomposition", "decompose", "circumnavigate", "tour_cells", "Tour",
           "stc_tour", "stc_tours", "heuristic_cover"]

METHODS: Registry[Callable[..., Plan]] = Registry("coverage method")
METHODS.add("heuristic", heuristic_cover)

from .forest import forest_method  # noqa: E402  (min-max tree covers: local search and MILP)
from .treecover import milp_cover  # noqa: E402

METHODS.add("forest", forest_method)
METHODS.add("milp", milp_cover)
from .best import best_cover  # noqa: E402  (the checked best of several methods)

METHODS.add("best", best_cover)


def _check_options(name: str, fn: Callable[..., Plan], opts: dict[str, Any]) -> None:
    params = inspect.signature(fn).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    valid = sorted(k for k, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY and k != "progress")
    bad = sorted(set(opts) - set(valid))
    if bad:
        raise UnknownOptionError(f"method {name!r} has no option(s) {', '.join(bad)}; valid: {', '.join(valid) or 'none'}")


def cover(instance: Instance, method: str | None = None, *, progress: Progress | None = None, **opts: Any) -> Plan:
    """Plan surveillance coverage with ``method`` (default: the instance's) and check the plan.

    The returned plan carries ``plan.report`` (the checker's figures, ``valid`` first) and
    ``plan.meta["timings"]`` (seconds per stage, the check included).

    >>> import sweepopt
    >>> inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"))
    >>> plan = sweepopt.cover(inst)
    >>> plan.report["valid"], plan.report["coverage"], plan.report["makespan"]
    (True, 1.0, 15)
    """
    name = method or instance.method
    fn = METHODS[name]
    opts = {k: v for k, v in opts.items() if v is not None}
    _check_options(name, fn, opts)
    plan = fn(instance, progress=progress or no_progress, **opts)
    t = time.perf_counter()
    report = check(plan, instance.grid)
    timings = dict(plan.meta.get("timings", {}))
    timings["check"] = time.perf_counter() - t
    return replace(plan, meta={**plan.meta, "timings": timings}, report=report.to_dict())
