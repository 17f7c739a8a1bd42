"""Rooted forest covers of the mega-cell graph: greedy balanced growth and a local search.

A *tree cover* of a graph ``G`` with node weights ``w`` is ``k`` connected vertex sets ``S_1..S_k``
(set ``i`` holding robot ``i``'s root when rooted) whose union is every vertex; a vertex may lie in
several sets.  The weight of a set is ``W_i = sum(w[v] for v in S_i)`` and the cover's makespan is
``max_i W_i``.  On whole mega-cells a tree of ``c`` mega-cells is circumnavigated in ``4 c`` sub-cell
steps and each step costs the mean terrain weight of the two cells it joins, so ``W_i`` is exactly the
robot's closed-tour cost divided by ``4 s`` (``s = 2R + 1``): the MIP-MCPP unit of the published
benchmarks.  The tree inside a set does not change that cost, so sets are the search space and a
spanning tree (minimum for the decomposition's edge ``weight``: fewest turns, no blocked crossings) is
chosen at the end.

The code is split by concern: the cover type and its validation in :mod:`.trees`, three initial
covers in :mod:`.initial` (:func:`forest_cover` improves each and keeps the best):

* :func:`grow_forest` grows the sets from the roots, lightest first: a set takes its best uncovered
  neighbour, or, when none is left next to it, the cheapest path to the nearest uncovered vertex
  (through other sets: overlap, as in MFC-like covers);
* :func:`voronoi_sets`: a balanced additively weighted Voronoi partition (the idea of DARP);
* :func:`split_sets`: the paper's tour split mapped to trees.

The local search in :mod:`.local_search` (:func:`improve_forest`) descends on ``(max W, sum W,
sum W^2)`` with moves that keep every set connected and rooted, and perturbs the best cover until its
rounds are done or the trivial bound ``W / k`` is met.

The glue to plans (roots, tours, the ``forest`` method) is in :mod:`.tree_plans`.  This module
re-exports the public names of all four.

All of it is deterministic for a seed; ``time_limit`` is a safety cap (when it stops the search, the
result depends on the machine's speed, and the returned :class:`TreeCover` says so in ``stopped``).
"""

from __future__ import annotations

from .initial import grow_forest, split_sets, voronoi_sets
from .local_search import forest_cover, improve_forest, prune_sets
from .tree_plans import cover_plan, forest_method, roots_of, tree_setup
from .trees import TreeCover, check_request, cover_from_sets, set_weights

__all__ = [
    "TreeCover",
    "check_request",
    "cover_from_sets",
    "cover_plan",
    "forest_cover",
    "forest_method",
    "prune_sets",
    "roots_of",
    "tree_setup",
    "grow_forest",
    "improve_forest",
    "set_weights",
    "split_sets",
    "voronoi_sets",
]
