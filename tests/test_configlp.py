"""The configuration LP's certificate (sweepopt.coverage.configlp) and its exact pricing
(sweepopt.coverage.tdprice): known answers, brute force on generated graphs, where it applies, and how
the bound probe uses it."""

from __future__ import annotations

import base64
import io
import itertools
import pickle

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt.coverage import configlp, probe as probe_mod
from sweepopt.coverage.configlp import ConfigLP, applicable
from sweepopt.coverage.probe import BoundProbe
from sweepopt.coverage.tdprice import TreeDecompositionPricer
from sweepopt.coverage.treecover import solve_treecover
from sweepopt.errors import InstanceError
from sweepopt.solve.highs import new_highs

ROW = nx.path_graph([(0, j) for j in range(6)])  # six mega-cells in a row, robots at both ends: optimum 3

@st.composite
def weighted_graphs(draw, max_n: int = 9, max_k: int = 3):
    """A connected graph of 2..``max_n`` vertices (a tree or a sparse graph with cycles), whole weights 1..3,
    and 1..``max_k`` distinct roots."""
    n = draw(st.integers(2, max_n))
    seed = draw(st.integers(0, 2**31 - 1))
    if draw(st.booleans()) or n < 4:
        g = nx.random_labeled_tree(n, seed=seed)
    else:
        g = nx.connected_watts_strogatz_graph(n, 2, 0.4, seed=seed)
    weights = draw(st.lists(st.integers(1, 3), min_size=n, max_size=n))
    nx.set_node_attributes(g, {v: float(w) for v, w in zip(sorted(g), weights)}, "weight")
    k = draw(st.integers(1, min(max_k, n)))
    roots = draw(st.permutations(sorted(g)))[:k]
    return g, list(roots)


def brute_price(g: nx.Graph, root, prize: dict, room: int) -> float:
    """The best prize of a connected set that holds ``root`` and weighs at most ``room``, by enumeration."""
    others = [v for v in g if v != root]
    best = -np.inf
    for size in range(len(others) + 1):
        for extra in itertools.combinations(others, size):
            X = {root, *extra}
            if sum(g.nodes[v]["weight"] for v in X) <= room and nx.is_connected(g.subgraph(X)):
                best = max(best, sum(prize[v] for v in X))
    return best


def priced_like_brute_force(g: nx.Graph, root, prize: dict, room: int, allowed: np.ndarray):
    """The pricer's best set with the vertices ``allowed`` marks (by pricer index; the root always), checked
    against enumeration on the graph without the others: the pricer, the mask, the value and the set."""
    p = TreeDecompositionPricer(g)
    allowed[p.idx[root]] = True
    value, chosen = p.price(p.idx[root], [prize[v] for v in p.nodes], room, allowed=allowed)
    kept = g.subgraph([v for v in p.nodes if allowed[p.idx[v]]])
    assert value == pytest.approx(brute_price(kept, root, prize, room))
    return p, allowed, value, chosen


def test_pricing_takes_the_far_prize_within_the_room():
    p = TreeDecompositionPricer(nx.path_graph(5))
    value, chosen = p.price(p.idx[2], [1.0, 0.0, 0.0, 0.0, 5.0], 3)
    assert value == 5.0 and chosen == {2, 3, 4}
    value, chosen = p.price(p.idx[2], [1.0, 0.0, 0.0, 0.0, 5.0], 2)  # the prize at 4 is out of reach
    assert value == 0.0 and 2 in chosen and len(chosen) <= 2
    assert p.price(p.idx[2], [0.0] * 5, 0.5) == (-np.inf, None)  # the root alone is too heavy


@settings(max_examples=60, deadline=None, derandomize=True)
@given(weighted_graphs(max_n=8, max_k=1), st.integers(1, 12), st.integers(0, 2**31 - 1))
def test_pricing_equals_brute_force(case, room, seed):
    g, (root,) = case
    rng = np.random.default_rng(seed)
    prize = {v: float(x) for v, x in zip(sorted(g), rng.choice([0.0, 0.25, 0.5, 1.0, 1.5], size=len(g)))}
    p = TreeDecompositionPricer(g)
    value, chosen = p.price(p.idx[root], [prize[v] for v in p.nodes], room)
    assert value == pytest.approx(brute_price(g, root, prize, room))
    if chosen is not None:
        X = {p.nodes[j] for j in chosen}
        assert root in X and nx.is_connected(g.subgraph(X))
        assert sum(g.nodes[v]["weight"] for v in X) <= room
        assert sum(prize[v] for v in X) == pytest.approx(value)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(weighted_graphs(max_n=8, max_k=1), st.integers(1, 12), st.integers(0, 2**31 - 1))
