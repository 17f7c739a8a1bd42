"""sweepopt: surveillance coverage and security sweeps for robot teams, with optimality bounds.

Read an instance, plan it, check it::

    import sweepopt
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"))
    plan = sweepopt.cover(inst)              # checked: plan.report holds the checker's figures
    report = sweepopt.check(plan, inst.grid)  # the same checker, again, by hand
    plan.report == report                     # one Report type; plan.solver: a SolveResult or None
"""

from ._version import __version__
from .check import Report, Violation, check
from .errors import (
    InfeasibleError,
    InstanceError,
    MapFormatError,
    ModelError,
    NoPathError,
    PlanFormatError,
    RegistrationError,
    ResultFormatError,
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
from .coverage import cover
from .registry import methods
from .results import SolveResult
from .sweep import min_robots, sweep
from ._assemble import assemble as _assemble

_assemble()  # the registries: coverage and sweep methods, instance formats

from . import bench  # sweepopt.bench.load(...) after a plain `import sweepopt`

__all__ = [
    "__version__",
    "Cell",
    "GridMap",
    "Sensor",
    "Instance",
    "Plan",
    "Report",
    "Violation",
    "SolveResult",
    "methods",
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
    "bench",
    "SweepoptError",
    "InstanceError",
    "MapFormatError",
    "UnknownOptionError",
    "PlanFormatError",
    "NoPathError",
    "InfeasibleError",
    "TooFewRobotsError",
    "SolverError",
    "ModelError",
    "ResultFormatError",
    "RegistrationError",
]
