"""The sweep frame, defined once: the four directions, the line axis and the cross axis.

Both the planners (:mod:`sweepopt.sweep`) and the checker (:mod:`sweepopt.check`) use this module, so
that a line means the same to the plan and to its judge.

A sweep moves a line of robots across the map in one of four :data:`DIRECTIONS`.  In the *frame* every
direction is seen as top-to-bottom: the line moves from frame row 0 down to the last frame row.  A frame
row is a *line*: a map row for the vertical directions, a map column for the horizontal ones
(:attr:`Frame.axis`, ``"row"`` or ``"column"``; :attr:`Frame.cross_axis` is the other one, the axis
*along* a line).  Line ``k`` is the ``k``-th line the sweep crosses from where it starts.

======================  ==============================================  ================  ==========
direction               frame cell ``(fr, fc)`` of map cell ``(r, c)``  frame shape       line ``k``
======================  ==============================================  ================  ==========
``top-to-bottom``       ``(r, c)``                                      ``(H, W)``        row ``k``
``bottom-to-top``       ``(H - 1 - r, c)``                              ``(H, W)``        row ``H-1-k``
``left-to-right``       ``(c, r)``                                      ``(W, H)``        column ``k``
``right-to-left``       ``(W - 1 - c, r)``                              ``(W, H)``        column ``W-1-k``
======================  ==============================================  ================  ==========

Positions *along* a line are never flipped: a frame column is a map column (vertical sweeps) or a map
row (horizontal sweeps).  The four transforms are flips and a transpose, under which the square and disc
footprints and the occlusion rule are symmetric, so a plan made in the frame and mapped back is judged
the same way by the checker.

Axis names are ``"row"`` and ``"column"`` everywhere; :func:`axis_name` also reads the ``"col"`` that
reports written before this module used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .errors import UnknownOptionError
from .grid import GridMap
from .types import Cell

__all__ = [
    "DIRECTIONS",
    "AXES",
    "check_direction",
    "axis_name",
    "Frame",
    "line_axis",
    "n_lines",
    "grid_index",
    "lines_of",
    "line_values",
    "OPPOSITE",
    "ARROWS",
    "swept_direction",
]

DIRECTIONS: tuple[str, ...] = ("top-to-bottom", "bottom-to-top", "left-to-right", "right-to-left")
"""The four sweep directions; ``top-to-bottom`` is the default."""

AXES: tuple[str, ...] = ("row", "column")
"""What a line is in map terms."""

_LEGACY_AXES = {"col": "column"}


def check_direction(direction: str) -> str:
    """Return ``direction`` if it is one of :data:`DIRECTIONS`, else raise :class:`UnknownOptionError`.

    >>> check_direction("left-to-right")
    'left-to-right'
    >>> check_direction("up")
    Traceback (most recent call last):
    ...
    sweepopt.errors.UnknownOptionError: unknown direction 'up'; valid: top-to-bottom, bottom-to-top, left-to-right, right-to-left
    """
    if not isinstance(direction, str) or direction not in DIRECTIONS:
        raise UnknownOptionError(f"unknown direction {direction!r}; valid: {', '.join(DIRECTIONS)}")
    return direction


def axis_name(axis: str) -> str:
    """The canonical name (``"row"`` or ``"column"``) of an axis read from a file (``"col"`` accepted).

    >>> axis_name("col"), axis_name("row")
    ('column', 'row')
    """
    name = _LEGACY_AXES.get(axis, axis)
    if name not in AXES:
        raise UnknownOptionError(f"unknown line axis {axis!r}; valid: {', '.join(AXES)}")
    return name


@dataclass(frozen=True)
class Frame:
    """The transform between map coordinates and the top-to-bottom sweep frame.

    ``shape`` is the map's ``(height, width)``.

    >>> f = Frame("left-to-right", (2, 3))
    >>> f.frame_shape, f.to_frame_cell((1, 2)), f.to_map_cell((2, 1))
    ((3, 2), (2, 1), (1, 2))
    >>> f.axis, f.cross_axis, f.n_lines
    ('column', 'row', 3)
    """

    direction: str
    shape: tuple[int, int]

    def __post_init__(self) -> None:
        check_direction(self.direction)
        object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))

    # -- facts ------------------------------------------------------------------------------------
    @property
    def transposed(self) -> bool:
        """True when frame rows are map columns (horizontal sweeps)."""
        return self.direction in ("left-to-right", "right-to-left")

    @property
    def flipped(self) -> bool:
        """True when frame row 0 is the map's last row (or last column)."""
        return self.direction in ("bottom-to-top", "right-to-left")

    @property
    def frame_shape(self) -> tuple[int, int]:
        h, w = self.shape
        return (w, h) if self.transposed else (h, w)

    @property
    def n_lines(self) -> int:
        """How many lines the sweep crosses (frame rows)."""
        return self.frame_shape[0]

    @property
    def axis(self) -> str:
        """What a line is in map terms: ``"row"`` or ``"column"``."""
        return "column" if self.transposed else "row"

    @property
    def cross_axis(self) -> str:
        """The map axis along a line: ``"column"`` for row lines, ``"row"`` for column lines."""
        return "row" if self.transposed else "column"

    # -- arrays -----------------------------------------------------------------------------------
    def to_frame(self, array: npt.ArrayLike) -> np.ndarray:
        """A map-shaped 2-D array seen in the frame (a view where possible)."""
        a = np.asarray(array)
        if self.transposed:
            a = a.T
        if self.flipped:
            a = a[::-1]
        return a

    def to_map(self, array: npt.ArrayLike) -> np.ndarray:
        """A frame-shaped 2-D array back in map coordinates (inverse of :meth:`to_frame`)."""
        a = np.asarray(array)
        if self.flipped:
            a = a[::-1]
        if self.transposed:
            a = a.T
        return a

    def grid(self, grid: GridMap) -> GridMap:
        """The map seen in the frame, as a new :class:`GridMap` (weights follow)."""
        weights = None if grid.weights is None else np.ascontiguousarray(self.to_frame(grid.weights))
        return GridMap(np.ascontiguousarray(self.to_frame(grid.obstacles)), source=grid.source,
                       name=grid.name, weights=weights)

    # -- cells ------------------------------------------------------------------------------------
    def to_frame_cells(self, cells: npt.ArrayLike) -> np.ndarray:
        """Map cells ``(..., 2)`` to frame cells ``(..., 2)``."""
        c = np.asarray(cells, dtype=np.int64)
        r, k = c[..., 0], c[..., 1]
        if self.transposed:
            r, k = k, r
        if self.flipped:
            r = self.frame_shape[0] - 1 - r
        return np.stack([r, k], axis=-1)

    def to_map_cells(self, cells: npt.ArrayLike) -> np.ndarray:
        """Frame cells ``(..., 2)`` to map cells ``(..., 2)`` (inverse of :meth:`to_frame_cells`)."""
        c = np.asarray(cells, dtype=np.int64)
        r, k = c[..., 0], c[..., 1]
        if self.flipped:
            r = self.frame_shape[0] - 1 - r
        if self.transposed:
            r, k = k, r
        return np.stack([r, k], axis=-1)

    def to_frame_cell(self, cell: Cell) -> Cell:
        r, c = self.to_frame_cells(cell).tolist()
        return (int(r), int(c))

    def to_map_cell(self, cell: Cell) -> Cell:
        r, c = self.to_map_cells(cell).tolist()
        return (int(r), int(c))

    # -- lines ------------------------------------------------------------------------------------
    def map_line(self, line: int) -> int:
        """The map row (or column, see :attr:`axis`) of frame row ``line``."""
        return self.frame_shape[0] - 1 - int(line) if self.flipped else int(line)

    def frame_line(self, map_line: int) -> int:
        """The frame row of map row (or column) ``map_line`` (its own inverse)."""
        return self.map_line(map_line)

    def lines_of(self, cells: npt.ArrayLike) -> np.ndarray:
        """Frame line (frame row) of each map cell of ``cells`` ``(..., 2)``."""
        return self.to_frame_cells(cells)[..., 0]

    def along(self, cells: npt.ArrayLike) -> np.ndarray:
        """Position along its line (frame column, never flipped) of each map cell of ``cells``."""
        return self.to_frame_cells(cells)[..., 1]

    def line_values(self, array: npt.ArrayLike, line: int) -> np.ndarray:
        """The 1-D slice of a map-shaped array on frame line ``line``, indexed along the line."""
        return self.to_frame(array)[int(line)]