def test_pricing_keeps_out_the_vertices_not_allowed(case, room, seed):
    """``allowed`` is the pricing on the graph without the vertices it marks false (the root stays in)."""
    g, (root,) = case
    rng = np.random.default_rng(seed)
    prize = {v: float(x) for v, x in zip(sorted(g), rng.choice([0.0, 0.5, 1.0, 2.0], size=len(g)))}
    p, allowed, value, chosen = priced_like_brute_force(g, root, prize, room, rng.random(len(g)) < 0.7)
    assert (chosen is None) == (value == -np.inf) and all(allowed[j] for j in chosen or ())
    assert p.price(p.idx[root], [prize[v] for v in p.nodes], room)[0] >= value - 1e-9  # no allowed: no less


def test_pricing_out_of_reach_vertices_change_nothing():
    """What ConfigLP passes: the vertices farther from the root than the room; the best set is the same."""
    g = nx.grid_2d_graph(4, 5)
    nx.set_node_attributes(g, 1.0, "weight")
    p = TreeDecompositionPricer(g)
    root, room = p.idx[(0, 0)], 5
    dist = nx.single_source_shortest_path_length(g, (0, 0))
    prize = [float((v[0] * 7 + v[1] * 3) % 4) for v in p.nodes]
    near = np.array([dist[v] + 1 <= room for v in p.nodes])
    assert not near.all()
    assert p.price(root, prize, room, allowed=near)[0] == p.price(root, prize, room)[0]


def test_pricing_refuses_a_root_not_allowed():
    p = TreeDecompositionPricer(nx.path_graph(3))
    with pytest.raises(InstanceError, match="root"):
        p.price(0, [1.0, 1.0, 1.0], 2, allowed=[False, True, True])
    with pytest.raises(InstanceError, match="every vertex"):
        p.price(0, [1.0, 1.0, 1.0], 2, allowed=[True, True])


def test_pricing_refuses_fractional_weights():
    g = nx.path_graph(3)
    g.nodes[1]["weight"] = 1.5
    with pytest.raises(InstanceError, match="whole vertex weights"):
        TreeDecompositionPricer(g)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(2, 3), st.integers(3, 4), st.integers(1, 7), st.integers(0, 2**31 - 1))
def test_pricing_on_grids_with_joins_and_wide_bags_equals_brute_force(rows, cols, room, seed):
    """Grids and grids with diagonals: decompositions of width 2-4, bags of several children (the joins), weights
    1-2 and a random part of the vertices allowed."""
    rng = np.random.default_rng(seed)
    g = nx.grid_2d_graph(rows, cols)
    if seed % 2:
        g.add_edges_from(((i, j), (i + 1, j + 1)) for i in range(rows - 1) for j in range(cols - 1))
    g = nx.convert_node_labels_to_integers(g)
    nx.set_node_attributes(g, {v: float(rng.integers(1, 3)) for v in g}, "weight")
    root = int(rng.integers(len(g)))
    prize = {v: float(x) for v, x in zip(sorted(g), rng.choice([0.0, 0.5, 1.0, 3.0], size=len(g)))}
    p, allowed, value, chosen = priced_like_brute_force(g, root, prize, room, rng.random(len(g)) < 0.8)
    if chosen is not None:
        X = {p.nodes[j] for j in chosen}
        assert root in X and nx.is_connected(g.subgraph(X)) and all(allowed[j] for j in chosen)
        assert sum(g.nodes[v]["weight"] for v in X) <= room and sum(prize[v] for v in X) == pytest.approx(value)


def test_pricing_walks_a_deep_decomposition_back_without_recursion():
    p = TreeDecompositionPricer(nx.path_graph(600))  # a chain of about 600 bags
    value, chosen = p.price(p.idx[0], [1.0] * 600, 5)
    assert value == 5.0 and chosen == {0, 1, 2, 3, 4}


