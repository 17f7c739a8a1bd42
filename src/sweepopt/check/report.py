"""What the checker found: validity, metrics and violations, as plain data."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["Report", "Violation"]


@dataclass(frozen=True)
class Violation:
    """One thing wrong with a plan, located so that a repair step or a person can act on it.

    ``kind`` is one of ``off-map``, ``obstacle``, ``jump`` (not a 4-neighbour or a wait),
    ``conflict`` (two robots in one cell), ``swap`` (two robots exchange cells), ``recontamination``
    (a cleared cell contaminated again), ``contaminated`` (cells left contaminated at the end).
    """

    kind: str
    time: int | None = None
    robots: tuple[int, ...] = ()
    cells: tuple[tuple[int, int], ...] = ()
    rows: tuple[int, ...] = ()
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "time": self.time,
            "robots": list(self.robots),
            "cells": [list(c) for c in self.cells],
            "rows": list(self.rows),
            "message": self.message,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Violation":
        return cls(
            kind=d["kind"], time=d.get("time"), robots=tuple(d.get("robots", ())),
            cells=tuple(tuple(c) for c in d.get("cells", ())), rows=tuple(d.get("rows", ())),
            message=d.get("message", ""),
        )


@dataclass(frozen=True)
class Report:
    """The checker's verdict on one plan.

    ``valid`` is the verdict (coverage: every step legal; sweep: legal, conflict-free and secure).
    ``metrics`` holds the figures under plain names (``coverage``, ``makespan``, ...).
    """

    kind: str
    valid: bool
    metrics: dict[str, Any] = field(default_factory=dict)
    violations: tuple[Violation, ...] = ()

    def __getitem__(self, key: str) -> Any:
        if key == "valid":
            return self.valid
        return self.metrics[key]

    def get(self, key: str, default: Any = None) -> Any:
        try:
            return self[key]
        except KeyError:
            return default

    def to_dict(self) -> dict[str, Any]:
        """Flat JSON-ready dict: ``valid``, the metrics, then ``violations``."""
        return {"kind": self.kind, "valid": self.valid, **self.metrics,
                "violations": [v.to_dict() for v in self.violations]}

    @classmethod
    def from_dict(cls, d: dict) -> "Report":
        d = dict(d)
        kind, valid = d.pop("kind"), d.pop("valid")
        viol = tuple(Violation.from_dict(v) for v in d.pop("violations", ()))
        return cls(kind=kind, valid=valid, metrics=d, violations=viol)
