"""Surveillance by spanning-tree coverage: the paper's pipeline and the methods that improve on it.

``cover(instance, method=...)`` resolves the options once (the instance-level ones into the instance),
runs a method registered in :data:`~sweepopt.registry.COVER_METHODS` and then the checker; every
method returns an unchecked :class:`~sweepopt.plan.Plan` and ``cover`` attaches the checker's report.
"""

from __future__ import annotations

from .decompose import Decomposition, decompose
from .options import INSTANCE_OPTIONS, cover, resolve
from .stc import Tour, heuristic_cover, stc_tour, stc_tours
from .tour import circumnavigate, tour_cells
from ..registry import COVER_METHODS as METHODS

__all__ = ["cover", "resolve", "METHODS", "INSTANCE_OPTIONS", "Decomposition", "decompose", "circumnavigate",
           "tour_cells", "Tour", "stc_tour", "stc_tours", "heuristic_cover"]
