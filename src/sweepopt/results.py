"""The result types every method shares: the checker's :class:`Report` and a solver's :class:`SolveResult`.

Both are frozen dataclasses that travel in a plan (``plan.report``, ``plan.solver``) and in the
``sweepopt.plan/1`` file, and read back equal to what was written.  They live here, beside the other
shared types, so that the checker, the planners and the plan format depend on them and not on each
other.

``Report`` has two views: attributes are typed (``report.valid``, ``report.violations`` as
:class:`Violation` objects) and mapping access is the JSON view (``report["makespan"]``,
``report["violations"]`` as plain dicts, ``dict(report) == report.to_dict()``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from .errors import ResultFormatError

__all__ = ["Report", "Violation", "SolveResult", "OPTIMAL_GAP", "STATUSES", "BOUND_NAMES", "relative_gap", "json_ready", "json_default"]


def json_ready(o: Any) -> Any:
    """``o`` as the plain JSON value it is written as (numpy scalars and arrays, tuples and sets to lists)."""
    return json.loads(json.dumps(o, default=json_default))


def json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (set, frozenset, tuple)):
        return list(o)
    if hasattr(o, "to_dict"):
        return o.to_dict()
    raise TypeError(f"cannot write {type(o).__name__} to JSON")


# -- the checker's report ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Violation:
    """One thing wrong with a plan, located so that a repair step or a person can act on it.

    ``kind`` is one of ``off-map``, ``obstacle``, ``jump`` (not a 4-neighbour or a wait),
    ``conflict`` (two robots in one cell), ``swap`` (two robots exchange cells), ``recontamination``
    (a cleared cell contaminated again), ``contaminated`` (cells left contaminated at the end).
    ``violation["time"]`` reads a field as its JSON value.
    """

    kind: str
    time: int | None = None
    robots: tuple[int, ...] = ()
    cells: tuple[tuple[int, int], ...] = ()
    rows: tuple[int, ...] = ()
    message: str = ""

    def __getitem__(self, key: str) -> Any:
        return self.to_dict()[key]

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "time": None if self.time is None else int(self.time),
            "robots": [int(r) for r in self.robots],
            "cells": [[int(x) for x in c] for c in self.cells],
            "rows": [int(r) for r in self.rows],
            "message": self.message,
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> "Violation":
        try:
            return cls(
                kind=d["kind"], time=d.get("time"), robots=tuple(d.get("robots", ())),
                cells=tuple(tuple(c) for c in d.get("cells", ())), rows=tuple(d.get("rows", ())),
                message=d.get("message", ""),
            )
        except (KeyError, TypeError) as e:
            raise ResultFormatError(f"violation: {e}") from None


_REPORT_FIELDS = ("kind", "valid", "violations")


@dataclass(frozen=True, eq=False)
class Report(Mapping):
    """The checker's verdict on one plan.

    ``valid`` is the verdict (coverage: every step legal; sweep: legal, conflict-free and secure).
    ``metrics`` holds the figures under plain names (``coverage``, ``makespan``, ...).  Two reports
    are equal when their JSON forms are: a report read back from a plan file equals the one written.

    >>> r = Report("coverage", True, {"makespan": 3})
    >>> r.valid, r["makespan"], r.makespan, dict(r)
    (True, 3, 3, {'kind': 'coverage', 'valid': True, 'makespan': 3, 'violations': []})
    >>> Report.from_dict(r.to_dict()) == r
    True
    """

    kind: str
    valid: bool
    metrics: dict[str, Any] = field(default_factory=dict)
    violations: tuple[Violation, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str):
            raise ResultFormatError(f"report: kind must be a string, got {self.kind!r}")
        clash = set(self.metrics) & set(_REPORT_FIELDS)
        if clash:
            raise ResultFormatError(f"report: metric name(s) {', '.join(sorted(clash))} are reserved")
        object.__setattr__(self, "valid", bool(self.valid))
        object.__setattr__(self, "violations", tuple(self.violations))

    def __getattr__(self, name: str) -> Any:
        """The figures as attributes too (``report.makespan``), as in a notebook one would type them."""
        metrics = self.__dict__.get("metrics")
        if name.startswith("_") or metrics is None:
            raise AttributeError(name)
        if name in metrics:
            return metrics[name]
        raise AttributeError(f"this {self.__dict__.get('kind', '')} report has no figure {name!r}; "
                             f"figures: {', '.join(sorted(metrics))}")

    # -- mapping view (the JSON form) --
    def __getitem__(self, key: str) -> Any:
        if key == "kind":
            return self.kind
        if key == "valid":
            return self.valid
        if key == "violations":
            return [v.to_dict() for v in self.violations]
        return self.metrics[key]

    def __iter__(self) -> Iterator[str]:
        yield "kind"
        yield "valid"
        yield from self.metrics
        yield "violations"

    def __len__(self) -> int:
        return len(self.metrics) + len(_REPORT_FIELDS)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Mapping):
            return NotImplemented
        mine = self.to_dict()
        theirs = other.to_dict() if isinstance(other, Report) else dict(other)
        return json_ready(mine) == json_ready(theirs)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        """The verdict and the scalar figures; lists and tables by their length (``to_dict()`` has all)."""
        parts = []
        for k, v in self.metrics.items():
            if isinstance(v, (list, tuple, dict)):
                parts.append(f"{k}=<{len(v)}>")
            elif isinstance(v, float):
                parts.append(f"{k}={v:.6g}")
            else:
                parts.append(f"{k}={v!r}")
        return (f"Report({self.kind!r}, valid={self.valid}, {', '.join(parts)}"
                f"{', ' if parts else ''}violations=<{len(self.violations)}>)")

    def to_dict(self) -> dict[str, Any]:
        """Flat JSON-ready dict: ``kind``, ``valid``, the metrics, then ``violations``."""
        return {"kind": self.kind, "valid": self.valid, **self.metrics,
                "violations": [v.to_dict() for v in self.violations]}

    @classmethod
    def from_dict(cls, d: Mapping, *, kind: str | None = None) -> "Report":
        """Read a report's JSON form; ``kind`` fills in a file that does not name it (older plan files)."""
        if isinstance(d, Report):
            return d
        if not isinstance(d, Mapping):
            raise ResultFormatError(f"report must be an object, got {type(d).__name__}")
        d = dict(d)
        kind = d.pop("kind", kind)
        if kind is None:
            raise ResultFormatError("report: missing field 'kind'")
        if "valid" not in d:
            raise ResultFormatError("report: missing field 'valid'")
        valid = d.pop("valid")
        viol = d.pop("violations", None) or ()
        return cls(kind=kind, valid=valid, metrics=d, violations=tuple(Violation.from_dict(v) for v in viol))


