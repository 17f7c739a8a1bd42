"""From tree covers to plans: roots from the instance, one closed tour per tree, the ``forest`` method."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Callable

import networkx as nx
import numpy as np
from scipy import ndimage

from ..errors import InfeasibleError, InstanceError, NoPathError
from ..instance import Instance
from ..paths.astar import astar, bfs_distances
from ..plan import Plan
from ..progress import Progress, no_progress
from .decompose import Decomposition, decompose
from .bounds import trivial_bound
from .local_search import forest_cover
from .stc import check_regions, kept_regions, tree_options
from .tour import circumnavigate, tour_cells
from .trees import TreeCover

__all__ = ["tree_setup", "roots_of", "cover_plan", "forest_method", "local_search_time", "separate_regions",
           "by_region", "JOINED_MAX"]


def tree_setup(instance: Instance, rooted: bool | None) -> tuple[Decomposition, list, dict[str, float]]:
    """What both tree methods start from: the decomposition (the instance's variant, preference and
    seed), the roots and the timings dict with the decomposition's time."""
    t = time.perf_counter()
    decomp = decompose(instance.grid, instance.sensor, instance.variant, instance.prefer, instance.seed)
    timings = {"decompose": time.perf_counter() - t}
    return decomp, roots_of(instance, decomp, rooted), timings


def kept_components(decomp: Decomposition, roots: list, regions: str | int) -> Decomposition:
    """The decomposition with only the components of its mega-cell graph that a region policy covers
    (they are the regions of the basic variant, whose mega-cells avoid obstacles).

    Unrooted: :func:`~sweepopt.coverage.stc.kept_regions` by vertex count.  Rooted (``"largest"`` or a
    count): the components a root lies in, as the heuristic keeps the regions the robots start in; a
    count smaller than those is refused, since a robot cannot leave the region it starts in.
    """
    if regions == "all":
        return decomp
    comps = list(nx.connected_components(decomp.graph))
    if roots[0] is None:
        chosen = kept_regions([len(c) for c in comps], len(roots), regions)
    else:
        chosen = [i for i, c in enumerate(comps) if any(r in c for r in roots)]
        if isinstance(regions, int) and regions < len(chosen):
            raise InstanceError(f"the robots start in {len(chosen)} separate regions of the mega-cell graph, and "
                                f"--regions {regions} would leave robots where nothing is covered: give "
                                f"--regions largest, or starts in fewer regions")
        if len(chosen) == len(comps):
            chosen = None
    if chosen is None:
        return decomp
    return replace(decomp, graph=decomp.graph.subgraph(set().union(*(comps[i] for i in chosen))).copy())


def roots_of(instance: Instance, decomp: Decomposition, rooted: bool | None) -> list:
    """Root mega-cell per robot (its start's), or ``[None] * k`` for the unrooted cover.

    ``rooted=None`` means rooted exactly when the instance gives start cells.
    """
    k = instance.require_robots()
    if rooted is None:
        rooted = instance.starts is not None
    if not rooted:
        return [None] * k
    if instance.starts is None:
        raise InstanceError("a rooted tree cover needs start cells: give starts in the instance, "
                            "or use rooted=False (each tree chooses its root)")
    roots = []
    for i, s in enumerate(instance.starts):
        m = decomp.mega_of(s)
        if m not in decomp.graph:
            raise InfeasibleError(
                f"start of robot {i} {list(s)} lies in mega-cell {list(m)}, which the {decomp.variant} "
                f"decomposition does not keep (it holds obstacles): move the start or use variant 'improved'")
        roots.append(m)
    return roots


