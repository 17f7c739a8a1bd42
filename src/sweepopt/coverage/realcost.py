"""What a tree's route really costs on the fine grid: the weights the tree-cover model is built on.

A tree's closed tour (:func:`~sweepopt.coverage.tour.circumnavigate`, :func:`~sweepopt.coverage.tour.tour_cells`)
is a chain of *moves* between neighbouring sub-cell centres.  Inside mega-cell ``v`` the ring has four
moves (top, right, bottom, left side); a tree edge ``uv`` removes the two ring moves on the sides that face
each other and adds two *crossing* moves.  So the tour of a tree ``T`` costs exactly

    sum_{v in T} ring(v)  +  sum_{uv in T} (cross(uv) - side(u, uv) - side(v, uv))

once every move has a cost: a node term and an edge term, what a MILP can carry.  A move costs its
straight line (``s = 2R + 1`` steps, or their terrain cost) when the line is free, else its free cells one
step apart with the gaps joined by A* (as the tour's repair does); at an end whose centre is an obstacle
the move is charged half of the mean repair there (the repair joins the line the tour comes in on to the
one it leaves on, which depends on the tree); a line with no free cell at all costs the shortest path
between the stand-in cells of its two sub-cells (the free cell of the sub-cell, else of its mega-cell,
nearest the centre).  On whole free mega-cells every move is a straight line, the edge terms are 0 and
``ring(v) = 4 s w_v``: the MIP-MCPP model exactly.  When every sub-cell centre is free it is exact; else
an estimate; the checker measures the plan.

Costs are returned in the model unit ``4 s`` (one whole free unweighted mega-cell = 1), so that the
published instances keep their unit.  A robot's travel from its start to its root's nearest stand-in cell
is a per-robot offset in the same unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..errors import NoPathError
from ..grid import GridMap
from ..paths.astar import astar, bfs_distances
from ..types import Cell
from .decompose import Decomposition

__all__ = ["RouteCosts", "route_costs", "route_graph", "model_value"]

_SIDES = ("top", "right", "bottom", "left")


@dataclass(frozen=True, eq=False)
class RouteCosts:
    """Fine-grid costs of a decomposition's routes, in the model unit (``unit`` fine steps)."""

    unit: float
    node: dict
    edge: dict
    detours: int = 0
    info: dict = field(default_factory=dict)


