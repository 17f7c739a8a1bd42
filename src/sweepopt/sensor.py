"""The sensor: range, footprint shape and occlusion, and the vectorised footprint model.

A robot at cell ``p`` senses cell ``q`` when ``q`` is free, within range and visible:

* within range: ``max(|dr|, |dc|) <= R`` for ``square``; ``dr**2 + dc**2 <= R**2`` for ``disc``;
* visible (``occlusion=True``): no obstacle cell other than ``p`` and ``q`` meets the closed segment
  between the centres of ``p`` and ``q``, a cell touched only at a corner included (strict supercover).

For each range the offsets in the footprint and, per offset, the cells its ray crosses are computed once
(exactly, with rational arithmetic); a footprint is then a numpy gather over positions.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from .errors import InstanceError
from .grid import GridMap
from .types import Cell

__all__ = ["Sensor", "Footprints", "footprints", "footprint_offsets", "ray_cells", "SHAPES"]

SHAPES = ("square", "disc")


@dataclass(frozen=True)
class Sensor:
    """Range in cells, footprint shape and whether obstacles occlude.

    >>> Sensor(range=1).side
    3
    """

    range: int = 1
    shape: str = "square"
    occlusion: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.range, bool) or not isinstance(self.range, (int, np.integer)):
            raise InstanceError(f"sensor.range must be an integer number of cells, got {self.range!r}")
        if self.range < 0:
            raise InstanceError(f"sensor.range must be >= 0, got {self.range}")
        object.__setattr__(self, "range", int(self.range))
        if self.shape not in SHAPES:
            raise InstanceError(f"sensor.shape must be one of {', '.join(SHAPES)}, got {self.shape!r}")
        if not isinstance(self.occlusion, (bool, np.bool_)):
            raise InstanceError(f"sensor.occlusion must be true or false, got {self.occlusion!r}")
        object.__setattr__(self, "occlusion", bool(self.occlusion))

    @property
    def side(self) -> int:
        """Side ``2R + 1`` of the square a robot senses from its centre (the STC sub-cell)."""
        return 2 * self.range + 1

    def to_dict(self) -> dict:
        return {"range": self.range, "shape": self.shape, "occlusion": self.occlusion}

    @classmethod
    def from_dict(cls, d: dict) -> "Sensor":
        unknown = set(d) - {"range", "shape", "occlusion"}
        if unknown:
            raise InstanceError(f"sensor: unknown key(s) {', '.join(sorted(unknown))}; valid: range, shape, occlusion")
        return cls(**d)


def ray_cells(dr: int, dc: int) -> list[Cell]:
    """Cells, other than both ends, that the closed segment from (0, 0) to (dr, dc) meets.

    Strict supercover: a cell touched only at a corner counts.

    >>> ray_cells(1, 1)
    [(0, 1), (1, 0)]
    >>> ray_cells(0, 3)
    [(0, 1), (0, 2)]
    """
    out: list[Cell] = []
    half = Fraction(1, 2)
    for i in range(min(0, dr), max(0, dr) + 1):
        for j in range(min(0, dc), max(0, dc) + 1):
            if (i, j) in ((0, 0), (dr, dc)):
                continue
            lo, hi = Fraction(0), Fraction(1)
            ok = True
            for d, k in ((dr, i), (dc, j)):
                if d == 0:
                    if abs(k) > half:
                        ok = False
                        break
                else:
                    a, b = (k - half) / d, (k + half) / d
                    if a > b:
                        a, b = b, a
                    lo, hi = max(lo, a), min(hi, b)
            if ok and lo <= hi:
                out.append((i, j))
    return sorted(out)


@lru_cache(maxsize=None)
def footprint_offsets(radius: int, shape: str, occlusion: bool,
                      within: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Footprint offsets (K, 2) and their ray cells padded with (0, 0) to (K, L, 2).

    ``within=(height, width)`` keeps only the offsets that can join two cells of such a map
    (``|dr| < height``, ``|dc| < width``): a footprint is never larger than the map, so a range far
    beyond it costs no more than the map.
    """
    offs = []
    hr = radius if within is None else min(radius, within[0] - 1)
    wr = radius if within is None else min(radius, within[1] - 1)
    for dr in range(-hr, hr + 1):
        for dc in range(-wr, wr + 1):
            if shape == "disc" and dr * dr + dc * dc > radius * radius:
                continue
            offs.append((dr, dc))
    offsets = np.array(offs, dtype=np.int64).reshape(-1, 2)
    if not occlusion:
        return offsets, np.zeros((len(offs), 1, 2), dtype=np.int64)
    rays = [ray_cells(dr, dc) for dr, dc in offs]
    length = max(1, max(len(r) for r in rays))
    padded = np.zeros((len(offs), length, 2), dtype=np.int64)
    for k, r in enumerate(rays):
        if r:
            padded[k, : len(r)] = r
    return offsets, padded


