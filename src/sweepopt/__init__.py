"""sweepopt: surveillance coverage and security sweeps for robot teams, with optimality bounds.

Read an instance, plan it, check it::

    import sweepopt
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"))
    plan = sweepopt.cover(inst)              # checked: plan.report holds the checker's figures
    report = sweepopt.check(plan, inst.grid)  # the same checker, again, by hand
    plan.report == report                     # one Report type; plan.solver: a SolveResult or None
"""

import importlib as _importlib
import sys as _sys
import types as _types

from ._version import __version__
from .check import Report, Violation, check
from .errors import (
    InfeasibleError,
    InstanceError,
    MapFormatError,
    ModelError,
    NoPathError,
    RoutingError,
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
from .plan import Plan, read_plan, write_plan
from .sensor import Sensor, footprints
from .types import Cell
from .registry import methods
from .results import SolveResult


class _Planner:
    """A name of the package that is imported on first use (``sweepopt.cover``, ``from sweepopt import
    sweep``), so that ``import sweepopt`` and the command line's ``check`` do not load networkx,
    scipy.optimize and the solvers.  A data descriptor: when the import system binds the subpackage
    ``sweepopt.sweep`` to the package, the name stays the function, as it was with eager imports."""

    def __init__(self, module: str, attr: str | None = None) -> None:
        self.module, self.attr = module, attr
        self.value: object = None  # an explicit assignment (a test's monkeypatch), which wins

    def __get__(self, obj: object, owner: type | None = None) -> object:
        if obj is None:
            return self
        if self.value is not None:
            return self.value
        value = _importlib.import_module(self.module)
        return value if self.attr is None else getattr(value, self.attr)

    def __set__(self, obj: object, value: object) -> None:
        if isinstance(value, _types.ModuleType) and value.__name__ == self.module and self.attr is not None:
            return  # the subpackage of the same name being bound: keep the function
        self.value = value


class _Package(_types.ModuleType):
    cover = _Planner("sweepopt.coverage", "cover")
    sweep = _Planner("sweepopt.sweep", "sweep")
    min_robots = _Planner("sweepopt.sweep", "min_robots")
    astar = _Planner("sweepopt.paths", "astar")
    bench = _Planner("sweepopt.bench")  # sweepopt.bench.load(...) after a plain `import sweepopt`


_sys.modules[__name__].__class__ = _Package


def __dir__() -> list[str]:
    return sorted(set(globals()) | {k for k, v in vars(_Package).items() if isinstance(v, _Planner)})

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
    "RoutingError",
    "InfeasibleError",
    "TooFewRobotsError",
    "SolverError",
    "ModelError",
    "ResultFormatError",
    "RegistrationError",
]
