"""Grid path search: A* and BFS distance fields (cooperative A* lives in :mod:`.cooperative`)."""

from .astar import astar, astar_length, bfs_distances, grid_graph
from .cooperative import Stop, cooperative_astar, plan_mapf, sum_of_costs

__all__ = ["astar", "astar_length", "bfs_distances", "grid_graph", "Stop", "cooperative_astar", "plan_mapf", "sum_of_costs"]
