"""Branch-and-price at one level (sweepopt.coverage.branch): the search's logic on a scripted LP, its claims on
generated graphs against proven optima, and the published row where the LP alone is feasible."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt.coverage.branch import _pick, behind_weights, branch_and_price
from sweepopt.coverage.configlp import ConfigLP, LevelResult
from sweepopt.coverage.treecover import solve_treecover


class ScriptedLP:
    """A stand-in for ConfigLP: two robots on a path of three vertices (robot 0 at 0, robot 1 at 2), whose
    level() answers from ``script`` by the branch it is asked about, and records the branches."""

    def __init__(self, script):
        self.pricer = type("P", (), {"w": np.ones(3), "n": 3})()
        self.rid, self.k = [0, 2], 2
        self.sides = [(1, 1.0, [0]), (1, 1.0, [1])]  # vertex 1 cuts 0 (robot 0's side) from 2 (robot 1's)
        self.script, self.asked = script, []

    def level(self, T, seconds, forbid=None, force=None, cover_seconds=0.0, stop=None):
        key = (tuple(sorted((i, tuple(sorted(v))) for i, v in (forbid or {}).items())),
               tuple(sorted((i, tuple(sorted(v))) for i, v in (force or {}).items())))
        self.asked.append(key)
        status, mix, sets = self.script[key]
        return LevelResult(T, status, mix=None if mix is None else np.array(mix, dtype=float), sets=sets)


HALF = [[1.0, 0.5, 0.0], [0.0, 0.5, 1.0]]  # both robots half in the middle vertex


def test_both_branches_closed_prove_the_level_infeasible():
    lp = ScriptedLP({((), ()): ("lp-feasible", HALF, None),
                     ((), ((0, (1,)),)): ("infeasible", None, None),    # robot 0 holds 1
                     (((0, (1,)),), ()): ("infeasible", None, None)})   # robot 0 does not
    r = branch_and_price(lp, 5.0, 10.0)
    assert (r.status, r.nodes, r.open, r.depth) == ("infeasible", 3, 0, 1)
    assert lp.asked[1] == ((), ((0, (1,)),))  # the forcing branch first


def test_a_cover_in_a_branch_ends_the_search():
    lp = ScriptedLP({((), ()): ("lp-feasible", HALF, None),
                     ((), ((0, (1,)),)): ("cover", None, [{0, 1}, {2}])})
    r = branch_and_price(lp, 5.0, 10.0)
    assert r.status == "cover" and r.sets == [{0, 1}, {2}] and r.nodes == 2 and r.open == 1


def test_no_time_leaves_the_level_open_and_claims_nothing():
    lp = ScriptedLP({})
    r = branch_and_price(lp, 5.0, 0.0)
    assert (r.status, r.nodes, r.open) == ("time", 0, 1)


def test_an_unsolved_master_claims_nothing():
    lp = ScriptedLP({((), ()): ("error", None, None)})
    assert branch_and_price(lp, 5.0, 10.0).status == "error"


def test_the_branch_goes_where_the_mix_is_most_fractional_behind_a_cut_vertex():
    g = nx.path_graph(5)
    c = ConfigLP(g, [0, 4])
    B = behind_weights(c)
    assert B[0, c.pricer.idx[1]] == 3.0 and B[0, c.pricer.idx[3]] == 1.0 and B[1, c.pricer.idx[3]] == 3.0
    mix = np.zeros((2, 5))
    mix[0, [1, 3]] = 0.5
    assert _pick(mix, B, {}, {}) == (0, c.pricer.idx[1])
    assert _pick(mix, B, {}, {0: {c.pricer.idx[1]}}) == (0, c.pricer.idx[3])  # a fixed share is not branched on
    assert _pick(np.round(mix + 0.1), B, {}, {}) is None
    assert behind_weights(ConfigLP(nx.path_graph(7), [3]))[0, 3] == 0.0  # a robot's own root: nothing to force


@st.composite
def rooted_graphs(draw):
    n = draw(st.integers(3, 9))
    seed = draw(st.integers(0, 2**31 - 1))
    g = nx.random_labeled_tree(n, seed=seed) if draw(st.booleans()) or n < 4 else \
        nx.connected_watts_strogatz_graph(n, 2, 0.4, seed=seed)
    nx.set_node_attributes(g, {v: float(w) for v, w in zip(sorted(g), draw(
        st.lists(st.integers(1, 3), min_size=n, max_size=n)))}, "weight")
    k = draw(st.integers(1, min(3, n)))
    return g, list(draw(st.permutations(sorted(g)))[:k])


@settings(max_examples=30, deadline=None, derandomize=True)
@given(rooted_graphs())
def test_branch_and_price_never_excludes_a_feasible_level(case):
    g, roots = case
    res = solve_treecover(g, roots, time_limit=20, probe=False, regroup=False)
    assert res.solver.status == "optimal"
    opt = int(res.cover.makespan)
    c = ConfigLP(g, roots)
    for T in range(max(1, opt - 2), opt + 1):
        r = branch_and_price(c, T, 60.0)
        assert r.status in ("infeasible", "cover")
        assert (r.status == "infeasible") == (T < opt)
        if r.status == "cover":
            assert set().union(*r.sets) == set(g)
            assert all(root in s and nx.is_connected(g.subgraph(s)) for root, s in zip(roots, r.sets))
            assert max(sum(g.nodes[v]["weight"] for v in s) for s in r.sets) <= T


@pytest.mark.slow
def test_maze_medium_k4_has_a_cover_of_63(mcpp_dir):
    """The published maze_medium row (k = 4): the LP proves 62 infeasible and covers at 63; branching finds a
    cover of 63 (62 nodes on a 2-core machine), so the row's optimum is 63."""
    import sweepopt
    from sweepopt.coverage.tree_plans import tree_setup

    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / "maze_medium-20x20-k6.istc.json", robots=4)
    decomp, roots, _ = tree_setup(inst, None)
    c = ConfigLP(decomp.graph, roots)
    assert c.level(62).status == "infeasible"
    r = branch_and_price(c, 63, 900)
    assert r.status == "cover"
    g = decomp.graph
    assert set().union(*r.sets) == set(g)
    assert max(sum(g.nodes[v].get("weight", 1.0) for v in s) for s in r.sets) <= 63
    assert all(root in s and nx.is_connected(g.subgraph(s)) for root, s in zip(roots, r.sets))


