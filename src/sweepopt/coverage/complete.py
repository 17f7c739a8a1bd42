"""Complete coverage (variant ``"complete"``): the free cells that no route senses get sensed.

After a method has built its routes (with the improved decomposition), three steps:

1. **Missed cells.** The free cells that the routes do not sense (the checker's footprint model), less
   those that no cell a robot can reach senses (:func:`~sweepopt.check.coverage.visible_cells`): those
   are named in ``meta["complete"]["unseeable"]``, never an exception.
2. **Viewpoints.** The fewest free cells whose occlusion-aware footprints together hold every missed
   cell (and, as a second cover, the cells nearest the routes: see :data:`OBJECTIVES`; the plan keeps
   the cover whose insertion gives the shorter makespan): a set-cover MILP (:func:`viewpoint_model`, HiGHS; the greedy cover is kept if it is no worse), ties
   broken towards cells near the routes.  A run that ends without a solution falls back to the greedy
   cover, and the result says so.
3. **Insertion.** :func:`~sweepopt.coverage.insertion.insert_viewpoints` puts each viewpoint into a
   robot's route where it raises the makespan least, then moves viewpoints off the longest route
   while that shortens it (distances from BFS, detours by A*).
4. **Re-tour.** Each patrol cycle that robots share without travel is replaced by a shorter closed walk
   that senses every cell only it sensed, if one is found (:func:`~sweepopt.coverage.retour.retour`:
   its keypoints re-ordered, the shadows repaired, the extra keypoints dropped), and cut again.  The
   out-and-back detours of step 3 become part of a tour built with the shadows in view.

The model is documented in ``models/coverage-complete.md``.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..check.coverage import visible_cells
from ..errors import InstanceError
from ..grid import GridMap
from ..instance import Instance
from ..paths.astar import grid_graph
from ..plan import Plan
from ..sensor import Sensor, footprints
from ..solve import LinearModel, SolveResult, solve
from .insertion import _patrol_robots, _travel_length, insert_viewpoints
from .retour import RETOUR_MAX_POINTS, retour
from .split import equal_cuts, open_part_cells, open_parts, parts_of

__all__ = ["complete_plan", "retoured", "missed_cells", "viewpoint_model", "choose_viewpoints", "greedy_cover",
           "COMPLETE_TIME", "OBJECTIVES"]

COMPLETE_TIME = 25.0
"""At most this many seconds for the set cover (and as much again for the local moves)."""


def missed_cells(grid: GridMap, sensor: Sensor, paths) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of the free cells the paths miss that some reachable cell senses, and of the
    free cells that nothing a robot can reach senses (``unseeable``)."""
    cells = np.concatenate([np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in paths])
    sensed = footprints(grid, sensor).mask(cells).ravel()
    visible = visible_cells(grid, sensor, cells).ravel()
    free = grid.free.ravel()
    return np.flatnonzero(free & visible & ~sensed), np.flatnonzero(free & ~visible)


def _reach(grid: GridMap, paths) -> np.ndarray:
    from scipy import ndimage

    lab, _ = ndimage.label(grid.free)
    cells = np.concatenate([np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in paths])
    regions = np.unique(lab[cells[:, 0], cells[:, 1]])
    return np.isin(lab, regions[regions > 0]).ravel()


def _cover_matrix(grid: GridMap, sensor: Sensor, missed: np.ndarray, reach: np.ndarray):
    """``(A, candidates)``: ``A[i, j] = 1`` when candidate cell ``candidates[j]`` (flat) senses missed
    cell ``missed[i]``.  The footprint relation is symmetric, so the cells that sense ``q`` are the
    footprint of ``q``; only cells a robot can reach are candidates."""
    w = grid.width
    pos = np.column_stack(np.divmod(missed, w))
    owner, target = footprints(grid, sensor).pairs(pos)
    keep = reach[target]
    owner, target = owner[keep], target[keep]
    candidates, col = np.unique(target, return_inverse=True)
    A = sp.csr_matrix((np.ones(len(owner)), (owner, col)), shape=(len(missed), len(candidates)))
    return A, candidates


def greedy_cover(A: sp.csr_matrix, cost: np.ndarray) -> np.ndarray:
    """Column indices of a greedy set cover: repeatedly the column that covers the most uncovered rows
    (ties: the cheaper).  Every row must have a column."""
    Ar = A.tocsr().astype(np.int64)
    A = Ar.tocsc()
    uncovered = np.ones(A.shape[0], dtype=np.int64)
    chosen = []
    gain = np.asarray(Ar.T @ uncovered).ravel()
    while uncovered.any():
        score = gain - cost / (cost.max() + 1.0)  # most rows first, then the cheaper column
        j = int(np.argmax(score))
        chosen.append(j)
        rows = A.indices[A.indptr[j]:A.indptr[j + 1]]
        newly = rows[uncovered[rows] > 0]
        uncovered[newly] = 0
        # columns that covered the newly covered rows lose one each
        lost = np.asarray(Ar[newly].sum(axis=0)).ravel() if len(newly) else 0
        gain = gain - lost
    return np.asarray(chosen, dtype=np.int64)


