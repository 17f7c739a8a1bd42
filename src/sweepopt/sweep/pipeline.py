"""The security sweep pipeline: set-up, sync lines, cooperative A*, the checker and the repair loop.

``sweep(instance)`` follows the paper's part 2, in the top-to-bottom frame of :mod:`.frame`:

1. the row-scan bound (:func:`.zones.min_robots`) sets the default team and rejects a smaller one;
2. starts and goals per lane (:mod:`.setup`);
3. initial sync lines: the first and last lines of the swept area, every ``spacing`` lines between
   (default ``R``, so that neighbours never drift more than ``R`` lines apart) and every line where the
   zone structure changes; on each, positions that make the line intact (:mod:`.repair`), computed line
   after line so that robots move as little sideways as they can;
4. cooperative A* through each robot's stops, waiting on every sync point for the whole line;
5. the checker (the one judge); while the sweep is not secure and rounds are left, a sync line is added
   on a line where the first recontamination broke through, and the team is replanned.

A plan that still is not secure after the last round is returned with its report (``valid`` False),
never called secure.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..check import check
from ..errors import InfeasibleError, InstanceError, NoPathError, TooFewRobotsError
from ..grid import GridMap
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from .frame import Frame, check_direction
from .repair import line_positions
from .setup import SweepSetup, make_setup
from .zones import MinRobots, min_robots, row_zones

__all__ = ["sweep", "SyncLine"]


@dataclass(frozen=True)
class SyncLine:
    """One line of stops in the frame: per robot a column and whether it syncs there (else waypoint)."""

    line: int
    cols: tuple[int, ...]
    sync: tuple[bool, ...]
    round: int = 0


# -- validation -------------------------------------------------------------------------------------

def _validated(instance: Instance, robots: int | None, direction: str | None, max_rounds: int | None
               ) -> tuple[str, int, int, MinRobots]:
    if not isinstance(instance, Instance):
        raise InstanceError(f"sweep needs an Instance (see sweepopt.load_instance), got {type(instance).__name__}")
    direction = check_direction(instance.direction if direction is None else direction)
    radius = instance.sensor.range
    if radius == 0:
        raise InfeasibleError(
            "sensor.range is 0: at R = 0 a moving robot never blocks the intruder (a cell blocks only if it is "
            "seen at both ends of a step), so no sweep is secure; use R >= 1 (--range 1)")
    rounds = instance.max_rounds if max_rounds is None else max_rounds
    if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 0:
        raise InstanceError(f"max_rounds must be a whole number >= 0, got {rounds!r}")
    bound = min_robots(instance.grid, instance.sensor, direction)
    if robots is None:
        n = len(instance.starts) if instance.starts is not None else bound.count
    else:
        if isinstance(robots, bool) or not isinstance(robots, (int, np.integer)) or robots < 1:
            raise InstanceError(f"robots must be a whole number >= 1, got {robots!r}")
        n = int(robots)
    if n < bound.count:
        needs = " + ".join(str(z.need) for z in bound.zones)
        raise TooFewRobotsError(
            f"{n} robots are too few for a {direction} sweep at R = {radius}: {bound.axis} {bound.line} has "
            f"{len(bound.zones)} zone{'s' if len(bound.zones) != 1 else ''} needing {needs} = {bound.count} robots; "
            f"use --robots {bound.count} or more")
    for what in ("starts", "goals"):
        cells = getattr(instance, what)
        if cells is not None and len(cells) != n:
            raise InstanceError(f"{what}: the instance gives {len(cells)} cells for {n} robots; give one per robot "
                                f"or none")
    return direction, n, int(rounds), bound


# -- initial sync lines -----------------------------------------------------------------------------

def _zone_signature(row: np.ndarray, radius: int) -> tuple:
    return tuple((z.start, z.end) for z in row_zones(row, radius))


def initial_lines(component: np.ndarray, radius: int, starts: Sequence[tuple[int, int]],
                  spacing: int, goals_hint: Sequence[tuple[int, int]] | None = None) -> list[SyncLine]:
    """Sync lines of the first plan: first and last lines, every ``spacing`` lines and zone changes."""
    rows = np.flatnonzero(component.any(axis=1))
    first, last = int(rows[0]), int(rows[-1])
    chosen = {first, last}
    chosen.update(range(first, last + 1, max(1, spacing)))
    prev = None
    for r in range(first, last + 1):
        sig = _zone_signature(component[r], radius)
        if sig != prev and prev is not None:
            chosen.add(r)
            if r - 1 >= first:
                chosen.add(r - 1)  # the last line of the old structure, so the change is made in place
        prev = sig
    out: list[SyncLine] = []
    current = [float(c) for _, c in starts]
    for r in sorted(chosen):
        if not component[r].any():
            continue
        hint = current
        if r == last and goals_hint is not None:
            hint = [float(c) for _, c in goals_hint]
        pos = line_positions(component[r], radius, hint, line=r)
        out.append(SyncLine(r, pos.cols, pos.sync))
        current = [float(c) for c in pos.cols]
    return out


# -- routes and planning -----------------------------------------------------------------------------

def _distinct_goals(component: np.ndarray, cells: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
    """``cells`` made distinct: a repeated cell moves to the nearest unused cell of ``component``."""
    used: set[tuple[int, int]] = set()
    out = []
    rr, cc = np.nonzero(component)
    for r, c in cells:
        cell = (int(r), int(c))
        if cell in used:
            d = np.abs(rr - r) + np.abs(cc - c)
            for k in np.argsort(d, kind="stable"):
                cand = (int(rr[k]), int(cc[k]))
                if cand not in used:
                    cell = cand
                    break
        used.add(cell)
        out.append(cell)
    return out


def _routes(lines: Sequence[SyncLine], goals: Sequence[tuple[int, int]] | None, n: int,
            component: np.ndarray, waypoints: bool = False) -> list[list[tuple[tuple[int, int], int | None]]]:
    """Per robot: its stops (frame cell, sync id or None), in line order, goal last.

    Without given goals, each robot ends on its cell of the last line.  A robot that cannot have a cell
    of its own on a line (its zone is narrower than the robots in it) would pass there as a plain
    waypoint, on a cell where another robot waits; with ``waypoints=False`` (the default) it skips that
    line instead, because a robot parked on its sync point holds the cell until its next phase and the
    waypoint could then never be reached (as at the end of a dead-end corridor).
    """
    ordered = sorted(lines, key=lambda s: s.line)
    routes: list[list[tuple[tuple[int, int], int | None]]] = [[] for _ in range(n)]
    for sid, sl in enumerate(ordered):
        for i in range(n):
            if sl.sync[i]:
                routes[i].append(((sl.line, sl.cols[i]), sid))
            elif waypoints:
                routes[i].append(((sl.line, sl.cols[i]), None))
    if goals is None:
        goals = _distinct_goals(component, [(ordered[-1].line, ordered[-1].cols[i]) for i in range(n)])
    for i in range(n):
        routes[i].append(((int(goals[i][0]), int(goals[i][1])), None))
    return routes


def _plan_paths(fgrid: GridMap, starts: Sequence[tuple[int, int]], routes, progress: Progress) -> list[np.ndarray]:
    """Cooperative A* in robot order; on failure once more in reverse order, then the error stands."""
    from ..paths.cooperative import cooperative_astar

    n = len(starts)
    try:
        return cooperative_astar(fgrid, list(starts), routes, progress=progress)
    except NoPathError:
        if n < 2:
            raise
    return cooperative_astar(fgrid, list(starts), routes, order=list(range(n - 1, -1, -1)), progress=progress)


def _sync_records(lines: Sequence[SyncLine], routes, frame: Frame) -> list[dict]:
    """``plan.sync``: per line, its sync points and its waypoints as used in ``routes`` (map cells)."""
    ordered = sorted(lines, key=lambda s: s.line)
    used = [{cell for cell, _ in route[:-1]} for route in routes]
    out: list[dict] = []
    for sl in ordered:
        cells = {"sync": [], "waypoint": []}
        for i, (c, s) in enumerate(zip(sl.cols, sl.sync)):
            if s:
                cells["sync"].append(frame.to_map_cell((sl.line, c)))
            elif (sl.line, c) in used[i]:
                cells["waypoint"].append(frame.to_map_cell((sl.line, c)))
        for kind in ("sync", "waypoint"):
            if cells[kind]:
                out.append({"kind": kind, "line": sl.line, "cells": [list(c) for c in cells[kind]],
                            "round": sl.round})
    return out


def _frame_positions(paths: Sequence[np.ndarray]) -> np.ndarray:
    t_end = max(len(p) for p in paths)
    out = np.empty((t_end, len(paths), 2), dtype=np.int64)
    for i, p in enumerate(paths):
        out[: len(p), i] = p
        out[len(p):, i] = p[-1]
    return out


def _lateral_at(fpos: np.ndarray, line: int, step: int | None) -> list[float]:
    """Each robot's column when its path first reaches frame row ``line`` (else at ``step``, else last)."""
    out = []
    for i in range(fpos.shape[1]):
        hit = np.flatnonzero(fpos[:, i, 0] == line)
        if len(hit):
            out.append(float(fpos[hit[0], i, 1]))
        else:
            t = min(step, len(fpos) - 1) if step is not None else len(fpos) - 1
            out.append(float(fpos[t, i, 1]))
    return out


