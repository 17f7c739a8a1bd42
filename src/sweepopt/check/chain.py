"""The sweep frame and the paper's per-line chain diagnostic.

A sweep moves a line of robots across the map in one of four directions.  The *lines* are the grid
rows (vertical sweeps) or the grid columns (horizontal sweeps); line ``k`` is the ``k``-th line the sweep
crosses from where it starts:

================  ==============  ======================
direction         line ``k`` is   along the line
================  ==============  ======================
top-to-bottom     row ``k``       columns
bottom-to-top     row ``H-1-k``   columns
left-to-right     column ``k``    rows
right-to-left     column ``W-1-k`` rows
================  ==============  ======================

Positions *along* a line are always given as grid indices (the column of a row line, the row of a
column line), never flipped.

The chain rule of the paper (neighbouring robots' ranges touch or meet one obstacle; the end robots reach
the border) says, on one line, that every free cell of the line is sensed.  :func:`line_gaps` returns the
runs of free cells of a line that no robot senses; :func:`broken_lines` applies it to the lines where the
robots stand.  This is a diagnostic that tells a repair step which line to fix; the verdict is the exact
contamination simulation of :mod:`.contamination`.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from ..errors import InstanceError
from ..grid import GridMap
from ..instance import DIRECTIONS  # the four sweep directions, named once; top-to-bottom is the default
from ..sensor import Sensor, footprints

__all__ = [
    "DIRECTIONS",
    "check_direction",
    "line_axis",
    "n_lines",
    "grid_index",
    "lines_of",
    "line_values",
    "runs",
    "line_gaps",
    "broken_lines",
]



def check_direction(direction: str) -> str:
    """Return ``direction`` if it is one of :data:`DIRECTIONS`, else raise :class:`InstanceError`."""
    if direction not in DIRECTIONS:
        raise InstanceError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    return direction


def line_axis(direction: str) -> str:
    """``"row"`` when the lines are grid rows (vertical sweeps), ``"col"`` otherwise."""
    return "row" if check_direction(direction) in ("top-to-bottom", "bottom-to-top") else "col"


def n_lines(shape: tuple[int, int], direction: str) -> int:
    """How many lines the sweep crosses on a map of ``shape`` (H, W)."""
    return shape[0] if line_axis(direction) == "row" else shape[1]


def grid_index(line: int, shape: tuple[int, int], direction: str) -> int:
    """Grid row (or column) of sweep-frame line ``line``; the map is the inverse of itself.

    >>> grid_index(0, (10, 4), "bottom-to-top"), grid_index(1, (10, 4), "right-to-left")
    (9, 2)
    """
    n = n_lines(shape, direction)
    return n - 1 - int(line) if direction in ("bottom-to-top", "right-to-left") else int(line)


def lines_of(cells: npt.ArrayLike, shape: tuple[int, int], direction: str) -> np.ndarray:
    """Sweep-frame line of each cell of ``cells`` (..., 2) as ``(row, col)``."""
    c = np.asarray(cells, dtype=np.int64)
    along = c[..., 0] if line_axis(direction) == "row" else c[..., 1]
    n = n_lines(shape, direction)
    return n - 1 - along if direction in ("bottom-to-top", "right-to-left") else along


def line_values(mask: npt.NDArray, line: int, direction: str) -> np.ndarray:
    """The 1-D slice of an (H, W) array on sweep-frame line ``line`` (indexed along the line by grid index)."""
    k = grid_index(line, mask.shape, direction)
    return mask[k, :] if line_axis(direction) == "row" else mask[:, k]


def runs(flags: npt.ArrayLike) -> list[tuple[int, int]]:
    """Maximal runs of True in a 1-D array, as inclusive ``(start, end)`` pairs.

    >>> runs([0, 1, 1, 0, 1])
    [(1, 2), (4, 4)]
    """
    f = np.asarray(flags, dtype=bool).astype(np.int8)
    d = np.diff(np.concatenate([[0], f, [0]]))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends)]


def _sensed(grid: GridMap, sensor: Sensor, positions_t: npt.ArrayLike) -> np.ndarray:
    pos = np.asarray(positions_t, dtype=np.int64).reshape(-1, 2)
    return footprints(grid, sensor).mask(pos)


def line_gaps(grid: GridMap, sensor: Sensor, positions_t: npt.ArrayLike, line: int,
              direction: str = "top-to-bottom", *, sensed: npt.NDArray[np.bool_] | None = None
              ) -> list[tuple[int, int]]:
    """Runs of free cells of one line that no robot senses at one step.

    Parameters
    ----------
    grid, sensor
        The map and the robots' sensor.
    positions_t : array_like, shape (N, 2)
        The robots' cells at the step.
    line : int
        Sweep-frame line index (see the module docstring).
    direction : str
        One of :data:`DIRECTIONS`.
    sensed : ndarray of bool, shape (H, W), optional
        The sensed set at that step, if already known (saves recomputing it).

    Returns
    -------
    list of (int, int)
        Inclusive ``(start, end)`` grid indices along the line; empty when the line is intact.

    Examples
    --------
    >>> g = GridMap(np.zeros((3, 7), bool))
    >>> line_gaps(g, Sensor(1), [(1, 1)], line=1)
    [(3, 6)]
    >>> line_gaps(g, Sensor(1), [(1, 1), (1, 4), (1, 5)], line=1)
    []
    """
    check_direction(direction)
    if not 0 <= int(line) < n_lines(grid.shape, direction):
        raise InstanceError(f"line {line} is outside the map: a {direction} sweep of a "
                            f"{grid.height}x{grid.width} map has lines 0..{n_lines(grid.shape, direction) - 1}")
    s = _sensed(grid, sensor, positions_t) if sensed is None else sensed
    free = line_values(grid.free, line, direction)
    seen = line_values(s, line, direction)
    return runs(free & ~seen)


def broken_lines(grid: GridMap, sensor: Sensor, positions_t: npt.ArrayLike, direction: str = "top-to-bottom",
                 lines: Iterable[int] | None = None, *, sensed: npt.NDArray[np.bool_] | None = None
                 ) -> dict[int, list[tuple[int, int]]]:
    """Lines near the robots' front whose free cells are not all sensed, with their gaps.

    By default the lines examined are those from the rearmost to the foremost robot (sweep frame);
    pass ``lines`` to examine others.  A staggered formation can be secure with no single straight line
    intact, so an entry here is a hint for repair, not a violation.

    Returns
    -------
    dict
        ``{line: [(start, end), ...]}`` for each examined line with at least one gap.

    Examples
    --------
    >>> g = GridMap(np.zeros((5, 7), bool))
    >>> broken_lines(g, Sensor(1), [(1, 1), (3, 5)])
    {1: [(3, 6)], 2: [(3, 3)], 3: [(0, 3)]}
    """
    check_direction(direction)
    pos = np.asarray(positions_t, dtype=np.int64).reshape(-1, 2)
    s = _sensed(grid, sensor, pos) if sensed is None else sensed
    if lines is None:
        k = lines_of(pos, grid.shape, direction)
        lines = range(int(k.min()), int(k.max()) + 1)
    out: dict[int, list[tuple[int, int]]] = {}
    for line in lines:
        gaps = line_gaps(grid, sensor, pos, int(line), direction, sensed=s)
        if gaps:
            out[int(line)] = gaps
    return out
