"""Circumnavigation of a spanning tree into a closed tour, and the tour in grid cells.

Each mega-cell's four sub-cells form a clockwise ring (top-left, top-right, bottom-right,
bottom-left).  A tree edge between two mega-cells cuts the two facing sides of their rings and joins
them across the boundary, so the rings of a tree merge into one closed cycle that walks around the
tree clockwise and turns at its endpoints.
"""

from __future__ import annotations

import networkx as nx
import numpy as np

from ..errors import InstanceError
from ..grid import GridMap
from ..paths.astar import astar
from ..types import Cell
from .decompose import Decomposition

__all__ = ["circumnavigate", "tour_cells", "ideal_walk"]

Sub = tuple[int, int]


def circumnavigate(tree: nx.Graph) -> list[Sub]:
    """Closed sequence of sub-cells around ``tree`` (nodes are mega-cells ``(I, J)``), clockwise.

    Starts at the top-left sub-cell of the smallest node.  Every sub-cell of every node appears once.

    >>> t = nx.Graph([((0, 0), (0, 1))])
    >>> circumnavigate(t)
    [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (1, 2), (1, 1), (1, 0)]
    """
    if tree.number_of_nodes() == 0:
        raise InstanceError("cannot circumnavigate an empty tree")
    if tree.number_of_edges() != tree.number_of_nodes() - 1 or not nx.is_connected(tree):
        raise InstanceError("circumnavigate needs a tree (connected, |E| = |V| - 1)")
    succ: dict[Sub, Sub] = {}
    for I, J in tree.nodes:
        tl, tr, br, bl = (2 * I, 2 * J), (2 * I, 2 * J + 1), (2 * I + 1, 2 * J + 1), (2 * I + 1, 2 * J)
        succ[tl], succ[tr], succ[br], succ[bl] = tr, br, bl, tl
    for u, v in tree.edges:
        (I, J), (K, L) = sorted((u, v))
        if I == K and L == J + 1:  # horizontal: A left of B
            a_tr, a_br = (2 * I, 2 * J + 1), (2 * I + 1, 2 * J + 1)
            b_tl, b_bl = (2 * K, 2 * L), (2 * K + 1, 2 * L)
            succ[a_tr] = b_tl
            succ[b_bl] = a_br
        elif J == L and K == I + 1:  # vertical: A above B
            a_br, a_bl = (2 * I + 1, 2 * J + 1), (2 * I + 1, 2 * J)
            b_tr, b_tl = (2 * K, 2 * L + 1), (2 * K, 2 * L)
            succ[a_br] = b_tr
            succ[b_tl] = a_bl
        else:
            raise InstanceError(f"tree edge {u}-{v} does not join 4-adjacent mega-cells")
    first_node = min(tree.nodes)
    start = (2 * first_node[0], 2 * first_node[1])
    out = [start]
    cur = succ[start]
    while cur != start:
        out.append(cur)
        cur = succ[cur]
    return out


def ideal_walk(decomp: Decomposition, subcells: list[Sub]) -> np.ndarray:
    """The closed walk through the sub-cell centres in straight steps, ignoring obstacles: (K * s, 2)."""
    s = decomp.side
    r = decomp.radius
    c = np.asarray(subcells, dtype=np.int64) * s + r
    nxt = np.roll(c, -1, axis=0)
    d = (nxt - c) // s  # unit steps
    j = np.arange(s)
    walk = c[:, None, :] + j[None, :, None] * d[:, None, :]
    return walk.reshape(-1, 2)


def tour_cells(decomp: Decomposition, subcells: list[Sub], grid: GridMap | None = None) -> np.ndarray:
    """The closed tour in grid cells: straight steps between centres, A* detours around obstacles.

    Consecutive rows are 4-adjacent (or equal), and the last row is 4-adjacent to the first.  Cells of
    the straight walk that are obstacles or off the map are dropped and the free cells on either side
    are joined by a shortest path (the paper's local repair).  ``grid`` defaults to the decomposition's.
    """
    grid = decomp.grid if grid is None else grid
    walk = ideal_walk(decomp, subcells)
    h, w = grid.shape
    inb = (walk[:, 0] >= 0) & (walk[:, 0] < h) & (walk[:, 1] >= 0) & (walk[:, 1] < w)
    ok = inb.copy()
    ok[inb] = grid.free[walk[inb, 0], walk[inb, 1]]
    if not ok.any():
        # a region too small or too oddly placed for any sub-cell line to cross it (improved variant,
        # e.g. a 2 x 2 pocket at R = 2): patrol from its free cell nearest to the walk instead of failing
        free = np.argwhere(grid.free)
        if len(free) == 0:
            raise InstanceError("the tour meets no free cell")
        d = np.abs(free - walk[0]).sum(axis=1)  # nearest to the first sub-cell centre
        return free[int(np.argmin(d))][None, :].astype(np.int64)
    if ok.all():
        return walk
    first = int(np.argmax(ok))
    walk = np.roll(walk, -first, axis=0)
    ok = np.roll(ok, -first)
    # closed: append the first cell so the wrap-around gap is repaired too
    walk = np.vstack([walk, walk[:1]])
    ok = np.append(ok, True)
    pieces: list[np.ndarray] = []
    k = 0
    n = len(walk)
    idx_bad = np.flatnonzero(~ok)
    # split into runs of good cells separated by bad runs
    starts_bad = idx_bad[np.r_[True, np.diff(idx_bad) > 1]]
    ends_bad = idx_bad[np.r_[np.diff(idx_bad) > 1, True]]
    for b0, b1 in zip(starts_bad, ends_bad):
        pieces.append(walk[k:b0])
        a: Cell = (int(walk[b0 - 1, 0]), int(walk[b0 - 1, 1]))
        b: Cell = (int(walk[b1 + 1, 0]), int(walk[b1 + 1, 1]))
        detour = astar(grid, a, b)
        if len(detour) > 2:
            pieces.append(np.asarray(detour[1:-1], dtype=np.int64))
        k = b1 + 1
    pieces.append(walk[k:n - 1])  # drop the appended copy of the first cell
    out = np.vstack([p for p in pieces if len(p)])
    # remove immediate repeats (a detour may come back to the same cell)
    keep = np.ones(len(out), bool)
    keep[1:] = np.any(out[1:] != out[:-1], axis=1)
    out = out[keep]
    if len(out) > 1 and np.all(out[-1] == out[0]):
        out = out[:-1]
    return out
