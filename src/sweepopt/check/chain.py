"""The paper's per-line chain diagnostic, on the shared sweep frame.

A sweep moves a line of robots across the map in one of four directions; the lines, their axis and
their order are those of :mod:`sweepopt.frame` (the module the planners use too), re-exported here:
line ``k`` is the ``k``-th line the sweep crosses from where it starts, a map row (``"row"``) for
vertical sweeps and a map column (``"column"``) for horizontal ones.  Positions *along* a line are
always grid indices (the column of a row line, the row of a column line), never flipped.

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
from ..frame import DIRECTIONS, check_direction, grid_index, line_axis, line_values, lines_of, n_lines
from ..grid import GridMap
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
