"""The trivial lower bound of a tree cover: no cover of ``k`` trees is lighter than the total over ``k``."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np

__all__ = ["trivial_bound", "cover_lower_bound", "all_whole", "whole_bound", "WHOLE_TOL"]

WHOLE_TOL = 1e-6
"""How far below a whole number a solver's bound on a whole-valued objective may fall and still prove it
(HiGHS proved an optimum of 27 with the bound 26.999999 once)."""


def all_whole(*arrays) -> bool:
    """Every value of every array a whole number (to 1e-9): the objective then takes whole values only."""
    return all(bool(np.all(np.abs(np.asarray(a, dtype=float) - np.round(a)) < 1e-9)) for a in arrays)


def whole_bound(bound: float) -> float:
    """A solver's lower bound on a whole-valued objective, rounded up to the whole number it proves."""
    return float(math.ceil(bound - WHOLE_TOL))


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


def cover_lower_bound(graph: nx.Graph, k: int, offsets=None) -> float:
    """:func:`trivial_bound` for graphs whose edges carry route terms (``extra``) and robots' offsets.

    Every vertex but a tree's root pays its parent edge's term, so a tree weighs at least the sum over its
    vertices of ``w_v + min(0, the most negative term at v)``; the trees cover every vertex, so the heaviest
    weighs at least that total over ``k``, plus the smallest offset.  Without negative terms and offsets it
    is ``W / k``.

    >>> g = nx.path_graph(3)
    >>> nx.set_node_attributes(g, 2.0, "weight")
    >>> g.edges[0, 1]["extra"] = -1.0
    >>> cover_lower_bound(g, 2), cover_lower_bound(g, 2, [0.5, 1.0])
    (2.0, 2.5)
    """
    total = 0.0
    for v, d in graph.nodes(data=True):
        m = min((float(e.get("extra", 0.0)) for *_, e in graph.edges(v, data=True)), default=0.0)
        total += float(d.get("weight", 1.0)) + min(0.0, m)
    return total / k + (min(offsets) if offsets is not None and len(offsets) else 0.0)