# -- the same facts as functions of (shape, direction), for callers that hold no Frame --------------
def line_axis(direction: str) -> str:
    """``"row"`` when the lines are map rows (vertical sweeps), ``"column"`` otherwise.

    >>> line_axis("top-to-bottom"), line_axis("right-to-left")
    ('row', 'column')
    """
    return Frame(direction, (1, 1)).axis


def n_lines(shape: tuple[int, int], direction: str) -> int:
    """How many lines the sweep crosses on a map of ``shape`` (H, W)."""
    return Frame(direction, shape).n_lines


def grid_index(line: int, shape: tuple[int, int], direction: str) -> int:
    """Map row (or column) of frame line ``line``; the map is its own inverse.

    >>> grid_index(0, (10, 4), "bottom-to-top"), grid_index(1, (10, 4), "right-to-left")
    (9, 2)
    """
    return Frame(direction, shape).map_line(line)


def lines_of(cells: npt.ArrayLike, shape: tuple[int, int], direction: str) -> np.ndarray:
    """Frame line of each map cell of ``cells`` ``(..., 2)`` as ``(row, col)``.

    >>> lines_of([(2, 3)], (10, 4), "bottom-to-top").tolist()
    [7]
    """
    return Frame(direction, shape).lines_of(cells)


def line_values(array: npt.ArrayLike, line: int, direction: str) -> np.ndarray:
    """The 1-D slice of an (H, W) array on frame line ``line`` (indexed along the line)."""
    a = np.asarray(array)
    return Frame(direction, a.shape).line_values(a, line)