def test_bad_requests_are_refused_with_what_is_wrong():
    with pytest.raises(InstanceError, match="offsets must be 2 finite numbers"):
        ConfigLP(ROW, [(0, 0), (0, 5)], offsets=[1.0])
    with pytest.raises(InstanceError, match="not vertices of the graph"):
        ConfigLP(ROW, [(0, 0), (9, 9)])
    with pytest.raises(InstanceError, match="finite number"):
        ConfigLP(ROW, [(0, 0), (0, 5)]).level(float("nan"))


def test_a_master_highs_refuses_to_run_claims_nothing(monkeypatch):
    ConfigLP(nx.cycle_graph(7), [0, 1]).level(3)  # the thread pool now runs one thread

    def two_threads(threads=None):  # a master under another thread count, the pool not rebuilt: HiGHS refuses it
        h = new_highs()
        h.setOptionValue("threads", 2)
        return h

    monkeypatch.setattr(configlp, "new_highs", two_threads)
    r = ConfigLP(nx.cycle_graph(7), [0, 1]).level(3)
    assert r.status == "error" and "HiGHS" in r.reason and r.sets is None


def test_levels_below_the_optimum_are_infeasible_and_the_optimum_gives_a_cover():
    c = ConfigLP(nx.cycle_graph(7), [0, 1])  # seven vertices on a ring: two trees need 4
    low, opt = c.level(3), c.level(4)
    assert low.status == "infeasible" and low.reason == "lagrangian" and low.lb > 0
    assert opt.status == "cover" and max(len(s) for s in opt.sets) == 4
    assert set().union(*opt.sets) == set(range(7))


def test_a_level_asked_to_stop_claims_nothing_and_goes_on_later():
    g, roots = nx.grid_2d_graph(3, 5), [(0, 0), (2, 4)]  # 15 vertices, 2 robots: 7 is too few
    c = ConfigLP(g, roots)
    cut = c.level(7, stop=lambda: True)
    assert (cut.status, cut.iterations) == ("time", 1)
    assert c.level(7).status == "infeasible"  # from the columns the first call left


def test_a_side_no_robot_can_reach_in_time_is_infeasible_without_an_lp():
    c = ConfigLP(nx.path_graph(6), [0, 1])  # behind vertex 2 lie 3 vertices; at T = 2 no room is left there
    assert c.entry_cuts(2) is None
    r = c.level(2)
    assert r.status == "infeasible" and r.reason == "side" and r.iterations == 0


def test_offsets_shrink_the_rooms():
    g = nx.path_graph(6)
    c = ConfigLP(g, [0, 5], offsets=[1.0, 0.0])  # robot 0 has a step to walk before its tree
    assert list(c.rooms(3)) == [2.0, 3.0]
    assert c.level(3).status == "infeasible" and c.level(4).status == "cover"


@settings(max_examples=40, deadline=None, derandomize=True)
@given(weighted_graphs(max_n=9, max_k=3))
def test_certificate_never_excludes_a_feasible_level(case):
    g, roots = case
    res = solve_treecover(g, roots, time_limit=20, probe=False, regroup=False)
    assert res.solver.status == "optimal"
    opt = res.cover.makespan
    c = ConfigLP(g, roots)
    for T in range(max(1, int(opt) - 3), int(opt) + 1):
        r = c.level(T)
        assert r.status in ("infeasible", "lp-feasible", "cover")
        if r.status == "infeasible":
            assert T < opt - 1e-9
        if r.status == "cover":
            assert set().union(*r.sets) == set(g)
            assert max(sum(g.nodes[v]["weight"] for v in s) for s in r.sets) <= T
            assert all(root in s and nx.is_connected(g.subgraph(s)) for root, s in zip(roots, r.sets))
    assert c.level(opt).status != "infeasible"


