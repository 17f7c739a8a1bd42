"""The cvxpy adapter: a :class:`cvxpy.Problem` solved with ``solver=cp.HIGHS``, as a :class:`SolveResult`.

For models where cvxpy keeps the formulation readable.  The bound and gap come from the HiGHS
statistics that cvxpy passes back (``solver_stats.extra_stats``); where they are missing the result
says so in ``message`` and leaves them ``None``.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any

from ..errors import SolverError
from .highs import highs_options, new_highs
from .result import SolveResult

__all__ = ["solve_cvxpy", "CVXPY_STATUS"]

#: cvxpy status -> sweepopt status (``user_limit`` becomes ``feasible`` or ``no-solution``).
CVXPY_STATUS = {
    "optimal": "optimal",
    "optimal_inaccurate": "feasible",
    "infeasible": "infeasible",
    "infeasible_inaccurate": "infeasible",
    "unbounded": "unbounded",
    "unbounded_inaccurate": "unbounded",
    "infeasible_or_unbounded": "infeasible",
    "user_limit": "no-solution",
    "solver_error": "error",
    "unknown": "error",
}

_LIMITS = {"kTimeLimit": "time", "kIterationLimit": "iterations", "kSolutionLimit": "solutions",
           "kObjectiveBound": "objective-bound", "kObjectiveTarget": "objective-target"}


def solve_cvxpy(problem: Any, *, time_limit: float | None = None, gap: float | None = None,
                threads: int | None = None, seed: int | None = None, initial: Any = None,
                output: bool = False, options: dict | None = None) -> SolveResult:
    """Solve a :class:`cvxpy.Problem` with HiGHS.

    ``initial`` is accepted for symmetry with the HiGHS backend: set ``variable.value`` yourself and
    pass ``initial=True`` to ask cvxpy for a warm start.  ``values`` of the result is the problem
    (read the variables' ``.value``).
    """
    try:
        import cvxpy as cp
    except ImportError as e:  # pragma: no cover - cvxpy is a dependency
        raise SolverError(f"the cvxpy backend needs cvxpy: {e}") from None
    if not isinstance(problem, cp.Problem):
        raise SolverError(f"the cvxpy backend solves cvxpy.Problem objects, got {type(problem).__name__}")
    # silences HiGHS's one-off banner before cvxpy builds its own Highs object, and rebuilds the process's
    # thread pool for ``threads`` (see new_highs)
    new_highs(threads)
    opts: dict[str, Any] = {**dict(options or {}),
                            **highs_options(time_limit=time_limit, gap=gap, threads=threads, seed=seed)}
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():  # a limited run is labelled in the result, not warned about
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=cp.HIGHS, verbose=bool(output), warm_start=bool(initial), **opts)
    except cp.error.SolverError as e:
        return SolveResult("error", time=time.perf_counter() - t0, backend="cvxpy", message=f"cvxpy: {e}")
    elapsed = time.perf_counter() - t0
    status = CVXPY_STATUS.get(problem.status, "error")
    info = getattr(problem.solver_stats, "extra_stats", None)
    raw = _raw_status(problem)
    limit = _LIMITS.get(raw) if raw else ("time" if problem.status == "user_limit" else None)
    objective = problem.value if problem.status in ("optimal", "optimal_inaccurate", "user_limit") else None
    if objective is not None:
        objective = float(objective) if math.isfinite(objective) else None
    if status == "no-solution" and objective is not None:
        status = "feasible"
    bound = None
    notes = [f"cvxpy status {problem.status}"]
    is_mip = bool(problem.is_mixed_integer())
    if objective is not None and info is not None and hasattr(info, "mip_dual_bound"):
        internal = float(info.objective_function_value)
        raw_bound = float(info.mip_dual_bound) if is_mip else (internal if status == "optimal" else math.nan)
        if math.isfinite(raw_bound):
            if isinstance(problem.objective, cp.Minimize):
                bound = float(raw_bound + (objective - internal))
            else:  # cvxpy hands HiGHS -f: value = -(internal + offset)
                bound = float(-(raw_bound + (-objective - internal)))
    elif objective is not None:
        notes.append("HiGHS statistics not reachable through cvxpy: bound and gap unknown")
        if status == "optimal" and not is_mip:
            bound = objective
    nodes = int(info.mip_node_count) if is_mip and info is not None and hasattr(info, "mip_node_count") else None
    gap_value = None
    if objective is not None and bound is not None:
        gap_value = 0.0 if objective == bound else (abs(objective - bound) / abs(objective) if objective else math.inf)
    return SolveResult(status=status, objective=objective, bound=bound, gap=gap_value, time=elapsed, nodes=nodes,
                       backend="cvxpy", model="cvxpy", limit=limit, message="; ".join(notes), values=problem)


def _raw_status(problem: Any) -> str | None:
    """The HiGHS model status name, where cvxpy kept it (it does not in every version)."""
    stats = problem.solver_stats
    info = getattr(stats, "extra_stats", None)
    if info is None or not hasattr(info, "mip_node_count"):
        return None
    if problem.status == "user_limit":
        return "kTimeLimit"  # the only limit sweepopt passes
    return None