def _candidate_lines(report: dict, fpos: np.ndarray, frame: Frame, component: np.ndarray) -> list[int]:
    """Frame lines worth a sync line, best first, from the first recontamination (or what is left)."""
    first = report.get("first_recontamination")
    cands: list[int] = []
    if first:
        step = int(first["step"])
        robot_lines = fpos[min(step - 1, len(fpos) - 1), :, 0]
        breach = list(first.get("breach_lines") or [])
        cells = list(first.get("lines") or [])
        mid = float(np.median(breach or cells or robot_lines.tolist()))
        cands += sorted(set(breach), key=lambda k: (abs(k - mid), k))
        cands += sorted(set(cells), key=lambda k: (abs(k - mid), k))
        lo, hi = int(robot_lines.min()), int(robot_lines.max())
        cands += sorted(range(lo, hi + 1), key=lambda k: (abs(k - mid), k))
    left = report.get("contaminated_cells") or []
    if left:
        lines = frame.to_frame_cells(np.asarray(left, dtype=np.int64).reshape(-1, 2))[:, 0]
        cands += sorted(set(int(k) for k in lines))
    seen: set[int] = set()
    out = []
    for k in cands:
        k = int(k)
        if k in seen or not (0 <= k < component.shape[0]) or not component[k].any():
            continue
        seen.add(k)
        out.append(k)
    return out