def test_entry_cuts_with_more_robots_outside_than_full_subsets_hold_for_an_optimal_cover():
    """Eleven robots around a hub and a 3 x 4 room behind a door: the cuts over the room's side take the
    robots outside two at a time at most (``FULL_SUBSETS``), and an optimal cover meets every one of them."""
    g = nx.grid_2d_graph(3, 4)
    door, hub = (-1, 0), (-2, 0)
    g.add_edge(door, (0, 0))
    g.add_edge(hub, door)
    roots = [(-3, i) for i in range(11)]
    g.add_edges_from((hub, r) for r in roots)
    nx.set_node_attributes(g, 1.0, "weight")
    assert len(roots) > configlp.FULL_SUBSETS
    res = solve_treecover(g, roots, time_limit=30, probe=False, regroup=False)
    assert res.solver.status == "optimal"
    opt = int(res.cover.makespan)
    c = ConfigLP(g, roots)
    cuts = c.entry_cuts(opt)
    assert cuts  # the room's 12 cells need at least two robots through the door
    sets = [set(s) for s in res.cover.sets]
    assert any(cut.a == c.pricer.idx[door] and cut.m >= 2 for cut in cuts)
    for cut in cuts:
        a = c.pricer.nodes[cut.a]
        assert sum(1 for i, s in enumerate(sets) if cut.members[i] and a in s) >= cut.m
    assert c.level(opt - 1).status == "infeasible" and c.level(opt).status == "cover"


def test_a_branch_forbids_and_forces_vertices_per_robot():
    c = ConfigLP(nx.path_graph(6), [0, 5])  # optimum 3: {0, 1, 2} and {3, 4, 5}
    assert c.level(3).status == "cover"
    away = c.level(3, forbid={0: {2}})  # robot 0 may not hold 2, so robot 1 needs 4
    assert away.status == "infeasible" and away.reason == "lagrangian"
    assert c.level(4, forbid={0: {2}}).status == "cover"
    far = c.level(3, force={0: {3}})  # vertex 3 lies 4 from robot 0's root
    assert far.status == "infeasible" and far.reason == "branch" and far.iterations == 0
    assert c.level(3, forbid={1: {5}}).reason == "branch"  # a robot's own root
    mixed = c.level(4, force={1: {2}})
    assert mixed.status == "cover" and mixed.mix.shape == (2, 6)
    assert np.all(mixed.mix.sum(axis=0) >= 1 - 1e-6) and mixed.mix[1, 2] == pytest.approx(1.0)


def test_a_forced_vertex_is_priced_exactly_when_other_prizes_outweigh_any_fixed_extra():
    """Entry-cut duals stack on one vertex, so its prize can pass the vertex count: robot 0 (root 2, room 2) on
    a path of 5 with 30 on vertex 3, forced to hold 1, is worth {1, 2} = 2 in the branch, neither 0 nor 31."""
    c = ConfigLP(nx.path_graph(5), [2])
    prize = np.array([0.0, 1.0, 1.0, 30.0, 0.0])
    value, X = c.price_in_branch(0, prize, 2, np.ones(5, dtype=bool), np.array([1]))
    assert value == 2.0 and X == {1, 2}
    value, X = c.price_in_branch(0, prize, 1, np.ones(5, dtype=bool), np.array([1]))  # no set holds 1 and 2 in 1
    assert X is None and value >= 0.0
    assert c.price_in_branch(0, prize, 2, np.ones(5, dtype=bool), np.array([], dtype=int)) == (31.0, {2, 3})


def _brute_cover_exists(g, roots, T, forbid, force) -> bool:
    """Whether some cover of makespan ``T`` has robot ``i`` holding none of ``forbid[i]`` and all of ``force[i]``."""
    options = []
    for i, r in enumerate(roots):
        others = [v for v in g if v != r]
        sets = []
        for size in range(len(others) + 1):
            for extra in itertools.combinations(others, size):
                X = {r, *extra}
                if (sum(g.nodes[v]["weight"] for v in X) <= T and nx.is_connected(g.subgraph(X))
                        and not X & forbid.get(i, set()) and force.get(i, set()) <= X):
                    sets.append(X)
        options.append(sets)
    return any(set().union(*combo) == set(g) for combo in itertools.product(*options))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(weighted_graphs(max_n=7, max_k=2), st.integers(0, 2**31 - 1))