def viewpoint_model(A: sp.csr_matrix, cost: np.ndarray, names: list | None = None) -> tuple[LinearModel, np.ndarray]:
    """Set cover: minimise ``sum_j cost_j x_j`` s.t. every row has a chosen column, ``x`` binary."""
    m = LinearModel("complete_viewpoints")
    keys = names if names is not None else range(A.shape[1])
    x = m.add_vars("x", keys, lb=0, ub=1, integer=True, cost=cost)
    coo = A.tocoo()
    m.add_rows_coo(coo.row, x[coo.col], coo.data, lb=np.ones(A.shape[0]), ub=np.full(A.shape[0], np.inf),
                   prefix="see")
    return m, x


OBJECTIVES = ("fewest", "nearest")
"""Set-cover objectives: the fewest viewpoints (ties: nearest the routes), or the least total distance
from the routes (each viewpoint costs its distance, a detour of about twice that)."""


def choose_viewpoints(grid: GridMap, sensor: Sensor, paths, missed: np.ndarray, *, time_limit: float,
                      gap: float, objective: str = "fewest") -> tuple[np.ndarray, SolveResult | None, dict]:
    """Viewpoint cells (flat indices) that together sense every ``missed`` cell, the set cover's
    :class:`SolveResult` (``None`` when nothing is missed) and figures (candidates, greedy count, how
    the answer was found)."""
    if objective not in OBJECTIVES:
        raise InstanceError(f"unknown viewpoint objective {objective!r}; valid: {', '.join(OBJECTIVES)}")
    if len(missed) == 0:
        return np.zeros(0, np.int64), None, {"candidates": 0, "greedy": 0, "chosen_by": "none needed",
                                             "objective": objective}
    reach = _reach(grid, paths)
    A, cand = _cover_matrix(grid, sensor, missed, reach)
    # tie-break: a cell near the routes costs less; the whole tie-break stays below one viewpoint
    cells = np.concatenate([np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in paths])
    src = np.unique(cells[:, 0] * grid.width + cells[:, 1])
    d = dijkstra(grid_graph(grid), unweighted=True, directed=False, indices=src, min_only=True)[cand]
    d = np.where(np.isfinite(d), d, 0.0)
    if objective == "fewest":
        cost = 1.0 + 0.5 * d / (len(missed) * (d.max() + 1.0))
    else:
        cost = np.maximum(d, 1.0)
    greedy = greedy_cover(A, cost)
    info = {"objective": objective, "candidates": int(len(cand)), "greedy": int(len(greedy)),
            "rows": int(A.shape[0])}
    names = [tuple(int(v) for v in divmod(int(c), grid.width)) for c in cand]
    model, x = viewpoint_model(A, cost, names)
    # no warm start: with highspy 1.16 a MIP start on this model came back with the start's column
    # values and an objective one viewpoint below the proven optimum; the greedy cover is compared below
    res = solve(model, time_limit=time_limit, gap=gap)
    chosen = None
    if res.has_solution and res.values is not None:
        pick = np.flatnonzero(res.values[x] > 0.5)
        if np.all(np.asarray(A[:, pick].sum(axis=1)).ravel() >= 1):
            chosen = pick
    if chosen is None or cost[chosen].sum() > cost[greedy].sum():
        info["chosen_by"] = "greedy (the set cover gave no better cover)"
        chosen = greedy
    else:
        info["chosen_by"] = "set cover MILP"
    res = replace(res, values=None)
    return cand[chosen], res, info