def _rep(decomp: Decomposition, grid: GridMap, sub: tuple[int, int]) -> Cell | None:
    """The sub-cell's centre if free, else its free cell nearest the centre, else its mega-cell's."""
    s = decomp.side
    c = decomp.centre(sub)
    h, w = grid.shape
    if 0 <= c[0] < h and 0 <= c[1] < w and grid.free[c]:
        return c
    for r0, c0, size in ((sub[0] * s, sub[1] * s, s), ((sub[0] // 2) * 2 * s, (sub[1] // 2) * 2 * s, 2 * s)):
        block = grid.free[r0:r0 + size, c0:c0 + size]
        cells = np.argwhere(block)
        if len(cells):
            d = np.abs(cells[:, 0] + r0 - c[0]) + np.abs(cells[:, 1] + c0 - c[1])
            k = int(np.argmin(d))
            return (int(cells[k, 0] + r0), int(cells[k, 1] + c0))
    return None


def _path_cost(grid: GridMap, path) -> float:
    if grid.weights is None:
        return float(len(path) - 1)
    p = np.asarray(path)
    w = grid.weights
    return float(0.5 * (w[p[:-1, 0], p[:-1, 1]] + w[p[1:, 0], p[1:, 1]]).sum())


class _Mover:
    """Cost of a move between two sub-cells, memoised."""

    def __init__(self, decomp: Decomposition, grid: GridMap) -> None:
        self.decomp, self.grid = decomp, grid
        self.reps: dict = {}
        self.memo: dict = {}
        self.paths: dict = {}
        self.halves: dict = {}
        self.detours = 0

    def rep(self, sub):
        if sub not in self.reps:
            self.reps[sub] = _rep(self.decomp, self.grid, sub)
        return self.reps[sub]

    def _line(self, a, b) -> list[Cell]:
        ca, cb = self.decomp.centre(a), self.decomp.centre(b)
        n = abs(cb[0] - ca[0]) + abs(cb[1] - ca[1])
        dr, dc = (cb[0] - ca[0]) // n, (cb[1] - ca[1]) // n
        return [(ca[0] + j * dr, ca[1] + j * dc) for j in range(n + 1)]

    def _free(self, c: Cell) -> bool:
        h, w = self.grid.shape
        return 0 <= c[0] < h and 0 <= c[1] < w and bool(self.grid.free[c])

    def _astar(self, p: Cell, q: Cell) -> float:
        key = (p, q) if p <= q else (q, p)
        if key not in self.paths:
            self.detours += 1
            try:
                self.paths[key] = _path_cost(self.grid, astar(self.grid, p, q, weighted=self.grid.weights is not None))
            except NoPathError:
                self.paths[key] = math.inf
        return self.paths[key]

    def half(self, b, a) -> float:
        """Half of the repair at sub-cell ``b`` (centre an obstacle) for the move that comes from ``a``.

        The tour enters ``b`` along one of its (up to four) lines and leaves along another; the repair
        joins the first free cells of the two lines by a shortest path.  Which two depends on the tree,
        so each line is charged half the mean of its joins to the others."""
        if b not in self.halves:
            ends = {}
            I, J = b
            for nb in ((I - 1, J), (I, J + 1), (I + 1, J), (I, J - 1)):
                line = self._line(b, nb)
                p = next((c for c in line if self._free(c)), None)
                if p is not None:
                    ends[nb] = p
            out = {}
            for k, p in ends.items():
                d = [self._astar(p, q) for j, q in ends.items() if j != k]
                d = [x for x in d if math.isfinite(x)]
                out[k] = 0.5 * sum(d) / len(d) if d else float(abs(p[0] - self.decomp.centre(b)[0])
                                                               + abs(p[1] - self.decomp.centre(b)[1]))
            self.halves[b] = out
        return self.halves[b].get(a, 0.0)

    def cost(self, a, b) -> float:
        """The move from sub-cell ``a``'s centre to ``b``'s as :func:`~sweepopt.coverage.tour.tour_cells`
        walks it: the free cells of the straight line, consecutive ones one step apart, the others joined
        by a shortest path; at an end whose centre is an obstacle, half of the repair there (:meth:`half`)."""
        key = (a, b) if a <= b else (b, a)
        if key in self.memo:
            return self.memo[key]
        line = self._line(*key)
        n = len(line) - 1
        idx = [j for j, c in enumerate(line) if self._free(c)]
        wts = self.grid.weights
        if not idx:
            # no free cell on the line: the repair joins cells near both ends; charge the shortest path
            # between the ends' stand-in cells (their sub-cells' free cells nearest the centres)
            pa, pb = self.rep(key[0]), self.rep(key[1])
            val = float(n) if pa is None or pb is None else self._astar(pa, pb)
            if not math.isfinite(val):
                val = float(n)
        else:
            val = 0.0
            if idx[0] > 0:
                val += self.half(key[0], key[1])
            if idx[-1] < n:
                val += self.half(key[1], key[0])
            for i, j in zip(idx[:-1], idx[1:]):
                if j == i + 1:
                    val += 1.0 if wts is None else 0.5 * (float(wts[line[i]]) + float(wts[line[j]]))
                else:
                    val += self._astar(line[i], line[j])
        self.memo[key] = val
        return val


def route_costs(decomp: Decomposition, grid: GridMap | None = None) -> RouteCosts:
    """Ring cost of every mega-cell and the edge term of every edge of ``decomp.graph`` (model unit).

    An edge whose crossing cannot be walked (its ends are not connected on ``grid``) gets ``inf``.

    >>> import numpy as np
    >>> from sweepopt.sensor import Sensor
    >>> from sweepopt.coverage.decompose import decompose
    >>> d = decompose(GridMap(np.zeros((2, 4), bool)), Sensor(0))
    >>> rc = route_costs(d)
    >>> rc.node, rc.edge
    ({(0, 0): 1.0, (0, 1): 1.0}, {((0, 0), (0, 1)): 0.0})
    """
    grid = decomp.grid if grid is None else grid
    mv = _Mover(decomp, grid)
    unit = 4.0 * decomp.side
    ring_side: dict = {}
    node = {}
    for v in decomp.graph.nodes:
        tl, tr, br, bl = decomp.subcells(v)
        sides = {"top": mv.cost(tl, tr), "right": mv.cost(tr, br), "bottom": mv.cost(br, bl), "left": mv.cost(bl, tl)}
        ring_side[v] = sides
        node[v] = sum(sides.values()) / unit
    edge = {}
    for u, v in decomp.graph.edges:
        a, b = sorted((u, v))
        A, B = decomp.subcells(a), decomp.subcells(b)
        if a[0] == b[0]:  # a left of b: a's right side and b's left side make way for two crossings
            cross = mv.cost(A[1], B[0]) + mv.cost(B[3], A[2])
            removed = ring_side[a]["right"] + ring_side[b]["left"]
        else:  # a above b
            cross = mv.cost(A[2], B[1]) + mv.cost(B[0], A[3])
            removed = ring_side[a]["bottom"] + ring_side[b]["top"]
        edge[(a, b)] = (cross - removed) / unit
    return RouteCosts(unit=unit, node=node, edge=edge, detours=mv.detours, info={"reps": mv.reps})


def route_graph(decomp: Decomposition, grid: GridMap | None = None,
                starts: list[Cell] | None = None, roots: list | None = None) -> tuple[nx.Graph, list[float] | None, RouteCosts]:
    """The mega-cell graph re-weighted by :func:`route_costs`, and each robot's travel offset.

    Nodes get ``weight`` = ring cost; edges get ``extra`` = edge term and a spanning-tree ``weight`` that
    prefers small edge terms (the decomposition's weight breaks ties).  Edges that cannot be walked are
    left out.  ``offsets[i]`` is robot ``i``'s fewest moves (terrain cost on weighted maps, at its root's
    weight) from its start to a stand-in cell of its root mega-cell, in the model unit.
    """
    rc = route_costs(decomp, grid)
    g = nx.Graph()
    for v, d in decomp.graph.nodes(data=True):
        g.add_node(v, **{**d, "weight": rc.node[v]})
    for u, v, d in decomp.graph.edges(data=True):
        key = tuple(sorted((u, v)))
        x = rc.edge[key]
        if not math.isfinite(x):
            continue
        g.add_edge(u, v, **{**d, "extra": x, "weight": x + 1e-3 * float(d.get("weight", 1.0)),
                             "cost": 0.5 * (rc.node[u] + rc.node[v])})
    offsets = None
    if starts is not None and roots is not None and roots and roots[0] is not None:
        grid = decomp.grid if grid is None else grid
        dist = bfs_distances(grid, list(starts))
        offsets = []
        for i, (s, r) in enumerate(zip(starts, roots)):
            reps = [p for p in (_rep(decomp, grid, sub) for sub in decomp.subcells(r)) if p is not None]
            dmin = min((float(dist[i][p]) for p in reps), default=0.0)
            wr = 1.0 if grid.weights is None else float(decomp.graph.nodes[r].get("weight", 1.0))
            offsets.append(0.0 if not math.isfinite(dmin) else dmin * wr / rc.unit)
    return g, offsets, rc


def model_value(graph: nx.Graph, tree: nx.Graph, offset: float = 0.0) -> float:
    """The model's cost of one tree: node weights, edge terms and the robot's offset."""
    return (float(sum(graph.nodes[v].get("weight", 1.0) for v in tree.nodes))
            + float(sum(graph.edges[u, v].get("extra", 0.0) for u, v in tree.edges)) + offset)