def test_a_branch_excludes_only_levels_with_no_cover_in_it(case, seed):
    g, roots = case
    rng = np.random.default_rng(seed)
    c = ConfigLP(g, roots)
    nodes = c.pricer.nodes
    i, v = int(rng.integers(len(roots))), int(rng.integers(len(nodes)))
    branch = {i: {v}}
    total = int(sum(g.nodes[u]["weight"] for u in g))
    for T in range(1, total + 1):
        for forbid, force in ((branch, {}), ({}, branch)):
            r = c.level(T, forbid=forbid, force=force)
            truth = _brute_cover_exists(g, roots, T, {a: {nodes[x] for x in b} for a, b in forbid.items()},
                                        {a: {nodes[x] for x in b} for a, b in force.items()})
            if r.status == "infeasible":
                assert not truth
            if r.status == "cover":
                assert set().union(*r.sets) == set(g)


def test_entry_cuts_in_the_milp_keep_the_optimum_and_its_infeasible_level():
    """The probe's MILP at a level gets the configuration LP's entry cuts: they keep every cover of that level."""
    from sweepopt.coverage.probe import add_entry_cuts
    from sweepopt.coverage.treecover import build_treecover
    from sweepopt.solve import solve

    g = nx.grid_2d_graph(3, 4)
    g.add_edges_from([((-1, 0), (0, 0)), ((-2, 0), (-1, 0)), ((-3, 0), (-2, 0)), ((-3, 1), (-2, 0))])
    nx.set_node_attributes(g, 1.0, "weight")
    roots = [(-3, 0), (-3, 1)]
    opt = int(solve_treecover(g, roots, time_limit=30, probe=False, regroup=False).cover.makespan)
    c = ConfigLP(g, roots)
    assert opt == 10  # both trees pass the door and the room's first cell
    tcm = build_treecover(g, roots, upper=opt)
    assert add_entry_cuts(tcm, c, opt) > 0 and tcm.info["entry_cuts"] > 0
    assert solve(tcm.model, time_limit=30, threads=1).status == "optimal"
    tcm = build_treecover(g, roots, upper=opt - 1)
    assert add_entry_cuts(tcm, c, opt - 1) == 0  # no side can be filled at 9: nothing to add, the MILP proves it
    assert solve(tcm.model, time_limit=30, threads=1).status == "infeasible"


def test_where_the_certificate_applies():
    assert applicable(ROW, [(0, 0), (0, 5)]) == (True, "treewidth 1")
    assert applicable(ROW, [None, None])[1] == "unrooted"
    weighted = ROW.copy()
    weighted.nodes[(0, 2)]["weight"] = 0.5
    assert applicable(weighted, [(0, 0), (0, 5)])[1] == "vertex weights not whole"
    routed = ROW.copy()
    routed.edges[(0, 0), (0, 1)]["extra"] = 1.0
    assert applicable(routed, [(0, 0), (0, 5)])[1] == "edge terms"
    assert applicable(nx.complete_graph(7), [0, 1])[1] == f"treewidth 6 above {configlp.MAX_WIDTH}"
    assert applicable(ROW, [(0, 0), (7, 7)])[1] == "a root not in the graph"
    assert applicable(ROW, [(0, 0), (0, 5)], offsets=[0.0, float("inf")])[1] == "offsets not finite"
    assert applicable(nx.path_graph(configlp.MAX_VERTICES + 1), [0])[1] == f"more than {configlp.MAX_VERTICES} vertices"


def test_probe_settles_levels_with_the_lp_and_says_so():
    r = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30).start().collect(wait=30)
    assert [how for _lv, _s, how in r.infeasible] == ["config-lp", "config-lp"] and r.bound == 3.0


def _worker_messages(monkeypatch, graph, roots, levels, status: str | None = None) -> list[tuple]:
    """The probe worker's messages, run here (``status``: what every configuration-LP level is made to say)."""
    if status is not None:
        monkeypatch.setattr(ConfigLP, "level", lambda self, T, seconds=0, **kw: configlp.LevelResult(T, status))
    out = io.StringIO()
    probe_mod._levels_worker(graph, roots, None, levels, 30.0, out)
    return [pickle.loads(base64.b64decode(line)) for line in out.getvalue().splitlines()]