def complete_plan(plan: Plan, instance: Instance, *, time_limit: float | None = None) -> Plan:
    """``plan`` with viewpoints inserted so that every visible free cell is sensed (see the module).

    ``meta["complete"]`` gains the figures: cells missed before, viewpoints (``[row, col]``, in the
    order chosen), which robot visits each, the set cover's result, the makespan before and after,
    the cells nothing can see, and the re-tour's figures per shared cycle (``retour``; after a new walk
    the viewpoints listed are those of step 2 that it still passes).  ``meta["variant"]`` becomes
    ``"complete"``.
    """
    t0 = time.perf_counter()
    grid, sensor = instance.grid, instance.sensor
    budget = min(COMPLETE_TIME, instance.time_limit if time_limit is None else time_limit)
    missed, unseeable = missed_cells(grid, sensor, plan.paths)
    before = max(len(p) for p in plan.paths) - 1
    tried, best, seen = [], None, set()
    for objective in OBJECTIVES if len(missed) else OBJECTIVES[:1]:
        t = time.perf_counter()
        paths, patrol, vps, robot_of, rounds = plan.paths, plan.meta.get("patrol"), [], [], []
        todo, obj = missed, objective
        while len(todo) and len(rounds) < 3:
            v, res, info = choose_viewpoints(grid, sensor, paths, todo, time_limit=max(budget / 4, 0.1),
                                             gap=instance.gap, objective=obj)
            if not rounds:
                key = tuple(sorted(int(x) for x in v))
                if key in seen:  # the same viewpoints as an earlier cover: the same plan
                    break
                seen.add(key)
            out = insert_viewpoints(grid, paths, patrol, v, starts=instance.starts,
                                    idle=plan.meta.get("idle_robots", ()), time_limit=max(budget / 4, 0.1),
                                    sensor=sensor)
            keep = np.asarray(out["robot_of"], dtype=np.int64) >= 0
            vps.extend(int(x) for x in v[keep])
            robot_of.extend(int(r) for r in np.asarray(out["robot_of"], dtype=np.int64)[keep])
            paths, patrol = out["paths"], out["patrol"]
            rounds.append({**info, "viewpoints": int(keep.sum()), "missed": int(len(todo)),
                           "set_cover": None if res is None else res.to_dict(), "insertion": out["info"]})
            todo, _ = missed_cells(grid, sensor, paths)
            obj = "fewest"  # a safety net: each round senses every cell it was given
        if not rounds and len(todo):
            tried.append({"objective": objective, "same_as_earlier": True, "seconds": time.perf_counter() - t})
            continue
        after = max(len(p) for p in paths) - 1
        row = {"objective": objective, "viewpoints": len(vps), "makespan": after, "left": int(len(todo)),
               "rounds": rounds, "seconds": time.perf_counter() - t}
        tried.append(row)
        if best is None or (len(todo), after, len(vps)) < (best[3]["left"], best[0], len(best[1])):
            best = (after, np.asarray(vps, dtype=np.int64),
                    {"paths": paths, "patrol": patrol, "robot_of": robot_of}, row)
    after, vps, out, row = best
    left = budget - (time.perf_counter() - t0)
    if len(missed) and out["patrol"] is not None and instance.starts is None:
        out, retoured = _retour_cycles(grid, sensor, out, plan.meta.get("idle_robots", ()),
                                       time_limit=max(min(left, budget / 2), 0.5), seed=instance.seed or 0)
        after = max(len(p) for p in out["paths"]) - 1
    else:
        retoured = []
    w = grid.width
    # who visits each viewpoint, on the final paths (a later round may cut a shared tour again)
    on_path: dict[int, int] = {}
    for r in range(len(out["paths"]) - 1, -1, -1):
        p = np.asarray(out["paths"][r])
        on_path.update((int(c), r) for c in p[:, 0] * w + p[:, 1])
    out["robot_of"] = [on_path.get(int(v), -1) for v in vps]
    if any(map(_walk_changed, retoured)):  # a new walk, or parts that leave stretches out: the viewpoints they pass
        vps = np.asarray([v for v, r in zip(vps, out["robot_of"]) if r >= 0], dtype=np.int64)
        out["robot_of"] = [r for r in out["robot_of"] if r >= 0]
    figures = {
        "missed": int(len(missed)),
        "viewpoints": [list(divmod(int(v), w)) for v in vps],
        "robot_of_viewpoint": out["robot_of"],
        "objective": row["objective"],
        "set_cover": row["rounds"][0]["set_cover"] if row["rounds"] else None,
        "left": row["left"],
        "covers": tried,
        "makespan_before": before,
        "makespan_after": after,
        "retour": retoured,
        "unseeable": [list(divmod(int(v), w)) for v in unseeable],
    }
    meta = dict(plan.meta)
    if out["patrol"] is not None:
        meta["patrol"] = out["patrol"]
    else:
        meta.pop("patrol", None)
    timings = dict(meta.get("timings", {}))
    timings["complete"] = time.perf_counter() - t0
    meta.update(timings=timings, variant="complete", complete=figures)
    return replace(plan, paths=tuple(out["paths"]), meta=meta, report=None)


def retoured(f: dict) -> bool:
    """Whether a cycle's figures (:func:`_retour_cycles`, ``meta["complete"]["retour"]``) say it was
    re-toured: its walk is no longer the circumnavigation of its tree."""
    return "moves_after" in f and "kept" not in f


def _walk_changed(f: dict) -> bool:
    """Whether a cycle's figures (:func:`_retour_cycles`) say its robots walk something new: a
    re-toured walk, or parts that leave stretches out."""
    return retoured(f) or bool(f.get("open_parts"))


