"""The security sweep: zones, the minimum team, set-up, cooperative planning and repair."""

from .frame import Frame
from .pipeline import sweep
from .zones import MinRobots, Zone, min_robots, row_zones

__all__ = ["sweep", "min_robots", "row_zones", "MinRobots", "Zone", "Frame"]
