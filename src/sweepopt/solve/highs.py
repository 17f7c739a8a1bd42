"""The HiGHS adapter: a :class:`~sweepopt.solve.model.LinearModel` in, a :class:`SolveResult` out.

Every :class:`highspy.HighsModelStatus` is mapped to one of :data:`~sweepopt.solve.result.STATUSES`
in :data:`STATUS_MAP`; a run stopped by a limit keeps its incumbent as ``feasible`` (with ``limit``
naming the limit) or reports ``no-solution``, never ``optimal``.  ``highspy`` is imported lazily, so
importing :mod:`sweepopt` does not load the solver.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InstanceError, SolverError
from .model import LinearModel
from .result import SolveResult

__all__ = ["solve_highs", "write_model", "new_highs", "highspy_module", "STATUS_MAP", "MODEL_SUFFIXES"]

#: HiGHS model status name -> (sweepopt status, limit that stopped the run).  For the limit rows the
#: status given here is the one without an incumbent; with one, the result is ``feasible``.
STATUS_MAP: dict[str, tuple[str, str | None]] = {
    "kNotset": ("error", None),
    "kLoadError": ("error", None),
    "kModelError": ("error", None),
    "kPresolveError": ("error", None),
    "kSolveError": ("error", None),
    "kPostsolveError": ("error", None),
    "kModelEmpty": ("optimal", None),
    "kOptimal": ("optimal", None),
    "kInfeasible": ("infeasible", None),
    "kUnboundedOrInfeasible": ("infeasible", None),  # resolved once without presolve, see below
    "kUnbounded": ("unbounded", None),
    "kObjectiveBound": ("no-solution", "objective-bound"),
    "kObjectiveTarget": ("no-solution", "objective-target"),
    "kTimeLimit": ("no-solution", "time"),
    "kIterationLimit": ("no-solution", "iterations"),
    "kUnknown": ("error", None),
    "kSolutionLimit": ("no-solution", "solutions"),  # HiGHS's node, leaf and improving-solution limits
    "kInterrupt": ("no-solution", "interrupt"),
    "kMemoryLimit": ("no-solution", "memory"),
    "kHighsInterrupt": ("no-solution", "interrupt"),
}

MODEL_SUFFIXES = (".lp", ".mps")

_FEASIBLE_SOLUTION = 2  # HiGHS kSolutionStatusFeasible
#: A run longer than its time limit by more than this (and 2 % of the limit) says so in its message.
OVERRUN_NOTE_SECONDS = 0.5
#: How that part of the message starts (the CLI shows it as a note).
OVERRUN_PREFIX = "HiGHS ran "
#: The fewest seconds between two calls of a run's ``stop`` question.
STOP_POLL_SECONDS = 0.2
_STOPPED_NOTE = "stopped when asked"
_banner_done = False


def highspy_module() -> Any:
    """The ``highspy`` module, imported on first use (:class:`SolverError` when it is missing)."""
    try:
        import highspy
    except ImportError as e:  # pragma: no cover - highspy is a dependency
        raise SolverError(f"the HiGHS backend needs highspy (pip install highspy): {e}") from None
    return highspy


def new_highs(threads: int | None = None) -> Any:
    """A silent ``Highs`` object, for this module and for code that drives HiGHS itself (the configuration
    LP's column generation).  The first construction in a process prints a banner on the C stdout; the
    library never prints, so that one is sent to /dev/null.

    ``threads``, if given, is set, and HiGHS's thread pool is rebuilt for it: HiGHS keeps one pool per
    process and refuses to run under another ``threads`` value (status ``kNotset``, objective 0).  The
    pool is the process's, so rebuild it only between solves, never while another ``Highs`` object of the
    process is running.

    The C stdout is file descriptor 1 whatever ``sys.stdout`` is: a Jupyter kernel's ``sys.stdout``
    reports a copy of the original descriptor, and fd 1 is captured into the cell's output."""
    global _banner_done
    highspy = highspy_module()
    if _banner_done:
        h = highspy.Highs()
    else:
        fd = 1
        try:
            sys.stdout.flush()
        except (AttributeError, OSError, ValueError):
            pass
        saved = os.dup(fd)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, fd)
        try:
            h = highspy.Highs()
        finally:
            os.dup2(saved, fd)
            os.close(saved)
            os.close(null)
        _banner_done = True
    h.setOptionValue("output_flag", False)
    if threads is not None:
        h.setOptionValue("threads", int(threads))
        highspy.Highs.resetGlobalScheduler(True)
    return h