OPEN_SECONDS = 3.0
"""Seconds the open parts of one walk may take (:func:`~sweepopt.coverage.split.open_parts`), besides
the re-tour's time, and at most a quarter of it (the re-tour has half the complete variant's budget,
so the plan stays within it): a walk of 9000 cells took about 2 s (lak303d, ost003d at R = 3)."""


def _open(fp, walk: np.ndarray, n: int, others: np.ndarray, seconds: float
          ) -> tuple[np.ndarray, list[np.ndarray]] | None:
    """Starts and cells of ``n`` parts of ``walk`` with the stretches that only pass cells sensed
    elsewhere left out (:func:`~sweepopt.coverage.split.open_parts`), or None; ``others``: the sensing
    counts of every other robot's path (flat)."""
    pos, tgt = fp.pairs(walk)
    sensed = np.split(tgt[np.argsort(pos, kind="stable")], np.cumsum(np.bincount(pos, minlength=len(walk)))[:-1])
    counts = others + np.bincount(tgt, minlength=len(others))
    got = open_parts(walk, n, sensed, counts, deadline=time.perf_counter() + seconds)
    return None if got is None else (got[0], open_part_cells(walk, *got))


def _retour_cycles(grid: GridMap, sensor: Sensor, out: dict, idle, *, time_limit: float, seed: int
                   ) -> tuple[dict, list[dict]]:
    """``out`` with each patrol cycle that robots share without travel replaced by a shorter walk that
    senses every free cell no other robot senses (:func:`~sweepopt.coverage.retour.retour`), cut again
    into near-equal parts, or into parts that leave out the stretches whose cells other stretches
    sense (:func:`~sweepopt.coverage.split.open_parts`, of the new walk or the old one), whichever has
    the shorter longest part; and per cycle the figures.  A cycle is kept as it was when neither
    shortens its longest part."""
    paths = [np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in out["paths"]]
    patrol = out["patrol"]
    cycles = [np.asarray(c, dtype=np.int64).reshape(-1, 2) for c in patrol.get("cycles", [])]
    on = _patrol_robots(patrol, len(paths), idle)
    fp = footprints(grid, sensor)
    figures, t_end = [], time.perf_counter() + time_limit
    total = fp.counts(np.concatenate(paths)).ravel()  # every robot's sensing, with repetition
    for ci, cyc in enumerate(cycles):
        mine = sorted((r for r, (c, _) in on.items() if c == ci), key=lambda r: on[r][1])
        if not mine or any(_travel_length(paths[r], cyc, on[r][1]) != 0 for r in mine) \
                or sum(len(paths[r]) for r in mine) != len(cyc) or len(cyc) < 4:
            continue
        if len(cyc) > RETOUR_MAX_POINTS * (2 * sensor.range + 1):  # too many keypoints, for sure
            figures.append({"cycle": ci, "moves_before": int(len(cyc)), "skipped": "too long"})
            continue
        own = fp.counts(cyc).ravel()
        need = (own > 0) & (total == own)  # the cells only this cycle senses
        left = t_end - time.perf_counter()
        if left <= 0.05:
            break
        new, info = retour(grid, sensor, cyc, np.flatnonzero(need), time_limit=left / (len(cycles) - ci), seed=seed)
        info["cycle"] = ci
        figures.append(info)
        # the ways to cut: the new walk in equal parts, then either walk in open parts (ties: the earlier)
        tries = []
        if new is not None:
            cuts = equal_cuts(grid, new, len(mine))
            tries.append((new, cuts, parts_of(new, cuts)))
        if not grid.weighted:
            for walk in ([] if new is None else [new]) + [cyc]:
                opened = _open(fp, walk, len(mine), total - own, min(OPEN_SECONDS, 0.25 * time_limit))
                if opened is not None:
                    tries.append((walk, *opened))
        best = min(tries, key=lambda x: max(len(p) for p in x[2]), default=None)
        if best is None or max(len(p) for p in best[2]) >= max(len(paths[r]) for r in mine):
            if new is not None:
                info["kept"] = "old (no shorter part)"
            continue
        walk, cuts, parts = best
        if walk is not new and new is not None:
            info["kept"] = "old walk, in open parts"
        walked = int(sum(len(p) for p in parts))
        info.update(open_parts=walked < len(walk), walk=int(len(walk)), walked=walked)  # cells of the cycle, of its parts
        for r, part, c in zip(mine, parts, cuts):
            paths[r] = part
            on[r] = (ci, int(c))
        cycles[ci] = walk
        # a later cycle must see what this one no longer does
        total += fp.counts(np.concatenate(parts)).ravel() - own
    if not any(map(_walk_changed, figures)):
        return out, figures
    robots = [[int(on[r][0]), int(on[r][1])] for r in on]
    patrol = {**patrol, "cycles": [c.tolist() for c in cycles], "robots": robots}
    return {**out, "paths": paths, "patrol": patrol}, figures