# -- a solver's result ---------------------------------------------------------------------------------
STATUSES = (
    "optimal",       # proven optimal within the requested gap
    "feasible",      # an incumbent, not proven optimal (time or node limit, interrupted)
    "no-solution",   # limit reached before any incumbent was found
    "infeasible",    # proven infeasible
    "unbounded",
    "error",         # solver failure or unavailable backend
)

BOUND_NAMES = ("lp", "trivial", "bottleneck", "vertex", "probe", "solver")
"""Names of the lower bounds a method may report in ``SolveResult.bounds``: the LP relaxation's optimum,
the trivial bound (total work over robots, in the model's unit), the bottleneck bound of the tree cover
(what the trees must share to reach rootless branches, :func:`sweepopt.coverage.bounds.bottleneck_bound`),
its vertex bound (the lightest tree holding the costliest vertex, :func:`sweepopt.coverage.treecover.vertex_bound`),
the bound probes' (levels of the objective proven infeasible, :mod:`sweepopt.coverage.probe`) and the
solver's best bound."""


OPTIMAL_GAP = 1e-4 + 1e-9
"""The largest relative gap a result may have and still be called ``optimal`` (HiGHS's default
``mip_rel_gap``); one stopped at a looser gap target is ``feasible`` with ``limit="gap"``."""

