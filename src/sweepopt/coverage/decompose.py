"""Spanning-tree coverage cells: sub-cells of side ``2R + 1`` and mega-cells of 2 x 2 sub-cells.

A robot at a sub-cell's centre senses all of it (square footprint, no occlusion inside it).  Sub-cell
``(a, b)`` spans rows ``a*s .. a*s + s - 1`` and columns ``b*s .. b*s + s - 1``; mega-cell ``(I, J)``
holds sub-cells ``(2I + i, 2J + j)`` for ``i, j`` in ``{0, 1}``.  Tiling starts at cell ``(0, 0)``.

* ``basic``: keep the mega-cells that lie inside the map and hold no obstacle cell.
* ``improved``: keep every mega-cell that holds free space; edges whose crossing meets an obstacle are
  penalised so that the tree avoids them.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np

from ..errors import InstanceError
from ..grid import GridMap
from ..instance import PREFERENCES, VARIANTS
from ..sensor import Sensor
from ..types import Cell

__all__ = ["Decomposition", "decompose", "CROSSING_PENALTY"]

CROSSING_PENALTY = 10.0
"""Added to the weight of an edge whose crossing meets an obstacle (improved variant)."""

_PREFERRED, _OTHER = 1.0, 2.0
_NOISE = 0.5  # seed perturbation, below the preference step so preference is kept


@dataclass(frozen=True, eq=False)
class Decomposition:
    """The mega-cell graph of one map for one sensor range and variant."""

    grid: GridMap
    side: int
    variant: str
    graph: nx.Graph

    @property
    def radius(self) -> int:
        return (self.side - 1) // 2

    def centre(self, sub: tuple[int, int]) -> Cell:
        """Grid cell at the centre of sub-cell ``(a, b)`` (may lie outside the map or on an obstacle)."""
        r = self.radius
        return (sub[0] * self.side + r, sub[1] * self.side + r)

    def mega_of(self, cell: Cell) -> tuple[int, int]:
        """Mega-cell holding grid cell ``cell``."""
        m = 2 * self.side
        return (cell[0] // m, cell[1] // m)

    def subcells(self, node: tuple[int, int]) -> list[tuple[int, int]]:
        """The four sub-cells of a mega-cell: top-left, top-right, bottom-right, bottom-left."""
        i, j = 2 * node[0], 2 * node[1]
        return [(i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)]

    @property
    def n_subcells(self) -> int:
        return 4 * self.graph.number_of_nodes()


def _block_counts(mask: np.ndarray, block: int, dtype: type = np.int64) -> np.ndarray:
    """Sum of ``mask`` over ``block x block`` tiles from (0, 0), the map padded with zeros."""
    h, w = mask.shape
    H, W = -(-h // block) * block, -(-w // block) * block
    pad = np.zeros((H, W), dtype=dtype)
    pad[:h, :w] = mask
    return pad.reshape(H // block, block, W // block, block).sum(axis=(1, 3))


def _crossing_blocked(grid: GridMap, side: int, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """Does the tour's crossing between adjacent mega-cells ``a`` and ``b`` meet an obstacle or the border?

    The crossing is the two straight lines between the facing sub-cell centres.
    """
    r = (side - 1) // 2
    h, w = grid.shape
    obs = grid.obstacles
    if a[0] == b[0]:  # horizontal neighbours: rows of both sub-cell rows, columns from a's right centre to b's left
        rows = [2 * a[0] * side + r, (2 * a[0] + 1) * side + r]
        c0 = (2 * a[1] + 1) * side + r
        cols = range(c0, c0 + side + 1)
        cells = [(rr, cc) for rr in rows for cc in cols]
    else:
        cols = [2 * a[1] * side + r, (2 * a[1] + 1) * side + r]
        r0 = (2 * a[0] + 1) * side + r
        cells = [(rr, cc) for rr in range(r0, r0 + side + 1) for cc in cols]
    return any(not (0 <= rr < h and 0 <= cc < w) or obs[rr, cc] for rr, cc in cells)


def decompose(grid: GridMap, sensor: Sensor, variant: str = "improved", prefer: str = "none",
              seed: int | None = None) -> Decomposition:
    """Build the mega-cell graph with edge weights for the spanning tree.

    ``prefer`` gives horizontal or vertical edges the lower weight (fewer turns); ``seed`` perturbs the
    weights (below the preference step) so that different seeds give different trees.

    >>> import numpy as np
    >>> d = decompose(GridMap(np.zeros((4, 4), bool)), Sensor(0), "basic")
    >>> sorted(d.graph.nodes), d.n_subcells
    ([(0, 0), (0, 1), (1, 0), (1, 1)], 16)
    """
    if variant not in VARIANTS:
        raise InstanceError(f"unknown variant {variant!r}; valid: {', '.join(VARIANTS)}")
    if variant == "complete":  # complete coverage adds viewpoints to the improved routes
        variant = "improved"
    if prefer not in PREFERENCES:
        raise InstanceError(f"unknown edge preference {prefer!r}; valid: {', '.join(PREFERENCES)}")
    side = sensor.side
    mega = 2 * side
    h, w = grid.shape
    free_count = _block_counts(grid.free, mega)
    if variant == "basic":
        inside = np.zeros_like(free_count, dtype=bool)
        inside[: h // mega, : w // mega] = True
        keep = inside & (free_count == mega * mega)
    else:
        keep = free_count > 0
    if grid.weights is not None:
        wsum = _block_counts(np.where(grid.free, grid.weights, 0.0), mega, dtype=float)
        node_w = np.where(free_count > 0, wsum / np.maximum(free_count, 1), 1.0)
    else:
        node_w = np.ones(free_count.shape)
    g = nx.Graph()
    nodes = [tuple(map(int, ij)) for ij in np.argwhere(keep)]
    for ij in nodes:
        g.add_node(ij, free=int(free_count[ij]), weight=float(node_w[ij]))
    rng = np.random.default_rng(seed) if seed is not None else None
    h_w = _PREFERRED if prefer == "horizontal" else (_OTHER if prefer == "vertical" else _PREFERRED)
    v_w = _PREFERRED if prefer == "vertical" else (_OTHER if prefer == "horizontal" else _PREFERRED)
    rows, cols = keep.shape
    for i, j in nodes:
        for di, dj, base in ((0, 1, h_w), (1, 0, v_w)):
            ni, nj = i + di, j + dj
            if ni < rows and nj < cols and keep[ni, nj]:
                crosses = variant == "improved" and _crossing_blocked(grid, side, (i, j), (ni, nj))
                wgt = base + (CROSSING_PENALTY if crosses else 0.0)
                if rng is not None:
                    wgt += float(rng.uniform(0.0, _NOISE))
                g.add_edge((i, j), (ni, nj), weight=wgt, crosses=bool(crosses),
                           cost=0.5 * (node_w[i, j] + node_w[ni, nj]))
    return Decomposition(grid=grid, side=side, variant=variant, graph=g)
