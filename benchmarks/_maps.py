"""The maps a benchmark script runs on: the ``.map`` files of a folder, by name, up to a side length."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from sweepopt.grid import GridMap
from sweepopt.io.maps import load_map


def maps_in(folder: Path, keep: Callable[[str], bool] | None = None, max_side: int = 256) -> list[tuple[Path, GridMap]]:
    """``(path, grid)`` of every ``.map`` file of ``folder`` (by name) whose stem ``keep`` accepts
    (default: all) and whose longer side is at most ``max_side``."""
    out = []
    for f in sorted(Path(folder).glob("*.map")):
        if keep is not None and not keep(f.stem):
            continue
        grid = load_map(f)
        if max(grid.shape) <= max_side:
            out.append((f, grid))
    return out
