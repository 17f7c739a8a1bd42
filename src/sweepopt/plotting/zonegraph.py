"""A figure of a sweep's zone graph over the map.

Each zone (a run of free cells on one line of the sweep) is drawn as a segment across its run,
coloured by its event (where the sweep starts, continues, splits, merges, meets a zone born below an
obstacle, ends in a dead end or ends); zones the line reaches from the first line (*active*) are
solid, those of pockets (reached only from below or the side) dashed and thinner.  Edges of the graph
join the centres of zones of consecutive lines that touch.

The zone graph lives in the sweep frame; pass the :class:`~sweepopt.sweep.solver.SweepBounds` that
holds it (its frame is used), or a zone graph with the ``direction`` it was built in.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..frame import Frame
from ..grid import GridMap
from ._common import figure_axes, frame_axes, legend_below, line_width, map_image

__all__ = ["plot_zone_graph", "EVENT_COLOURS"]

EVENT_COLOURS = {
    "start": "#1f5fd6",      # blue
    "continue": "#8c8c8c",   # grey
    "split": "#ff8c00",      # orange
    "merge": "#2ca02c",      # green
    "born": "#9467bd",       # purple
    "dead end": "#d62728",   # red
    "end": "#17becf",        # cyan
}
EDGE = "#c7c7c7"


def _zone_graph_and_frame(zg_or_bounds: Any, grid: GridMap, direction: str | None) -> tuple[Any, Frame]:
    if hasattr(zg_or_bounds, "zone_graph") and hasattr(zg_or_bounds, "frame"):
        return zg_or_bounds.zone_graph, zg_or_bounds.frame
    if not hasattr(zg_or_bounds, "graph"):
        raise TypeError(f"plot_zone_graph needs a ZoneGraph or SweepBounds, got {type(zg_or_bounds).__name__}")
    return zg_or_bounds, Frame(direction or "top-to-bottom", grid.shape)


def plot_zone_graph(zg_or_bounds: Any, grid: GridMap, ax: Any = None, *, direction: str | None = None,
                    edges: bool = True, title: str | None = None) -> Any:
    """Zones as segments coloured by event, pockets dashed, edges grey, over the map (returns ``ax``).

    ``direction`` is the zone graph's sweep direction when a bare zone graph is given (default
    ``top-to-bottom``); a ``SweepBounds`` brings its own.
    """
    zg, frame = _zone_graph_and_frame(zg_or_bounds, grid, direction)
    ax = figure_axes(grid) if ax is None else ax
    ax.imshow(map_image(grid), interpolation="nearest", origin="upper")
    lw = line_width(grid)
    g = zg.graph

    def map_xy(line: float, cross: float) -> tuple[float, float]:
        # frame (line, cross) to map (x = column, y = row), for half-cell coordinates too
        r, c = frame.to_map_cell((int(line), int(round(cross))))
        return float(c), float(r)

    if edges:
        segs = []
        for u, v in g.edges:
            a, b = g.nodes[u], g.nodes[v]
            segs.append((map_xy(a["line"], (a["start"] + a["end"]) / 2), map_xy(b["line"], (b["start"] + b["end"]) / 2)))
        if segs:
            from matplotlib.collections import LineCollection

            ax.add_collection(LineCollection(segs, colors=EDGE, linewidths=0.5 * lw, zorder=2))
    seen: set = set()
    for v, d in g.nodes(data=True):
        x0, y0 = map_xy(d["line"], d["start"])
        x1, y1 = map_xy(d["line"], d["end"])
        # stretch the segment to the outer edges of its end cells
        dx, dy = np.sign(x1 - x0) * 0.4, np.sign(y1 - y0) * 0.4
        if x0 == x1 and y0 == y1:
            if frame.axis == "row":
                dx = 0.4
            else:
                dy = 0.4
        key = (d["event"], d["active"])
        label = None
        if key not in seen:
            seen.add(key)
            label = d["event"] + ("" if d["active"] else " (pocket)")
        ax.plot([x0 - dx, x1 + dx], [y0 - dy, y1 + dy], color=EVENT_COLOURS[d["event"]],
                lw=(1.6 if d["active"] else 1.0) * lw, ls="-" if d["active"] else "--", solid_capstyle="butt",
                zorder=4 if d["event"] not in ("continue",) else 3, label=label)
    if title is None:
        n_pockets = sum(1 for _, d in g.nodes(data=True) if not d["active"])
        title = (f"zone graph ({frame.direction}, R = {zg.radius}): {g.number_of_nodes()} zones, "
                 f"{g.number_of_edges()} edges, {n_pockets} in pockets")
    ax.set_title(title, fontsize=9)
    if g.number_of_nodes():
        handles, _ = ax.get_legend_handles_labels()
        legend_below(ax, handles)  # below the map: in a corner it hid zones
    frame_axes(ax, grid)
    return ax