@pytest.mark.parametrize("toward, first", [(None, "force"), ({0: {2}}, "force"), ({0: set()}, "forbid")])
def test_a_dive_toward_a_cover_takes_the_branch_that_agrees_with_it_first(toward, first):
    g = nx.path_graph(5)
    c = ConfigLP(g, [0, 4])
    mix = np.zeros((2, 5))
    mix[0, :2], mix[1, 3:] = 1.0, 1.0
    mix[0, 2] = mix[1, 2] = 0.5  # the one fractional share: robot 0 at vertex 2 (robot 1 ties, later)
    calls = []

    def level(T, seconds, *, forbid=None, force=None, **kw):
        calls.append(({i: set(v) for i, v in (forbid or {}).items()}, {i: set(v) for i, v in (force or {}).items()}))
        if len(calls) == 1:
            return LevelResult(T, "lp-feasible", mix=mix)
        return LevelResult(T, "cover", sets=[{0, 1, 2}, {3, 4}])

    c.level = level
    r = branch_and_price(c, 3, 30.0, toward=toward)
    assert r.status == "cover" and len(calls) == 2
    forbid, force = calls[1]
    assert (force == {0: {2}}) if first == "force" else (forbid.get(0) == {2} and not force)


def test_a_search_out_of_time_goes_on_from_its_open_branches():
    g = nx.path_graph(5)
    c = ConfigLP(g, [0, 4])
    mix = np.zeros((2, 5))
    mix[0, :2], mix[1, 3:] = 1.0, 1.0
    mix[0, 2] = mix[1, 2] = 0.5
    calls = []

    def level(T, seconds, *, forbid=None, force=None, **kw):
        calls.append(({i: set(v) for i, v in (forbid or {}).items()}, {i: set(v) for i, v in (force or {}).items()}))
        if len(calls) == 1:
            return LevelResult(T, "lp-feasible", mix=mix)
        if len(calls) == 2:
            return LevelResult(T, "infeasible")
        return LevelResult(T, "cover", sets=[{0, 1}, {2, 3, 4}])

    c.level = level
    first = branch_and_price(c, 3, 30.0, stop=lambda: len(calls) >= 1)  # stopped after the root
    assert first.status == "time" and first.nodes == 1 and first.open == len(first.pending) == 2
    rest = branch_and_price(c, 3, 30.0, resume=first.pending)
    # on from the root's two branches: "robot 0 holds 2" (closed), then "it does not" (a cover)
    assert rest.status == "cover" and rest.nodes == 2 and len(calls) == 3
    assert calls[1][1] == {0: {2}} and calls[2][0].get(0) == {2}


def test_a_node_cut_off_by_stop_stays_open():
    """``stop`` is asked within a node's column generation too: the node it cuts off is left open, not closed."""
    clp = ConfigLP(nx.grid_2d_graph(3, 5), [(0, 0), (2, 4)])  # level 8 needs two rounds of pricing at the root
    answers = iter([False])  # before the root: go on; within it: stop
    r = branch_and_price(clp, 8.0, 30.0, stop=lambda: next(answers, True))
    assert (r.status, r.nodes, r.open) == ("time", 1, 1)
    assert branch_and_price(clp, 8.0, 30.0, resume=r.pending).status == "cover"
