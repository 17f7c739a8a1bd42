"""The security sweep pipeline: set-up, sync lines, cooperative A*, the checker and the repair loop.

``heuristic_sweep(instance)`` (``sweep(instance, method="heuristic")``) follows the paper's part 2, in the top-to-bottom frame of :mod:`.frame`:

1. the row-scan bound (:func:`.zones.min_robots`) sets the default team and rejects a smaller one;
2. starts and goals per lane (:mod:`.setup`);
3. initial sync lines: the first and last lines of the swept area, every ``spacing`` lines between
   (default ``R``, so that neighbours never drift more than ``R`` lines apart) and every line where the
   zone structure changes (and the line before it); on each, positions that make the line intact
   (:mod:`.repair`), computed line after line so that robots move as little sideways as they can;
4. cooperative A* through each robot's stops, waiting on every sync point for the whole line (a sync
   line that parks robots across another's only way is dropped and the team replanned);
5. the checker (the one judge); while the sweep is not secure and rounds are left, the first breach
   *behind* the line (cells just ahead of it that flicker out of sight are swept again and do not
   count; events before the line has formed are skipped) is repaired, and the team replanned:

   * where the team travelled between two lines more than one row apart, a new sync line in between;
   * else a *handover*: stages in which the robots leave the line behind one at a time, in a greedy
     order that one step of the contamination rule judges safest, each mover's judged route pinned
     with waypoints at its turns (a line of robots all stepping at once under occlusion lets the
     intruder through a hole that moves from one row to the next);
   * for cells left contaminated at the end, a partial line through them on which only the robots
     of those zones stop.

   The repair is a heuristic; only the checker's verdict counts.

A plan that still is not secure after the last round is returned with its report (``valid`` False),
never called secure.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..check import check
from ..check.contamination import Contamination, Recontamination, iter_contamination, simulate
from ..errors import InfeasibleError, InstanceError, NoPathError, TooFewRobotsError, UnknownOptionError
from ..grid import GridMap
from ..instance import Instance
from ..plan import Plan
from ..paths.astar import astar
from ..paths.cooperative import TimeUp
from ..progress import Progress, no_progress
from ..sensor import footprints
from .frame import Frame, check_direction
from .repair import line_positions
from .setup import SweepSetup, make_setup, require_range
from .zones import MinRobots, min_robots, row_zones

__all__ = ["heuristic_sweep", "SyncLine"]

MAX_EVENTS = 400
"""Recontamination events examined per repair round."""

MAX_DROPPED = 40
"""Initial sync lines that may be dropped when cooperative A* cannot route through them."""


@dataclass(frozen=True)
class SyncLine:
    """One set of stops in the frame: per robot a cell and whether it syncs there (else waypoint).

    A *line* has every cell on frame row ``line``.  A *stage* (``kind="stage"``, added by repair) sits
    between two lines: some robots still hold their cells of the line behind while the others have
    reached the line ahead, so that the two rows hand the cut over in two steps.  ``key`` orders the
    stops along the sweep.
    """

    line: int
    cells: tuple[tuple[int, int], ...]
    sync: tuple[bool, ...]
    round: int = 0
    key: float | None = None
    kind: str = "line"
    via: tuple[tuple[tuple[int, int], ...], ...] | None = None  # per robot: waypoints before its stop

    @classmethod
    def on_row(cls, line: int, cols: Sequence[int], sync: Sequence[bool], round: int = 0) -> "SyncLine":
        return cls(int(line), tuple((int(line), int(c)) for c in cols), tuple(bool(x) for x in sync), round)

    @property
    def order(self) -> float:
        return float(self.line) if self.key is None else float(self.key)


# -- validation -------------------------------------------------------------------------------------

def _validated(instance: Instance, robots: int | None, direction: str | None, max_rounds: int | None
               ) -> tuple[str, int, int, MinRobots]:
    if not isinstance(instance, Instance):
        raise InstanceError(f"sweep needs an Instance (see sweepopt.load_instance), got {type(instance).__name__}")
    direction = check_direction(instance.direction if direction is None else direction)
    radius = instance.sensor.range
    require_range(radius)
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
            f"the heuristic needs that many: use --robots {bound.count} or more, or --method milp, whose clearing "
            "orders often need fewer (see sweepopt min-robots)")
    for what in ("starts", "goals"):
        cells = getattr(instance, what)
        if cells is not None and len(cells) != n:
            raise InstanceError(f"{what}: the instance gives {len(cells)} cells for {n} robots; give one per robot "
                                f"or none")
    return direction, n, int(rounds), bound


# -- initial sync lines -----------------------------------------------------------------------------

def _zone_signature(row: np.ndarray, radius: int, lines_at: str) -> tuple:
    zones = row_zones(row, radius)
    if lines_at == "needs":
        return tuple(z.need for z in zones)
    return tuple((z.start, z.end) for z in zones)


LINES_AT = ("zones", "needs")
"""Where the first plan puts sync lines besides every ``spacing`` lines: wherever a zone's ends move
(``zones``), or only where the zones' needs change (``needs``: fewer lines, for large maps)."""


