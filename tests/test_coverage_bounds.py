"""The bottleneck bound of the rooted tree cover: known answers on hand-drawn graphs, validity against the
MILP's optimum on generated ones, and the cases it does not cover."""

from __future__ import annotations

import math

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt.coverage.bounds import bottleneck_bound, cover_lower_bound
from sweepopt.coverage.treecover import build_treecover, solve_treecover
from sweepopt.solve import solve


def hub(leaves: int = 6) -> nx.Graph:
    """Robots' vertices 1 and 2 beside a hub 0; behind it a junction 3 with ``leaves`` leaves."""
    return nx.Graph([(1, 0), (2, 0), (0, 3)] + [(3, 4 + j) for j in range(leaves)])


def model_optimum(g: nx.Graph, roots, offsets=None) -> float:
    """The tree cover's optimum with the bottleneck bound taken off T, so that it cannot prove itself."""
    tcm = build_treecover(g, roots, offsets=offsets)
    tcm.model.set_bounds([tcm.T], lb=0.0)
    res = solve(tcm.model, time_limit=30, gap=0)
    assert res.status == "optimal"
    return res.objective


def test_hub_both_trees_pass_the_junction():
    g = hub()
    bound, info = bottleneck_bound(g, [1, 2])
    assert cover_lower_bound(g, 2) == 5.0  # ten vertices, two robots
    # a tree has room for T - 2 of the 7 vertices behind the hub: two trees need T >= 5.5, and 0 is in both
    assert bound == 6.0 and info["shared"] == 1.0
    assert model_optimum(g, [1, 2]) == 6.0


def test_a_small_branch_still_needs_room():
    g = hub(leaves=2)  # six vertices, W / k = 3, but at T = 3 a tree has room for 1 of the 3 behind 0
    bound, info = bottleneck_bound(g, [1, 2])
    assert cover_lower_bound(g, 2) == 3.0
    assert bound == 4.0 and info["shared"] == 1.0
    assert model_optimum(g, [1, 2]) == 4.0  # 1-0-3-4 and 2-0-3-5


def test_offsets_shrink_the_room_behind_the_hub():
    # robot 1 needs 2 steps to reach its root: it has less room for the branch, so robot 2 takes more
    g = hub()
    bound, _ = bottleneck_bound(g, [1, 2], [2.0, 0.0])
    assert bound == 7.0
    assert model_optimum(g, [1, 2], [2.0, 0.0]) == 7.0


def test_weighted_branch_gives_a_fractional_bound():
    g = hub()
    nx.set_node_attributes(g, 1.5, "weight")
    bound, _ = bottleneck_bound(g, [1, 2])
    assert bound == pytest.approx(8.25, abs=1e-6)  # 2 (T - 3) >= 10.5, not rounded up to whole weights
    assert model_optimum(g, [1, 2]) == pytest.approx(9.0)


def test_no_cut_vertex_is_the_trivial_bound():
    g = nx.cycle_graph(8)
    bound, info = bottleneck_bound(g, [0, 4])
    assert info["branches"] == 0 and bound == 4.0


def test_unrooted_and_negative_weights_have_none():
    assert bottleneck_bound(hub(), [None, None])[0] == -math.inf
    g = hub()
    g.edges[0, 3]["extra"] = -2.0  # lower weight of 0 and 3 below zero
    assert bottleneck_bound(g, [1, 2])[0] == -math.inf


def test_solve_treecover_reports_it_and_proves_with_it():
    res = solve_treecover(nx.relabel_nodes(hub(), {v: (0, v) for v in hub()}), [(0, 1), (0, 2)], time_limit=10)
    assert res.bounds["bottleneck"] == 6.0 and res.bounds["trivial"] == 5.0
    assert res.solver.status == "optimal" and res.solver.bound == pytest.approx(6.0)


@st.composite
def rooted_graphs(draw):
    n = draw(st.integers(4, 10))
    parents = [draw(st.integers(0, j - 1)) for j in range(1, n)]
    g = nx.Graph((j, p) for j, p in enumerate(parents, start=1))
    for _ in range(draw(st.integers(0, 2))):
        u, v = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        if u != v:
            g.add_edge(u, v)
    for v in g:
        g.nodes[v]["weight"] = draw(st.sampled_from([1.0, 1.0, 1.5, 2.5]))
    k = draw(st.integers(1, 3))
    roots = [draw(st.integers(0, n - 1)) for _ in range(k)]
    offsets = draw(st.one_of(st.none(), st.lists(st.sampled_from([0.0, 1.0, 2.5]), min_size=k, max_size=k)))
    return g, roots, offsets


@settings(max_examples=60, deadline=None)
@given(rooted_graphs())
def test_bound_never_above_the_optimum(case):
    g, roots, offsets = case
    bound, _ = bottleneck_bound(g, roots, offsets)
    assert bound <= model_optimum(g, roots, offsets) + 1e-6
    assert bound >= cover_lower_bound(g, len(roots)) - 1e-9 or offsets  # never below W / k (no offsets)