def test_probe_hands_a_level_the_lp_cannot_exclude_to_the_milp(monkeypatch):
    monkeypatch.setattr(probe_mod, "USE_BRANCHING", False)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [1.0, 2.0, 3.0], status="lp-feasible")
    assert [(m[0], m[1], m[2] if m[0] == "infeasible" else None) for m in msgs[:2]] == [
        ("infeasible", 1.0, "milp"), ("infeasible", 2.0, "milp")]
    assert msgs[2][0] == "feasible" and msgs[2][1] == 3.0  # the MILP's cover at the optimum


def test_probe_branches_on_a_level_the_lp_covers(monkeypatch):
    from sweepopt.coverage import branch

    outcomes = iter([branch.BranchResult(1.0, "infeasible", nodes=3), branch.BranchResult(2.0, "cover", sets=[{1}])])
    monkeypatch.setattr(branch, "branch_and_price", lambda clp, level, seconds, **kw: next(outcomes))
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [1.0, 2.0, 3.0], status="lp-feasible")
    assert msgs[0][:3] == ("infeasible", 1.0, "branch-price")
    assert msgs[1][:3] == ("feasible", 2.0, [{1}]) and len(msgs) == 2


def test_probe_branching_out_of_time_says_what_is_open(monkeypatch):
    from sweepopt.coverage import branch

    monkeypatch.setattr(branch, "branch_and_price",
                        lambda clp, level, seconds, **kw: branch.BranchResult(level, "time", nodes=7, open=4))
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [1.0], status="lp-feasible")
    assert msgs == [("stopped", 1.0, "time (7 nodes, 4 open)", msgs[0][3])]


ROW_COVER4 = [{(0, j) for j in range(4)}, {(0, 4), (0, 5)}]  # a cover of ROW of makespan 4 (the optimum is 3)


def _offered(monkeypatch, sets) -> None:
    monkeypatch.setitem(probe_mod._OFFER, "sets", sets)
    monkeypatch.setitem(probe_mod._OFFER, "serial", 1)
    monkeypatch.setitem(probe_mod._OFFER, "taken", 0)


def test_probe_searches_neighbourhoods_of_a_cover_offered_two_levels_up(monkeypatch):
    """At a level the LP covers, a cover the owner offered two levels or more above it goes to the neighbourhood
    search first (down to the level above), whose lighter cover is sent; then the branching takes the level."""
    from sweepopt.coverage import branch, price_lns as lns_mod

    monkeypatch.setattr(branch, "branch_and_price",
                        lambda clp, level, seconds, **kw: branch.BranchResult(level, "time", nodes=1, open=1))
    asked = []

    def lighter(clp, sets, *, seconds, lower, progress=None, **_kw):
        asked.append((max(len(x) for x in sets), lower))
        progress({"level": 3.0, "free": [0, 1], "status": "cover", "nodes": 2, "seconds": 0.1})
        return lns_mod.PriceLNSResult(start=4.0, makespan=3.0, sets=[{(0, 0), (0, 1), (0, 2)}, {(0, 3), (0, 4), (0, 5)}],
                                      stopped="lower bound met")

    monkeypatch.setattr(lns_mod, "price_lns", lighter)
    _offered(monkeypatch, ROW_COVER4)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [2.0], status="lp-feasible")
    assert asked == [(4, 3.0)]
    assert [m[:2] for m in msgs] == [("progress", 3.0), ("cover", 3.0), ("lns", 2.0), ("stopped", 2.0)]
    assert msgs[1][2] == [{(0, 0), (0, 1), (0, 2)}, {(0, 3), (0, 4), (0, 5)}]
    assert msgs[2][2]["improved"] is True and msgs[3][2] == "time (1 nodes, 1 open)"