OPTIMAL_ABS_GAP = 1e-6
"""An absolute gap that proves optimality whatever the relative one (HiGHS's ``mip_abs_gap``: near an
objective of 0 the relative gap says little)."""


@dataclass(frozen=True)
class SolveResult:
    """Outcome of one solve.  A time-limited incumbent has status ``feasible``, never ``optimal``, and
    so has one whose gap is above :data:`OPTIMAL_GAP` (a run stopped at a looser gap target).

    ``objective`` and ``bound`` are in the model's unit; ``bound`` is the best lower bound the method
    proves (for minimisation) and ``bounds`` names where bounds came from (:data:`BOUND_NAMES`: ``lp``,
    ``trivial``, ``bottleneck``, ``vertex``, ``probe``, ``solver``; ``None`` where a method has none).  ``gap`` is ``(objective - bound) /
    |objective|`` (``None`` without both numbers); ``limit`` names the limit that stopped the run
    (``time``, ``nodes``, ...), if any; ``model`` is the model's name and ``columns`` / ``rows`` its size.
    """

    status: str
    objective: float | None = None
    bound: float | None = None
    gap: float | None = None
    time: float = 0.0
    nodes: int | None = None
    backend: str = ""
    model: str = ""
    limit: str | None = None
    message: str = ""
    columns: int | None = None
    rows: int | None = None
    bounds: dict = field(default_factory=dict, compare=True)
    values: Any = field(default=None, repr=False, compare=False)  # decoded solution (model-specific)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ResultFormatError(f"SolveResult.status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        bad = set(self.bounds) - set(BOUND_NAMES)
        if bad:
            raise ResultFormatError(f"SolveResult.bounds: unknown name(s) {', '.join(sorted(bad))}; "
                                    f"valid: {', '.join(BOUND_NAMES)}")
        if self.gap is None and self.objective is not None and self.bound is not None:
            object.__setattr__(self, "gap", relative_gap(self.objective, self.bound))
        if (self.status == "optimal" and self.gap is not None and self.gap > OPTIMAL_GAP
                and not abs(self.objective - self.bound) <= OPTIMAL_ABS_GAP):
            # a run stopped at a looser gap target (``gap=0.3``) has an incumbent, not a proven optimum
            object.__setattr__(self, "status", "feasible")
            object.__setattr__(self, "limit", self.limit or "gap")
            object.__setattr__(self, "message", "; ".join(filter(None, [
                self.message, f"stopped at the gap target with a gap of {100 * self.gap:.2f} %: not proven optimal"])))

    @property
    def proven_optimal(self) -> bool:
        return self.status == "optimal"

    @property
    def has_solution(self) -> bool:
        return self.status in ("optimal", "feasible")

    def to_dict(self) -> dict:
        """JSON-ready fields (the decoded ``values`` are not written); every bound name is present."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "values"}
        d["bounds"] = {k: self.bounds.get(k) for k in BOUND_NAMES}
        return json_ready(d)

    @classmethod
    def from_dict(cls, d: Mapping) -> "SolveResult":
        if not isinstance(d, Mapping):
            raise ResultFormatError(f"solver result must be an object, got {type(d).__name__}")
        names = {f.name for f in fields(cls)} - {"values"}
        unknown = set(d) - names
        if unknown:
            raise ResultFormatError(f"solver result: unknown field(s) {', '.join(sorted(unknown))}")
        if "status" not in d:
            raise ResultFormatError("solver result: missing field 'status'")
        kw = dict(d)
        kw["bounds"] = {k: v for k, v in (kw.get("bounds") or {}).items() if v is not None}
        return cls(**kw)


def relative_gap(objective: float, bound: float) -> float:
    """``(objective - bound) / |objective|``, 0 when both are 0 (minimisation)."""
    if objective == bound:
        return 0.0
    if objective == 0 or not math.isfinite(objective) or not math.isfinite(bound):
        return math.inf
    return max(0.0, (objective - bound) / abs(objective))
