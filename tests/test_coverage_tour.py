"""Circumnavigation of spanning trees and the closed tour in grid cells (detours included)."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, InstanceError, Sensor
from sweepopt.coverage import circumnavigate, decompose, stc_tour, tour_cells
from sweepopt.coverage.stc import spanning_tree

from .strategies import grids


def assert_closed_walk(grid: GridMap, cells: np.ndarray) -> None:
    """Consecutive cells 4-adjacent or equal, the last one next to the first, all free."""
    closed = np.vstack([cells, cells[:1]])
    steps = np.abs(np.diff(closed, axis=0)).sum(axis=1)
    assert (steps <= 1).all(), f"jump in the tour at {np.flatnonzero(steps > 1)[:5]}"
    assert all(grid.is_free(tuple(c)) for c in cells)


def shoelace(points) -> float:
    """Twice the signed area with x = col, y = row (rows down): positive means clockwise on screen."""
    p = np.asarray(points, float)
    x, y = p[:, 1], p[:, 0]
    return float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


# -- known answers ---------------------------------------------------------------------------------
def test_one_node_tree_gives_its_four_sub_cells_clockwise():
    t = nx.Graph()
    t.add_node((1, 2))
    assert circumnavigate(t) == [(2, 4), (2, 5), (3, 5), (3, 4)]


def test_two_node_trees():
    assert circumnavigate(nx.Graph([((0, 0), (0, 1))])) == [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (1, 2), (1, 1), (1, 0)]
    assert circumnavigate(nx.Graph([((0, 0), (1, 0))])) == [(0, 0), (0, 1), (1, 1), (2, 1), (3, 1), (3, 0), (2, 0), (1, 0)]


def test_exact_tour_of_a_given_tree_on_the_open_4x4():
    # the tree A-B-D-C: (0,0)-(0,1), (0,1)-(1,1), (1,1)-(1,0)
    tree = nx.Graph([((0, 0), (0, 1)), ((0, 1), (1, 1)), ((1, 1), (1, 0))])
    expected = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3), (3, 2),
                (3, 1), (3, 0), (2, 0), (2, 1), (2, 2), (1, 2), (1, 1), (1, 0)]
    assert circumnavigate(tree) == expected
    d = decompose(GridMap(np.zeros((4, 4), bool)), Sensor(0), "basic")
    np.testing.assert_array_equal(tour_cells(d, expected), np.array(expected))


def test_open_4x4_pipeline_tour_for_prefer_horizontal_seed_0():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"))
    tour = stc_tour(inst, prefer="horizontal", seed=0)
    assert sorted(map(sorted, tour.tree.edges)) == [[(0, 0), (0, 1)], [(0, 1), (1, 1)], [(1, 0), (1, 1)]]
    assert tour.cells.tolist() == [[0, 0], [0, 1], [0, 2], [0, 3], [1, 3], [2, 3], [3, 3], [3, 2],
                                   [3, 1], [3, 0], [2, 0], [2, 1], [2, 2], [1, 2], [1, 1], [1, 0]]
    assert tour.length == 16  # 16 moves around the closed tour, through all 16 cells once
    assert len({tuple(c) for c in tour.cells}) == 16
    assert_closed_walk(inst.grid, tour.cells)


def test_tour_cells_at_range_1_walk_between_centres():
    d = decompose(GridMap(np.zeros((6, 6), bool)), Sensor(1), "basic")
    cells = tour_cells(d, circumnavigate(spanning_tree(d.graph)))
    assert cells.tolist() == [[1, 1], [1, 2], [1, 3], [1, 4], [2, 4], [3, 4],
                              [4, 4], [4, 3], [4, 2], [4, 1], [3, 1], [2, 1]]


def test_tour_detours_around_an_obstacle_on_the_walk():
    obs = np.zeros((6, 6), bool)
    obs[1, 2] = True
    g = GridMap(obs)
    d = decompose(g, Sensor(1), "improved")
    cells = tour_cells(d, circumnavigate(spanning_tree(d.graph)))
    assert_closed_walk(g, cells)
    assert [1, 2] not in cells.tolist()
    # (1, 2) is dropped and the shortest detour from (1, 1) to (1, 3) adds its 3 inner cells
    assert len(cells) == 12 - 1 + 3
    ideal = {(1, 1), (1, 3), (1, 4), (2, 4), (3, 4), (4, 4), (4, 3), (4, 2), (4, 1), (3, 1), (2, 1)}
    assert ideal <= {tuple(c) for c in cells}


def test_sub_cell_centre_on_an_obstacle_is_skipped():
    obs = np.zeros((6, 6), bool)
    obs[4, 4] = True  # the bottom-right centre
    g = GridMap(obs)
    d = decompose(g, Sensor(1), "improved")
    cells = tour_cells(d, circumnavigate(spanning_tree(d.graph)))
    assert_closed_walk(g, cells)
    assert [4, 4] not in cells.tolist() and [3, 4] in cells.tolist() and [4, 3] in cells.tolist()


def test_tiny_pocket_that_no_walk_crosses_still_gets_a_tour():
    # regression: a 2 x 2 pocket at R = 2 lies off every sub-cell line of its mega-cell; this used to
    # raise "the tour meets no free cell"
    obs = np.ones((6, 6), bool)
    obs[0:2, 0:2] = False
    inst = Instance(grid=GridMap(obs), sensor=Sensor(2), robots=1)
    tour = stc_tour(inst)
    assert tour.length == 1 and inst.grid.is_free(tuple(tour.cells[0]))
    plan = sweepopt.cover(inst)
    assert plan.report["valid"] and plan.report["coverage"] == 1.0


# -- properties ------------------------------------------------------------------------------------
@st.composite
def trees(draw):
    """A random tree on a random connected set of mega-cells."""
    h, w = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    g = nx.grid_2d_graph(h, w)
    keep = rng.random(len(g)) < draw(st.floats(0.3, 1.0))
    nodes = [n for n, k in zip(g.nodes, keep) if k] or [(0, 0)]
    sub = g.subgraph(nodes)
    comp = max(nx.connected_components(sub), key=len)
    sub = nx.Graph(sub.subgraph(comp))
    for e in sub.edges:
        sub.edges[e]["weight"] = float(rng.random())
    return nx.minimum_spanning_tree(sub)


@given(trees())
def test_circumnavigation_visits_every_sub_cell_once_clockwise(tree):
    tour = circumnavigate(tree)
    expected = {(2 * i + a, 2 * j + b) for i, j in tree.nodes for a in (0, 1) for b in (0, 1)}
    assert len(tour) == len(expected) == 4 * tree.number_of_nodes()
    assert set(tour) == expected
    closed = np.vstack([tour, tour[:1]])
    assert (np.abs(np.diff(closed, axis=0)).sum(axis=1) == 1).all()
    assert tour[0] == (2 * min(tree.nodes)[0], 2 * min(tree.nodes)[1])
    assert shoelace(tour) > 0  # clockwise on screen


@given(grids(max_side=14, max_density=0.35), st.integers(0, 2), st.sampled_from(["basic", "improved"]),
       st.integers(0, 50))
def test_tour_is_a_closed_walk_on_free_cells(grid, radius, variant, seed):
    d = decompose(grid, Sensor(radius), variant, seed=seed)
    for nodes in nx.connected_components(d.graph):
        cells = tour_cells(d, circumnavigate(spanning_tree(d.graph.subgraph(nodes))))
        assert_closed_walk(grid, cells)
        assert len(cells) >= 1


# -- errors ----------------------------------------------------------------------------------------
def test_empty_tree():
    with pytest.raises(InstanceError, match="empty tree"):
        circumnavigate(nx.Graph())


def test_not_a_tree():
    cycle = nx.Graph([((0, 0), (0, 1)), ((0, 1), (1, 1)), ((1, 1), (1, 0)), ((1, 0), (0, 0))])
    with pytest.raises(InstanceError, match="needs a tree"):
        circumnavigate(cycle)
    with pytest.raises(InstanceError, match="needs a tree"):
        circumnavigate(nx.Graph([((0, 0), (0, 1)), ((3, 3), (3, 4))]))


def test_tree_edge_between_non_adjacent_mega_cells():
    with pytest.raises(InstanceError, match=r"does not join 4-adjacent mega-cells"):
        circumnavigate(nx.Graph([((0, 0), (1, 1))]))
