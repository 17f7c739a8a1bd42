"""The paper's surveillance pipeline: decompose, spanning tree (Prim), circumnavigate, split.

Free space that falls into several 4-connected components (or, in the basic variant, several
pieces of the mega-cell graph) is planned region by region: each region gets its own tree and tour,
and the robots are shared in proportion to the tours' lengths (at least one each).
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
from scipy import ndimage

from ..errors import InstanceError, TooFewRobotsError
from ..grid import GridMap
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from ..types import Cell
from .decompose import Decomposition, decompose
from .split import assign_parts, build_paths, equal_cuts, parts_of, step_costs
from .tour import circumnavigate, tour_cells

__all__ = ["Tour", "region_grids", "stc_tours", "stc_tour", "spanning_tree", "allocate", "heuristic_cover",
           "REGION_POLICIES", "check_regions", "kept_regions"]

REGION_POLICIES = ("all", "largest")
"""The named region policies; a whole number ``m >= 1`` is a policy too: the ``m`` largest regions."""


def check_regions(regions) -> str | int:
    """A valid region policy (``"all"``, ``"largest"`` or a whole number ``m >= 1``), else :class:`InstanceError`."""
    if regions in REGION_POLICIES:
        return regions
    if isinstance(regions, (int, np.integer)) and not isinstance(regions, bool) and regions >= 1:
        return int(regions)
    raise InstanceError(f"unknown regions policy {regions!r}; valid: {', '.join(REGION_POLICIES)}, or a whole "
                        "number m >= 1 (the m largest regions)")


def kept_regions(lengths: Sequence[float], n: int, regions: str | int) -> list[int] | None:
    """The regions a policy covers with ``n`` robots: ``None`` for every region (``"all"``, or a count no
    smaller than the regions), else their indices, largest first (ties to the earlier region).

    ``"largest"``: as many of the largest as there are robots; ``m``: the ``m`` largest (all of them when
    there are no more), which needs a robot each (:class:`TooFewRobotsError`).  ``"all"`` with too few
    robots is the caller's error to raise (it knows what to suggest).
    """
    if regions == "all":
        return None
    want = min(n if regions == "largest" else regions, len(lengths))
    if want > n:
        raise TooFewRobotsError(f"--regions {regions} needs at least {want} robots (one a region), got {n}: "
                                f"give --robots {want} or more, or a smaller --regions")
    return None if want == len(lengths) else sorted(range(len(lengths)), key=lambda i: (-lengths[i], i))[:want]


@dataclass(frozen=True, eq=False)
class Tour:
    """One region's spanning tree and closed tour.

    ``cells`` is the closed walk (K, 2): consecutive cells 4-adjacent, the last adjacent to the first.
    ``grid`` is the region's own map (other components blocked), on which every detour was planned.
    """

    decomp: Decomposition
    tree: nx.Graph
    subcells: list[tuple[int, int]]
    cells: np.ndarray
    grid: GridMap
    component: int = 0

    @property
    def length(self) -> int:
        """Moves around the closed tour."""
        return len(self.cells)

    @property
    def cost(self) -> float:
        return float(step_costs(self.grid, self.cells).sum())


def spanning_tree(graph: nx.Graph) -> nx.Graph:
    """Minimum spanning tree by Prim (edge attribute ``weight``)."""
    return nx.minimum_spanning_tree(graph, weight="weight", algorithm="prim")


def region_grids(grid: GridMap) -> list[GridMap]:
    """One map per 4-connected region of the free space (the others blocked), largest first."""
    lab, n = ndimage.label(grid.free)
    if n <= 1:
        return [grid]
    sizes = np.bincount(lab.ravel())[1:]
    order = np.argsort(-sizes, kind="stable")
    out = []
    for k in order:
        out.append(GridMap(lab != (k + 1), source=grid.source, name=f"{grid.name}#{len(out)}", weights=grid.weights))
    return out


def stc_tours(instance: Instance, *, timings: dict | None = None, progress: Progress = no_progress) -> list[Tour]:
    """One tour per region of the instance's free space (largest first), with the instance's variant,
    edge preference and seed."""
    timings = {} if timings is None else timings
    variant, prefer, seed = instance.variant, instance.prefer, instance.seed
    tours: list[Tour] = []
    t = time.perf_counter()
    comps = region_grids(instance.grid)
    decomps = [decompose(g, instance.sensor, variant, prefer, seed) for g in comps]
    timings["decompose"] = timings.get("decompose", 0.0) + time.perf_counter() - t
    total = sum(d.graph.number_of_nodes() for d in decomps)
    done = 0
    for ci, (g, d) in enumerate(zip(comps, decomps)):
        for nodes in sorted(nx.connected_components(d.graph), key=lambda c: (-len(c), min(c))):
            t = time.perf_counter()
            tree = spanning_tree(d.graph.subgraph(nodes))
            subs = circumnavigate(tree)
            timings["tree"] = timings.get("tree", 0.0) + time.perf_counter() - t
            t = time.perf_counter()
            cells = tour_cells(d, subs, g)
            timings["tour"] = timings.get("tour", 0.0) + time.perf_counter() - t
            tours.append(Tour(d, tree, subs, cells, g, ci))
            done += len(nodes)
            progress("tours", done, total)
    return tours


def tree_options(instance: Instance) -> dict:
    """The options that shape the trees, as every coverage plan records them in ``meta``."""
    return {"variant": instance.variant, "prefer": instance.prefer, "seed": instance.seed}


def stc_tour(instance: Instance, **options) -> Tour:
    """The single tour of an instance whose free space is one region (else :class:`InstanceError`).

    ``options`` (``variant``, ``prefer``, ``seed``) override the instance's.
    """
    tours = stc_tours(instance.replace(**options) if options else instance)
    if len(tours) != 1:
        raise InstanceError(f"the free space forms {len(tours)} regions; use stc_tours() for one tour per region")
    return tours[0]


def allocate(n: int, sizes: list[float], caps: list[int]) -> list[int]:
    """Share ``n`` robots over regions in proportion to ``sizes``: at least one each, at most ``caps``.

    One robot each, then every further robot goes to the region with the largest size per robot (ties to
    the earlier region) that is below its cap: this minimises the largest ``size / robots``.  Robots that
    no region has room for are left out (the sum is then below ``n``).  Requires ``n >= len(sizes)``.

    >>> allocate(5, [30, 10, 10], [100, 100, 100])
    [3, 1, 1]
    """
    out = [1] * len(sizes)
    heap = [(-float(s), i) for i, s in enumerate(sizes) if caps[i] > 1]
    heapq.heapify(heap)
    for _ in range(n - len(sizes)):
        if not heap:
            break
        _, i = heapq.heappop(heap)
        out[i] += 1
        if out[i] < caps[i]:
            heapq.heappush(heap, (-float(sizes[i]) / out[i], i))
    return out


def _too_few(n: int, tours: list[Tour]) -> TooFewRobotsError:
    lens = sorted((t.length for t in tours), reverse=True)
    cells = sorted((len(t.cells) for t in tours), reverse=True)
    share = 100.0 * cells[0] / sum(cells)
    return TooFewRobotsError(
        f"the free space forms {len(tours)} separate regions (tours of {lens[0]} .. {lens[-1]} moves) and "
        f"{n} robots cannot reach them all: use --robots {len(tours)} or more, --regions largest to cover "
        f"the {n} largest, or --regions 1 to put every robot in the largest ({share:.1f} % of the tour cells)"
    )


def heuristic_cover(instance: Instance, *, progress: Progress = no_progress, regions: str | int = "all") -> Plan:
    """The paper's pipeline: one spanning tree and tour per region, cut into near-equal parts.

    Variant, edge preference and seed are the instance's (:func:`~sweepopt.coverage.cover` writes
    given options into it).

    ``regions="all"`` covers every region (error when there are fewer robots than regions);
    ``"largest"`` covers as many of the largest regions as there are robots (with given starts: the
    regions the robots start in); a whole number ``m`` covers the ``m`` largest regions (by tour length)
    and shares every robot among them, so ``regions=1`` puts the whole team in the largest region (with
    given starts: robots that start elsewhere stay idle).
    """
    regions = check_regions(regions)
    n = instance.require_robots()
    timings: dict[str, float] = {}
    tours = stc_tours(instance, timings=timings, progress=progress)
    if not tours:
        raise InstanceError(
            f"no mega-cell of side {2 * instance.sensor.side} fits in the free space (basic variant): "
            "use --variant improved or a smaller --range"
        )
    t = time.perf_counter()
    grid = instance.grid
    starts = list(instance.starts) if instance.starts is not None else None
    # which robots go to which region
    groups: list[list[int]] = [[] for _ in tours]
    if starts is None:
        if regions == "all" and n < len(tours):
            raise _too_few(n, tours)
        chosen = kept_regions([tr.length for tr in tours], n, regions)
        keep = list(range(len(tours))) if chosen is None else chosen
        counts = allocate(n, [tours[i].cost for i in keep], [tours[i].length for i in keep])
        r = 0
        for i, c in zip(keep, counts):
            groups[i] = list(range(r, r + c))
            r += c
    else:
        comp_of = {}
        for i, tr in enumerate(tours):
            comp_of.setdefault(tr.component, []).append(i)
        comp_grids = {tr.component: tr.grid for tr in tours}
        by_comp: dict[int, list[int]] = {}
        for ri, s in enumerate(starts):
            comp = next((c for c, g in comp_grids.items() if g.is_free(s)), None)
            if comp is not None:
                by_comp.setdefault(comp, []).append(ri)
        chosen = None
        if isinstance(regions, int):  # the M largest of the regions some robot starts in
            open_tours = [i for c, idx in comp_of.items() if by_comp.get(c) for i in idx]
            if not open_tours:
                raise TooFewRobotsError("no robot starts in a region with a tour: give starts in the free space "
                                        "the tours cover")
            pick = kept_regions([tours[i].length for i in open_tours], len(open_tours), regions)
            chosen = set(open_tours) if pick is None else {open_tours[j] for j in pick}
        for comp, idx in comp_of.items():
            robots = by_comp.get(comp, [])
            if chosen is not None:
                idx = [i for i in idx if i in chosen]
            if len(robots) < len(idx):
                if regions == "all":
                    raise TooFewRobotsError(
                        f"region(s) of component {comp} ({len(idx)} tours) have {len(robots)} robots starting there: "
                        "each separate region needs a robot that starts in it; add starts there or use --regions largest"
                    )
                idx = [idx[j] for j in kept_regions([tours[i].length for i in idx], len(robots), "largest")]
            if not idx:
                continue
            counts = allocate(len(robots), [tours[i].cost for i in idx], [tours[i].length for i in idx])
            r = 0
            for i, c in zip(idx, counts):
                groups[i] = robots[r : r + c]
                r += c
    paths: list[np.ndarray | None] = [None] * n
    cycles, patrol_robots, trees = [], [None] * n, []
    for i, (tr, robots) in enumerate(zip(tours, groups)):
        trees.append([[list(u), list(v)] for u, v in tr.tree.edges])
        if not robots:
            continue
        cuts = equal_cuts(tr.grid, tr.cells, len(robots))
        parts = parts_of(tr.cells, cuts)
        ci = len(cycles)
        cycles.append(tr.cells.tolist())
        rstarts = [starts[r] for r in robots] if starts is not None else None
        if rstarts is not None:
            assign = assign_parts(tr.grid, rstarts, [tuple(map(int, p[0])) for p in parts])
        else:
            assign = list(range(len(robots)))
        built = build_paths(tr.grid, parts, rstarts, assign)
        for r, p, j in zip(robots, built, assign):
            paths[r] = p
            patrol_robots[r] = [ci, int(cuts[j])]
    idle = [r for r in range(n) if paths[r] is None]
    # robots with nothing to cover (their region is too narrow for a mega-cell, or more robots than
    # tour cells) wait at their start, or without starts at distinct free cells that no one starts on
    spare = _spare_cells(grid, {tuple(map(int, p[0])) for p in paths if p is not None}, len(idle))
    for r in idle:
        paths[r] = np.asarray([starts[r]] if starts is not None else [next(spare)], dtype=np.int64)
    timings["split"] = time.perf_counter() - t
    # the patrol of the robots that cover (an idle robot senses only its own cell, every step)
    patrol = {"cycles": cycles, "robots": [pr for pr in patrol_robots if pr is not None]} if cycles else None
    meta = {
        "timings": timings,
        "trees": trees,
        "regions": [{"moves": tr.length, "robots": len(g)} for tr, g in zip(tours, groups)],
        **tree_options(instance),
    }
    if patrol is not None:
        meta["patrol"] = patrol
    if idle:
        meta["idle_robots"] = idle
    return Plan(kind="coverage", paths=tuple(paths), sensor=instance.sensor, map_shape=grid.shape,
                map_source=grid.source, method="heuristic", meta=meta)


def _spare_cells(grid: GridMap, taken: set[Cell], k: int):
    """Free cells not in ``taken``, in row-major order (then taken ones, if the map is that full)."""
    free = [(int(r), int(c)) for r, c in np.argwhere(grid.free)]
    rest = [c for c in free if c not in taken] + [c for c in free if c in taken]
    return iter((rest * (k // max(len(rest), 1) + 1))[: max(k, 1)])
