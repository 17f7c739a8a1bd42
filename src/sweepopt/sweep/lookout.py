"""Lookouts: the free cells the line never crosses, seen once from the swept area.

Free cells that are not 4-connected to the swept area (a diagonal staircase of single cells beside
a wall, a room with no door) hold contamination that can never leave them, but the sweep is secure
only when nothing is contaminated at its end.  Each such pocket is cleared for good the moment it is
seen whole.  :func:`lookouts` picks cells of the swept area whose footprints see whole pockets, the
fewest by greedy set cover, and :func:`lookout_phases` turns them into executor phases after the
last wave: robots walk to them in batches while the rest stand, everything swept staying guarded.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from ..grid import GridMap
from ..sensor import Sensor, footprints
from ..types import Cell

__all__ = ["lookouts", "lookout_phases", "Lookouts"]

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


class Lookouts:
    """``cells``: the lookout cells (frame); ``blind``: free cells outside the swept area that no
    cell of it sees whole with their pocket (they stay contaminated, and the checker says so)."""

    def __init__(self, cells: list[Cell], blind: int, pockets: int) -> None:
        self.cells = cells
        self.blind = blind
        self.pockets = pockets


def lookouts(grid: GridMap, sensor: Sensor, swept: np.ndarray) -> Lookouts:
    """Cells of ``swept`` (a frame-shaped mask) that see every pocket of free cells outside it.

    >>> obstacles = np.zeros((3, 5), bool); obstacles[:, 3] = True     # column 4 is walled off
    >>> g = GridMap(obstacles)
    >>> swept = g.free.copy(); swept[:, 4] = False
    >>> lookouts(g, Sensor(2, occlusion=False), swept).cells            # sees the whole of column 4
    [(0, 2)]
    """
    outside = grid.free & ~swept
    if not outside.any():
        return Lookouts([], 0, 0)
    lab, n = ndimage.label(outside, structure=_CROSS)
    size = np.bincount(lab.ravel(), minlength=n + 1)
    r = sensor.range
    near = ndimage.binary_dilation(outside, structure=np.ones((2 * r + 1, 2 * r + 1), bool)) & swept
    cand = np.argwhere(near)
    fp = footprints(grid, sensor)
    pos, tgt = fp.pairs(cand)
    comp = lab.ravel()[tgt]
    keep = comp > 0
    pos, comp = pos[keep], comp[keep]
    key, counts = np.unique(pos.astype(np.int64) * (n + 1) + comp, return_counts=True)
    p_of, c_of = key // (n + 1), key % (n + 1)
    whole = counts == size[c_of]
    covers: dict[int, set[int]] = {}
    for p, c in zip(p_of[whole].tolist(), c_of[whole].tolist()):
        covers.setdefault(p, set()).add(c)
    left = set().union(*covers.values()) if covers else set()
    blind = int(sum(size[c] for c in range(1, n + 1) if c not in left))
    chosen: list[Cell] = []
    while left:
        p = max(covers, key=lambda q: (len(covers[q] & left), -q))
        got = covers[p] & left
        if not got:
            break
        chosen.append((int(cand[p][0]), int(cand[p][1])))
        left -= got
    return Lookouts(chosen, blind, n)


def lookout_phases(cells: Sequence[Cell], last: Sequence[Cell]) -> list[list[Cell]]:
    """Phases (one target per robot) that bring robots to ``cells`` in batches, nearest first.

    ``last`` are the targets of the phase before (one per robot); in each phase the robots nearest a
    batch of lookouts walk to them, the others keep their cells.
    """
    n = len(last)
    todo = sorted(set(cells) - set(last))
    out: list[list[Cell]] = []
    cur = [tuple(c) for c in last]
    while todo:
        batch = todo[:n]
        todo = todo[n:]
        # the robots that stay: those farthest from every cell of the batch
        b = np.asarray(batch)
        c = np.asarray(cur)
        far = np.abs(c[:, None, :] - b[None, :, :]).sum(axis=2).min(axis=1)
        stay = [cur[i] for i in np.argsort(-far, kind="stable")[: n - len(batch)]]
        cur = list(batch) + stay
        out.append(list(cur))
    return out
