"""What every figure shares: colours, the map image, axes without pyplot state, line widths."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..grid import GridMap

__all__ = ["SENSED", "RED", "OBSTACLE", "FREE", "figure_axes", "robot_colours", "map_image", "frame_axes",
           "line_width", "legend_below", "patch", "line"]

SENSED = (0.80, 0.95, 0.78)   # light green
RED = (0.93, 0.25, 0.22)      # never sensed (coverage) / contaminated (sweep)
OBSTACLE = (0.18, 0.18, 0.20)
FREE = (1.0, 1.0, 1.0)


def figure_axes(grid: GridMap, size: float = 7.0) -> Any:
    """New axes on a new ``Figure`` sized to the map (no pyplot global state)."""
    from matplotlib.figure import Figure

    h, w = grid.shape
    scale = size / max(h, w)
    fig = Figure(figsize=(max(3.0, w * scale) + 0.6, max(3.0, h * scale) + 0.8))
    return fig.add_subplot()


def robot_colours(n: int) -> list:
    import matplotlib

    cmap = matplotlib.colormaps["tab20" if n > 10 else "tab10"]
    return [cmap(i % cmap.N) for i in range(n)]


def map_image(grid: GridMap, green: np.ndarray | None = None, red: np.ndarray | None = None) -> np.ndarray:
    """RGB image of the map: obstacles dark, free white, ``green`` / ``red`` masks over free cells."""
    img = np.empty(grid.shape + (3,))
    img[:] = FREE
    if green is not None:
        img[green & grid.free] = SENSED
    if red is not None:
        img[red & grid.free] = RED
    img[grid.obstacles] = OBSTACLE
    return img


def frame_axes(ax: Any, grid: GridMap) -> None:
    ax.set_xlim(-0.5, grid.width - 0.5)
    ax.set_ylim(grid.height - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])


def line_width(grid: GridMap) -> float:
    return max(0.4, min(2.0, 60.0 / max(grid.shape)))


def patch(colour: Any, label: str) -> Any:
    """A legend entry for an area of the map image (a filled square)."""
    from matplotlib.patches import Patch

    return Patch(facecolor=colour, edgecolor="0.5", linewidth=0.5, label=label)


def line(label: str, colour: Any = "0.3", **style: Any) -> Any:
    """A legend entry for a line or a marker (``style``: ``ls``, ``marker``, ``ms``, ...)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], color=colour, label=label, **style)


def legend_below(ax: Any, handles: list) -> Any:
    """The key to a figure, below the map so that it hides nothing (saved with ``bbox_inches="tight"``)."""
    return ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=min(4, len(handles)),
                     fontsize=7, frameon=False, handlelength=1.6, columnspacing=1.2)
