"""The security sweep: zones, bounds, the sweep methods and the dispatcher ``sweep(instance, method=...)``.

``sweep`` runs a method of :data:`METHODS` (``milp``, the default; ``heuristic``; ``best``); every
method returns a plan that the checker has judged (``plan.report``).
"""

from __future__ import annotations

import inspect
from dataclasses import replace
from typing import Any

from ..errors import UnknownOptionError
from ..instance import Instance, as_instance, require_team_fits
from ..plan import Plan
from ..progress import Progress, no_progress
from ..registry import SWEEP_DEFAULT
from .certify import TeamCertificate, certify_team
from .frame import Frame
from .methods import METHODS, check_sweep_direction, row_scan_direction
from .pipeline import heuristic_sweep
from .solver import SweepBounds, best_direction, plan_bounds, sweep_milp
from .zones import MinRobots, Zone, min_robots, row_zones

__all__ = ["sweep", "METHODS", "DEFAULT_METHOD", "heuristic_sweep", "sweep_milp", "plan_bounds", "best_direction",
           "row_scan_direction", "SweepBounds", "certify_team", "TeamCertificate", "min_robots", "row_zones",
           "MinRobots", "Zone", "Frame"]

DEFAULT_METHOD = SWEEP_DEFAULT


def _options(name: str, fn, opts: dict[str, Any]) -> None:
    params = inspect.signature(fn).parameters
    valid = sorted(k for k, p in params.items() if p.kind is inspect.Parameter.KEYWORD_ONLY and k != "progress")
    bad = sorted(set(opts) - set(valid))
    if bad:
        raise UnknownOptionError(f"sweep method {name!r} has no option(s) {', '.join(bad)}; "
                                 f"valid: {', '.join(valid)}")


def sweep(instance: Instance, method: str = DEFAULT_METHOD, *, progress: Progress | None = None,
          **options: Any) -> Plan:
    """Plan a security sweep of ``instance`` with ``method`` and return the checked plan.

    Parameters
    ----------
    instance : Instance
        Map, sensor (``R >= 1``), optional starts and goals, the default direction.
    method : str
        ``milp`` (default: the solver layer), ``heuristic`` (the paper's pipeline and repair loop) or
        ``best`` (both, the checker's best kept; ``meta["candidates"]`` lists both).
    **options
        ``robots``, ``direction`` (one of the four or ``best``), ``time_limit`` (seconds) for every
        method, and a method's own options (``heuristic``: ``max_rounds``, ``spacing``, ``lines_at``,
        ``batch``; ``milp``: ``pacing``, ``compact``).  ``None`` values count as not given.

    Returns
    -------
    Plan
        ``plan.report`` is the checker's report; ``plan.meta`` holds ``direction``, ``robots``,
        ``bounds`` (``row_scan``, ``assignment``, ``assignment_set_by``), ``stopped`` and ``timings``
        for every method, and what the method itself records.

    Raises
    ------
    UnknownOptionError
        For an unknown method, direction or option (the message lists the valid ones).

    Examples
    --------
    >>> import numpy as np
    >>> from sweepopt import GridMap, Instance, Sensor
    >>> corridor = Instance(grid=GridMap(np.zeros((8, 3), bool)), sensor=Sensor(1))
    >>> plan = sweep(corridor)
    >>> plan.method, plan.n_robots, plan.report["secure"], plan.meta["bounds"]["assignment"]
    ('milp', 1, True, 1)
    >>> sweep(corridor, "fastest")
    Traceback (most recent call last):
    ...
    sweepopt.errors.UnknownOptionError: unknown sweep method 'fastest'; valid: best, heuristic, milp
    """
    instance = as_instance(instance, "sweep")
    fn = METHODS[method]
    opts = {k: v for k, v in options.items() if v is not None}
    _options(method, fn, opts)
    if "direction" in opts:
        check_sweep_direction(opts["direction"])
    require_team_fits(instance.grid, opts.get("robots", instance.robots), "sweep")
    plan = fn(instance, progress=progress or no_progress, **opts)
    more = {"map_digest": instance.grid.digest}  # `check` compares it
    if isinstance(opts.get("robots"), int) and plan.n_robots != opts["robots"]:
        more["robots_asked"] = opts["robots"]  # a team the plan could not use whole: the report says so
    return replace(plan, meta={**plan.meta, **more})
