"""Instances: a map, a sensor, a team and the options of the planners, read from TOML.

An instance file (paths relative to the file)::

    name = "default"
    map = "maps/default.txt"      # MovingAI .map, ASCII grid or PNG
    robots = 20
    seed = 0
    starts = [[1, 1], [1, 3]]      # optional, one [row, col] per robot
    goals = [[38, 1], [38, 3]]     # optional (sweep)

    [sensor]
    range = 1
    shape = "square"               # or "disc"
    occlusion = true

    [coverage]
    variant = "improved"           # or "basic", "complete" (improved + viewpoints: every visible cell sensed)
    prefer = "horizontal"          # or "vertical", "none"
    method = "heuristic"

    [sweep]
    direction = "top-to-bottom"    # bottom-to-top, left-to-right, right-to-left
    max_rounds = 50

    [solver]
    time_limit = 60.0
    gap = 0.01

Any file that is not ``.toml`` is loaded as a bare map (or through a format registered in
:data:`INSTANCE_LOADERS`, such as the published coverage benchmarks) with default options.
"""

from __future__ import annotations

import numbers
import tomllib
from dataclasses import dataclass, field, fields, replace
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InstanceError
from .frame import DIRECTIONS  # the four sweep directions, defined once
from .grid import GridMap
from .io.maps import load_map
from .registry import INSTANCE_LOADERS
from .sensor import Sensor
from .types import Cell

__all__ = [
    "Instance",
    "load_instance",
    "as_instance",
    "require_team_fits",
    "INSTANCE_LOADERS",
    "VARIANTS",
    "PREFERENCES",
    "DIRECTIONS",
]

VARIANTS = ("basic", "improved", "complete")
PREFERENCES = ("none", "horizontal", "vertical")


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _cells(value: Any, what: str) -> tuple[Cell, ...] | None:
    if value is None:
        return None
    try:
        cells = tuple((int(r), int(c)) for r, c in value)
    except (TypeError, ValueError):
        raise InstanceError(f"{what} must be a list of [row, col] pairs, got {value!r}") from None
    return cells


