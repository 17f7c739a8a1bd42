"""The sweep checker: legal moves, no conflicts, and secure under the exact contamination rule.

A sweep plan is ``valid`` when every step is a 4-move or a wait on a free cell, no two robots share a
cell or swap, and nothing is contaminated at its last step but sealed cells, which no plan can reach or
see (:mod:`.contamination`).

Metrics (plain names, JSON-ready):

* ``secure``, ``robots``, ``mission_time`` (last step), ``total_distance`` (moves), ``total_waiting``
  (waits before each robot's last step), ``distances`` and ``waiting`` per robot;
* ``sealed_cells``: free cells the team can neither reach nor see (another component of free space, out
  of sight); they may hold an intruder that can never leave, and no plan can clear them, so they do not
  count against ``secure`` (:func:`.contamination.sealed_cells`);
* ``contaminated_end`` (count, sealed cells left out) and ``contaminated_cells`` (``[r, c]``, at most ``MAX_CELLS``;
  ``contaminated_cells_truncated`` says when the list was cut);
* ``recontaminations``: number of steps at which cleared cells were contaminated again (DESIGN.md's
  definition: every event), split into ``breaches`` (a cell clear and unseen at the step before, behind
  the line, was reached through a gap) and ``flickers`` (only cells seen at the step before, at the
  line's edge, were lost; the line sweeps them again), see :mod:`.contamination`;
* ``first_recontamination``: the first *breach*, ``{step, cells, n_cells, rows, lines, breach,
  breach_lines, robots, gaps}``, or None;
* ``first_flicker``: ``{step, cells, n_cells, rows, lines}`` of the first flicker, or None;
* ``broken_lines``: per breach recorded in detail, the sweep-frame lines through its gate with their
  unsensed runs at that step (``[{step, line, gaps}]``, from :mod:`.chain`);
* ``direction`` (``plan.meta["direction"]``, default ``top-to-bottom``) and ``line_axis`` (``row`` or
  ``column``, :mod:`sweepopt.frame`): ``lines`` are counted in the sweep frame, ``rows`` are grid rows.

A breach in a sweep that ends secure was swept clear again: it is counted (``breaches``) and
described (``first_recontamination``), but it is not a violation.

Violations: one ``recontamination`` per breach recorded in detail (the first :data:`MAX_EVENTS`: time,
robots that opened the gap, cells, grid rows, a message naming where the line broke; the rest are
counted) and one ``contaminated`` for what is left at the end, plus the move and conflict violations of
:mod:`.moves`.  Flickers are not violations: a secure sweep may have many.
"""

from __future__ import annotations

import numpy as np

from ..errors import PlanFormatError
from ..grid import GridMap
from ..plan import Plan
from ..sensor import footprints
from ..frame import DIRECTIONS, line_axis, lines_of
from .chain import line_gaps, runs
from .contamination import BREACH, FLICKER, Recontamination, simulate
from .moves import MAX_LISTED, conflicts, move_counts, step_violations
from .report import Report, Violation

__all__ = ["check_sweep", "wait_counts", "MAX_CELLS", "MAX_EVENTS"]

MAX_CELLS = 5000
"""Longest ``contaminated_cells`` list written into a report."""

MAX_EVENTS = 10
"""Breaches recorded in detail (every event is counted and classified)."""


def wait_counts(paths: tuple[np.ndarray, ...]) -> list[int]:
    """Per robot, the steps before its last one at which it stays on its cell."""
    return [int((np.abs(np.diff(p, axis=0)).sum(axis=1) == 0).sum()) if len(p) > 1 else 0 for p in paths]


def _direction(plan: Plan) -> str:
    d = plan.meta.get("direction", "top-to-bottom") if isinstance(plan.meta, dict) else "top-to-bottom"
    if d not in DIRECTIONS:
        raise PlanFormatError(f"plan: meta.direction must be one of {', '.join(DIRECTIONS)}, got {d!r}")
    return d


def _span(values: list[int]) -> str:
    """``3``, ``3-7`` or ``3-7, 9`` for a sorted list of ints."""
    if not values:
        return "-"
    flags = np.zeros(max(values) + 1, bool)
    flags[values] = True
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in runs(flags))


def _where(cells: np.ndarray, shape: tuple[int, int], direction: str, limit: int = 4) -> str:
    """Human description of cells by sweep line: ``line 12 (row 12) cols 5-7``."""
    if len(cells) == 0:
        return "an unseen cell"
    axis = line_axis(direction)
    lines = lines_of(cells, shape, direction)
    along = cells[:, 1] if axis == "row" else cells[:, 0]
    other = "columns" if axis == "row" else "rows"
    parts = []
    uniq = sorted(set(int(k) for k in lines))
    for k in uniq[:limit]:
        g = int(cells[lines == k][0, 0 if axis == "row" else 1])
        at = sorted(set(int(a) for a in along[lines == k]))
        parts.append(f"line {k} ({axis} {g}) {other if len(at) > 1 else other[:-1]} {_span(at)}")
    if len(uniq) > limit:
        parts.append(f"and {len(uniq) - limit} more lines")
    return "; ".join(parts)


def _flicker_record(ev: Recontamination | None, shape: tuple[int, int], direction: str) -> dict | None:
    if ev is None:
        return None
    return {
        "step": ev.step,
        "cells": [[int(r), int(c)] for r, c in ev.cells[:MAX_LISTED]],
        "n_cells": int(len(ev.cells)),
        "rows": list(ev.rows),
        "lines": sorted(set(int(k) for k in lines_of(ev.cells, shape, direction))),
    }


