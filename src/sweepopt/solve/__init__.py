"""The generic solver layer: build a model, solve it with a backend, read back a :class:`SolveResult`.

No grid geometry lives here; the planners build their models with :class:`LinearModel` (or cvxpy)
and decode the column vector themselves.

>>> from sweepopt.solve import LinearModel, solve
>>> m = LinearModel("tiny")
>>> x = m.add_var("x", ub=3, integer=True, cost=-1)
>>> solve(m).objective
-3.0
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import InstanceError
from ..registry import Registry
from .cvxpy_backend import solve_cvxpy
from .highs import STATUS_MAP, solve_highs, write_model
from .model import LinearModel, ModelArrays
from .result import STATUSES, SolveResult, relative_gap

__all__ = [
    "BACKENDS",
    "LinearModel",
    "ModelArrays",
    "SolveResult",
    "STATUSES",
    "STATUS_MAP",
    "check_solve_options",
    "relative_gap",
    "solve",
    "solve_cvxpy",
    "solve_highs",
    "write_model",
]

BACKENDS: Registry[Callable[..., SolveResult]] = Registry("backend")
BACKENDS.add("highs", solve_highs)
BACKENDS.add("cvxpy", solve_cvxpy)


def check_solve_options(*, time_limit: Any = None, gap: Any = None, threads: Any = None, seed: Any = None) -> None:
    """Raise :class:`InstanceError` naming the first bad solver argument."""
    if time_limit is not None:
        if isinstance(time_limit, bool) or not isinstance(time_limit, (int, float)) or not (time_limit > 0) \
                or math.isnan(time_limit):
            raise InstanceError(f"time_limit must be a number of seconds > 0 (or None for no limit), got {time_limit!r}")
    if gap is not None:
        if isinstance(gap, bool) or not isinstance(gap, (int, float)) or not (0 <= gap < 1):
            raise InstanceError(f"gap must be a relative MIP gap in [0, 1), e.g. 0.01, got {gap!r}")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise InstanceError(f"threads must be a whole number >= 1, got {threads!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise InstanceError(f"seed must be a whole number >= 0, got {seed!r}")


def solve(model: Any, backend: str = "highs", *, time_limit: float | None = None, gap: float | None = None,
          threads: int | None = None, seed: int | None = None, initial: Any = None, output: bool = False,
          options: dict | None = None, stop: Callable[[], bool] | None = None) -> SolveResult:
    """Solve ``model`` (a :class:`LinearModel`, or a ``cvxpy.Problem`` with ``backend="cvxpy"``).

    Parameters
    ----------
    model : LinearModel or cvxpy.Problem
    backend : str
        A key of :data:`BACKENDS` (``"highs"``, ``"cvxpy"``).
    time_limit : float, optional
        Seconds; a run stopped by it returns ``feasible`` with ``limit="time"`` or ``no-solution``.
    gap : float, optional
        Relative MIP gap in ``[0, 1)`` at which the solver may stop and call its incumbent optimal.
    initial : array, optional
        Warm start: one value per column (``NaN`` = unknown).
    stop : callable, optional
        ``highs`` only: asked now and then during a MIP whether to stop (say, another process has proven the
        incumbent optimal); a run it stops is ``feasible`` with ``limit="interrupt"``.

    Returns
    -------
    SolveResult
        Infeasible and time-limited runs are statuses, not exceptions.

    Raises
    ------
    InstanceError
        For a bad argument (named in the message).
    UnknownOptionError
        For an unknown backend.
    SolverError
        When the backend itself is broken or refuses the model.
    """
    fn = BACKENDS[backend]
    check_solve_options(time_limit=time_limit, gap=gap, threads=threads, seed=seed)
    if backend == "highs":
        if not isinstance(model, LinearModel):
            raise InstanceError(f"model: the highs backend takes a LinearModel, got {type(model).__name__} "
                                "(use backend='cvxpy' for a cvxpy.Problem)")
        if initial is not None:
            x = np.asarray(initial, dtype=float)
            if x.shape != (model.num_cols,):
                raise InstanceError(f"initial must hold one value per column ({model.num_cols}), got shape {x.shape}")
            initial = x
    if stop is not None and backend != "highs":
        raise InstanceError(f"stop: only the highs backend can be stopped, not {backend!r}")
    res = fn(model, time_limit=time_limit, gap=gap, threads=threads, seed=seed, initial=initial, output=output,
             options=options, **({"stop": stop} if stop is not None else {}))
    if isinstance(model, LinearModel):  # the model's name and size, and the solver's bound under its name
        res = replace(res, model=res.model or model.name, columns=model.num_cols, rows=model.num_rows,
                      bounds={**res.bounds, "solver": res.bound} if res.bound is not None else res.bounds)
    return res