# -- the pipeline ------------------------------------------------------------------------------------

def sweep(instance: Instance, *, robots: int | None = None, direction: str | None = None,
          max_rounds: int | None = None, spacing: int | None = None,
          progress: Progress | None = None) -> Plan:
    """Plan a security sweep of ``instance`` with the paper's heuristic, checked and repaired.

    Parameters
    ----------
    instance : Instance
        Map, sensor (range ``R >= 1``), optional ``starts`` / ``goals`` (map cells) and options
        (``direction``, ``max_rounds``).  The instance's ``robots`` is not used (it is the coverage
        team): pass ``robots`` here.
    robots : int, optional
        Team size; default: one per given start, else the row-scan minimum.
    direction : str, optional
        ``top-to-bottom`` (default: the instance's), ``bottom-to-top``, ``left-to-right``,
        ``right-to-left``.
    max_rounds : int, optional
        Repair rounds at most (default: the instance's ``max_rounds``).
    spacing : int, optional
        Lines between the initial sync lines (default ``R``).
    progress : callable, optional
        ``progress(stage, done, total)``.

    Returns
    -------
    Plan
        Kind ``sweep``, method ``heuristic``; ``plan.report`` is the checker's report (``valid`` is
        True only when the sweep is secure and conflict-free); ``plan.sync`` the sync lines and
        waypoints; ``plan.meta`` holds ``direction``, ``rounds``, ``min_robots``, ``timings``.

    Raises
    ------
    InfeasibleError
        At ``R = 0``.
    TooFewRobotsError
        With fewer robots than the row-scan bound (the message names the line).
    UnknownOptionError
        For an unknown direction.
    NoPathError
        When cooperative A* cannot route the first plan.
    """
    t0 = time.perf_counter()
    progress = progress or no_progress
    direction, n, rounds_max, bound = _validated(instance, robots, direction, max_rounds)
    grid, sensor = instance.grid, instance.sensor
    radius = sensor.range
    spacing = radius if spacing is None else int(spacing)
    if spacing < 1:
        raise InstanceError(f"spacing must be >= 1 line, got {spacing}")
    frame = Frame(direction, grid.shape)
    fgrid = frame.grid(grid)
    starts = None if instance.starts is None else [frame.to_frame_cell(c) for c in instance.starts]
    goals = None if instance.goals is None else [frame.to_frame_cell(c) for c in instance.goals]
    setup: SweepSetup = make_setup(fgrid, n, starts, goals)
    lines = initial_lines(setup.component, radius, setup.starts, spacing, goals_hint=setup.goals)
    final_goals = goals  # given goals are visited after the last line; else the robots end on it
    timings = {"setup": time.perf_counter() - t0, "plan": 0.0, "check": 0.0}

    def build(lines_now: list[SyncLine]) -> tuple[Plan, dict, np.ndarray]:
        t1 = time.perf_counter()
        routes = _routes(lines_now, final_goals, n, setup.component)
        fpaths = _plan_paths(fgrid, setup.starts, routes, progress)
        t2 = time.perf_counter()
        paths = tuple(frame.to_map_cells(np.asarray(p, dtype=np.int64)) for p in fpaths)
        plan = Plan(kind="sweep", paths=paths, sensor=sensor, map_shape=grid.shape, map_source=grid.source,
                    method="heuristic", sync=tuple(_sync_records(lines_now, routes, frame)),
                    meta={"direction": direction})
        report = check(plan, grid).to_dict()
        timings["plan"] += t2 - t1
        timings["check"] += time.perf_counter() - t2
        return plan, report, _frame_positions(fpaths)

    plan, report, fpos = build(lines)
    history: list[dict] = []
    tried: set[int] = set()
    rnd = 0
    while not report["secure"] and rnd < rounds_max:
        progress("sweep repair", rnd, rounds_max)
        synced = {sl.line for sl in lines}
        cands = [k for k in _candidate_lines(report, fpos, frame, setup.component) if k not in synced | tried]
        if not cands:
            break
        rnd += 1
        first = report.get("first_recontamination") or {}
        step = first.get("step")
        done = False
        for k in cands[:4]:
            tried.add(k)
            current = _lateral_at(fpos, k, step)
            pos = line_positions(setup.component[k], radius, current, line=k)
            new_line = SyncLine(k, pos.cols, pos.sync, round=rnd)
            try:
                cand_plan, cand_report, cand_fpos = build(lines + [new_line])
            except NoPathError:
                continue
            lines = lines + [new_line]
            history.append({
                "round": rnd,
                "line": k,
                frame.axis: frame.map_line(k),
                "sync_points": int(sum(pos.sync)),
                "waypoints": int(n - sum(pos.sync)),
                "recontaminations_left": cand_report.get("recontaminations"),
                "contaminated_end": cand_report.get("contaminated_end"),
                "secure": bool(cand_report["secure"]),
            })
            plan, report, fpos = cand_plan, cand_report, cand_fpos
            done = True
            break
        if not done:
            history.append({"round": rnd, "line": None, "sync_points": 0, "waypoints": 0,
                            "recontaminations_left": report.get("recontaminations"),
                            "contaminated_end": report.get("contaminated_end"), "secure": False,
                            "note": "no candidate line could be routed"})
    progress("sweep repair", rounds_max, rounds_max)
    timings["total"] = time.perf_counter() - t0
    meta = {
        "direction": direction,
        "robots": n,
        "min_robots": bound.count,
        "min_robots_line": {"axis": bound.axis, "index": bound.line},
        "spacing": spacing,
        "sync_lines": len(lines),
        "rounds": history,
        "unreachable_cells": setup.unreachable,
        "timings": {k: round(v, 4) for k, v in timings.items()},
    }
    return Plan(kind="sweep", paths=plan.paths, sensor=sensor, map_shape=grid.shape, map_source=grid.source,
                method="heuristic", sync=plan.sync, meta=meta, report=report)