def _event_record(ev: Recontamination, grid: GridMap, plan: Plan, pos: np.ndarray, direction: str
                  ) -> tuple[dict, list[dict], Violation]:
    shape = grid.shape
    lines = sorted(set(int(k) for k in lines_of(ev.cells, shape, direction)))
    breach_lines = sorted(set(int(k) for k in lines_of(ev.breach, shape, direction))) if len(ev.breach) else []
    sensed = footprints(grid, plan.sensor).mask(pos[ev.step])
    gaps = {k: [list(g) for g in line_gaps(grid, plan.sensor, pos[ev.step], k, direction, sensed=sensed)]
            for k in breach_lines}
    cells = [[int(r), int(c)] for r, c in ev.cells[:MAX_LISTED]]
    record = {
        "step": ev.step,
        "cells": cells,
        "n_cells": int(len(ev.cells)),
        "rows": list(ev.rows),
        "lines": lines,
        "breach": [[int(r), int(c)] for r, c in ev.breach[:MAX_LISTED]],
        "breach_lines": breach_lines,
        "robots": list(ev.robots),
        "gaps": {str(k): v for k, v in gaps.items()},
    }
    broken = [{"step": ev.step, "line": k, "gaps": v} for k, v in gaps.items()]
    who = (f"opened by robot{'s' if len(ev.robots) > 1 else ''} {', '.join(map(str, ev.robots))}"
           if ev.robots else "no robot's footprint held it")
    rows = list(ev.rows)
    msg = (f"between steps {ev.step - 1} and {ev.step} the line broke at {_where(ev.breach, shape, direction)} "
           f"({who}); {len(ev.cells)} cleared cell{'s' if len(ev.cells) != 1 else ''} contaminated again "
           f"on row{'s' if len(rows) > 1 else ''} {_span(rows)}")
    viol = Violation("recontamination", ev.step, ev.robots, tuple((int(r), int(c)) for r, c in ev.cells[:MAX_LISTED]),
                     tuple(rows), msg)
    return record, broken, viol


def check_sweep(plan: Plan, grid: GridMap) -> Report:
    """Check a sweep plan; see the module docstring for the metrics and violations.

    >>> import numpy as np
    >>> from sweepopt import GridMap, Plan, Sensor
    >>> g = GridMap(np.zeros((6, 3), bool))
    >>> p = Plan("sweep", ([[r, 1] for r in range(6)],), Sensor(1), (6, 3))
    >>> r = check_sweep(p, g)
    >>> r.valid, r["secure"], r["mission_time"], r["recontaminations"]
    (True, True, 5, 0)
    """
    direction = _direction(plan)
    violations = step_violations(grid, plan.paths)
    legal = not violations
    moves = move_counts(plan.paths)
    waits = wait_counts(plan.paths)
    metrics: dict = {
        "robots": plan.n_robots,
        "mission_time": plan.horizon,
        "total_distance": int(sum(moves)),
        "total_waiting": int(sum(waits)),
        "distances": moves,
        "waiting": waits,
        "direction": direction,
        "line_axis": line_axis(direction),
    }
    if not legal:
        metrics.update(secure=False, conflicts=None, swaps=None, contaminated_end=None, sealed_cells=None, contaminated_cells=[],
                       recontaminations=None, breaches=None, flickers=None, first_recontamination=None,
                       first_flicker=None, broken_lines=[])
        return Report(kind="sweep", valid=False, metrics=metrics, violations=tuple(violations))

    pos = plan.positions()
    n_vertex, n_swap, conf = conflicts(pos, grid.width)
    violations += conf
    cont = simulate(grid, plan.sensor, pos, max_events=0, max_breaches=MAX_EVENTS, max_flickers=1)
    first = None
    broken: list[dict] = []
    for ev in (e for e in cont.events if e.kind == BREACH):
        record, b, viol = _event_record(ev, grid, plan, pos, direction)
        if first is None:
            first = record
        if len(broken) < MAX_LISTED:
            broken.extend(b[: MAX_LISTED - len(broken)])
        if not cont.secure:  # in a secure sweep every breach was swept clear again: not a violation
            violations.append(viol)
    left = np.argwhere(cont.left)
    sealed = int(cont.sealed.sum()) if cont.sealed is not None else 0
    if len(left):
        rows = sorted(set(int(r) for r in left[:, 0]))
        violations.append(Violation(
            "contaminated", cont.last_step, (), tuple((int(r), int(c)) for r, c in left[:MAX_LISTED]), tuple(rows),
            f"{len(left)} cell{'s' if len(left) != 1 else ''} still contaminated at the end (step {cont.last_step}) "
            f"at {_where(left, grid.shape, direction)}: the sweep is not secure"))
    metrics.update(
        secure=cont.secure,
        conflicts=n_vertex,
        swaps=n_swap,
        contaminated_end=int(len(left)),
        sealed_cells=sealed,
        contaminated_cells=[[int(r), int(c)] for r, c in left[:MAX_CELLS]],
        contaminated_cells_truncated=bool(len(left) > MAX_CELLS),
        recontaminations=cont.n_events,
        breaches=cont.n_breaches,
        flickers=cont.n_flickers,
        first_recontamination=first,
        first_flicker=_flicker_record(next((e for e in cont.events if e.kind == FLICKER), None), grid.shape,
                                      direction),
        broken_lines=broken,
    )
    valid = bool(cont.secure and n_vertex == 0 and n_swap == 0)
    return Report(kind="sweep", valid=valid, metrics=metrics, violations=tuple(violations))