OPPOSITE = {"top-to-bottom": "bottom-to-top", "bottom-to-top": "top-to-bottom",
            "left-to-right": "right-to-left", "right-to-left": "left-to-right"}
"""Each direction's reverse."""

ARROWS = {"top-to-bottom": "\u2193", "bottom-to-top": "\u2191", "left-to-right": "\u2192", "right-to-left": "\u2190"}
"""The arrow figures show beside a direction."""


def swept_direction(paths, map_shape: tuple[int, int], direction: str) -> str:
    """The way a sweep's line went: ``direction``, or its opposite when the lines were passed in reverse.

    A line is passed when robots stand on it for the last time (the approach to a far start line
    crosses lines too, but the line passes them again later).  When the order of those last times
    runs against the frame's line order (a rank correlation below -0.5), the line went the other way:
    a sweep from given starts clears from where the robots stand, whatever the frame.  Plans that
    barely move keep ``direction``.
    """
    frame = Frame(check_direction(direction), map_shape)
    last = np.full(frame.n_lines, -1, dtype=np.int64)  # per frame line, the last step a robot stood on it
    for p in paths:
        rows = frame.to_frame_cells(np.asarray(p, dtype=np.int64).reshape(-1, 2))[:, 0]
        np.maximum.at(last, rows, np.arange(len(rows)))
    times = last[last >= 0].astype(float)  # in line order
    if len(times) < 3 or np.ptp(times) == 0:
        return direction
    rank = np.argsort(np.argsort(times, kind="stable"), kind="stable").astype(float)
    corr = np.corrcoef(np.arange(len(times), dtype=float), rank)[0, 1]
    return OPPOSITE[direction] if corr < -0.5 else direction
