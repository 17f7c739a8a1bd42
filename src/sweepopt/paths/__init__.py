"""Grid path search: A* and BFS distance fields (cooperative A* lives in :mod:`.cooperative`)."""

from .astar import astar, astar_length, bfs_distances, grid_graph

__all__ = ["astar", "astar_length", "bfs_distances", "grid_graph"]
