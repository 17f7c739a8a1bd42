"""The coverage checker: legality, conflicts, coverage, makespan, turns, redundancy, revisits, bound.

Definitions (DESIGN.md, "Exact semantics"):

* covered set: the union of the footprints over all robots and all steps; ``coverage`` is its share
  of the free cells;
* ``makespan``: steps until the last robot finishes (the longest path's last step index);
* ``lower_bound``: a bound in steps that holds for *any* plan that covers everything: a footprint holds
  at most ``K`` cells and one move brings at most ``m`` new cells into it (``K = (2R+1)**2``, ``m = 2R+1``
  for the square; counted from the offsets for the disc), so ``N (K + m T) >= F`` free cells and
  ``T >= ceil((F - N K) / (N m))``; ``ratio_to_bound`` is the makespan over it;
* ``stc_bound``: ``s * (ceil(M / N) - 1)`` steps with ``M`` the sub-cells of side ``s = 2R + 1`` (tiled
  from (0, 0)) that hold free space: a plan that visits every sub-cell centre (the STC model) has some
  robot visit ``ceil(M / N)`` centres, ``s`` steps apart;
* visible cells: the free cells that some free cell a robot can reach senses (a robot's 4-connected
  region of free space, and whatever its sensor sees beyond it); ``coverage_visible`` is the covered
  share of them, ``unseeable`` lists the free cells outside them (no route can sense those), and
  ``complete_visible`` says that every visible cell is covered; ``regions`` counts the 4-connected
  regions of free space and ``regions_reached`` those some robot stands in, idle or not (a plan that
  leaves regions without a robot, by its region policy, says so here);
* ``worst_revisit``: with ``meta["patrol"]`` (closed cycles that the robots keep following), the
  longest time between two sensings of a covered cell, in steady state.
"""

from __future__ import annotations

import math

import numpy as np

from ..grid import GridMap
from ..plan import Plan
from scipy import ndimage

from ..sensor import footprint_offsets, footprints
from .moves import conflicts, move_counts, step_violations, turn_counts, weighted_lengths
from .report import Report

__all__ = ["check_coverage", "subcell_count", "revisit_intervals", "footprint_growth", "visible_cells"]


