"""The one result type of every model, whatever the backend: status, objective, bound, gap, time."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

__all__ = ["SolveResult", "STATUSES"]

STATUSES = (
    "optimal",       # proven optimal within the requested gap
    "feasible",      # an incumbent, not proven optimal (time or node limit, interrupted)
    "no-solution",   # limit reached before any incumbent was found
    "infeasible",    # proven infeasible
    "unbounded",
    "error",         # solver failure or unavailable backend
)


@dataclass(frozen=True)
class SolveResult:
    """Outcome of one solve.  A time-limited incumbent has status ``feasible``, never ``optimal``.

    ``gap`` is ``(objective - bound) / |objective|`` for minimisation (``None`` without both numbers);
    ``limit`` names the limit that stopped the run (``time``, ``nodes``, ...), if any.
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
    values: Any = field(default=None, repr=False, compare=False)  # decoded solution (model-specific)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"SolveResult.status must be one of {', '.join(STATUSES)}, got {self.status!r}")
        if self.gap is None and self.objective is not None and self.bound is not None:
            object.__setattr__(self, "gap", relative_gap(self.objective, self.bound))

    @property
    def proven_optimal(self) -> bool:
        return self.status == "optimal"

    @property
    def has_solution(self) -> bool:
        return self.status in ("optimal", "feasible")

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("values")
        return d


def relative_gap(objective: float, bound: float) -> float:
    """``(objective - bound) / |objective|``, 0 when both are 0 (minimisation)."""
    if objective == bound:
        return 0.0
    if objective == 0 or not math.isfinite(objective) or not math.isfinite(bound):
        return math.inf
    return max(0.0, (objective - bound) / abs(objective))
