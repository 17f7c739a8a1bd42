"""Coverage figures in the style of the paper's figures 2-4: tree, paths, sensed and never-sensed cells."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..grid import GridMap
from ..plan import Plan
from ..sensor import footprints
from ._common import (OBSTACLE, RED, SENSED, figure_axes, frame_axes, legend_below, line, line_width, map_image, patch,
                      robot_colours)

__all__ = ["plot_map", "plot_coverage", "save_figure", "robot_colours", "OBSTACLE", "SENSED"]  # colours re-exported

UNSENSED = RED


def plot_map(grid: GridMap, ax: Any = None, *, sensed: np.ndarray | None = None,
             unsensed: np.ndarray | None = None) -> Any:
    """Draw the map: obstacles dark, free cells white, optional sensed (green) / never-sensed (red) masks."""
    ax = figure_axes(grid) if ax is None else ax
    ax.imshow(map_image(grid, green=sensed, red=unsensed), interpolation="nearest", origin="upper")
    frame_axes(ax, grid)
    return ax


def plot_coverage(plan: Plan, grid: GridMap, ax: Any = None, *, tree: bool = True, paths: bool = True,
                  sensed: bool = True, viewpoints: bool = True, title: str | None = None,
                  legend: bool = True) -> Any:
    """Map, spanning tree(s), each robot's path in its own colour, sensed area and never-sensed cells;
    with ``viewpoints`` the cells that complete coverage added (``meta["complete"]``) as stars in the
    colour of the robot that visits them; with ``legend`` a key below the map.

    The tree joins mega-cell centres (side ``2 (2R + 1)``), so its edges may cross walls the routes go
    round; it is drawn thin and dashed, and left out once complete coverage re-toured the cycles (the
    routes no longer follow it)."""
    ax = figure_axes(grid) if ax is None else ax
    fp = footprints(grid, plan.sensor)
    covered = fp.mask(np.concatenate(plan.paths)) if sensed else None
    plot_map(grid, ax, sensed=covered, unsensed=(~covered if covered is not None else None))
    lw = line_width(grid)
    added = (plan.meta.get("complete") or {}) if isinstance(plan.meta, dict) else {}
    from ..coverage.complete import retoured as retoured_cycle

    retoured = any(retoured_cycle(f) for f in added.get("retour") or [])
    key = [patch(OBSTACLE, "obstacle")]
    if covered is not None:
        key.append(patch(SENSED, "sensed"))
        if (grid.free & ~covered).any():
            key.append(patch(UNSENSED, "never sensed"))
    if tree and plan.meta.get("trees") and not retoured:
        s = plan.sensor.side
        for edges in plan.meta["trees"]:
            for u, v in edges:
                (a, b), (c, d) = u, v
                ax.plot([b * 2 * s + s - 0.5, d * 2 * s + s - 0.5], [a * 2 * s + s - 0.5, c * 2 * s + s - 0.5],
                        color="0.45", lw=lw * 0.6, ls=(0, (3, 2)), alpha=0.7, zorder=2)
        key.append(line("spanning tree (mega-cell centres)", "0.45", lw=lw * 0.6, ls=(0, (3, 2))))
    if paths:
        cols = robot_colours(plan.n_robots)
        for p, col in zip(plan.paths, cols):
            ax.plot(p[:, 1], p[:, 0], color=col, lw=lw, zorder=3)
            ax.plot(p[0, 1], p[0, 0], "o", color=col, ms=3 + lw, mec="k", mew=0.5, zorder=4)
        key += [line("robot path (a colour each)", cols[0], lw=lw),
                line("start", cols[0], ls="none", marker="o", mec="k", mew=0.5, ms=5)]
    if viewpoints and added.get("viewpoints"):
        cols = robot_colours(plan.n_robots)
        vp = np.asarray(added["viewpoints"])
        who = added.get("robot_of_viewpoint") or [-1] * len(vp)
        ax.scatter(vp[:, 1], vp[:, 0], marker="*", s=(6 + 3 * lw) ** 2, c=[cols[r] if r >= 0 else "k" for r in who],
                   edgecolors="k", linewidths=0.6, zorder=5, label=f"{len(vp)} viewpoints added")
        key.append(line("viewpoint added for complete coverage", cols[0], ls="none", marker="*", mec="k",
                        mew=0.6, ms=9))
    if legend:
        legend_below(ax, key)
    rep = plan.report or {}
    if title is None:
        cov = rep.get("coverage")
        source = plan.meta.get("source")  # whose paths they are, where a method may keep another's
        kept = f" (paths from {source})" if source and source != plan.method.split(":")[-1] else ""
        title = (f"{plan.method}{kept}: {plan.n_robots} robot{'s' if plan.n_robots != 1 else ''}, "
                 f"R = {plan.sensor.range}")
        if cov is not None:
            title += f", makespan {rep.get('makespan')}, coverage {100 * cov:.1f} %"
            if added.get("viewpoints"):
                title += f" ({len(added['viewpoints'])} viewpoints added)"
    ax.set_title(title, fontsize=9)
    return ax


def save_figure(ax: Any, path: str | Path, dpi: int = 150) -> None:
    """Save the figure of ``ax`` and close it."""
    import matplotlib.pyplot as plt

    fig = ax.figure
    fig.tight_layout()
    fig.savefig(str(path), dpi=dpi, bbox_inches="tight")
    plt.close(fig)
