"""The sweep frame: every sweep direction seen as top-to-bottom.

The sweep pipeline reasons in one frame only, where the line of robots moves from frame row 0 down to
the last frame row.  :class:`Frame` maps a map (and cells) of any of the four directions into that frame
and back; it is written once here and used everywhere in :mod:`sweepopt.sweep`.

======================  ==========================================  =============================
direction               frame cell ``(fr, fc)`` of map cell ``(r, c)``  frame shape
======================  ==========================================  =============================
``top-to-bottom``       ``(r, c)``                                  ``(H, W)``
``bottom-to-top``       ``(H - 1 - r, c)``                          ``(H, W)``
``left-to-right``       ``(c, r)``                                  ``(W, H)``
``right-to-left``       ``(W - 1 - c, r)``                          ``(W, H)``
======================  ==========================================  =============================

A frame row is a *line* across the sweep direction: a map row for the vertical directions, a map
column for the horizontal ones.  The four transforms are flips and a transpose, under which the square
and disc footprints and the occlusion rule are symmetric, so a plan made in the frame and mapped back is
judged the same way by the checker.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..errors import UnknownOptionError
from ..grid import GridMap
from ..instance import DIRECTIONS
from ..types import Cell

__all__ = ["Frame", "DIRECTIONS", "check_direction"]


def check_direction(direction: str) -> str:
    """Return ``direction`` if it is one of :data:`DIRECTIONS`, else raise :class:`UnknownOptionError`."""
    if direction not in DIRECTIONS:
        raise UnknownOptionError(f"unknown direction {direction!r}; valid: {', '.join(DIRECTIONS)}")
    return direction


@dataclass(frozen=True)
class Frame:
    """The transform between map coordinates and the top-to-bottom sweep frame.

    ``shape`` is the map's ``(height, width)``.

    >>> f = Frame("left-to-right", (2, 3))
    >>> f.frame_shape, f.to_frame_cell((1, 2)), f.to_map_cell((2, 1))
    ((3, 2), (2, 1), (1, 2))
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
    def axis(self) -> str:
        """What a line is in map terms: ``"row"`` or ``"column"``."""
        return "column" if self.transposed else "row"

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

    def map_line(self, line: int) -> int:
        """The map row (or column, see :attr:`axis`) of frame row ``line``."""
        return self.frame_shape[0] - 1 - int(line) if self.flipped else int(line)

    def frame_line(self, map_line: int) -> int:
        """The frame row of map row (or column) ``map_line`` (its own inverse)."""
        return self.map_line(map_line)