@dataclass(frozen=True, eq=False)
class Instance:
    """Everything a planner needs, checked when built."""

    grid: GridMap
    sensor: Sensor = field(default_factory=Sensor)
    robots: int | None = None
    starts: tuple[Cell, ...] | None = None
    goals: tuple[Cell, ...] | None = None
    seed: int = 0
    variant: str = "improved"
    prefer: str = "none"
    method: str = "heuristic"
    direction: str = "top-to-bottom"
    max_rounds: int = 50
    time_limit: float = 60.0
    gap: float = 1e-4
    name: str = "instance"
    source: str | None = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.grid, GridMap):
            raise InstanceError("instance: grid must be a GridMap")
        if not isinstance(self.sensor, Sensor):
            raise InstanceError("instance: sensor must be a Sensor")
        if self.robots is not None:
            if isinstance(self.robots, bool) or not isinstance(self.robots, int):
                raise InstanceError(f"robots must be a whole number, got {self.robots!r}")
            if self.robots < 1:
                raise InstanceError(f"robots must be at least 1, got {self.robots}")
        for what in ("starts", "goals"):
            cells = _cells(getattr(self, what), what)
            object.__setattr__(self, what, cells)
            if cells is None:
                continue
            if self.robots is not None and len(cells) != self.robots:
                raise InstanceError(f"{what}: {len(cells)} cells given for {self.robots} robots")
            for i, cell in enumerate(cells):
                if not self.grid.in_bounds(cell):
                    raise InstanceError(f"{what}[{i}] = {list(cell)} is outside the {self.grid.height}x{self.grid.width} map")
                if not self.grid.is_free(cell):
                    raise InstanceError(f"{what}[{i}] = {list(cell)} is on an obstacle")
            if len(set(cells)) != len(cells):
                raise InstanceError(f"{what}: two robots share a cell")
        if self.robots is None and self.starts is not None:
            object.__setattr__(self, "robots", len(self.starts))
        for name, choices in (("variant", VARIANTS), ("prefer", PREFERENCES), ("direction", DIRECTIONS)):
            if getattr(self, name) not in choices:
                raise InstanceError(f"unknown {name} {getattr(self, name)!r}; valid: {', '.join(choices)}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise InstanceError(f"seed must be a whole number >= 0, got {self.seed!r}")
        if not isinstance(self.max_rounds, int) or isinstance(self.max_rounds, bool) or self.max_rounds < 0:
            raise InstanceError(f"max_rounds must be a whole number >= 0, got {self.max_rounds!r}")
        if not _is_number(self.time_limit) or not (self.time_limit > 0):
            raise InstanceError(f"time_limit must be > 0 seconds, got {self.time_limit!r}")
        if not _is_number(self.gap) or not (0 <= self.gap < 1):
            raise InstanceError(f"gap must be in [0, 1), got {self.gap!r}")
        if not isinstance(self.name, str):
            raise InstanceError(f"name must be a string, got {self.name!r}")

    def replace(self, **changes: Any) -> "Instance":
        """A copy with some fields changed; ``None`` values are ignored (not given).

        ``range``, ``shape`` and ``occlusion`` change the sensor.  Changing ``robots`` drops starts
        and goals that no longer fit.
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        sensor_keys = {k: changes.pop(k) for k in ("range", "shape", "occlusion") if k in changes}
        if sensor_keys:
            changes["sensor"] = replace(self.sensor, **sensor_keys)
        valid = {f.name for f in fields(self)}
        unknown = set(changes) - valid
        if unknown:
            raise InstanceError(f"unknown instance option(s) {', '.join(sorted(unknown))}")
        if "robots" in changes:
            k = changes["robots"]
            for what in ("starts", "goals"):
                if what in changes or getattr(self, what) is None or not isinstance(k, int):
                    continue
                pool = self.extra.get(f"all_{what}", getattr(self, what))
                # published instances list more roots than a run may use: take the first k
                changes[what] = tuple(pool[:k]) if len(pool) >= k else None
        return replace(self, **changes)

    def require_robots(self) -> int:
        if self.robots is None:
            raise InstanceError("the instance gives no team size: pass --robots N (or robots = N in the file)")
        return self.robots


_TOP = {"name", "map", "robots", "seed", "starts", "goals", "sensor", "coverage", "sweep", "solver"}
_SECTIONS = {
    "coverage": {"variant", "prefer", "method"},
    "sweep": {"direction", "max_rounds"},
    "solver": {"time_limit", "gap"},
}


def parse_instance(doc: dict, base: Path, where: str) -> Instance:
    """Build an :class:`Instance` from a parsed TOML document."""
    unknown = set(doc) - _TOP
    if unknown:
        raise InstanceError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}; valid: {', '.join(sorted(_TOP))}")
    if "map" not in doc:
        raise InstanceError(f"{where}: missing 'map' (path of the map file, relative to the instance file)")
    if not isinstance(doc["map"], str):
        raise InstanceError(f"{where}: 'map' must be the path of the map file as a string, got {doc['map']!r}")
    grid = load_map(base / doc["map"])
    kw: dict[str, Any] = {}
    for key in ("robots", "seed", "starts", "goals"):
        if key in doc:
            kw[key] = doc[key]
    for section, keys in _SECTIONS.items():
        sec = doc.get(section, {})
        if not isinstance(sec, dict):
            raise InstanceError(f"{where}: [{section}] must be a table")
        bad = set(sec) - keys
        if bad:
            raise InstanceError(f"{where}: unknown key(s) in [{section}]: {', '.join(sorted(bad))}; valid: {', '.join(sorted(keys))}")
        kw.update(sec)
    sensor_doc = doc.get("sensor", {})
    if not isinstance(sensor_doc, dict):
        raise InstanceError(f"{where}: [sensor] must be a table")
    try:
        sensor = Sensor.from_dict(sensor_doc)
        return Instance(grid=grid, sensor=sensor, name=doc.get("name", Path(where).stem), source=where, **kw)
    except InstanceError as e:
        raise InstanceError(f"{where}: {e}") from None
    except TypeError as e:
        raise InstanceError(f"{where}: {e}") from None


def load_toml(path: Path) -> Instance:
    """A sweepopt instance file (TOML: map, team, sensor and options)."""
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise InstanceError(f"{path}: not valid TOML ({e})") from None
    except UnicodeDecodeError:
        raise InstanceError(f"{path}: not valid TOML (not UTF-8 text)") from None
    except OSError as e:  # a folder, no permission
        raise InstanceError(f"{path}: cannot read the instance file ({e.strerror or e})") from None
    return parse_instance(doc, path.parent, str(path))


def _load_bare_map(path: Path) -> Instance:
    grid = load_map(path)
    return Instance(grid=grid, name=grid.name, source=str(path))


# INSTANCE_LOADERS (in sweepopt.registry): loaders by file-name ending, longest match wins; anything
# else is a bare map.  Filled by sweepopt._assemble.


def load_instance(path: str | Path, **overrides: Any) -> Instance:
    """Load an instance file (or a bare map) and apply ``overrides`` (``None`` = not given).  A bare name with no
    such file, such as ``default``, is the bundled instance of that name (:func:`bundled_instance`).

    >>> import sweepopt
    >>> inst = sweepopt.load_instance(sweepopt.bundled_instance("default"))
    >>> inst.robots
    20
    """
    p = Path(path)
    if not p.exists() and p.parent == Path(".") and not p.suffix and (bundled_instances_dir() / f"{p}.toml").exists():
        p = bundled_instance(p.name)  # a bare name that is a bundled instance: `sweepopt cover default`
    if not p.exists():
        raise InstanceError(f"{p}: file not found")
    name = p.name.lower()
    from .plan import is_plan_file

    if p.is_file() and is_plan_file(p):
        raise InstanceError(f"{p} is a sweepopt plan, not a map or an instance: re-check it with "
                            f"`sweepopt check {p}`, or give the map it was planned on")
    loader = _load_bare_map
    for suffix in sorted(INSTANCE_LOADERS, key=len, reverse=True):
        if name.endswith(suffix):
            loader = INSTANCE_LOADERS[suffix]
            break
    inst = loader(p)
    return inst.replace(**overrides) if overrides else inst


def bundled_instances_dir() -> Path:
    """The ``instances/`` folder of a source checkout (the bundled instances)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "instances"
        if (cand / "default.toml").exists():
            return cand
    from importlib.resources import files

    return Path(str(files("sweepopt") / "data" / "instances"))


def bundled_instance(name: str = "default") -> Path:
    """Path of a bundled instance file by name."""
    p = bundled_instances_dir() / f"{name}.toml"
    if not p.exists():
        names = sorted(q.stem for q in bundled_instances_dir().glob("*.toml"))
        raise InstanceError(f"no bundled instance {name!r}; available: {', '.join(names)}")
    return p


def as_instance(instance: Any, what: str) -> Instance:
    """``instance`` itself, or the instance file (or bare map) at that path; anything else is an
    :class:`~sweepopt.errors.InstanceError` that names what ``what`` needs."""
    if isinstance(instance, (str, PathLike)):
        return load_instance(instance)
    if not isinstance(instance, Instance):
        raise InstanceError(f"{what} needs an Instance (see sweepopt.load_instance) or an instance file's path, "
                            f"got {type(instance).__name__}")
    return instance


def require_team_fits(grid: GridMap, robots: int | None, plan: str) -> None:
    """A team larger than the free cells is an :class:`~sweepopt.errors.InstanceError` (a ``plan``,
    "coverage plan" or "sweep", has at most one robot per cell); no method caps it silently."""
    if isinstance(robots, int) and not isinstance(robots, bool) and robots > grid.n_free:
        raise InstanceError(f"robots: {robots} robots for {grid.n_free} free cells; a {plan} has at most one robot "
                            f"per cell, so use at most {grid.n_free} robots")