def _load(h: Any, model: LinearModel) -> None:
    highspy = highspy_module()
    a = model.to_arrays()
    lp = highspy.HighsLp()
    lp.model_name_ = a.name
    lp.num_col_ = a.c.size
    lp.num_row_ = a.row_lb.size
    lp.col_cost_ = a.c
    lp.col_lower_ = a.lb
    lp.col_upper_ = a.ub
    lp.row_lower_ = a.row_lb
    lp.row_upper_ = a.row_ub
    lp.offset_ = a.offset
    lp.sense_ = highspy.ObjSense.kMaximize if a.sense == "maximize" else highspy.ObjSense.kMinimize
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.num_col_ = a.c.size
    lp.a_matrix_.num_row_ = a.row_lb.size
    lp.a_matrix_.start_ = a.A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = a.A.indices.astype(np.int32)
    lp.a_matrix_.value_ = a.A.data
    if a.is_mip:
        vt = highspy.HighsVarType
        lp.integrality_ = [vt.kInteger if v else vt.kContinuous for v in a.integrality]
    lp.col_names_ = a.col_names
    lp.row_names_ = a.row_names
    status = h.passModel(lp)
    if status == highspy.HighsStatus.kError:
        raise SolverError(f"HiGHS refused model {a.name!r} ({a.c.size} columns, {a.row_lb.size} rows)")


def highs_options(*, time_limit: float | None, gap: float | None, threads: int | None,
                  seed: int | None) -> dict[str, Any]:
    """HiGHS option names for the solver arguments that are given (shared by both backends)."""
    opts: dict[str, Any] = {}
    if time_limit is not None:
        opts["time_limit"] = float(time_limit)
    if gap is not None:
        opts["mip_rel_gap"] = float(gap)
    if threads is not None:
        opts["threads"] = int(threads)
    if seed is not None:
        opts["random_seed"] = int(seed)
    return opts


def _set_options(h: Any, *, time_limit: float | None, gap: float | None, threads: int | None,
                 seed: int | None, output: bool, options: dict | None) -> list[str]:
    notes = []
    opts: dict[str, Any] = {"output_flag": bool(output),
                            **highs_options(time_limit=time_limit, gap=gap, threads=threads, seed=seed)}
    opts.update(options or {})
    highspy = highspy_module()
    for key, value in opts.items():
        if h.setOptionValue(key, value) == highspy.HighsStatus.kError:
            raise InstanceError(f"HiGHS option {key}={value!r} was refused (unknown option or bad value)")
    return notes


def _warm_start(h: Any, model: LinearModel, initial: np.ndarray) -> str:
    highspy = highspy_module()
    x = np.asarray(initial, dtype=float)
    known = np.flatnonzero(np.isfinite(x))
    if known.size == x.size:
        sol = highspy.HighsSolution()
        sol.col_value = x
        sol.value_valid = True
        st = h.setSolution(sol)
        viol = model.violation(x)
        what = "feasible" if viol <= 1e-6 else f"infeasible (violation {viol:.3g}), HiGHS may discard it"
    else:
        st = h.setSolution(int(known.size), known.astype(np.int32), x[known])
        what = f"partial ({known.size} of {x.size} columns)"
    if st == highspy.HighsStatus.kError:
        return "warm start refused by HiGHS"
    return f"warm start {what}"


def _run_within(h: Any, time_limit: float | None, t0: float) -> None:
    """Run HiGHS with what is left of ``time_limit`` since ``t0``: HiGHS's own clock starts at ``run``, so
    loading a large model and its warm start (seconds at 30 000 columns) would otherwise come on top."""
    if time_limit is not None:
        h.setOptionValue("time_limit", max(1e-3, float(time_limit) - (time.perf_counter() - t0)))
    h.run()


