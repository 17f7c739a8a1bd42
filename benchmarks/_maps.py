"""The maps a benchmark script runs on: the ``.map`` files of a folder, by name, up to a side length; and the
published MIP-MCPP instances."""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from sweepopt.errors import SweepoptError
from sweepopt.grid import GridMap
from sweepopt.io.maps import load_map


def maps_in(folder: Path, keep: Callable[[str], bool] | None = None, max_side: int = 256) -> list[tuple[Path, GridMap]]:
    """``(path, grid)`` of every ``.map`` file of ``folder`` (by name) whose stem ``keep`` accepts
    (default: all) and whose longer side is at most ``max_side``.

    A folder that is missing, holds no ``.map`` file, or none that ``keep`` and ``max_side`` let through,
    and a map that does not load, end the script with one line on stderr and exit code 2: a benchmark
    that prints an empty table reads like a result.
    """
    folder = Path(folder)
    files = sorted(folder.glob("*.map")) if folder.is_dir() else []
    if not files:
        _fail(f"{folder}: {'no .map file in this folder' if folder.is_dir() else 'no such folder'}; "
              f"give the MovingAI maps folder, such as ../shared/benchmarks/maps")
    out = []
    for f in files:
        if keep is not None and not keep(f.stem):
            continue
        try:
            grid = load_map(f)
        except SweepoptError as e:
            _fail(f"{f}: {e}")
        if max(grid.shape) <= max_side:
            out.append((f, grid))
    if not out:
        _fail(f"{folder}: none of its {len(files)} maps is selected (check --only and --max-side {max_side})")
    return out


#: the mcpp folder beside the project's checkout (``../shared/benchmarks/mcpp``), the scripts' default
DEFAULT_MCPP = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "mcpp"


def mcpp_instances(folder: Path | str) -> Path:
    """The MIP-MCPP instance folder of the mcpp folder ``folder``; a missing one ends the script with one line on
    stderr and exit code 2."""
    base = Path(folder) / "mip-mcpp" / "instances"
    if not base.exists():
        _fail(f"{base} not found: pass the mcpp folder (../shared/benchmarks/mcpp)")
    return base


def _fail(message: str) -> None:
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)
