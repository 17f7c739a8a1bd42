"""The one result type of every model, whatever the backend: status, objective, bound, gap, time.

Defined with the other shared result types in :mod:`sweepopt.results`; re-exported here for the solver layer.
"""

from __future__ import annotations

from ..results import BOUND_NAMES, STATUSES, SolveResult, relative_gap

__all__ = ["SolveResult", "STATUSES", "BOUND_NAMES", "relative_gap"]