def solve_highs(model: LinearModel, *, time_limit: float | None = None, gap: float | None = None,
                threads: int | None = None, seed: int | None = None, initial: np.ndarray | None = None,
                output: bool = False, options: dict | None = None,
                stop: Callable[[], bool] | None = None) -> SolveResult:
    """Solve ``model`` with HiGHS.

    Parameters
    ----------
    model : LinearModel
    time_limit : float, optional
        Seconds of wall time for the whole call: loading the model and the warm start count against it.
        HiGHS checks it between steps of its search, so a run can end later; the message then says by
        how much.
    gap : float, optional
        Relative MIP gap at which HiGHS stops and calls the incumbent optimal (``mip_rel_gap``).
    threads, seed : int, optional
        HiGHS ``threads`` and ``random_seed``.
    initial : array of ``model.num_cols`` floats, optional
        Warm start (``NaN`` marks unknown columns: a partial solution HiGHS completes).
    output : bool
        Let HiGHS log to the console (off by default: the library never prints).
    options : dict, optional
        Further raw HiGHS options.
    stop : callable, optional
        Asked (at most every ``STOP_POLL_SECONDS``, when HiGHS offers to be interrupted during a MIP) whether
        to stop now; a run it stops ends with ``limit="interrupt"`` and its incumbent.

    Returns
    -------
    SolveResult
        ``values`` is the column vector (``None`` without a solution); ``bound`` is the MIP dual
        bound (the objective itself for an optimal LP).
    """
    highspy = highspy_module()
    t0 = time.perf_counter()
    h = new_highs(threads)  # the thread pool rebuilt for ``threads``, if given
    _load(h, model)
    notes = _set_options(h, time_limit=time_limit, gap=gap, threads=threads, seed=seed, output=output,
                         options=options)
    if initial is not None:
        notes.append(_warm_start(h, model, initial))
    if stop is not None:
        h.cbMipInterrupt += _interrupt_when(stop)
    _run_within(h, time_limit, t0)
    name = h.getModelStatus().name
    if name == "kUnboundedOrInfeasible":
        h.setOptionValue("presolve", "off")
        _run_within(h, time_limit, t0)
        name = h.getModelStatus().name
        if name == "kUnboundedOrInfeasible":
            notes.append("HiGHS could not tell infeasible from unbounded")
    if stop is not None and name == "kInterrupt":
        notes.append(_STOPPED_NOTE)
    elapsed = time.perf_counter() - t0
    if time_limit is not None and elapsed - time_limit > max(OVERRUN_NOTE_SECONDS, 0.02 * time_limit):
        notes.append(_overrun_note(elapsed, time_limit))
    return _result(h, model, name, elapsed, notes, highspy)


def _interrupt_when(stop: Callable[[], bool]) -> Callable[[Any], None]:
    """A MIP interrupt callback that asks ``stop`` at most every ``STOP_POLL_SECONDS``."""
    last = [-math.inf]

    def check(event: Any) -> None:
        now = time.perf_counter()
        if now - last[0] < STOP_POLL_SECONDS:
            return
        last[0] = now
        if stop():
            event.interrupt()

    return check


def _overrun_note(elapsed: float, time_limit: float) -> str:
    # HiGHS checks its limit between steps, and one step can be long: a round of cuts at the root of a large
    # MIP (maze_large k = 8: limit 36 s, 41.3 s; an interrupt callback, called 9 times in that run, does no better)
    return f"{OVERRUN_PREFIX}{elapsed - time_limit:.1f} s past its {time_limit:.3g} s time limit (it checks it between steps)"


def _result(h: Any, model: LinearModel, name: str, elapsed: float, notes: list[str], highspy: Any) -> SolveResult:
    if name not in STATUS_MAP:  # a HiGHS newer than this map
        return SolveResult("error", time=elapsed, backend="highs", model=model.name,
                           message=f"unmapped HiGHS status {name}")
    status, limit = STATUS_MAP[name]
    info = h.getInfo()
    is_mip = model.is_mip
    has_sol = info.primal_solution_status == _FEASIBLE_SOLUTION
    if name == "kModelEmpty":
        has_sol = True
    objective = bound = None
    values = None
    if has_sol and status not in ("infeasible", "unbounded", "error"):
        values = np.asarray(h.getSolution().col_value, dtype=float)
        if values.size != model.num_cols:  # empty model
            values = np.zeros(model.num_cols)
        objective = float(info.objective_function_value) if name != "kModelEmpty" else float(model.offset)
        if status == "no-solution":
            status = "feasible"
    if is_mip and status in ("optimal", "feasible"):
        b = float(info.mip_dual_bound)
        bound = b if math.isfinite(b) else None
        if name == "kModelEmpty":
            bound = objective
    elif status == "optimal":
        bound = objective
    nodes = int(info.mip_node_count) if is_mip and info.mip_node_count >= 0 else None
    gap = None
    if objective is not None and bound is not None:
        gap = 0.0 if objective == bound else (
            abs(objective - bound) / abs(objective) if objective != 0 else math.inf)
    msg = "; ".join([f"HiGHS {h.modelStatusToString(h.getModelStatus())}"] + notes)
    return SolveResult(status=status, objective=objective, bound=bound, gap=gap, time=elapsed, nodes=nodes,
                       backend="highs", model=model.name, limit=limit, message=msg, values=values)


def write_model(model: LinearModel, path: str | Path) -> Path:
    """Write ``model`` to ``path`` (``.lp`` or ``.mps``, chosen by the suffix) without solving it."""
    p = Path(path)
    if p.suffix.lower() not in MODEL_SUFFIXES:
        raise InstanceError(f"path {str(p)!r}: a model file must end in {' or '.join(MODEL_SUFFIXES)}")
    highspy = highspy_module()
    h = new_highs()
    _load(h, model)
    p.parent.mkdir(parents=True, exist_ok=True)
    if h.writeModel(str(p)) == highspy.HighsStatus.kError:
        raise SolverError(f"HiGHS could not write {p}")
    return p
