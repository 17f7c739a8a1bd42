"""STC decomposition: sub-cells, mega-cells, variants, edge preference, crossing penalty and seeds."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from sweepopt import GridMap, InstanceError, Sensor
from sweepopt.coverage import decompose
from sweepopt.coverage.decompose import CROSSING_PENALTY
from sweepopt.coverage.stc import spanning_tree

OPEN4 = GridMap(np.zeros((4, 4), bool))


# -- known answers ---------------------------------------------------------------------------------
def test_open_4x4_at_range_0_has_four_mega_cells():
    d = decompose(OPEN4, Sensor(0), "basic")
    assert d.side == 1 and d.radius == 0 and d.variant == "basic"
    assert sorted(d.graph.nodes) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert sorted(map(sorted, d.graph.edges)) == [[(0, 0), (0, 1)], [(0, 0), (1, 0)], [(0, 1), (1, 1)], [(1, 0), (1, 1)]]
    assert d.n_subcells == 16
    assert all(d.graph.nodes[n]["free"] == 4 and d.graph.nodes[n]["weight"] == 1.0 for n in d.graph)
    assert not any(d.graph.edges[e]["crosses"] for e in d.graph.edges)


def test_centres_and_mega_cells_at_range_1():
    d = decompose(GridMap(np.zeros((12, 12), bool)), Sensor(1), "basic")
    assert d.side == 3
    assert d.centre((0, 0)) == (1, 1)
    assert d.centre((1, 2)) == (4, 7)
    assert d.mega_of((5, 7)) == (0, 1)
    assert d.mega_of((6, 0)) == (1, 0)
    assert d.subcells((1, 0)) == [(2, 0), (2, 1), (3, 1), (3, 0)]
    assert d.graph.number_of_nodes() == 4


def test_basic_keeps_only_whole_obstacle_free_mega_cells_improved_keeps_any_free_space():
    obs = np.zeros((5, 5), bool)
    obs[0, 3] = True  # mega-cell (0, 1) is not obstacle-free
    g = GridMap(obs)
    basic = decompose(g, Sensor(0), "basic")
    assert sorted(basic.graph.nodes) == [(0, 0), (1, 0), (1, 1)]  # row/col 4: partial mega-cells dropped
    improved = decompose(g, Sensor(0), "improved")
    assert sorted(improved.graph.nodes) == [(i, j) for i in range(3) for j in range(3)]
    assert improved.graph.nodes[(0, 1)]["free"] == 3
    assert improved.graph.nodes[(2, 2)]["free"] == 1


def test_improved_drops_mega_cells_without_free_space():
    obs = np.zeros((4, 4), bool)
    obs[2:, 2:] = True
    d = decompose(GridMap(obs), Sensor(0), "improved")
    assert sorted(d.graph.nodes) == [(0, 0), (0, 1), (1, 0)]


def test_improved_flags_and_penalises_edges_that_cross_obstacles():
    obs = np.zeros((4, 4), bool)
    obs[0, 2] = True  # on the crossing (rows 0-1, cols 1-2) between mega-cells (0, 0) and (0, 1)
    d = decompose(GridMap(obs), Sensor(0), "improved", prefer="none")
    e = d.graph.edges[(0, 0), (0, 1)]
    assert e["crosses"] and e["weight"] >= CROSSING_PENALTY
    f = d.graph.edges[(0, 0), (1, 0)]
    assert not f["crosses"] and f["weight"] < CROSSING_PENALTY
    tree = spanning_tree(d.graph)
    assert not tree.has_edge((0, 0), (0, 1))  # the tree avoids the crossing edge


def test_weighted_mega_cell_weight_is_mean_of_its_free_cells():
    w = np.ones((4, 4))
    w[0:2, 0:2] = [[1.0, 2.0], [3.0, 6.0]]
    obs = np.zeros((4, 4), bool)
    obs[0, 0] = True
    d = decompose(GridMap(obs, weights=w), Sensor(0), "improved")
    assert d.graph.nodes[(0, 0)]["weight"] == pytest.approx((2 + 3 + 6) / 3)
    assert d.graph.nodes[(1, 1)]["weight"] == 1.0


@pytest.mark.parametrize("seed", [None, 0, 1, 7])
def test_edge_preference(seed):
    g = GridMap(np.zeros((8, 8), bool))
    for prefer, cheap in (("horizontal", 0), ("vertical", 1)):
        d = decompose(g, Sensor(0), "basic", prefer, seed)
        weights = {True: [], False: []}  # horizontal?
        for (a, b), attrs in d.graph.edges.items():
            weights[a[0] == b[0]].append(attrs["weight"])
        hor, ver = weights[True], weights[False]
        if cheap == 0:
            assert max(hor) < min(ver)
        else:
            assert max(ver) < min(hor)
        # the preferred direction wins: every row (column) of mega-cells is one straight run in the tree
        tree = spanning_tree(d.graph)
        straight = sum(1 for a, b in tree.edges if (a[0] == b[0]) == (cheap == 0))
        assert straight == 4 * 3


def test_no_preference_and_no_seed_gives_equal_weights():
    d = decompose(GridMap(np.zeros((8, 8), bool)), Sensor(0), "basic", "none", None)
    assert {attrs["weight"] for attrs in d.graph.edges.values()} == {1.0}


def test_same_seed_same_weights_other_seeds_other_trees():
    g = GridMap(np.zeros((8, 8), bool))
    w = lambda s: sorted((tuple(sorted(e)), a["weight"]) for e, a in decompose(g, Sensor(0), "basic", "none", s).graph.edges.items())
    assert w(3) == w(3)
    trees = {frozenset(map(frozenset, spanning_tree(decompose(g, Sensor(0), "basic", "none", s).graph).edges))
             for s in range(8)}
    assert len(trees) > 1


def test_spanning_tree_is_a_tree_on_every_node():
    d = decompose(GridMap(np.zeros((10, 14), bool)), Sensor(0), "improved", seed=5)
    t = spanning_tree(d.graph)
    assert nx.is_tree(t) and set(t.nodes) == set(d.graph.nodes)


# -- errors ----------------------------------------------------------------------------------------
def test_unknown_variant():
    with pytest.raises(InstanceError, match=r"unknown variant 'fast'; valid: basic, improved"):
        decompose(OPEN4, Sensor(0), "fast")


def test_unknown_preference():
    with pytest.raises(InstanceError, match=r"unknown edge preference 'up'; valid: none, horizontal, vertical"):
        decompose(OPEN4, Sensor(0), "basic", "up")
