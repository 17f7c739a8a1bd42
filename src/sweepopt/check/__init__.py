"""The checker: the one judge of every plan, whatever made it.

``check(plan, grid)`` replays the plan and returns a :class:`Report`; it never prints or raises on a
bad plan (violations are data).  It imports no planner and no solver.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from ..errors import PlanFormatError
from ..grid import GridMap
from ..io.maps import load_grid
from ..plan import Plan
from ..registry import Registry
from .coverage import check_coverage, revisit_intervals, subcell_count
from .report import Report, Violation
from .sweep import check_sweep

__all__ = ["check", "CHECKERS", "Report", "Violation", "check_coverage", "subcell_count", "revisit_intervals"]

CHECKERS: Registry = Registry("plan kind")
CHECKERS.add("coverage", check_coverage)
CHECKERS.add("sweep", check_sweep)


def check(plan: Plan | str | PathLike, grid: GridMap | None = None) -> Report:
    """Check ``plan`` (or the plan file at that path) on ``grid`` (default: the map named in the plan's
    ``map.source``).

    >>> import numpy as np
    >>> from sweepopt import GridMap, Plan, Sensor
    >>> g = GridMap(np.zeros((1, 3), bool))
    >>> p = Plan("coverage", ([[0, 0], [0, 1], [0, 2]],), Sensor(0), (1, 3))
    >>> r = check(p, g)
    >>> r.valid, r["coverage"], r["makespan"]
    (True, 1.0, 2)
    """
    if isinstance(plan, (str, PathLike)):  # a plan file, as `sweepopt check` takes it
        from ..plan import read_plan

        plan = read_plan(plan)
    if not isinstance(plan, Plan):
        raise PlanFormatError(f"check needs a Plan (or a plan file's path), got {type(plan).__name__}")
    if grid is not None and not isinstance(grid, GridMap):
        raise PlanFormatError(f"check needs the map as a GridMap (sweepopt.load_map), got {type(grid).__name__}")
    if grid is None:
        if not plan.map_source:
            raise PlanFormatError("plan names no map source: pass the map to check against")
        src = Path(plan.map_source)
        if not src.exists():
            raise PlanFormatError(f"the plan's map {src} is not found: pass the map to check against")
        grid = load_grid(src)  # the same loaders as the planners (weights included)
    if tuple(plan.map_shape) != grid.shape:
        raise PlanFormatError(
            f"plan is for a {plan.map_shape[0]}x{plan.map_shape[1]} map, the map given is {grid.height}x{grid.width}"
        )
    return CHECKERS[plan.kind](plan, grid)
