"""Coverage figures in the style of the paper's figures 2-4: tree, paths, sensed and never-sensed cells."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..grid import GridMap
from ..plan import Plan
from ..sensor import footprints

__all__ = ["plot_map", "plot_coverage", "save_figure", "robot_colours"]

SENSED = (0.80, 0.95, 0.78)   # light green
UNSENSED = (0.93, 0.25, 0.22)  # red
OBSTACLE = (0.18, 0.18, 0.20)
FREE = (1.0, 1.0, 1.0)


def _axes(ax: Any, grid: GridMap, size: float = 7.0) -> Any:
    if ax is None:
        import matplotlib.pyplot as plt

        h, w = grid.shape
        scale = size / max(h, w)
        _, ax = plt.subplots(figsize=(max(3.0, w * scale) + 0.5, max(3.0, h * scale) + 0.5))
    return ax


def robot_colours(n: int) -> list:
    import matplotlib

    cmap = matplotlib.colormaps["tab20" if n > 10 else "tab10"]
    return [cmap(i % cmap.N) for i in range(n)]


def plot_map(grid: GridMap, ax: Any = None, *, sensed: np.ndarray | None = None,
             unsensed: np.ndarray | None = None) -> Any:
    """Draw the map: obstacles dark, free cells white, optional sensed (green) / never-sensed (red) masks."""
    ax = _axes(ax, grid)
    img = np.empty(grid.shape + (3,))
    img[:] = FREE
    if sensed is not None:
        img[sensed & grid.free] = SENSED
    if unsensed is not None:
        img[unsensed & grid.free] = UNSENSED
    img[grid.obstacles] = OBSTACLE
    ax.imshow(img, interpolation="nearest", origin="upper")
    ax.set_xlim(-0.5, grid.width - 0.5)
    ax.set_ylim(grid.height - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])
    return ax


def plot_coverage(plan: Plan, grid: GridMap, ax: Any = None, *, tree: bool = True, paths: bool = True,
                  sensed: bool = True, title: str | None = None) -> Any:
    """Map, spanning tree(s), each robot's path in its own colour, sensed area and never-sensed cells."""
    ax = _axes(ax, grid)
    fp = footprints(grid, plan.sensor)
    covered = fp.mask(np.concatenate(plan.paths)) if sensed else None
    plot_map(grid, ax, sensed=covered, unsensed=(~covered if covered is not None else None))
    lw = max(0.4, min(2.0, 60.0 / max(grid.shape)))
    if tree and plan.meta.get("trees"):
        s = plan.sensor.side
        for edges in plan.meta["trees"]:
            for u, v in edges:
                (a, b), (c, d) = u, v
                ax.plot([b * 2 * s + s - 0.5, d * 2 * s + s - 0.5], [a * 2 * s + s - 0.5, c * 2 * s + s - 0.5],
                        color="0.45", lw=lw * 0.8, zorder=2)
    if paths:
        for p, col in zip(plan.paths, robot_colours(plan.n_robots)):
            ax.plot(p[:, 1], p[:, 0], color=col, lw=lw, zorder=3)
            ax.plot(p[0, 1], p[0, 0], "o", color=col, ms=3 + lw, mec="k", mew=0.5, zorder=4)
    rep = plan.report or {}
    if title is None:
        cov = rep.get("coverage")
        title = f"{plan.method}: {plan.n_robots} robots, R = {plan.sensor.range}"
        if cov is not None:
            title += f", makespan {rep.get('makespan')}, coverage {100 * cov:.1f} %"
    ax.set_title(title, fontsize=9)
    return ax


def save_figure(ax: Any, path: str | Path, dpi: int = 150) -> None:
    """Save the figure of ``ax`` and close it."""
    import matplotlib.pyplot as plt

    fig = ax.figure
    fig.tight_layout()
    fig.savefig(str(path), dpi=dpi)
    plt.close(fig)
