"""Sweep figures in the style of the paper's figures 5, 7 and 9.

* :func:`plot_sweep`: the map with each robot's path in its own colour, sync points (blue), waypoints
  (orange), starts (circles) and ends of the paths (squares: the goals of a finished sweep), and the cells left contaminated (red);
* :func:`plot_sweep_step`: the sensed (light green) and contaminated (red) areas at one step, with the
  robots and their footprints;
* :func:`animate_sweep`: a GIF of the contaminated area, step by step.

Every function takes ``ax=None`` and returns the axes.  Figures are made with
:class:`matplotlib.figure.Figure` directly, so nothing is left in pyplot's state.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..check.contamination import iter_contamination, simulate
from ..frame import ARROWS, swept_direction
from ..grid import GridMap
from ..errors import InstanceError
from ..plan import Plan
from ._common import (OBSTACLE, RED, SENSED, figure_axes, frame_axes, legend_below, line, line_width, map_image, patch,
                      robot_colours)

__all__ = ["plot_sweep", "plot_sweep_step", "animate_sweep", "save_sweep_figure", "SYNC", "WAYPOINT"]

SYNC = "#1f5fd6"       # blue
WAYPOINT = "#ff8c00"   # orange
CONTAMINATED = RED
DENSE_MARKERS = 150
"""Above this many sync or waypoint cells, :func:`plot_sweep` draws them small and light."""
SYNC_LABELS = {None: "sync point (robots wait for each other)",
               "relay": "stop (a robot waits for its neighbours)"}
"""The key's name for the sync cells, by ``plan.meta["pacing"]``: the relay pacing has each robot wait only for
the robots whose footprints join its own, the others wait for the whole line."""

_figure_axes = figure_axes
_colours = robot_colours
_frame_ax = frame_axes
_lw = line_width


def _image(grid: GridMap, sensed: np.ndarray | None = None, contaminated: np.ndarray | None = None) -> np.ndarray:
    return map_image(grid, green=sensed, red=contaminated)


def _left_contaminated(plan: Plan, grid: GridMap) -> np.ndarray | None:
    """The cells the checker left contaminated at the end, or ``None`` when it left none (or did not run).  A
    report lists at most ``MAX_CELLS`` of them; when it says its list was cut, the contamination is simulated
    again, so that the figure shows every one."""
    rep = plan.report or {}
    cells = rep.get("contaminated_cells")
    if not cells:
        return None
    if rep.get("contaminated_cells_truncated") or int(rep.get("contaminated_end") or 0) > len(cells):
        return simulate(grid, plan.sensor, plan.positions(), max_events=0).left
    mask = np.zeros(grid.shape, dtype=bool)
    a = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    mask[a[:, 0], a[:, 1]] = True
    return mask


def plot_sweep(plan: Plan, grid: GridMap, ax: Any = None, *, title: str | None = None, legend: bool = True) -> Any:
    """Map, paths (one colour per robot), sync points (blue), waypoints (orange), starts and goals, the
    direction with an arrow in the title; with ``legend`` a key below the map.

    Cells the checker left contaminated at the end (``plan.report["contaminated_cells"]``) are red.
    """
    ax = _figure_axes(grid) if ax is None else ax
    left = _left_contaminated(plan, grid)
    ax.imshow(_image(grid, contaminated=left), interpolation="nearest", origin="upper")
    lw = _lw(grid)
    ms = 2.0 + 2.5 * lw
    cols = _colours(plan.n_robots)
    for p, col in zip(plan.paths, cols):
        ax.plot(p[:, 1], p[:, 0], color=col, lw=lw, zorder=3)
        ax.plot(p[0, 1], p[0, 0], "o", color=col, ms=ms, mec="k", mew=0.6, zorder=5)
        ax.plot(p[-1, 1], p[-1, 0], "s", color=col, ms=ms, mec="k", mew=0.6, zorder=5)
    key = [patch(OBSTACLE, "obstacle"), line("robot path (a colour each)", cols[0], lw=lw),
           line("start", cols[0], ls="none", marker="o", mec="k", mew=0.6, ms=5),
           line("end of path", cols[0], ls="none", marker="s", mec="k", mew=0.6, ms=5)]
    labels = {"sync": SYNC_LABELS.get(plan.meta.get("pacing"), SYNC_LABELS[None]), "waypoint": "waypoint"}
    on_paths = {(int(r), int(c)) for p in plan.paths for r, c in p}
    for kind, colour, marker in (("sync", SYNC, "D"), ("waypoint", WAYPOINT, "o")):
        # a plan that is secure before its last stage ends there: the stops no path reaches are not drawn
        cells = [c for s in plan.sync if s.get("kind") == kind for c in s.get("cells", [])
                 if (int(c[0]), int(c[1])) in on_paths]
        if cells:
            # one marker per cell (a stop taken on many stages is drawn once); where they are dense (the
            # milp method has stops on every stage) small and light, so that the paths stay readable
            a = np.unique(np.asarray(cells, dtype=np.int64).reshape(-1, 2), axis=0).astype(float)
            dense = len(a) > DENSE_MARKERS
            ax.plot(a[:, 1], a[:, 0], marker, color=colour, ms=(0.35 if dense else 0.7) * ms,
                    mec="none" if dense else "white", mew=0.3, ls="none", alpha=0.55 if dense else 1.0,
                    zorder=4, label=f"{kind} points")
            key.append(line(labels[kind], colour, ls="none", marker=marker, ms=5))
    if left is not None:
        key.append(patch(CONTAMINATED, "contaminated at the end"))
    if legend:
        legend_below(ax, key)
    if title is None:
        rep = plan.report or {}
        verdict = "secure" if rep.get("secure") else "NOT secure" if rep else "unchecked"
        direction = plan.meta.get("direction", "top-to-bottom")
        went = swept_direction(plan.paths, plan.map_shape, direction) if direction in ARROWS else direction
        title = (f"sweep {went} {ARROWS.get(went, '')}"
                 + (f" (from the starts; {direction} frame)" if went != direction else "")
                 + f": {plan.n_robots} robots, "
                 f"R = {plan.sensor.range}, {verdict}")
        if rep.get("mission_time") is not None:
            title += f", mission time {rep['mission_time']}"
    ax.set_title(title, fontsize=9)
    _frame_ax(ax, grid)
    return ax


def _state_at(plan: Plan, grid: GridMap, t: int) -> tuple[np.ndarray, np.ndarray]:
    pos = plan.positions()
    t = int(np.clip(t, 0, len(pos) - 1))
    for k, c, s in iter_contamination(grid, plan.sensor, pos[: t + 1]):
        if k == t:
            return c, s
    raise InstanceError(f"step {t} not reached")  # pragma: no cover


def _draw_step(ax: Any, plan: Plan, grid: GridMap, t: int, contaminated: np.ndarray, sensed: np.ndarray,
               pos_t: np.ndarray, artists: dict | None = None) -> None:
    img = _image(grid, sensed=sensed, contaminated=contaminated)
    if artists is not None and "img" in artists:
        artists["img"].set_data(img)
        artists["pts"].set_data(pos_t[:, 1], pos_t[:, 0])
        artists["title"].set_text(_step_title(plan, t, contaminated))
        return
    im = ax.imshow(img, interpolation="nearest", origin="upper")
    (pts,) = ax.plot(pos_t[:, 1], pos_t[:, 0], "o", color="k", ms=2.0 + 2.5 * _lw(grid), mfc="#333333",
                     mec="white", mew=0.6, ls="none", zorder=4)
    legend_below(ax, [patch(OBSTACLE, "obstacle"), patch(SENSED, "seen now"), patch(CONTAMINATED, "contaminated"),
                      patch((1.0, 1.0, 1.0), "clear"),
                      line("robot", "k", ls="none", marker="o", mfc="#333333", mec="white", ms=5)])
    title = ax.set_title(_step_title(plan, t, contaminated), fontsize=9)
    _frame_ax(ax, grid)
    if artists is not None:
        artists.update(img=im, pts=pts, title=title)


def _step_title(plan: Plan, t: int, contaminated: np.ndarray) -> str:
    return f"step {t} of {plan.horizon}: {int(contaminated.sum())} contaminated cells"


def plot_sweep_step(plan: Plan, grid: GridMap, t: int, ax: Any = None) -> Any:
    """Sensed (light green) and contaminated (red) areas at step ``t``, with the robots (dots)."""
    ax = _figure_axes(grid) if ax is None else ax
    c, s = _state_at(plan, grid, t)
    t = int(np.clip(t, 0, plan.horizon))
    _draw_step(ax, plan, grid, t, c, s, plan.positions()[t])
    return ax


def animate_sweep(plan: Plan, grid: GridMap, path: str | Path, *, fps: int = 10, max_frames: int = 150,
                  dpi: int = 80) -> Path:
    """Write a GIF of the sweep: contaminated area red, sensed light green, robots as dots.

    Long plans are subsampled to at most ``max_frames`` frames (the first and last steps are kept).
    Returns the path written.
    """
    from matplotlib.animation import PillowWriter

    if fps < 1 or max_frames < 2:
        raise InstanceError("animate_sweep: fps must be >= 1 and max_frames >= 2")
    pos = plan.positions()
    n_steps = len(pos)
    keep = set(np.unique(np.linspace(0, n_steps - 1, min(n_steps, max_frames)).round().astype(int)).tolist())
    ax = _figure_axes(grid, size=5.0)
    fig = ax.figure
    artists: dict = {}
    out = Path(path)
    writer = PillowWriter(fps=fps)
    with writer.saving(fig, str(out), dpi=dpi):
        for t, c, s in iter_contamination(grid, plan.sensor, pos):
            if t in keep:
                _draw_step(ax, plan, grid, t, c, s, pos[t], artists)
                writer.grab_frame()
    return out


def save_sweep_figure(ax: Any, path: str | Path, dpi: int = 150) -> Path:
    """Save the figure that holds ``ax`` (no pyplot involved)."""
    fig = ax.figure
    fig.tight_layout()
    fig.savefig(str(path), dpi=dpi, bbox_inches="tight")
    return Path(path)