def cover_plan(instance: Instance, decomp: Decomposition, cover: TreeCover, method: str, meta: dict) -> Plan:
    """One closed circumnavigation tour per tree; robot ``i`` joins tree ``i``'s tour at the tour cell
    nearest to its start (by moves), follows it once round and ends where it joined.

    Unrooted covers with start cells give each robot the tree whose tour is nearest (an assignment
    that minimises the total travel).  ``meta`` gains ``trees``, ``patrol`` and ``tours``.
    """
    grid = instance.grid
    tours = [tour_cells(decomp, circumnavigate(t)) for t in cover.trees]
    starts = list(instance.starts) if instance.starts is not None else None
    order = list(range(len(tours)))
    dist = None
    if starts is not None:
        dist = bfs_distances(grid, starts)  # (k, H, W)
        if cover.roots[0] is None and len(tours) > 1:
            from scipy.optimize import linear_sum_assignment

            cost = np.array([[dist[r][c[:, 0], c[:, 1]].min() for c in tours] for r in range(len(starts))])
            cost = np.where(np.isfinite(cost), cost, 1e9)
            _, order = linear_sum_assignment(cost)
            order = [int(j) for j in order]
    paths, cycles, patrol = [], [], []
    for r, j in enumerate(order):
        cells = tours[j]
        if starts is None:
            join, travel = 0, np.asarray(cells[:1])
        else:
            d = dist[r][cells[:, 0], cells[:, 1]]
            join = int(np.argmin(d))
            if not np.isfinite(d[join]):
                raise NoPathError(f"robot {r} at {list(starts[r])} cannot reach its tour")
            travel = np.asarray(astar(grid, starts[r], (int(cells[join, 0]), int(cells[join, 1]))), dtype=np.int64)
        loop = np.roll(cells, -join, axis=0)
        paths.append(np.vstack([travel[:-1], loop, loop[:1]]))
        cycles.append(cells.tolist())
        patrol.append([r, join])
    # one cycle per robot, in robot order
    meta = dict(meta)
    if meta.get("tree_weights") is not None:  # robot order, as the trees
        meta["tree_weights"] = [meta["tree_weights"][j] for j in order]
    meta["trees"] = [cover.edge_lists()[j] for j in order]
    meta["tree_nodes"] = [[list(v) for v in sorted(cover.trees[j].nodes)] for j in order]
    meta["patrol"] = {"cycles": cycles, "robots": patrol}
    return Plan(kind="coverage", paths=tuple(paths), sensor=instance.sensor, map_shape=grid.shape,
                map_source=grid.source, method=method, meta=meta)


def forest_method(instance: Instance, *, progress: Progress = no_progress, rooted: bool | None = None,
                  rounds: int = 200, ls_time: float | None = None, regions: str | int = "all") -> Plan:
    """Local search over N rooted trees (greedy, Voronoi and split starts), one closed tour per robot.

    ``rooted`` (default: when the instance gives starts) roots tree ``i`` at robot ``i``'s start
    mega-cell.  ``ls_time`` caps the search (default: the instance's time limit, at most 10 s).
    ``meta["makespan_mcpp"]`` is the heaviest tree's node weight (MIP-MCPP unit) and
    ``meta["trivial_bound"]`` the total weight over robots in that unit.  Free space in several regions
    is covered region by region (:func:`by_region`; ``regions="largest"``: as many of the largest as
    there are robots, the heuristic's policy; a whole number ``m``: the ``m`` largest, with every robot).
    """
    regions = check_regions(regions)
    if separate_regions(instance):
        plan, _ = by_region(instance, lambda sub: forest_method(sub, rooted=rooted, rounds=rounds, ls_time=ls_time),
                            regions=regions)
        return plan
    decomp, roots, timings = tree_setup(instance, rooted)
    decomp = kept_components(decomp, roots, regions)
    t = time.perf_counter()
    cap = local_search_time(instance.time_limit, ls_time, share=1.0)
    cover = forest_cover(decomp.graph, roots, seed=instance.seed, rounds=rounds, time_limit=cap, progress=progress)
    timings["trees"] = time.perf_counter() - t
    meta = {
        **tree_options(instance), "rooted": roots[0] is not None,
        "trivial_bound": trivial_bound(decomp.graph, len(roots)),
        "initial_makespan": cover.info.get("initial_makespan"), "stopped": cover.stopped,
        "tree_weights": list(cover.weights), "makespan_mcpp": cover.makespan, "timings": timings,
    }
    return cover_plan(instance, decomp, cover, "forest", meta)


def local_search_time(time_limit: float | None, ls_time: float | None, share: float) -> float:
    """Seconds for the local search: ``ls_time`` if given, else ``share`` of the time limit, at most 10 s."""
    if ls_time is not None:
        return max(ls_time, 0.05)
    return max(min(10.0, share * time_limit) if time_limit else 10.0, 0.05)


JOINED_MAX = ("makespan_mcpp", "trivial_bound", "initial_makespan", "local_search_makespan")
"""Figures of a plan joined from its regions that are the largest of the regions' (the makespan is the
heaviest region's, and so is each bound for the sharing)."""


def separate_regions(instance: Instance) -> bool:
    """Whether a tree method must plan region by region: the free space falls into several 4-connected
    regions and the decomposition keeps mega-cells with obstacles, so one mega-cell may hold cells of
    two regions, and a tree through it would have a tour that cannot be walked."""
    return instance.variant != "basic" and ndimage.label(instance.grid.free)[1] > 1


