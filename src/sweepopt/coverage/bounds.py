"""The trivial lower bound of a tree cover: no cover of ``k`` trees is lighter than the total over ``k``."""

from __future__ import annotations

import math

import networkx as nx

__all__ = ["trivial_bound"]


def trivial_bound(graph: nx.Graph, k: int, objective: str = "makespan", *, integral: bool = False) -> float:
    """``W / k`` (total node ``weight`` over robots; unweighted ``n / k``); for ``tau``: ``(n / k - 1) * c_min``.

    ``integral=True`` rounds ``W / k`` up when every node weight is a whole number (a tree's weight
    then is one too).

    >>> g = nx.path_graph(5)
    >>> trivial_bound(g, 2), trivial_bound(g, 2, integral=True)
    (2.5, 3)
    """
    if objective == "tau":
        cmin = min((float(d.get("cost", 1.0)) for *_, d in graph.edges(data=True)), default=0.0)
        return max(0.0, (graph.number_of_nodes() / k - 1) * cmin)
    w = [float(graph.nodes[v].get("weight", 1.0)) for v in graph]
    bound = sum(w) / k
    if integral and all(x == round(x) for x in w):
        return math.ceil(bound - 1e-9)
    return bound
