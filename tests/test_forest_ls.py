"""Rooted forest covers: greedy growth, tour split, local search and the "forest" coverage method."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Sensor
from sweepopt.coverage.decompose import decompose
from sweepopt.coverage.forest import (
    check_request,
    cover_from_sets,
    forest_cover,
    grow_forest,
    improve_forest,
    prune_sets,
    set_weights,
    split_sets,
)
from sweepopt.errors import InfeasibleError, InstanceError


@st.composite
def graphs_with_roots(draw, max_side: int = 7, max_k: int = 4, rooted: bool = True):
    rows = draw(st.integers(1, max_side))
    cols = draw(st.integers(2, max_side))
    g = nx.grid_2d_graph(rows, cols)
    nodes = sorted(g)
    drop = draw(st.sets(st.sampled_from(nodes), max_size=len(nodes) // 3))
    h = g.subgraph(set(nodes) - drop)
    comp = max(nx.connected_components(h), key=lambda c: (len(c), sorted(c))) if h.number_of_nodes() else set(g)
    h = g.subgraph(comp).copy()
    for v in sorted(h):
        h.nodes[v]["weight"] = float(draw(st.sampled_from([1.0, 1.0, 2.0, 0.5])))
    k = draw(st.integers(1, max_k))
    roots = [draw(st.sampled_from(sorted(h))) for _ in range(k)] if rooted else [None] * k
    return h, roots


def _valid(g, roots, sets):
    assert len(sets) == len(roots)
    assert set().union(*sets) == set(g)
    for r, s in zip(roots, sets):
        assert s and nx.is_connected(g.subgraph(s))
        if r is not None:
            assert r in s


@settings(max_examples=30)
@given(graphs_with_roots())
def test_greedy_growth_is_a_rooted_cover(case):
    g, roots = case
    _valid(g, roots, grow_forest(g, roots, seed=3))


@settings(max_examples=30)
@given(graphs_with_roots())
def test_local_search_keeps_a_cover_and_never_gets_worse(case):
    g, roots = case
    start = grow_forest(g, roots, seed=1)
    sets, stopped = improve_forest(g, roots, start, seed=1, rounds=15)
    _valid(g, roots, sets)
    assert max(set_weights(g, sets)) <= max(set_weights(g, start)) + 1e-9
    assert stopped is None


@settings(max_examples=20)
@given(graphs_with_roots(rooted=False))
def test_unrooted_cover(case):
    g, roots = case
    c = forest_cover(g, roots, seed=0, rounds=10)
    _valid(g, roots, c.sets)
    assert all(nx.is_tree(t) for t in c.trees)


@settings(max_examples=20)
@given(graphs_with_roots())
def test_split_sets_are_a_rooted_cover(case):
    g, roots = case
    _valid(g, roots, split_sets(g, roots))


def test_same_seed_same_cover():
    g = nx.grid_2d_graph(6, 7)
    roots = [(0, 0), (5, 6), (0, 6)]
    a = forest_cover(g, roots, seed=7, rounds=30)
    b = forest_cover(g, roots, seed=7, rounds=30)
    assert [sorted(s) for s in a.sets] == [sorted(s) for s in b.sets]
    assert a.stopped is None


def test_balanced_on_open_floor():
    g = nx.grid_2d_graph(6, 6)
    c = forest_cover(g, [(0, 0), (5, 5), (0, 5), (5, 0)], seed=0, rounds=50)
    assert c.makespan == 9  # 36 cells, 4 robots in the corners: a perfect split
    assert c.weights == (9.0, 9.0, 9.0, 9.0)


def test_robots_in_a_dead_end_share_the_corridor():
    # corridor (0,0)-(0,1)-(0,2) leading into a 3 x 3 room (columns 3-5); both robots start in it
    g = nx.grid_2d_graph(3, 6)
    g.remove_nodes_from([(r, c) for r in (1, 2) for c in range(3)])
    c = forest_cover(g, [(0, 0), (0, 1)], seed=0, rounds=50)
    _valid(g, [(0, 0), (0, 1)], c.sets)
    assert (0, 2) in c.sets[0] or (0, 2) in c.sets[1]
    assert c.makespan <= 8


def test_prune_drops_doubly_covered_vertices():
    g = nx.path_graph([(0, j) for j in range(4)])
    sets = prune_sets(g, [(0, 0), (0, 3)], [set(g), {(0, 2), (0, 3)}])
    assert sets == [{(0, 0), (0, 1)}, {(0, 2), (0, 3)}]


def test_cover_from_sets_rejects_a_disconnected_set():
    g = nx.path_graph([(0, j) for j in range(4)])
    with pytest.raises(InstanceError, match="not connected"):
        cover_from_sets(g, [(0, 0)], [{(0, 0), (0, 2)}])


def test_request_errors():
    g = nx.Graph()
    g.add_edges_from([((0, 0), (0, 1)), ((3, 3), (3, 4))])
    with pytest.raises(InfeasibleError, match="no robot starts in the component"):
        check_request(g, [(0, 0)])
    with pytest.raises(InstanceError, match="not a mega-cell"):
        check_request(g, [(9, 9), (3, 3)])
    with pytest.raises(InfeasibleError, match="2 components"):
        check_request(g, [None])
    with pytest.raises(InstanceError, match="empty"):
        check_request(nx.Graph(), [None])


# -- the coverage method ---------------------------------------------------------------------------
def test_forest_method_plan_passes_the_checker():
    obs = np.zeros((6, 12), bool)
    obs[0:3, 6:9] = True  # one obstacle mega-cell at R = 0 is 2 x 2; this block spans several
    obs = np.kron(np.array([[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 0, 0]], bool), np.ones((2, 2), bool))
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=2, starts=((0, 0), (3, 11)))
    plan = sweepopt.cover(inst, method="forest")
    rep = plan.report
    assert rep["valid"] and rep["coverage"] == 1.0 and rep["complete"]
    assert plan.method == "forest" and plan.meta["makespan_mcpp"] == 6  # 11 mega-cells: 6 + 5
    assert rep["makespan"] == 4 * 6
    assert len(plan.meta["trees"]) == 2 and plan.meta["patrol"]["robots"][0][0] == 0


def test_forest_method_with_starts_off_the_tour_travels_there():
    obs = np.zeros((6, 6), bool)
    inst = Instance(grid=GridMap(obs), sensor=Sensor(1), robots=1, starts=((0, 0),))
    plan = sweepopt.cover(inst, method="forest")
    rep = plan.report
    assert rep["valid"] and rep["coverage"] == 1.0
    # one mega-cell of 6 x 6: tour of 4 centres 3 apart (12 moves), plus 2 moves to reach (1, 1)
    assert rep["makespan"] == 12 + 2


def test_start_on_a_dropped_mega_cell_is_reported():
    obs = np.zeros((4, 4), bool)
    obs[0, 3] = True
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=1, starts=((1, 2),), variant="basic")
    with pytest.raises(InfeasibleError, match="does not keep"):
        sweepopt.cover(inst, method="forest")


def test_unknown_option_is_rejected():
    inst = Instance(grid=GridMap(np.zeros((4, 4), bool)), sensor=Sensor(0), robots=1)
    with pytest.raises(sweepopt.UnknownOptionError, match="valid"):
        sweepopt.cover(inst, method="forest", colour="red")


def test_decomposition_weights_are_used():
    w = np.kron(np.array([[1.0, 4.0]]), np.ones((2, 2)))
    g = decompose(GridMap(np.zeros((2, 4), bool), weights=w), Sensor(0), "basic").graph
    c = forest_cover(g, [(0, 0)], rounds=1)
    assert c.makespan == 5.0
