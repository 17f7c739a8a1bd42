"""The least team the checker certifies: the smallest ``N`` whose ``milp`` sweep plan is secure.

Both bounds are estimates of the team, from different sides: the row scan counts every zone of a
line, pockets included, and is not a true lower bound (a robot two lines off can see past the side of
a small obstacle); the assignment bound counts what the clearing order must hold at once, and is the
least team the solver method accepts.  So the search starts at the assignment bound (it may lie below
the row scan) and tries ``N, N + 1, ...`` up to a cap, each plan judged by the checker; the first
secure plan is the certificate.  A try that ran out of time proves nothing about its ``N``, so the
search stops there and says so.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

from ..errors import InstanceError, TooFewRobotsError
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from .solver import SweepBounds, best_direction, plan_bounds, sweep_milp

__all__ = ["TeamCertificate", "certify_team", "CAP_FACTOR"]

CAP_FACTOR = 1.5
"""Default cap of the search: this many times the larger bound (rounded up)."""


@dataclass(frozen=True)
class TeamCertificate:
    """What :func:`certify_team` found.

    ``robots`` is the least team whose plan the checker accepts (``None`` when none was found);
    ``stopped`` says why the search ended: ``found``, ``cap`` (every team up to ``cap`` tried, none
    secure) or ``time``.  ``tries`` lists per team size ``robots``, ``secure``, ``stopped`` (the
    executor's reason), ``mission_time``, ``seconds`` and, for a team the model refused, ``error``.
    ``plan`` is the certified plan.
    """

    direction: str
    row_scan: int
    assignment: int
    start: int
    cap: int
    robots: int | None
    stopped: str
    tries: tuple[dict, ...]
    seconds: float
    starts_dropped: bool = False
    plan: Plan | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        """JSON-ready figures (the plan left out)."""
        return {"direction": self.direction, "row_scan": self.row_scan, "assignment": self.assignment,
                "start": self.start, "cap": self.cap, "robots": self.robots, "stopped": self.stopped,
                "tries": list(self.tries), "seconds": round(self.seconds, 3), "starts_dropped": self.starts_dropped}


def _whole(name: str, value, least: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise InstanceError(f"{name} must be a whole number >= {least}, got {value!r}")
    return value


def certify_team(instance: Instance, direction: str | None = None, *, max_robots: int | None = None,
                 time_limit: float | None = None, start: int | None = None,
                 progress: Progress | None = None) -> TeamCertificate:
    """Search the least team whose ``milp`` sweep plan the checker accepts (see the module docstring).

    Parameters
    ----------
    instance : Instance
        Map and sensor; starts and goals, which fix the team, are dropped (``starts_dropped``).
    direction : str, optional
        One of the four directions or ``best`` (the one with the smallest assignment bound); default:
        the instance's.
    max_robots : int, optional
        The largest team tried (default: :data:`CAP_FACTOR` times the larger bound, rounded up).
    time_limit : float, optional
        Seconds for the whole search; each try gets what is left.
    start : int, optional
        The first team tried (default: the assignment bound, the least the solver method accepts).

    >>> import numpy as np
    >>> from sweepopt import GridMap, Instance, Sensor
    >>> c = certify_team(Instance(grid=GridMap(np.zeros((6, 4), bool)), sensor=Sensor(1)))
    >>> c.row_scan, c.assignment, c.robots, c.stopped
    (2, 2, 2, 'found')
    """
    t0 = time.perf_counter()
    progress = progress or no_progress
    if not isinstance(instance, Instance):
        raise InstanceError(f"certify_team needs an Instance, got {type(instance).__name__}")
    if time_limit is not None and not time_limit > 0:
        raise InstanceError(f"time_limit must be > 0 seconds, got {time_limit!r}")
    dropped = instance.starts is not None or instance.goals is not None
    inst = replace(instance, starts=None, goals=None, robots=None) if dropped else instance
    direction = inst.direction if direction is None else direction
    bounds: SweepBounds = best_direction(inst) if direction == "best" else plan_bounds(inst, direction)
    row_scan, assignment = bounds.row_scan.count, bounds.assignment
    first = assignment if start is None else _whole("start", start, 1)
    cap = (max(first, math.ceil(CAP_FACTOR * max(row_scan, assignment))) if max_robots is None
           else _whole("max_robots", max_robots, 1))
    tries: list[dict] = []
    found, plan, stopped = None, None, "cap"
    for n in range(first, cap + 1):
        progress("certify team", n - first, cap - first + 1)
        left = None if time_limit is None else time_limit - (time.perf_counter() - t0)
        if left is not None and left <= 0:
            stopped = "time"
            break
        t = time.perf_counter()
        try:
            p = sweep_milp(inst, robots=n, direction=bounds.direction, time_limit=left, progress=progress)
        except TooFewRobotsError as e:
            tries.append({"robots": n, "secure": False, "stopped": "too few", "mission_time": None,
                          "seconds": round(time.perf_counter() - t, 3), "error": str(e)})
            continue
        secure = bool(p.report["valid"])
        tries.append({"robots": n, "secure": secure, "stopped": p.meta.get("stopped"),
                      "mission_time": p.report.get("mission_time"), "seconds": round(time.perf_counter() - t, 3)})
        if secure:
            found, plan, stopped = n, p, "found"
            break
        if p.meta.get("stopped") == "time":
            stopped = "time"
            break
    progress("certify team", 1, 1)
    return TeamCertificate(direction=bounds.direction, row_scan=row_scan, assignment=assignment, start=first,
                           cap=cap, robots=found, stopped=stopped, tries=tuple(tries),
                           seconds=time.perf_counter() - t0, starts_dropped=dropped, plan=plan)