def initial_lines(component: np.ndarray, radius: int, starts: Sequence[tuple[int, int]],
                  spacing: int, goals_hint: Sequence[tuple[int, int]] | None = None,
                  lines_at: str = "zones") -> list[SyncLine]:
    """Sync lines of the first plan: first and last lines, every ``spacing`` lines and zone changes."""
    rows = np.flatnonzero(component.any(axis=1))
    first, last = int(rows[0]), int(rows[-1])
    chosen = {first, last}
    chosen.update(range(first, last + 1, max(1, spacing)))
    prev = None
    for r in range(first, last + 1):
        sig = _zone_signature(component[r], radius, lines_at)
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
        out.append(SyncLine.on_row(r, pos.cols, pos.sync))
        current = [float(c) for c in pos.cols]
    return out


# -- routes and planning -----------------------------------------------------------------------------

def _failed_sync(error: NoPathError, lines: Sequence[SyncLine]) -> int | None:
    """Index (in sweep order) of the sync line a cooperative A* failure names, if it is not the first."""
    m = re.search(r"\(sync point (\d+)\)", str(error))
    if not m:
        return None
    k = int(m.group(1))
    return k if 0 < k < len(lines) else None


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
    ordered = sorted(lines, key=lambda s: s.order)
    routes: list[list[tuple[tuple[int, int], int | None]]] = [[] for _ in range(n)]
    for sid, sl in enumerate(ordered):
        for i in range(n):
            if sl.via is not None and sl.via[i]:
                routes[i].extend((c, None) for c in sl.via[i])
            if sl.sync[i]:
                routes[i].append((sl.cells[i], sid))
            elif waypoints:
                routes[i].append((sl.cells[i], None))
    if goals is None:
        # a robot on the last line ends there; one that has no stop on it stays where it last stopped
        last_full = [x for x in ordered if x.kind != "partial"][-1]
        wanted = [last_full.cells[i] if last_full.sync[i] or not routes[i] else routes[i][-1][0] for i in range(n)]
        first = [i for i in range(n) if last_full.sync[i]] + [i for i in range(n) if not last_full.sync[i]]
        picked = _distinct_goals(component, [wanted[i] for i in first])
        goals = [None] * n
        for i, g in zip(first, picked):
            goals[i] = g
    for i in range(n):
        routes[i].append(((int(goals[i][0]), int(goals[i][1])), None))
    return routes


def _plan_paths(fgrid: GridMap, starts: Sequence[tuple[int, int]], routes, progress: Progress,
                deadline=None) -> list[np.ndarray]:
    """Cooperative A* in robot order; on failure once more in reverse order, then the error stands.
    Past ``deadline`` it raises :class:`~sweepopt.paths.cooperative.TimeUp` with the paths so far."""
    from ..paths.cooperative import cooperative_astar

    n = len(starts)
    try:
        return cooperative_astar(fgrid, list(starts), routes, progress=progress, deadline=deadline)
    except NoPathError:
        if n < 2:
            raise
    return cooperative_astar(fgrid, list(starts), routes, order=list(range(n - 1, -1, -1)), progress=progress,
                             deadline=deadline)


