"""The terrain: a boolean occupancy grid.

``GridMap.obstacles[r, c]`` is True where cell ``(r, c)`` is an obstacle; row 0 is the top row.
An optional ``weights`` array gives a terrain weight per cell (weighted coverage instances):
a move between two cells costs the mean of their weights; unweighted maps have weight 1.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import numpy.typing as npt

from .errors import InstanceError
from .types import NEIGHBOURS, Cell

__all__ = ["GridMap"]


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid (True = obstacle), with where it came from.

    >>> g = GridMap(np.array([[False, True], [False, False]]))
    >>> g.shape, g.n_free, g.is_free((0, 1))
    ((2, 2), 3, False)
    """

    obstacles: npt.NDArray[np.bool_]
    source: str | None = None
    name: str = "map"
    weights: npt.NDArray[np.float64] | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        obs = np.asarray(self.obstacles)
        if obs.ndim != 2:
            raise InstanceError(f"map: obstacles must be a 2-D array, got {obs.ndim}-D")
        if obs.shape[0] == 0 or obs.shape[1] == 0:
            raise InstanceError("map: the grid is empty (no rows or no columns)")
        obs = obs.astype(bool, copy=True)
        obs.setflags(write=False)
        object.__setattr__(self, "obstacles", obs)
        if not (~obs).any():
            where = f" ({self.source})" if self.source else ""
            raise InstanceError(f"map{where}: has no free cell")
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
            if w.shape != obs.shape:
                raise InstanceError(f"map: weights shape {w.shape} differs from the grid {obs.shape}")
            if not np.all(np.isfinite(w[~obs])) or np.any(w[~obs] <= 0):
                raise InstanceError("map: terrain weights of free cells must be finite and positive")
            w = w.copy()
            w.setflags(write=False)
            object.__setattr__(self, "weights", w)

    @cached_property
    def digest(self) -> str:
        """A short fingerprint of the terrain (size, obstacles, weights).  The plans that ``cover`` and
        ``sweep`` return record it (``meta["map_digest"]``), so ``sweepopt check`` can say when the
        map a plan is checked on is not the one it was made on.

        >>> GridMap(np.zeros((2, 2), bool)).digest == GridMap(np.zeros((2, 2), bool), name="other").digest
        True
        """
        h = hashlib.sha256(f"{self.height}x{self.width}".encode())
        h.update(np.packbits(self.obstacles).tobytes())
        if self.weights is not None:
            h.update(np.ascontiguousarray(self.weights, dtype=np.float64).tobytes())
        return h.hexdigest()[:16]

    # -- sizes ---------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.obstacles.shape[0]), int(self.obstacles.shape[1]))

    @property
    def height(self) -> int:
        return self.shape[0]

    @property
    def width(self) -> int:
        return self.shape[1]

    @cached_property
    def free(self) -> npt.NDArray[np.bool_]:
        """Boolean mask of free cells."""
        f = ~self.obstacles
        f.setflags(write=False)
        return f

    @cached_property
    def n_free(self) -> int:
        return int(self.free.sum())

    @property
    def weighted(self) -> bool:
        return self.weights is not None

    # -- cells ---------------------------------------------------------------------------------
    def in_bounds(self, cell: Cell) -> bool:
        r, c = cell
        return 0 <= r < self.height and 0 <= c < self.width

    def is_free(self, cell: Cell) -> bool:
        return self.in_bounds(cell) and not self.obstacles[cell[0], cell[1]]

    def neighbours(self, cell: Cell) -> list[Cell]:
        """Free 4-neighbours of ``cell``, clockwise from up."""
        r, c = cell
        return [(r + dr, c + dc) for dr, dc in NEIGHBOURS if self.is_free((r + dr, c + dc))]

    def move_cost(self, a: Cell, b: Cell) -> float:
        """Cost of one step from ``a`` to ``b`` (a wait costs the same as a move: 1 time unit).

        Unweighted maps: 1.  Weighted maps: mean of the two cells' weights.
        """
        if self.weights is None:
            return 1.0
        return 0.5 * (float(self.weights[a]) + float(self.weights[b]))

    def __repr__(self) -> str:
        return f"GridMap({self.name!r}, {self.height}x{self.width}, free={self.n_free})"