def subcell_count(grid: GridMap, side: int) -> int:
    """Number of ``side x side`` blocks (tiled from (0, 0)) holding at least one free cell."""
    h, w = grid.shape
    H, W = -(-h // side) * side, -(-w // side) * side
    free = np.zeros((H, W), dtype=bool)
    free[:h, :w] = grid.free
    return int(free.reshape(H // side, side, W // side, side).any(axis=(1, 3)).sum())


def footprint_growth(radius: int, shape: str, within: tuple[int, int] | None = None) -> tuple[int, int]:
    """Largest footprint size ``K`` and most new cells ``m`` that one move can add (open ground).

    ``within=(height, width)``: on such a map (a footprint never reaches past it, so a range far
    beyond the map is counted as the map).

    >>> footprint_growth(1, "square"), footprint_growth(50, "square", (3, 2))
    ((9, 3), (15, 5))
    """
    offs, _ = footprint_offsets(radius, shape, False, within)
    pts = {tuple(o) for o in offs.tolist()}
    m = max(len(pts - {(a + dr, b + dc) for a, b in pts}) for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)))
    return len(pts), max(m, 1)


def visible_cells(grid: GridMap, sensor, cells: np.ndarray) -> np.ndarray:
    """Boolean (H, W) mask of the free cells that a robot standing anywhere it can reach senses.

    ``cells`` (n, 2) are cells the robots occupy (their paths); a robot reaches the 4-connected
    region of free space it is in.  Every reached cell is visible (a robot senses its own cell);
    beyond the regions, the cells that the sensor sees from a reached cell within range are too.
    """
    lab, _ = ndimage.label(grid.free)
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    regions = np.unique(lab[cells[:, 0], cells[:, 1]])
    reach = np.isin(lab, regions[regions > 0])
    other = grid.free & ~reach
    if not other.any():
        return reach
    # only reached cells within range of another region can see into it
    r = sensor.range
    near = ndimage.binary_dilation(other, structure=np.ones((3, 3), bool), iterations=max(r, 1)) & reach
    return reach | footprints(grid, sensor).mask(np.argwhere(near))


def _cycle_ok(grid: GridMap, cycle: np.ndarray) -> bool:
    if len(cycle) == 0:
        return False
    closed = np.vstack([cycle, cycle[:1]])
    return not step_violations(grid, (closed,))


def revisit_intervals(grid: GridMap, plan: Plan, patrol: dict) -> tuple[int | None, np.ndarray | None]:
    """Worst steady-state revisit interval of the cells sensed while patrolling, and per-cell values.

    ``patrol = {"cycles": [[[r, c], ...], ...], "robots": [[cycle_index, offset], ...]}``: robot ``i``
    is at ``cycles[k][(offset + t) % len(cycles[k])]`` at patrol time ``t``.  With one shared cycle the
    answer is exact (one period); with several, the robots' joint period (lcm) is simulated when it is at
    most four times the longest cycle, else two longest periods are (a lower estimate).
    """
    cycles = [np.asarray(c, dtype=np.int64).reshape(-1, 2) for c in patrol.get("cycles", [])]
    assign = [(int(k), int(o)) for k, o in patrol.get("robots", [])]
    if not cycles or not assign or any(not _cycle_ok(grid, c) for c in cycles):
        return None, None
    fp = footprints(grid, plan.sensor)
    lengths = [len(cycles[k]) for k, _ in assign]
    lcm = math.lcm(*lengths)
    exact = lcm <= 4 * max(lengths)
    period = lcm if exact else 2 * max(lengths)
    hw = grid.height * grid.width
    cell_parts, time_parts = [], []
    sensed = {k: fp.pairs(cycles[k]) for k in {k for k, _ in assign}}
    for k, off in assign:
        owner, target = sensed[k]
        L = len(cycles[k])
        # cycle position j is visited at patrol times t = (j - off) mod L, + m L
        base = (owner - off) % L
        reps = period // L if exact else -(-period // L)
        for m in range(reps):
            t = base + m * L
            keep = t < period
            cell_parts.append(target[keep])
            time_parts.append(t[keep])
    cells = np.concatenate(cell_parts)
    times = np.concatenate(time_parts)
    order = np.lexsort((times, cells))
    cells, times = cells[order], times[order]
    keep = np.ones(len(cells), bool)
    keep[1:] = (cells[1:] != cells[:-1]) | (times[1:] != times[:-1])
    cells, times = cells[keep], times[keep]
    first = np.ones(len(cells), bool)
    first[1:] = cells[1:] != cells[:-1]
    gaps = np.zeros(len(cells), dtype=np.int64)
    gaps[1:] = times[1:] - times[:-1]
    gaps[first] = 0
    starts = np.flatnonzero(first)
    ends = np.append(starts[1:], len(cells)) - 1
    if exact:  # wrap-around gap
        gaps[starts] = times[starts] + period - times[ends]
    per_cell = np.full(hw, -1, dtype=np.int64)
    np.maximum.at(per_cell, cells, gaps)
    return int(per_cell.max()), per_cell.reshape(grid.shape)


def check_coverage(plan: Plan, grid: GridMap) -> Report:
    """Check a coverage plan; see the module docstring for the figures."""
    violations = step_violations(grid, plan.paths)
    legal = not violations
    metrics: dict = {}
    n = plan.n_robots
    if legal:
        pos = plan.positions()
        n_vertex, n_swap, conf = conflicts(pos, grid.width)
        violations += conf
        fp = footprints(grid, plan.sensor)
        all_cells = np.concatenate(plan.paths)
        counts = fp.counts(all_cells).ravel()
        covered = counts > 0
        free = grid.free.ravel()
        n_cov = int(covered.sum())
        uncovered = np.flatnonzero(free & ~covered)
        metrics.update(
            coverage=n_cov / grid.n_free,
            covered_cells=n_cov,
            free_cells=grid.n_free,
            uncovered=[list(divmod(int(k), grid.width)) for k in uncovered],
            redundancy=float(counts.sum() / max(n_cov, 1)),
            conflicts=n_vertex,
            swaps=n_swap,
        )
        visible = visible_cells(grid, plan.sensor, all_cells).ravel()
        n_vis = int(visible.sum())
        lab, n_regions = ndimage.label(grid.free)
        reached = np.unique(lab[all_cells[:, 0], all_cells[:, 1]])
        metrics.update(
            regions=int(n_regions),
            regions_reached=int((reached > 0).sum()),
            visible_cells=n_vis,
            coverage_visible=int((covered & visible).sum()) / max(n_vis, 1),
            unseeable=[list(divmod(int(k), grid.width)) for k in np.flatnonzero(free & ~visible)],
        )
    steps = [len(p) - 1 for p in plan.paths]
    makespan = max(steps)
    side = plan.sensor.side
    m_sub = subcell_count(grid, side)
    k_fp, m_new = footprint_growth(plan.sensor.range, plan.sensor.shape, grid.shape)
    bound = max(math.ceil((grid.n_free - n * k_fp) / (n * m_new)), 0)
    stc_bound = side * max(math.ceil(m_sub / n) - 1, 0)
    metrics.update(
        robots=n,
        makespan=makespan,
        steps=steps,
        moves=move_counts(plan.paths),
        turns=turn_counts(plan.paths),
        subcells=m_sub,
        lower_bound=bound,
        ratio_to_bound=makespan / bound if bound else None,
        stc_bound=stc_bound,
    )
    if grid.weighted:
        wl = weighted_lengths(grid, plan.paths)
        metrics.update(weighted_lengths=wl, weighted_makespan=max(wl))
    patrol = plan.meta.get("patrol") if isinstance(plan.meta, dict) else None
    if legal and patrol:
        worst, _ = revisit_intervals(grid, plan, patrol)
        metrics["worst_revisit"] = worst
    metrics["complete"] = bool(legal and metrics.get("coverage", 0) == 1.0)
    metrics["complete_visible"] = bool(legal and metrics.get("coverage_visible", 0) == 1.0)
    return Report(kind="coverage", valid=legal, metrics=metrics, violations=tuple(violations))