def test_the_levels_lp_is_not_cut_off_for_an_offer_but_the_branching_is(monkeypatch):
    """The LP at a level runs to its end whatever the owner offers (its bound comes first); the neighbourhood
    search then takes the offer before the branching, and the branching gives way to the next offer."""
    from sweepopt.coverage import branch, price_lns as lns_mod

    calls = []

    def level(self, T, seconds=0, stop=None, **kw):
        calls.append(("level", stop is None))
        return configlp.LevelResult(T, "lp-feasible")

    def lns(clp, sets, *, seconds, lower, **_kw):
        calls.append(("lns", lower))
        return lns_mod.PriceLNSResult(start=4.0, makespan=4.0, stopped="time")

    def bp(clp, level, seconds, stop=None, **kw):
        calls.append(("branch", stop()))
        return branch.BranchResult(level, "time", nodes=1, open=1)

    monkeypatch.setattr(ConfigLP, "level", level)
    monkeypatch.setattr(lns_mod, "price_lns", lns)
    monkeypatch.setattr(branch, "branch_and_price", bp)
    _offered(monkeypatch, ROW_COVER4)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [2.0])
    assert calls == [("level", True), ("lns", 3.0), ("branch", False)]  # the search took the offer
    assert [m[0] for m in msgs] == ["lns", "stopped"] and msgs[1][2] == "time (1 nodes, 1 open)"


def test_probe_leaves_a_cover_far_above_to_the_owner(monkeypatch):
    """Three levels up the LP is loose and the dives rarely end in a cover: no neighbourhood search, and the
    branching does not give way to such offers either."""
    from sweepopt.coverage import branch, price_lns as lns_mod

    calls = []

    def bp(clp, level, seconds, stop=None, **kw):
        calls.append(stop())
        return branch.BranchResult(level, "time", nodes=1, open=1)

    monkeypatch.setattr(branch, "branch_and_price", bp)
    monkeypatch.setattr(lns_mod, "price_lns", lambda *a, **k: pytest.fail("no neighbourhood search 3 levels up"))
    _offered(monkeypatch, ROW_COVER4)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [1.0], status="lp-feasible")
    assert calls == [False] and [m[0] for m in msgs] == ["stopped"]


def test_probe_leaves_a_cover_one_level_up_to_the_branching(monkeypatch):
    from sweepopt.coverage import branch, price_lns as lns_mod

    monkeypatch.setattr(branch, "branch_and_price",
                        lambda clp, level, seconds, **kw: branch.BranchResult(level, "time", nodes=1, open=1))
    monkeypatch.setattr(lns_mod, "price_lns", lambda *a, **k: pytest.fail("no neighbourhood search one level up"))
    _offered(monkeypatch, ROW_COVER4)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [3.0], status="lp-feasible")
    assert [m[0] for m in msgs] == ["stopped"]


def test_the_probe_reads_offers_after_its_problem_and_keeps_the_last(monkeypatch):
    monkeypatch.setitem(probe_mod._OFFER, "serial", 0)
    monkeypatch.setitem(probe_mod._OFFER, "sets", None)
    stream = io.BytesIO(pickle.dumps(("incumbent", [{1}])) + pickle.dumps(("incumbent", [{2}])))
    probe_mod._read_offers(stream)
    assert probe_mod._OFFER["serial"] == 2 and probe_mod._OFFER["sets"] == [{2}]


def test_the_probe_reads_its_share_of_the_neighbourhoods(monkeypatch):
    monkeypatch.setitem(probe_mod._SHARE, "share", (0, 1))
    probe_mod._read_offers(io.BytesIO(pickle.dumps(("share", (0, 2)))))
    assert probe_mod._SHARE["share"] == (0, 2)
    p = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30)
    sent = []
    p._tell = sent.append
    p.share(1, 2)
    assert sent == [("share", (1, 2))]


def test_the_probe_gives_its_lighter_cover_once():
    p = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30)  # not started: no messages come
    assert p.lighter(4.0) is None
    p._res.cover_sets, p._res.cover_level = [{(0, 0), (0, 1), (0, 2)}, {(0, 3), (0, 4), (0, 5)}], 3.0
    assert p.lighter(3.0) is None  # not lighter than the search's own
    assert p.lighter(4.0) == p._res.cover_sets
    assert p.lighter(4.0) is None  # given already


def test_only_lighter_covers_are_offered():
    p = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30)  # not started: what it would send is kept
    sent = []
    p._tell = sent.append
    four_three = [{(0, j) for j in range(4)}, {(0, 3), (0, 4), (0, 5)}]
    p.offer(four_three)
    p.offer(ROW_COVER4)  # 4 and 2: lighter (heaviest first, lexicographically), sent
    p.offer(four_three)  # heavier than the last: not sent
    assert [sorted((len(x) for x in msg[1]), reverse=True) for msg in sent] == [[4, 3], [4, 2]]
    assert all(msg[0] == "incumbent" for msg in sent)