def by_region(instance: Instance, run: Callable[[Instance], Plan], *, regions: str | int = "all",
              time_limit: float | None = None, heuristic: Plan | None = None
              ) -> tuple[Plan, list[tuple[list[int], Plan]]]:
    """Plan each separate region on its own map with ``run``, and join the plans.

    The robots are shared among the regions as the paper's heuristic shares them (a robot with a
    start goes to the region it starts in; without starts, by tour cost), and robots it leaves idle
    stay where it leaves them.  Each region's instance is the region's own map (the other regions
    blocked), its robots and their starts, and a share of ``time_limit`` (default: the instance's) by
    tour length.  ``heuristic`` is the heuristic's plan when it was made already.  ``meta["regions"]``
    gives each region's tour moves, robots, tree weights and figures; the second value lists
    ``(global robot indices, region plan)``.  Per-robot keys (``trees``, ``tree_nodes``, ``tree_weights``,
    ``patrol``) are joined in robot order, the makespans and bounds (:data:`JOINED_MAX`) are the
    largest over the regions, and the other keys (``model``, ``stopped``, ...) are the first region's,
    the largest.
    """
    from .stc import heuristic_cover, region_grids

    t = time.perf_counter()
    heur = heuristic if heuristic is not None else heuristic_cover(instance, regions=regions)  # raises the
    # typed error when the robots are too few for the regions
    # outside the basic variant each region has one tour, in the same order (largest first): its map and
    # tour length are all that is needed here, so the heuristic's tours are not built again
    n = len(heur.paths)
    idle = set(heur.meta.get("idle_robots", []))
    grids = region_grids(instance.grid)
    if len(grids) != len(heur.meta["regions"]):  # pragma: no cover - a region without a tour (basic variant)
        raise InstanceError(f"{len(grids)} regions but {len(heur.meta['regions'])} tours: plan with variant improved")
    used = [(g, reg["moves"]) for g, reg in zip(grids, heur.meta["regions"]) if reg["robots"] > 0]
    if not used:  # pragma: no cover - the heuristic gives every region it keeps a tour and a robot
        raise InfeasibleError("no region of the free space has a tour for the robots")
    groups: list[list[int]] = [[] for _ in used]
    for r, (ci, _cut) in zip([r for r in range(n) if r not in idle], heur.meta["patrol"]["robots"]):
        groups[ci].append(r)
    limit = instance.time_limit if time_limit is None else time_limit
    total = float(sum(moves for _, moves in used)) or 1.0
    starts = instance.starts
    paths, entry, cycles, trees, nodes, weights, per_region, subs = list(heur.paths), {}, [], {}, {}, {}, [], []
    timings = {"heuristic": time.perf_counter() - t}
    for (grid, moves), robots in zip(used, groups):
        sub = replace(instance, grid=grid, robots=len(robots), goals=None,
                      starts=None if starts is None else tuple(starts[r] for r in robots),
                      time_limit=max(0.5, limit * moves / total))
        plan = run(sub)
        subs.append((robots, plan))
        base = len(cycles)
        cycles.extend(plan.meta["patrol"]["cycles"])
        own = plan.meta.get("tree_weights") or [None] * len(robots)
        for r, path, (ci, off), edges, held, w in zip(robots, plan.paths, plan.meta["patrol"]["robots"],
                                                      plan.meta["trees"], plan.meta["tree_nodes"], own):
            paths[r], entry[r], trees[r], nodes[r], weights[r] = path, [base + ci, off], edges, held, w
        per_region.append({"moves": moves, "robots": len(robots), "tree_weights": plan.meta.get("tree_weights"),
                           **{k: plan.meta.get(k) for k in JOINED_MAX + ("source", "stopped", "model")
                              if k in plan.meta}})
        for key, v in plan.meta.get("timings", {}).items():
            timings[key] = timings.get(key, 0.0) + v
    first = subs[0][1]
    covering = sorted(entry)
    joined = {k: max(vals) for k in JOINED_MAX
              if (vals := [p.meta[k] for _, p in subs if p.meta.get(k) is not None])}
    meta = {**{k: v for k, v in first.meta.items() if k not in ("timings", "tree_weights", "regions") + JOINED_MAX},
            **joined, "timings": timings, "regions": per_region,
            "tree_weights": [weights[r] for r in covering],
            "trees": [trees[r] for r in covering], "tree_nodes": [nodes[r] for r in covering],
            "patrol": {"cycles": cycles, "robots": [entry[r] for r in covering]}}
    if idle:
        meta["idle_robots"] = sorted(idle)
    joined = Plan(kind="coverage", paths=tuple(paths), sensor=instance.sensor, map_shape=instance.grid.shape,
                  map_source=instance.grid.source, method=first.method, meta=meta)
    return joined, subs
