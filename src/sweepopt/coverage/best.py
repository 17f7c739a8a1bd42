"""Coverage method ``"best"``: run several methods, judge each plan with the checker, keep the best.

The methods optimise different things (the paper's split and ``split-milp``: the cover time of open
paths; ``milp``: the heaviest closed route of a tree cover), and a model's optimum is only as good as
its model: on terrain with many obstacles the tree model counts mega-cells, not the cells of the A*
detours.  So the choice is made on the checker's figures: valid first, then coverage, then makespan.
"""

from __future__ import annotations

import time

from ..check import check
from ..errors import SweepoptError
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress

__all__ = ["best_cover", "DEFAULT_CANDIDATES"]

DEFAULT_CANDIDATES = ("heuristic", "split-milp", "milp")


def best_cover(instance: Instance, *, progress: Progress = no_progress,
               candidates: tuple[str, ...] = DEFAULT_CANDIDATES) -> Plan:
    """The candidate plan with the best checked figures; every candidate's figures are kept in
    ``meta["candidates"]`` and the winner's name in ``meta["chosen"]``.

    Each solver candidate gets the instance's full ``time_limit``.  A candidate that fails with a
    :class:`~sweepopt.errors.SweepoptError` is recorded with its error and skipped; if all fail, the
    last error is raised.
    """
    from . import METHODS

    for name in candidates:
        METHODS.check(name)
    results = []
    last_error: SweepoptError | None = None
    t0 = time.perf_counter()
    for i, name in enumerate(candidates):
        progress("candidates", i, len(candidates))
        t = time.perf_counter()
        try:
            plan = METHODS[name](instance, progress=progress)
        except SweepoptError as e:
            last_error = e
            results.append((None, {"method": name, "error": str(e), "seconds": time.perf_counter() - t}))
            continue
        rep = check(plan, instance.grid)
        solver = plan.meta.get("solver") or {}
        row = {"method": name, "valid": rep.valid, "coverage": rep["coverage"] if rep.valid else None,
               "makespan": rep["makespan"], "status": solver.get("status"), "bound": solver.get("bound"),
               "gap": solver.get("gap"), "seconds": time.perf_counter() - t}
        key = (not rep.valid, -(rep.get("coverage") or 0.0), rep["makespan"])
        results.append(((key, i, plan), row))
    progress("candidates", len(candidates), len(candidates))
    scored = [r for r in results if r[0] is not None]
    if not scored:
        assert last_error is not None
        raise last_error
    (_, _, plan), row = min(scored, key=lambda r: r[0][:2])
    meta = {**plan.meta, "chosen": row["method"], "candidates": [r[1] for r in results]}
    meta.setdefault("timings", {})
    meta["timings"] = {**meta["timings"], "candidates": time.perf_counter() - t0}
    return Plan(kind=plan.kind, paths=plan.paths, sensor=plan.sensor, map_shape=plan.map_shape,
                map_source=plan.map_source, method=f"best:{row['method']}", sync=plan.sync, meta=meta)
