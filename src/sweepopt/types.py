"""The names of the grid types, defined once.

Axis order everywhere: a cell is ``(row, col)``, row 0 at the top, col 0 at the left.
A path is a sequence of cells, one per time step; waits are repeated cells.
As arrays, a path is an integer array of shape ``(T + 1, 2)`` with columns ``row, col``.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

__all__ = ["Cell", "Path", "PathArray", "NEIGHBOURS"]

Cell: TypeAlias = tuple[int, int]
"""A grid cell as ``(row, col)``."""

Path: TypeAlias = list[Cell]
"""One position per time step."""

PathArray: TypeAlias = npt.NDArray[np.int64]
"""A path as an ``(T + 1, 2)`` integer array of ``(row, col)``."""

NEIGHBOURS: tuple[Cell, ...] = ((-1, 0), (0, 1), (1, 0), (0, -1))
"""The four moves, clockwise from up: N, E, S, W."""
