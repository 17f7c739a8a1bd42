"""Figures (matplotlib).  Every function takes ``ax=None`` and returns the axes; the core never imports this."""

from .coverage import plot_coverage, plot_map, save_figure
from .sweep import animate_sweep, plot_sweep, plot_sweep_step
from .zonegraph import plot_zone_graph

__all__ = ["plot_map", "plot_coverage", "save_figure", "plot_sweep", "plot_sweep_step", "animate_sweep",
           "plot_zone_graph"]
