"""Zones along a line and the row-scan minimum team (the paper's section 2.3).

A *zone* is a maximal run of free cells on a line across the sweep direction (a frame row, see
:mod:`.frame`).  A zone of width ``w`` needs ``ceil(w / (2R + 1))`` robots: one robot senses ``2R + 1``
cells of its line.  The team needs at least the largest sum of needs over all lines: the row-scan
bound.  It is a lower bound; whether that many suffice is for the checker to say.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import InstanceError
from ..grid import GridMap
from ..sensor import Sensor
from .frame import Frame, check_direction

__all__ = ["Zone", "MinRobots", "row_zones", "line_zones", "zone_need", "min_robots"]


@dataclass(frozen=True)
class Zone:
    """A run of free cells ``start..end`` (inclusive) on one line, and the robots it needs.

    Positions are along the line, in the coordinates the zone was made in (frame columns for
    :func:`row_zones`, map columns or rows for :attr:`MinRobots.zones`).
    """

    start: int
    end: int
    need: int

    @property
    def width(self) -> int:
        return self.end - self.start + 1

    def to_dict(self) -> dict:
        return {"start": self.start, "end": self.end, "width": self.width, "need": self.need}


def zone_need(width: int | npt.ArrayLike, radius: int) -> int | np.ndarray:
    """Robots a zone of ``width`` cells needs at range ``radius``: ``ceil(width / (2R + 1))``.

    >>> zone_need(9, 1), zone_need(7, 3), zone_need(8, 3)
    (3, 1, 2)
    """
    side = 2 * int(radius) + 1
    w = np.asarray(width)
    out = -(-w // side)
    return int(out) if out.ndim == 0 else out


def row_zones(free_row: npt.ArrayLike, radius: int) -> list[Zone]:
    """The zones of one line, left to right, given its free-cell mask.

    >>> [z.to_dict() for z in row_zones([1, 1, 1, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1], 1)]
    [{'start': 0, 'end': 2, 'width': 3, 'need': 1}, {'start': 4, 'end': 12, 'width': 9, 'need': 3}]
    """
    f = np.asarray(free_row, dtype=bool)
    padded = np.concatenate([[False], f, [False]])
    d = np.diff(padded.astype(np.int8))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    needs = zone_need(ends - starts + 1, radius)
    return [Zone(int(a), int(b), int(n)) for a, b, n in zip(starts, ends, np.atleast_1d(needs))]


def _line_counts(free: np.ndarray, radius: int) -> np.ndarray:
    """Sum of zone needs per row of ``free`` (vectorised over all rows)."""
    h, w = free.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = free
    d = np.diff(padded, axis=1)
    rs, cs = np.nonzero(d == 1)
    _, ce = np.nonzero(d == -1)  # same row order: np.nonzero walks rows first, runs alternate
    widths = ce - cs
    return np.bincount(rs, weights=zone_need(widths, radius), minlength=h).astype(np.int64)


def line_zones(grid: GridMap, line: int, radius: int, frame: Frame | None = None) -> list[Zone]:
    """Zones of frame row ``line`` of ``grid`` (``frame`` = None: the grid is already in the frame)."""
    free = grid.free if frame is None else frame.to_frame(grid.free)
    return row_zones(free[line], radius)


@dataclass(frozen=True, eq=False)
class MinRobots:
    """The row-scan bound of a map for one sensor and sweep direction.

    ``count`` is the bound; ``line`` the map row (``axis == "row"``) or map column (``axis ==
    "column"``) that sets it, the first such line in the sweep direction; ``zones`` that line's zones
    (positions along the line in map coordinates, left to right / top to bottom); ``counts[k]`` the sum
    of needs of map line ``k``.
    """

    count: int
    line: int
    axis: str
    direction: str
    radius: int
    zones: tuple[Zone, ...]
    counts: npt.NDArray[np.int64]

    @property
    def widths(self) -> list[int]:
        return [z.width for z in self.zones]

    @property
    def needs(self) -> list[int]:
        return [z.need for z in self.zones]

    def to_dict(self) -> dict:
        return {
            "count": self.count,
            "line": self.line,
            "axis": self.axis,
            "direction": self.direction,
            "range": self.radius,
            "zones": [z.to_dict() for z in self.zones],
            "counts": self.counts.tolist(),
        }


def min_robots(grid: GridMap, sensor: Sensor | int, direction: str = "top-to-bottom") -> MinRobots:
    """The row-scan minimum team for sweeping ``grid`` in ``direction``.

    ``sensor`` is a :class:`~sweepopt.Sensor` or a range in cells.

    >>> g = GridMap(np.array([[0, 0, 0, 1] + [0] * 9, [1] * 6 + [0] * 7], bool))
    >>> m = min_robots(g, 1)
    >>> m.count, m.line, m.axis, m.needs, m.counts.tolist()
    (4, 0, 'row', [1, 3], [4, 3])
    """
    check_direction(direction)
    if isinstance(sensor, Sensor):
        radius = sensor.range
    elif isinstance(sensor, (int, np.integer)) and not isinstance(sensor, bool):
        radius = int(sensor)
    else:
        raise InstanceError(f"sensor must be a Sensor or a range in cells, got {sensor!r}")
    if radius < 0:
        raise InstanceError(f"sensor range must be >= 0, got {radius}")
    frame = Frame(direction, grid.shape)
    free = frame.to_frame(grid.free)
    per_frame_line = _line_counts(np.ascontiguousarray(free), radius)
    k = int(np.argmax(per_frame_line))
    zones = row_zones(free[k], radius)
    # positions along a line are never flipped: frame columns are map columns (or map rows)
    map_line = frame.map_line(k)
    counts = per_frame_line[::-1].copy() if frame.flipped else per_frame_line.copy()
    counts.setflags(write=False)
    return MinRobots(
        count=int(per_frame_line[k]),
        line=map_line,
        axis=frame.axis,
        direction=direction,
        radius=radius,
        zones=tuple(zones),
        counts=counts,
    )
