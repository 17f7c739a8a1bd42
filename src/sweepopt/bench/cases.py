"""The cases of a batch: one :class:`Case` per instance x method x variant x robots x range x seed, and its key.

A case names what was *asked* (``robots=None`` is "the instance's or the method's default"), so that
its :attr:`Case.key` is the same before and after it runs: resuming a batch skips the cases whose key
is already in the table.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ..errors import InstanceError, UnknownOptionError

__all__ = ["Case", "cases", "JOBS", "MAP_SUFFIXES"]

JOBS = ("cover", "sweep")
MAP_SUFFIXES = (".map", ".png", ".txt")
"""Bare-map files a folder contributes (besides the instance formats of ``sweepopt.registry``)."""


def _number(x: float | None) -> str:
    return "" if x is None else repr(float(x))


def _text(x: Any) -> str:
    return "" if x is None else str(x)


@dataclass(frozen=True)
class Case:
    """One run of a batch.

    ``instance`` is a file path; ``robots``, ``range``, ``seed``, ``direction``, ``variant`` (the
    coverage decomposition: ``basic``, ``improved`` or ``complete``) and ``regions`` (the cover's region
    policy: ``all``, ``largest`` or a count) are ``None`` for the instance's (or the method's) default;
    ``time_limit`` is the method's own limit (seconds), passed to the planner; ``case_limit`` the
    wall-clock limit after which the case's process is killed.
    """

    instance: str
    job: str = "cover"
    method: str = "heuristic"
    robots: int | None = None
    range: int | None = None
    seed: int | None = None
    direction: str | None = None
    time_limit: float | None = None
    case_limit: float | None = None
    variant: str | None = None
    regions: str | int | None = None

    def __post_init__(self) -> None:
        _check_case(self)

    @property
    def name(self) -> str:
        """The instance's file name, as the table's ``instance`` column writes it."""
        return Path(self.instance).name

    @property
    def key(self) -> str:
        """What identifies the case in a table: instance (file name), job, method, robots, range,
        seed, direction, both limits and variant, as asked, and the region policy when one was asked
        (so that the keys of tables written before it existed still match).

        >>> Case("maps/a.map", "sweep", "milp", range=2, case_limit=120).key
        'a.map|sweep|milp|robots=|range=2|seed=|direction=|time_limit=|case_limit=120.0|variant='
        """
        parts = [self.name, self.job, self.method, f"robots={_text(self.robots)}",
                 f"range={_text(self.range)}", f"seed={_text(self.seed)}",
                 f"direction={_text(self.direction)}", f"time_limit={_number(self.time_limit)}",
                 f"case_limit={_number(self.case_limit)}", f"variant={_text(self.variant)}"]
        if self.regions is not None:
            parts.append(f"regions={self.regions}")
        return "|".join(parts)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _whole(name: str, v: Any, least: int) -> None:
    if v is None:
        return
    if isinstance(v, bool) or not isinstance(v, int):
        raise InstanceError(f"{name} must be a whole number, got {v!r}")
    if v < least:
        raise InstanceError(f"{name} must be at least {least}, got {v}")


def _seconds(name: str, v: Any) -> None:
    if v is None:
        return
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise InstanceError(f"{name} must be a positive number of seconds, got {v!r}")


def _check_case(c: Case) -> None:
    if c.job not in JOBS:
        raise UnknownOptionError(f"unknown job {c.job!r}; valid: {', '.join(JOBS)}")
    _whole("robots", c.robots, 1)
    _whole("range", c.range, 0)
    _whole("seed", c.seed, 0)
    _seconds("time_limit", c.time_limit)
    _seconds("case_limit", c.case_limit)
    if c.regions is not None:
        from ..coverage.stc import check_regions

        if c.job != "cover":
            raise InstanceError("regions is an option of the cover job (the sweep plans one region)")
        check_regions(c.regions)
    if c.variant is not None:
        from ..instance import VARIANTS

        if c.job != "cover":
            raise InstanceError("variant is an option of the cover job (the sweep has no decomposition)")
        if c.variant not in VARIANTS:
            raise UnknownOptionError(f"unknown variant {c.variant!r}; valid: {', '.join(VARIANTS)}")


def _check_methods(job: str, methods: Sequence[str]) -> None:
    from ..registry import COVER_METHODS, SWEEP_METHODS

    registry = COVER_METHODS if job == "cover" else SWEEP_METHODS
    if not methods:
        raise InstanceError("no method given")
    for m in methods:
        registry.check(m)  # UnknownOptionError naming the valid ones


def _expand(instances: Sequence[str | Path]) -> list[str]:
    from ..registry import INSTANCE_LOADERS

    endings = tuple(INSTANCE_LOADERS) + MAP_SUFFIXES
    found: list[str] = []
    for p in instances:
        p = Path(p)
        if p.is_dir():
            inside = sorted(str(q) for q in p.iterdir() if q.is_file() and q.name.lower().endswith(endings))
            if not inside:
                raise InstanceError(f"{p}: no instance or map files in this folder "
                                    f"(looked for {', '.join(endings)})")
            found += inside
        elif p.exists():
            found.append(str(p))
        else:
            raise InstanceError(f"{p}: file not found")
    if not found:
        raise InstanceError("no instances given")
    return found


def cases(instances: Sequence[str | Path], *, job: str = "cover", methods: Sequence[str] = ("heuristic",),
          robots: Sequence[int | None] = (None,), ranges: Sequence[int | None] = (None,),
          seeds: Sequence[int | None] = (None,), direction: str | None = None,
          time_limit: float | None = None, case_limit: float | None = None,
          variants: Sequence[str | None] = (None,), regions: str | int | None = None) -> list[Case]:
    """The cross product instances x methods x variants x robots x ranges x seeds, as cases (folders
    expand to their instance and map files, in name order); ``regions`` is the cover job's region policy
    for every case (maps whose free space falls into more regions than robots).

    Raises :class:`~sweepopt.errors.InstanceError` for a missing file, an empty folder or a bad
    number, and :class:`~sweepopt.errors.UnknownOptionError` for an unknown job or method, before
    anything runs.

    >>> import sweepopt
    >>> todo = cases([sweepopt.bundled_instance("open-4x4")], methods=["heuristic", "milp"], robots=[1, 2])
    >>> [(c.method, c.robots) for c in todo]
    [('heuristic', 1), ('heuristic', 2), ('milp', 1), ('milp', 2)]
    """
    if job not in JOBS:
        raise UnknownOptionError(f"unknown job {job!r}; valid: {', '.join(JOBS)}")
    if isinstance(methods, str):
        methods = [methods]
    _check_methods(job, methods)
    if direction is not None:
        if job != "sweep":
            raise InstanceError("direction is an option of the sweep job")
        from ..sweep.methods import check_sweep_direction

        check_sweep_direction(direction)
    if isinstance(variants, str):
        variants = [variants]
    axes = [list(a) or [None] for a in (variants, robots, ranges, seeds)]  # Case checks each variant
    return [Case(i, job, m, n, r, s, direction, time_limit, case_limit, v, regions)
            for i, m, v, n, r, s in itertools.product(_expand(instances), methods, *axes)]