def test_probe_sends_a_line_per_branching_node(monkeypatch):
    """Each node of the branching is reported as it closes, so an owner who stops the probe first still knows how far
    it got."""
    from sweepopt.coverage import branch

    def two_nodes(clp, level, seconds, progress=None, **_kw):
        progress(configlp.LevelResult(level, "lp-feasible"), 2)
        progress(configlp.LevelResult(level, "infeasible"), 1)
        return branch.BranchResult(level, "time", nodes=2, open=1)

    monkeypatch.setattr(branch, "branch_and_price", two_nodes)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [1.0], status="lp-feasible")
    assert [m[:3] for m in msgs] == [("progress", 1.0, "1 nodes, 0 closed, 2 open"),
                                     ("progress", 1.0, "2 nodes, 1 closed, 1 open"),
                                     ("stopped", 1.0, "time (2 nodes, 1 open)")]


def test_a_probe_stopped_while_branching_says_how_far_it_got():
    p = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30)  # not started: its messages are put by hand
    p._lines.put(("infeasible", 1.0, "config-lp", 0.5))
    p._lines.put(("progress", 2.0, "3 nodes, 1 closed, 2 open", 4.25))
    r = p.collect()
    assert r.bound == 2.0
    assert r.stopped == "not finished; branch-and-price at T <= 2: 3 nodes, 1 closed, 2 open after 4.2 s"
    assert r.to_dict()["progress"] == "branch-and-price at T <= 2: 3 nodes, 1 closed, 2 open after 4.2 s"
    settled = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30)
    settled._lines.put(("progress", 1.0, "2 nodes, 2 closed, 0 open", 3.0))
    settled._lines.put(("infeasible", 1.0, "branch-price", 3.5))  # then the LP works on level 2, not branching
    assert settled.collect().stopped == "not finished"


def test_probe_claims_nothing_from_a_master_highs_did_not_solve(monkeypatch):
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [2.0], status="error")
    assert [(m[0], m[2]) for m in msgs] == [("infeasible", "milp"), ("stopped", "levels")]


def test_probe_falls_back_to_the_milp_when_the_lp_fails(monkeypatch):
    def broken(self, T, seconds=0):
        raise RecursionError("as a deep traceback once did")

    monkeypatch.setattr(ConfigLP, "level", broken)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [2.0])
    assert msgs[0][:3] == ("infeasible", 2.0, "milp")


def test_probe_without_the_lp_uses_the_milp(monkeypatch):
    monkeypatch.setattr(probe_mod, "USE_CONFIG_LP", False)
    msgs = _worker_messages(monkeypatch, ROW, [(0, 0), (0, 5)], [2.0])
    assert msgs[0][:3] == ("infeasible", 2.0, "milp")


@pytest.mark.slow
def test_maze_large_k8_cannot_be_covered_in_72(mcpp_dir):
    """The published maze_large row (k = 8): no relaxation tried before reached past 71; the configuration LP
    with entry cuts proves 72 infeasible (about 90 s on a 2-core machine)."""
    import sweepopt
    from sweepopt.coverage.tree_plans import tree_setup

    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / "maze_large-30x30-k8.istc.json", robots=8)
    decomp, roots, _ = tree_setup(inst, None)
    r = ConfigLP(decomp.graph, roots).level(72, 600)
    assert r.status == "infeasible" and r.lb > configlp.LB_TOL


def test_pricing_tables_too_large_are_refused_not_allocated(monkeypatch):
    from sweepopt.coverage import tdprice
    from sweepopt.errors import SolverError

    p = TreeDecompositionPricer(nx.path_graph(40))
    monkeypatch.setattr(tdprice, "MAX_TABLE_ENTRIES", 1000)
    with pytest.raises(SolverError, match="more than 1000 entries"):
        p.price(0, [1.0] * 40, 30)
    assert p.price(0, [1.0] * 40, 3)[0] == 3.0  # small rooms still fit