class Footprints:
    """Footprints of one sensor on one map, computed vectorised over positions.

    Positions must be free cells.  Results are flat cell indices ``r * width + c``.
    """

    def __init__(self, grid: GridMap, sensor: Sensor) -> None:
        self.grid = grid
        self.sensor = sensor
        self.offsets, self.rays = footprint_offsets(sensor.range, sensor.shape, sensor.occlusion, grid.shape)
        self._cache: dict[int, np.ndarray] = {}

    def pairs(self, cells: npt.ArrayLike, chunk: int = 20000) -> tuple[np.ndarray, np.ndarray]:
        """All sensed pairs for positions ``cells`` (n, 2): ``(position index, flat target index)``."""
        pos = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        h, w = self.grid.shape
        obs = self.grid.obstacles
        obs_flat = obs.ravel()
        occlude = self.sensor.occlusion and self.sensor.range > 0
        # ray cells as flat offsets: they lie in the box spanned by p and q, so p + offset is on the
        # map whenever p and q are, and is only looked up for such pairs (memory O(pairs x L))
        ray_flat = self.rays[..., 0] * w + self.rays[..., 1]  # (K, L)
        chunk = max(64, min(chunk, 4_000_000 // max(1, ray_flat.size)))
        owners, targets = [], []
        for s in range(0, len(pos), chunk):
            p = pos[s : s + chunk]
            t = p[:, None, :] + self.offsets[None, :, :]  # (n, K, 2)
            inb = (t[..., 0] >= 0) & (t[..., 0] < h) & (t[..., 1] >= 0) & (t[..., 1] < w)
            tr = np.clip(t[..., 0], 0, h - 1)
            tc = np.clip(t[..., 1], 0, w - 1)
            ok = inb & ~obs[tr, tc]
            i, k = np.nonzero(ok)
            if occlude and len(i):
                p_flat = p[i, 0] * w + p[i, 1]
                seen = ~obs_flat[p_flat[:, None] + ray_flat[k]].any(axis=1)
                i, k = i[seen], k[seen]
            owners.append(i + s)
            targets.append(tr[i, k] * w + tc[i, k])
        if not owners:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(owners), np.concatenate(targets)

    def footprint(self, cell: Cell) -> np.ndarray:
        """Flat indices of the free cells sensed from ``cell`` (cached)."""
        key = cell[0] * self.grid.width + cell[1]
        fp = self._cache.get(key)
        if fp is None:
            _, fp = self.pairs([cell])
            self._cache[key] = fp
        return fp

    def mask(self, cells: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Boolean (H, W) mask: union of the footprints of ``cells``."""
        out = np.zeros(self.grid.height * self.grid.width, dtype=bool)
        pos = np.unique(np.asarray(cells, dtype=np.int64).reshape(-1, 2), axis=0)
        _, t = self.pairs(pos)
        out[t] = True
        return out.reshape(self.grid.shape)

    def counts(self, cells: npt.ArrayLike) -> npt.NDArray[np.int64]:
        """(H, W) array: how many of ``cells`` (with repetition) sense each cell."""
        pos = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
        _, t = self.pairs(pos)
        return np.bincount(t, minlength=self.grid.height * self.grid.width).reshape(self.grid.shape)

    def step_masks(self, positions: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Per-step sensed sets: ``positions`` (T, N, 2) -> bool (T, H*W)."""
        p = np.asarray(positions, dtype=np.int64)
        t_steps, n = p.shape[:2]
        owner, target = self.pairs(p.reshape(-1, 2))
        out = np.zeros((t_steps, self.grid.height * self.grid.width), dtype=bool)
        out[owner // n, target] = True
        return out


_CACHE: "weakref.WeakKeyDictionary[GridMap, dict[Sensor, Footprints]]" = weakref.WeakKeyDictionary()


def footprints(grid: GridMap, sensor: Sensor) -> Footprints:
    """The (cached) footprint model of ``sensor`` on ``grid``."""
    per_grid = _CACHE.setdefault(grid, {})
    fp = per_grid.get(sensor)
    if fp is None:
        fp = per_grid[sensor] = Footprints(grid, sensor)
    return fp
