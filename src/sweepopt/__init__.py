"""sweepopt: surveillance coverage and security sweeps for robot teams, with optimality bounds.

Read an instance, plan it, check it::

    import sweepopt
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"))
    plan = sweepopt.cover(inst)              # checked: plan.report holds the checker's figures
    report = sweepopt.check(plan, inst.grid)  # the same checker, again, by hand
"""

from ._version import __version__
from .check import Report, Violation, check
from .errors import (
    InfeasibleError,
    InstanceError,
    MapFormatError,
    NoPathError,
    PlanFormatError,
    SolverError,
    SweepoptError,
    TooFewRobotsError,
    UnknownOptionError,
)
from .grid import GridMap
from .instance import Instance, bundled_instance, load_instance
from .io.maps import load_map
from .paths import astar
from .plan import Plan, read_plan, write_plan
from .sensor import Sensor, footprints
from .types import Cell

# -- planners (one line each) --
from .coverage import cover  # noqa: E402  (coverage pipeline)
from .sweep import sweep, min_robots  # noqa: E402  (security sweep pipeline)
from .io import mcpp as _mcpp  # noqa: E402,F401  (registers the .istc.json / .mcpp loaders; not in io/__init__: instance.py imports io)
from .coverage import split_milp as _split_milp  # noqa: E402,F401  (registers coverage method "split-milp")
# -- end planners --

__all__ = [
    "__version__",
    "Cell",
    "GridMap",
    "Sensor",
    "Instance",
    "Plan",
    "Report",
    "Violation",
    "load_map",
    "load_instance",
    "bundled_instance",
    "read_plan",
    "write_plan",
    "check",
    "astar",
    "footprints",
    "cover",
    "sweep",
    "min_robots",
    "SweepoptError",
    "InstanceError",
    "MapFormatError",
    "UnknownOptionError",
    "PlanFormatError",
    "NoPathError",
    "InfeasibleError",
    "TooFewRobotsError",
    "SolverError",
]