def _sync_records(lines: Sequence[SyncLine], routes, frame: Frame) -> list[dict]:
    """``plan.sync``: per line, its sync points and its waypoints as used in ``routes`` (map cells)."""
    ordered = sorted(lines, key=lambda s: s.order)
    used = [{cell for cell, k in route[:-1] if k is None} for route in routes]
    out: list[dict] = []
    for sl in ordered:
        cells = {"sync": [], "waypoint": []}
        for i, (c, s) in enumerate(zip(sl.cells, sl.sync)):
            if s:
                cells["sync"].append(frame.to_map_cell(c))
            elif c in used[i]:
                cells["waypoint"].append(frame.to_map_cell(c))
            if sl.via is not None:
                cells["waypoint"].extend(frame.to_map_cell(v) for v in sl.via[i])
        for kind in ("sync", "waypoint"):
            if cells[kind]:
                rec = {"kind": kind, "line": sl.line, "cells": [list(c) for c in cells[kind]], "round": sl.round}
                if sl.kind == "stage":
                    rec["stage"] = True
                out.append(rec)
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


def _release_times(fpos: np.ndarray, ordered: Sequence[SyncLine]) -> list[int | None]:
    """Per stop set, the first step (after the previous one's) at which its syncing robots are all on it."""
    out: list[int | None] = []
    t = 0
    for sl in ordered:
        idx = [i for i, s in enumerate(sl.sync) if s]
        if not idx:
            out.append(None)
            continue
        cells = np.asarray([sl.cells[i] for i in idx], dtype=np.int64)
        at = np.all(fpos[t:, idx, :] == cells[None], axis=(1, 2))
        hit = np.flatnonzero(at)
        if not len(hit):
            out.append(None)
            continue
        t += int(hit[0])
        out.append(t)
    return out


def _harmful_event(cont: Contamination, fpos: np.ndarray, formed: int = 0) -> Recontamination | None:
    """The first recontamination behind the line (else the first that lasts to the end, else the first).

    Cells just ahead of the line that flicker out of sight and back are recontaminations too, but the
    line sweeps them again; a breach behind the line floods the cleared area and stays.  Events before
    step ``formed`` (the team reaching its first line) clear nothing yet and are skipped.
    """
    events = [ev for ev in cont.events if ev.step > formed] or list(cont.events)
    for ev in events:
        t = min(ev.step, len(fpos) - 1)
        rear = int(min(fpos[t - 1, :, 0].min(), fpos[t, :, 0].min()))
        if (ev.cells[:, 0] < rear).any():
            return ev
    final = cont.final
    for ev in events:
        if final[ev.cells[:, 0], ev.cells[:, 1]].any():
            return ev
    return events[0] if events else None


_CROSS = ndimage.generate_binary_structure(2, 1)


