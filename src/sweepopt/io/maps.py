"""Map loaders: MovingAI ``.map``, plain ASCII grids and PNG images.

MovingAI: a header (``type``, ``height``, ``width``, ``map``), then ``height`` rows of ``width``
characters; ``.`` ``G`` ``S`` are free, ``@`` ``O`` ``T`` ``W`` are obstacles.
ASCII: rows of ``.`` (free) and ``#`` (obstacle), every row the same length; blank lines and lines
starting with ``;`` are ignored.  PNG: dark pixels (luminance < 0.5) are obstacles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InstanceError, MapFormatError
from ..grid import GridMap
from ..registry import INSTANCE_LOADERS

__all__ = ["load_map", "load_grid", "parse_movingai", "parse_ascii", "MOVINGAI_FREE", "MOVINGAI_BLOCKED"]

MOVINGAI_FREE = frozenset(".GS")
MOVINGAI_BLOCKED = frozenset("@OTW")
ASCII_FREE = frozenset(".")
ASCII_BLOCKED = frozenset("#")


def _rows_to_grid(rows: list[str], free: frozenset[str], blocked: frozenset[str], where: str,
                  first_line: int | list[int]) -> np.ndarray:
    # the file line of each row: consecutive from ``first_line``, or listed when lines were skipped
    line_of = first_line if isinstance(first_line, list) else list(range(first_line, first_line + len(rows)))
    if not rows:
        raise MapFormatError(f"{where}: no map rows")
    width = len(rows[0])
    for i, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(
                f"{where}:{line_of[i]}: row {i} has {len(row)} characters, expected {width} "
                "(ragged map; every row must have the same length)"
            )
    chars = np.array([list(r) for r in rows], dtype="<U1")
    known = np.isin(chars, list(free | blocked))
    if not known.all():
        r, c = map(int, np.argwhere(~known)[0])
        valid = "".join(sorted(free)) + " free, " + "".join(sorted(blocked)) + " obstacle"
        raise MapFormatError(
            f"{where}:{line_of[r]}: unknown character {str(chars[r, c])!r} at row {r}, column {c} "
            f"(valid: {valid})"
        )
    return np.isin(chars, list(blocked))


def parse_movingai(text: str, where: str = "<map>") -> np.ndarray:
    """Parse MovingAI map text into an obstacle array."""
    lines = text.splitlines()
    header: dict[str, str] = {}
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        if line == "map":
            break
        key, _, value = line.partition(" ")
        header[key] = value.strip()
    else:
        raise MapFormatError(f"{where}: no 'map' line: not a MovingAI map (header type/height/width/map)")
    try:
        h, w = int(header["height"]), int(header["width"])
    except KeyError as e:
        raise MapFormatError(f"{where}: header lacks {e.args[0]!r}") from None
    except ValueError:
        raise MapFormatError(f"{where}: height/width are not integers") from None
    rows = [ln.rstrip("\r\n") for ln in lines[i:]]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != h:
        raise MapFormatError(f"{where}: header says height {h}, file has {len(rows)} map rows")
    obs = _rows_to_grid(rows, MOVINGAI_FREE, MOVINGAI_BLOCKED, where, first_line=i + 1)
    if obs.shape[1] != w:
        raise MapFormatError(f"{where}: header says width {w}, rows have {obs.shape[1]} characters")
    return obs


def parse_ascii(text: str, where: str = "<map>") -> np.ndarray:
    """Parse a plain ASCII grid (``.`` free, ``#`` obstacle) into an obstacle array."""
    rows: list[str] = []
    lines: list[int] = []
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.rstrip("\r\n").rstrip()
        if not s or s.startswith(";"):
            continue
        lines.append(n)
        rows.append(s)
    return _rows_to_grid(rows, ASCII_FREE, ASCII_BLOCKED, where, first_line=lines)


def _load_png(path: Path) -> np.ndarray:
    import matplotlib.image as mpimg

    try:
        img = np.asarray(mpimg.imread(str(path)), dtype=float)
    except Exception as e:  # noqa: BLE001 - any decoder failure is a bad file
        raise MapFormatError(f"{path}: cannot read PNG image ({e})") from None
    if img.ndim == 3:
        rgb = img[..., :3]
        lum = rgb @ np.array([0.299, 0.587, 0.114])
        if img.shape[2] == 4:  # transparent pixels count as free
            lum = np.where(img[..., 3] < 0.5, 1.0, lum)
    else:
        lum = img
    if lum.max() > 1.0:
        lum = lum / 255.0
    return lum < 0.5


def load_map(path: str | Path) -> GridMap:
    """Load a map file, choosing the format by content and suffix.

    ``.png`` is an image; a file whose first line starts with ``type`` is MovingAI; anything else is
    a plain ASCII grid.
    """
    p = Path(path)
    if not p.exists():
        raise InstanceError(f"{p}: map file not found")
    if p.is_dir():
        raise InstanceError(f"{p}: is a folder, not a map file")
    if p.suffix.lower() == ".png":
        obs = _load_png(p)
    else:
        try:
            text = p.read_text()
        except UnicodeDecodeError:
            raise MapFormatError(f"{p}: not a text map (use .map, .txt or .png)") from None
        first = next((ln.strip() for ln in text.splitlines() if ln.strip()), "")
        if first.startswith("type") or p.suffix.lower() == ".map":
            obs = parse_movingai(text, str(p))
        else:
            obs = parse_ascii(text, str(p))
    return GridMap(obs, source=str(p), name=p.stem)


def load_grid(path: str | Path) -> GridMap:
    """The grid of a map file, or of a file in a registered instance format (its map, weights included).

    What a plan's ``map.source`` names: a bare map, or a published benchmark instance whose loader
    (in :data:`~sweepopt.registry.INSTANCE_LOADERS`) builds the map with its terrain weights.
    """
    name = Path(path).name.lower()
    for suffix in sorted(INSTANCE_LOADERS, key=len, reverse=True):
        if name.endswith(suffix):
            return INSTANCE_LOADERS[suffix](Path(path)).grid
    return load_map(path)
