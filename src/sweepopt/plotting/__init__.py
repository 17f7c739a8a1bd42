"""Figures (matplotlib).  Every function takes ``ax=None`` and returns the axes; the core never imports this."""

from .coverage import plot_coverage, plot_map, save_figure

__all__ = ["plot_map", "plot_coverage", "save_figure"]