def _spread_step(free: np.ndarray, c: np.ndarray, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
    """One step of the contamination rule (DESIGN.md), used only to order a handover; the checker judges."""
    passable = free & ~(s0 & s1)
    lab, n = ndimage.label(passable, structure=_CROSS)
    keep = np.zeros(n + 1, dtype=bool)
    keep[lab[c]] = True
    keep[0] = False
    return keep[lab] & ~s1


def _handover(fgrid: GridMap, sensor, c_start: np.ndarray, pa: SyncLine, pb: SyncLine, movers: list[int],
              rnd: int) -> list[SyncLine]:
    """Stages that move the robots from ``pa`` to ``pb`` one at a time, in a greedy safe order.

    At each stage every robot still to move is tried alone along a shortest path (the others stand
    still); the one whose move lets least contamination in behind the team moves next.
    """
    fp = footprints(fgrid, sensor)
    free = np.asarray(fgrid.free)
    cells = list(pa.cells)
    c = c_start.copy()
    remaining = list(movers)
    out: list[SyncLine] = []
    while remaining:
        best = None
        for i in remaining:
            others = {cells[j] for j in range(len(cells)) if j != i}
            if pb.cells[i] in others:  # its cell ahead is still taken: it moves after that robot
                continue
            for path in _candidate_paths(fgrid, cells[i], pb.cells[i], others):
                cc = c
                s_prev = fp.mask(cells)
                rear = min(min(r for r, _ in cells), pb.cells[i][0])
                bad = 0
                for cell in path[1:]:
                    trial = cells[:i] + [cell] + cells[i + 1:]
                    s_next = fp.mask(trial)
                    nc = _spread_step(free, cc, s_prev, s_next)
                    new = nc & ~cc
                    bad += 1000 * int(new[:rear].sum()) + int(new.sum())
                    cc, s_prev = nc, s_next
                if best is None or (bad, len(path)) < (best[0], len(best[3])):
                    best = (bad, i, cc, path)
                if bad == 0:
                    break
            if best is not None and best[0] == 0:
                break
        if best is None:
            break
        _, i, c, path = best
        cells[i] = pb.cells[i]
        remaining.remove(i)
        out.append((tuple(cells), i, _corners(path)))
    m = len(out)
    # robots that stay put wait in every stage; one that does not sync on both lines has no stop here
    sync = tuple(i in movers or bool(pa.sync[i] and pb.sync[i] and pa.cells[i] == pb.cells[i])
                 for i in range(len(cells)))
    stages = []
    if out and out[-1][0] == pb.cells and not out[-1][2]:
        out = out[:-1]  # the last mover goes straight: the line ahead is its stage
    m = len(out)
    for k, (st, i, corners) in enumerate(out):
        via = tuple(corners if j == i else () for j in range(len(cells)))
        stages.append(SyncLine(pa.line, st, sync, rnd, key=pa.order + (pb.order - pa.order) * (k + 1) / (m + 1),
                               kind="stage", via=via))
    return stages


def _candidate_paths(fgrid: GridMap, start: tuple[int, int], goal: tuple[int, int],
                     blocked: set[tuple[int, int]]) -> list[list[tuple[int, int]]]:
    """A shortest path, and the shortest ones that begin with each other first step (others blocked)."""
    out = []
    try:
        out.append(astar(fgrid, start, goal, blocked=blocked))
    except NoPathError:
        return out
    for nb in fgrid.neighbours(start):
        if nb in blocked or (len(out[0]) > 1 and nb == out[0][1]):
            continue
        try:
            tail = astar(fgrid, nb, goal, blocked=blocked | {start})
        except NoPathError:
            continue
        if len(tail) <= len(out[0]) + 2:
            out.append([start] + tail)
    return out


def _corners(path: Sequence[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    """The cells of ``path`` (ends excluded) where it turns: waypoints that pin the route it was judged on."""
    out = []
    for k in range(1, len(path) - 1):
        (r0, c0), (r1, c1), (r2, c2) = path[k - 1], path[k], path[k + 1]
        if (r1 - r0, c1 - c0) != (r2 - r1, c2 - c1):
            out.append((int(r1), int(c1)))
    return tuple(out)


def _repairs(ev: Recontamination | None, final: np.ndarray, lines: Sequence[SyncLine], fpos: np.ndarray,
             component: np.ndarray, radius: int, rnd: int, fgrid: GridMap, sensor,
             c_at: dict[int, np.ndarray] | None = None, leftovers: bool = True) -> list[list[SyncLine]]:
    """Candidate repairs (each a list of stop sets to add) that should close the breach of ``ev``."""
    ordered = sorted(lines, key=lambda s: s.order)
    n = fpos.shape[1]
    out: list[SyncLine] = []
    synced_rows = {sl.line for sl in lines if sl.kind == "line"}
    if ev is None:  # nothing recontaminated, yet cells are left
        return _leftover_lines(final, component, fpos, radius, rnd)
    t = ev.step
    taus = _release_times(fpos, ordered)
    a = max((j for j, tau in enumerate(taus) if tau is not None and tau <= t - 1), default=-1)
    b = a + 1
    if b >= len(ordered):
        return out
    lo = ordered[a].line if a >= 0 else -1
    hi = ordered[b].line
    # 1. a new line between the two the team was travelling between
    between = [k for k in range(lo + 1, hi) if k not in synced_rows and component[k].any()]
    if between:
        rows = ev.breach[:, 0] if len(ev.breach) else ev.cells[:, 0]
        mid = float(np.median(rows))
        for k in sorted(between, key=lambda k: (abs(k - mid), k))[:2]:
            pos = line_positions(component[k], radius, _lateral_at(fpos, k, t), line=k)
            out.append([SyncLine.on_row(k, pos.cols, pos.sync, rnd)])
    if a < 0:
        return out
    # 2. a handover: the robots leave the line behind one at a time, in an order that keeps the cut
    pa, pb = ordered[a], ordered[b]
    movers = [i for i in range(n) if pa.cells[i] != pb.cells[i] and pa.sync[i] and pb.sync[i]]
    if movers and taus[a] is not None:
        c_start = (c_at or {}).get(taus[a])
        if c_start is None:
            c_start = simulate(fgrid, sensor, fpos[: taus[a] + 1], max_events=0).final
        stages = _handover(fgrid, sensor, c_start, pa, pb, movers, rnd)
        if stages:
            out.append(stages)
    return out + (_leftover_lines(final, component, fpos, radius, rnd) if leftovers else [])


def _behind_events(cont: Contamination, fpos: np.ndarray, formed: int) -> list[Recontamination]:
    """Recontaminations after the line formed that reach cells behind it (see :func:`_harmful_event`)."""
    out = []
    for ev in cont.events:
        if ev.step <= formed:
            continue
        t = min(ev.step, len(fpos) - 1)
        rear = int(min(fpos[t - 1, :, 0].min(), fpos[t, :, 0].min()))
        if (ev.cells[:, 0] < rear).any():
            out.append(ev)
    return out


def _contamination_at(fgrid: GridMap, sensor, fpos: np.ndarray, steps: set[int]) -> dict[int, np.ndarray]:
    """``C_t`` (frame-shaped) at each of ``steps``, in one pass of the contamination rule."""
    out: dict[int, np.ndarray] = {}
    if not steps:
        return out
    last = max(steps)
    for t, c, _ in iter_contamination(fgrid, sensor, fpos[: last + 1]):
        if t in steps:
            out[t] = c.copy()
    return out


def _batch_repairs(events: list[Recontamination], cont: Contamination, lines: Sequence[SyncLine],
                   fpos: np.ndarray, component: np.ndarray, radius: int, rnd: int, fgrid: GridMap, sensor,
                   limit: int) -> list[SyncLine]:
    """One repair for each of up to ``limit`` transitions between stop sets with a breach behind the line."""
    ordered = sorted(lines, key=lambda s: s.order)
    taus = _release_times(fpos, ordered)
    firsts: dict[int, Recontamination] = {}
    for ev in events:
        a = max((j for j, tau in enumerate(taus) if tau is not None and tau <= ev.step - 1), default=-1)
        if a not in firsts:
            firsts[a] = ev
        if len(firsts) >= limit:
            break
    c_at = _contamination_at(fgrid, sensor, fpos, {taus[a] for a in firsts if a >= 0 and taus[a] is not None})
    for a, ev in firsts.items():  # judge each transition as if the line behind it had held
        if a >= 0 and taus[a] in c_at:
            rear = min(r for r, _ in ordered[a].cells)
            c_at[taus[a]][:rear] = False
    out: list[SyncLine] = []
    for ev in firsts.values():
        cands = _repairs(ev, cont.final, lines, fpos, component, radius, rnd, fgrid, sensor, c_at, leftovers=False)
        if cands:
            out.extend(cands[0])
    return out


def _leftover_lines(final: np.ndarray, component: np.ndarray, fpos: np.ndarray, radius: int,
                    rnd: int) -> list[list[SyncLine]]:
    """Partial lines through cells left contaminated: only the robots of zones holding such cells stop.

    The rest of the team keeps its plan, so a pocket no line reached (the end of a corridor seen
    around a corner, a nook behind an obstacle) is visited without parking the whole team across it.
    """
    out: list[list[SyncLine]] = []
    rows = sorted(set(np.nonzero(final & component)[0].tolist()))
    for k in rows[:2]:
        pos = line_positions(component[k], radius, _lateral_at(fpos, k, None), line=k)
        left = np.flatnonzero(final[k] & component[k])
        keep = []
        for c, s_ in zip(pos.cols, pos.sync):
            zone = next((z for z in pos.zones if z.start <= c <= z.end), None)
            keep.append(bool(s_ and zone is not None and ((left >= zone.start) & (left <= zone.end)).any()))
        if any(keep):
            out.append([SyncLine(k, tuple((k, int(c)) for c in pos.cols), tuple(keep), rnd, key=k + 0.25,
                                 kind="partial")])
    return out


# -- the pipeline ------------------------------------------------------------------------------------

def heuristic_sweep(instance: Instance, *, robots: int | None = None, direction: str | None = None,
                    max_rounds: int | None = None, spacing: int | None = None, lines_at: str = "zones",
                    time_limit: float | None = None, batch: int = 1, progress: Progress | None = None) -> Plan:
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
    lines_at : str
        Where else the first plan syncs: ``zones`` (wherever a zone's ends move, the default) or
        ``needs`` (only where the zones' needs change: fewer lines, faster on large maps).
    time_limit : float, optional
        Seconds after which no further repair round starts (default: no limit); the plan then
        comes back as it is, checked, with ``meta["stopped"] = "time"``.
    batch : int
        With ``batch > 1`` a round first tries to repair the first breach of up to this many
        transitions at once, each judged as if the line behind it had held (kept when the first breach
        comes later or fewer cells are left); else, and by default, one breach per round.  Batches
        save rounds on some maps and lose on others (measured: random-32-32-10 secure in 2 rounds
        instead of 9, random-32-32-20 no longer secure).
    progress : callable, optional
        ``progress(stage, done, total)``.

    Returns
    -------
    Plan
        Kind ``sweep``, method ``heuristic``; ``plan.report`` is the checker's report (``valid`` is
        True only when the sweep is secure and conflict-free); ``plan.sync`` the sync points and
        waypoints as ``{"kind": "sync" | "waypoint", "line": k, "cells": [[r, c], ...], "round": j}``
        (``line`` counted in the sweep frame, like the checker's ``lines``; ``"stage": True`` on a
        handover's stages); ``plan.meta`` holds ``direction``, ``robots``, ``min_robots``,
        ``rounds`` (per repair round: ``kind``, ``line``, ``step`` of the breach, ``sync_points``,
        ``recontaminations_left``, ``contaminated_end``, ``secure``), ``stopped`` (``secure``,
        ``rounds``, ``time`` or ``no repair left``), ``dropped_lines``, ``unreachable_cells`` and
        ``timings`` (seconds).

    Examples
    --------
    >>> import numpy as np
    >>> from sweepopt import GridMap, Instance, Sensor
    >>> corridor = GridMap(np.zeros((8, 3), bool))
    >>> plan = heuristic_sweep(Instance(grid=corridor, sensor=Sensor(1)))
    >>> plan.n_robots, plan.report["valid"], plan.report["mission_time"]
    (1, True, 7)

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
    if lines_at not in LINES_AT:
        raise UnknownOptionError(f"unknown lines_at {lines_at!r}; valid: {', '.join(LINES_AT)}")
    if isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1:
        raise InstanceError(f"batch must be a whole number >= 1, got {batch!r}")
    if time_limit is not None and not time_limit > 0:
        raise InstanceError(f"time_limit must be > 0 seconds, got {time_limit!r}")
    frame = Frame(direction, grid.shape)
    fgrid = frame.grid(grid)
    starts = None if instance.starts is None else [frame.to_frame_cell(c) for c in instance.starts]
    goals = None if instance.goals is None else [frame.to_frame_cell(c) for c in instance.goals]
    setup: SweepSetup = make_setup(fgrid, n, starts, goals)
    lines = initial_lines(setup.component, radius, setup.starts, spacing, goals_hint=setup.goals,
                          lines_at=lines_at)
    final_goals = goals  # given goals are visited after the last line; else the robots end on it
    timings = {"setup": time.perf_counter() - t0, "plan": 0.0, "check": 0.0}

    # path planning stops in time for the checker to judge the plan it has (about a tenth of the limit)
    stop_at = None if time_limit is None else t0 + 0.9 * time_limit

    def deadline() -> bool:
        return stop_at is not None and time.perf_counter() > stop_at

    def build(lines_now: list[SyncLine], partial=None) -> tuple[Plan, dict, np.ndarray]:
        t1 = time.perf_counter()
        routes = _routes(lines_now, final_goals, n, setup.component)
        try:
            fpaths = partial if partial is not None else _plan_paths(fgrid, setup.starts, routes, progress, deadline)
        except TimeUp:
            timings["plan"] += time.perf_counter() - t1  # the time the paths so far took
            raise
        t2 = time.perf_counter()
        paths = tuple(frame.to_map_cells(np.asarray(p, dtype=np.int64)) for p in fpaths)
        plan = Plan(kind="sweep", paths=paths, sensor=sensor, map_shape=grid.shape, map_source=grid.source,
                    method="heuristic", sync=tuple(_sync_records(lines_now, routes, frame)),
                    meta={"direction": direction})
        report = check(plan, grid).to_dict()
        timings["plan"] += t2 - t1
        timings["check"] += time.perf_counter() - t2
        return plan, report, _frame_positions(fpaths)

    dropped: list[int] = []
    stopped = None
    fallbacks = [lines_at] + [x for x in LINES_AT if x != lines_at]
    for which, policy in enumerate(fallbacks):
        if which:  # the first policy's lines could not be routed: start again with the other one
            lines = initial_lines(setup.component, radius, setup.starts, spacing, goals_hint=setup.goals,
                                  lines_at=policy)
            dropped = []
        try:
            for _attempt in range(MAX_DROPPED + 1):
                try:
                    plan, report, fpos = build(lines)
                    break
                except TimeUp as e:  # out of time before a whole plan: the paths so far, checked
                    plan, report, fpos = build(lines, partial=e.paths)
                    stopped = "time"
                    break
                except NoPathError as e:
                    # a sync line that parks robots across another's only way: drop it and plan again
                    k = _failed_sync(e, lines)
                    if k is None or _attempt == MAX_DROPPED:
                        raise
                    dropped.append(sorted(lines, key=lambda x: x.order)[k].line)
                    lines = [x for j, x in enumerate(sorted(lines, key=lambda x: x.order)) if j != k]
            lines_at = policy
            break
        except NoPathError:
            if which == len(fallbacks) - 1:
                raise
    history: list[dict] = []
    tried: set[tuple] = set()
    rnd = 0
    while stopped is None and not report["secure"] and rnd < rounds_max:
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            stopped = "time"
            break
        progress("sweep repair", rnd, rounds_max)
        t1 = time.perf_counter()
        cont = simulate(fgrid, sensor, fpos, max_events=MAX_EVENTS)
        taus = _release_times(fpos, sorted(lines, key=lambda x: x.order))
        ev = _harmful_event(cont, fpos, formed=taus[0] or 0)
        timings["check"] += time.perf_counter() - t1
        behind = _behind_events(cont, fpos, taus[0] or 0)
        if batch > 1 and len(behind) > 1:
            many = _batch_repairs(behind, cont, lines, fpos, setup.component, radius, rnd + 1, fgrid, sensor, batch)
            key = tuple((x.order, x.cells) for x in many)
            if len({x.order for x in many}) == len(many) and key not in tried and len(many) > 1:
                tried.add(key)
                try:
                    b_plan, b_report, b_fpos = build(lines + many)
                except TimeUp:  # out of time: the plan so far stands
                    stopped = "time"
                    break
                except (NoPathError, InstanceError):
                    b_report = None
                b_first = None
                if b_report is not None and not b_report["secure"]:
                    b_cont = simulate(fgrid, sensor, b_fpos, max_events=MAX_EVENTS)
                    b_taus = _release_times(b_fpos, sorted(lines + many, key=lambda x: x.order))
                    b_behind = _behind_events(b_cont, b_fpos, b_taus[0] or 0)
                    b_first = b_behind[0].step if b_behind else None
                if b_report is not None and (b_report["secure"] or b_first is None or b_first > behind[0].step
                                             or b_report["contaminated_end"] < report["contaminated_end"]):
                    rnd += 1
                    plan, report, fpos = b_plan, b_report, b_fpos
                    lines = lines + many
                    history.append({
                        "round": rnd, "kind": "batch", "line": min(x.line for x in many),
                        frame.axis: frame.map_line(min(x.line for x in many)),
                        "step": int(behind[0].step), "stages": len(many),
                        "sync_points": int(sum(sum(x.sync) for x in many)), "waypoints": 0,
                        "recontaminations_left": report.get("recontaminations"),
                        "contaminated_end": report.get("contaminated_end"), "secure": bool(report["secure"]),
                    })
                    continue
        cands = [c for c in _repairs(ev, cont.final, lines, fpos, setup.component, radius, rnd + 1, fgrid, sensor)
                 if tuple((x.order, x.cells) for x in c) not in tried]
        if not cands:
            break
        rnd += 1
        accepted = None
        for cand in cands[:3]:
            tried.add(tuple((x.order, x.cells) for x in cand))
            try:
                attempt = build(lines + cand)
            except TimeUp:  # out of time: the plan so far stands
                stopped = "time"
                break
            except (NoPathError, InstanceError):  # cannot be routed (or clashes): try the next repair
                continue
            accepted = (cand, attempt)
            break
        if stopped is not None:
            break
        if accepted is None:
            history.append({"round": rnd, "kind": None, "line": None, "sync_points": 0, "waypoints": 0,
                            "recontaminations_left": report.get("recontaminations"),
                            "contaminated_end": report.get("contaminated_end"), "secure": False,
                            "note": "no repair could be routed"})
            continue
        cand, (plan, report, fpos) = accepted
        lines = lines + cand
        history.append({
            "round": rnd,
            "kind": cand[0].kind if len(cand) == 1 else "handover",
            "line": cand[0].line,
            frame.axis: frame.map_line(cand[0].line),
            "step": None if ev is None else int(ev.step),
            "stages": len(cand),
            "sync_points": int(sum(sum(x.sync) for x in cand)),
            "waypoints": 0,
            "recontaminations_left": report.get("recontaminations"),
            "contaminated_end": report.get("contaminated_end"),
            "secure": bool(report["secure"]),
        })
    progress("sweep repair", rounds_max, rounds_max)
    timings["total"] = time.perf_counter() - t0
    meta = {
        "direction": direction,
        "robots": n,
        "min_robots": bound.count,
        "min_robots_line": {"axis": bound.axis, "index": bound.line},
        "spacing": spacing,
        "lines_at": lines_at,
        "batch": int(batch),
        "sync_lines": len(lines),
        "rounds": history,
        "dropped_lines": dropped,
        "stopped": stopped if stopped else ("secure" if report["secure"] else
                                            "rounds" if rnd >= rounds_max else "no repair left"),
        "unreachable_cells": setup.unreachable,
        "timings": {k: round(v, 4) for k, v in timings.items()},
    }
    return Plan(kind="sweep", paths=plan.paths, sensor=sensor, map_shape=grid.shape, map_source=grid.source,
                method="heuristic", sync=plan.sync, meta=meta, report=report)
