"""The tree-cover type and its validation, and the index form the searches work on.

A *tree cover* of a graph ``G`` with node weights ``w`` is ``k`` connected vertex sets ``S_1..S_k``
(set ``i`` holding robot ``i``'s root when rooted) whose union is every vertex; a vertex may lie in
several sets.  The weight of a set is ``W_i = sum(w[v] for v in S_i)`` and the cover's makespan is
``max_i W_i`` (see :mod:`sweepopt.coverage.forest` for why that is the MIP-MCPP unit).
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from ..errors import InfeasibleError, InstanceError

__all__ = ["Node", "TreeCover", "set_weights", "cover_from_sets", "check_request", "cover_key"]

Node = Hashable
EPS = 1e-9


@dataclass(frozen=True, eq=False)
class TreeCover:
    """``k`` trees covering a graph: tree ``i`` holds ``roots[i]`` (``None`` when unrooted).

    ``weights[i]`` is the sum of the node weights of tree ``i``; ``makespan`` the largest of them.
    """

    trees: tuple[nx.Graph, ...]
    roots: tuple[Node | None, ...]
    weights: tuple[float, ...]
    method: str = ""
    stopped: str | None = None  # "time" when the time cap stopped the search
    info: dict = field(default_factory=dict)

    @property
    def makespan(self) -> float:
        return max(self.weights)

    @property
    def sets(self) -> list[set]:
        return [set(t.nodes) for t in self.trees]

    def edge_lists(self) -> list[list[list]]:
        """Each tree's edges as ``[[u, v], ...]`` with nodes as lists (JSON-ready)."""
        return [[[list(u) if isinstance(u, tuple) else u, list(v) if isinstance(v, tuple) else v]
                 for u, v in sorted(t.edges)] for t in self.trees]


def set_weights(graph: nx.Graph, sets: Sequence[set]) -> list[float]:
    """Sum of node ``weight`` (default 1) over each set."""
    return [float(sum(graph.nodes[v].get("weight", 1.0) for v in s)) for s in sets]


def cover_from_sets(graph: nx.Graph, roots: Sequence[Node | None], sets: Sequence[set], *,
                    method: str = "", stopped: str | None = None, info: dict | None = None) -> TreeCover:
    """Turn connected vertex sets into a :class:`TreeCover` (minimum spanning tree of each set by ``weight``)."""
    trees = []
    for i, s in enumerate(sets):
        sub = graph.subgraph(s)
        if len(s) == 0 or not nx.is_connected(sub):
            raise InstanceError(f"tree {i} is empty or not connected")
        if roots[i] is not None and roots[i] not in s:
            raise InstanceError(f"tree {i} does not hold its root {roots[i]}")
        t = nx.minimum_spanning_tree(sub, weight="weight")
        t.add_nodes_from(s)
        trees.append(t)
    return TreeCover(tuple(trees), tuple(roots), tuple(set_weights(graph, sets)), method, stopped, info or {})



def cover_key(weights: Sequence[float]) -> tuple[float, float, float]:
    """What the searches lower, in this order: the heaviest set, the total weight (overlap), ``sum W^2``."""
    return (round(max(weights), 9), round(sum(weights), 9), round(sum(x * x for x in weights), 6))


# -- validation ------------------------------------------------------------------------------------
def check_request(graph: nx.Graph, roots: Sequence[Node | None]) -> None:
    """Raise unless every root is a node and every component of ``graph`` holds a root (when rooted)."""
    if graph.number_of_nodes() == 0:
        raise InstanceError("the mega-cell graph is empty: no mega-cell holds free space for this sensor range")
    if len(roots) < 1:
        raise InstanceError("robots must be at least 1")
    if any(r is None for r in roots):
        if not all(r is None for r in roots):
            raise InstanceError("roots: give a root for every robot or for none (unrooted)")
        n_comp = nx.number_connected_components(graph)
        if n_comp > len(roots):
            raise InfeasibleError(f"the mega-cell graph has {n_comp} components but there are only {len(roots)} "
                                  f"robots: each component needs its own robot (add robots)")
        return
    for i, r in enumerate(roots):
        if r not in graph:
            raise InstanceError(f"root of robot {i} {r} is not a mega-cell of the graph (start on a kept mega-cell)")
    rootset = set(roots)
    for comp in nx.connected_components(graph):
        if not comp & rootset:
            v = min(comp)
            raise InfeasibleError(f"no robot starts in the component of mega-cell {v} ({len(comp)} mega-cells): "
                                  f"a tree cannot leave its component; add a robot starting there")


# -- the index form used by the searches -------------------------------------------------------------
class Index:
    def __init__(self, graph: nx.Graph) -> None:
        self.nodes = sorted(graph.nodes)
        self.id = {v: i for i, v in enumerate(self.nodes)}
        self.w = np.array([float(graph.nodes[v].get("weight", 1.0)) for v in self.nodes])
        self.adj = [sorted(self.id[u] for u in graph.adj[v]) for v in self.nodes]
        self.n = len(self.nodes)


def articulation(adj: list[list[int]], s: set[int]) -> set[int]:
    """Articulation points of the subgraph induced by ``s`` (iterative Tarjan)."""
    out: set[int] = set()
    disc: dict[int, int] = {}
    low: dict[int, int] = {}
    t = 0
    for start in s:
        if start in disc:
            continue
        disc[start] = low[start] = t
        t += 1
        children = 0
        stack = [(start, -1, iter(adj[start]))]
        while stack:
            v, parent, it = stack[-1]
            advanced = False
            for u in it:
                if u not in s:
                    continue
                if u not in disc:
                    disc[u] = low[u] = t
                    t += 1
                    if v == start:
                        children += 1
                    stack.append((u, v, iter(adj[u])))
                    advanced = True
                    break
                if u != parent:
                    low[v] = min(low[v], disc[u])
            if advanced:
                continue
            stack.pop()
            if stack:
                p = stack[-1][0]
                low[p] = min(low[p], low[v])
                if p != start and low[v] >= disc[p]:
                    out.add(p)
        if children > 1:
            out.add(start)
    return out


