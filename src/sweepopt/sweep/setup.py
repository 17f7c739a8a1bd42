"""Set-up of a sweep: the swept component, lanes, start and goal cells (the paper's section 2.2).

Everything here works in the sweep frame (:mod:`.frame`): the line moves from frame row 0 downwards.
Lane ``i`` of ``N`` spans frame columns ``[i W / N, (i + 1) W / N)``; robot ``i`` starts on the first
frame row with a free cell of the swept component in its lane, at the free cell nearest to the lane's
centre on that row, and its goal is found the same way on the last such row.  Cells are kept distinct.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..errors import InfeasibleError, InstanceError
from ..grid import GridMap
from ..types import Cell

__all__ = ["SweepSetup", "swept_component", "lane_cells", "make_setup", "require_range"]


def require_range(radius: int) -> None:
    """Refuse R = 0, which no sweep planner here can serve (one message for every entry point)."""
    if radius < 1:
        raise InfeasibleError(
            "sensor.range is 0: at R = 0 a robot blocks only the cell it stands on (a cell blocks if it is "
            "seen at both ends of a step), so a moving line of robots opens a gap at every step unless a "
            "second line follows on its heels; the sweep planners need R >= 1 (--range 1), and "
            "`sweepopt check` judges a plan made by other means")


@dataclass(frozen=True, eq=False)
class SweepSetup:
    """Starts and goals in the frame, and the component of free space the team sweeps.

    ``component`` is a frame-shaped bool mask: the free cells the robots can reach.  Free cells outside
    it can never be sensed by moving there; ``unreachable`` counts them.
    """

    starts: tuple[Cell, ...]
    goals: tuple[Cell, ...]
    component: np.ndarray
    unreachable: int


_FOUR = ndimage.generate_binary_structure(2, 1)


def swept_component(free: np.ndarray, seeds: Sequence[Cell] | None = None) -> np.ndarray:
    """The 4-connected free cells the team sweeps: the components holding ``seeds``, else the largest."""
    lab, n = ndimage.label(free, structure=_FOUR)
    if n == 0:
        return np.zeros_like(free, dtype=bool)
    if seeds:
        keep = sorted({int(lab[r, c]) for r, c in seeds} - {0})
        return np.isin(lab, keep)
    sizes = np.bincount(lab.ravel(), minlength=n + 1)
    sizes[0] = 0
    return lab == int(np.argmax(sizes))


def _nearest_on_row(mask: np.ndarray, row: int, col: int, taken: set[Cell]) -> Cell | None:
    """The untaken cell of ``mask`` nearest to ``(row, col)``, preferring ``row`` itself."""
    cols = np.flatnonzero(mask[row])
    free = [c for c in cols.tolist() if (row, c) not in taken]
    if free:
        c = min(free, key=lambda k: (abs(k - col), k))
        return (row, int(c))
    rr, cc = np.nonzero(mask)
    if len(rr) == 0:
        return None
    d = np.abs(rr - row) * (mask.shape[1] + 1) + np.abs(cc - col)  # row distance first
    for k in np.argsort(d, kind="stable"):
        cell = (int(rr[k]), int(cc[k]))
        if cell not in taken:
            return cell
    return None


def lane_cells(component: np.ndarray, n: int, *, last: bool = False) -> list[Cell]:
    """One distinct cell per lane on the first (``last=False``) or last free row of each lane."""
    h, w = component.shape
    bounds = np.linspace(0, w, n + 1)
    taken: set[Cell] = set()
    out: list[Cell] = []
    for i in range(n):
        lo, hi = int(np.floor(bounds[i])), max(int(np.floor(bounds[i + 1])), int(np.floor(bounds[i])) + 1)
        centre = int((bounds[i] + bounds[i + 1]) / 2)
        lane = np.zeros_like(component)
        lane[:, lo:hi] = component[:, lo:hi]
        rows = np.flatnonzero(lane.any(axis=1))
        if len(rows) == 0:  # a lane with no free cell: use the whole component's first / last row
            rows = np.flatnonzero(component.any(axis=1))
            lane = component
        row = int(rows[-1] if last else rows[0])
        cell = _nearest_on_row(lane, row, centre, taken) or _nearest_on_row(component, row, centre, taken)
        if cell is None:
            raise InstanceError(f"the map has fewer free cells than the {n} robots")
        taken.add(cell)
        out.append(cell)
    return out


def make_setup(grid: GridMap, n: int, starts: Sequence[Cell] | None = None,
               goals: Sequence[Cell] | None = None) -> SweepSetup:
    """Starts, goals and swept component for ``n`` robots on the frame grid ``grid``.

    ``starts`` / ``goals`` (frame cells), when given, override the lanes; the swept component is then
    the free space the given starts lie in.
    """
    free = np.asarray(grid.free)
    component = swept_component(free, starts)
    if starts is None:
        starts = lane_cells(component, n)
    if goals is None:
        goals = lane_cells(component, n, last=True)
    for what, cells in (("starts", starts), ("goals", goals)):
        if len(cells) != n:
            raise InstanceError(f"{what}: {len(cells)} cells given for {n} robots")
    outside = [i for i, (r, c) in enumerate(goals) if not component[r, c]]
    if outside:
        raise InstanceError(f"goals[{outside[0]}] cannot be reached from the starts: put it in the same free area")
    return SweepSetup(
        starts=tuple((int(r), int(c)) for r, c in starts),
        goals=tuple((int(r), int(c)) for r, c in goals),
        component=component,
        unreachable=int(free.sum() - component.sum()),
    )
