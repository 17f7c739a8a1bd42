"""Large-neighbourhood search by branch-and-price (sweepopt.coverage.price_lns): which trees it frees, that what
it returns is a cover no heavier than its start, and that kept trees stay as they were."""

from __future__ import annotations

from types import SimpleNamespace

import networkx as nx
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt.coverage.branch import BranchResult, branch_and_price
from sweepopt.coverage.configlp import ConfigLP
from sweepopt.coverage.price_lns import groups, price_lns
from sweepopt.coverage.treecover import solve_treecover

RING = nx.cycle_graph(10)
ROOTS = [0, 2, 4, 6, 8]
#: robot 2 (root 4) walks to 7; every other tree holds its root and at most the next vertex: makespan 4
LOPSIDED = [{0, 1}, {2, 3}, {4, 5, 6, 7}, {6}, {8, 9}]


def is_cover(g, roots, sets) -> bool:
    return set().union(*sets) == set(g) and all(r in s and nx.is_connected(g.subgraph(s)) for r, s in zip(roots, sets))


def test_the_groups_grow_from_the_heavy_tree_through_the_trees_it_touches():
    c = ConfigLP(RING, ROOTS)
    # at 3 only robot 2's tree is over; it touches robots 1 (edge 3-4), 3 (vertex 6) and 4 (edge 7-8), so the
    # first group of four frees 1-4 and keeps robot 0; the next would free all five, which is not a neighbourhood
    assert groups(c, LOPSIDED, 3) == [[1, 2, 3, 4]]
    assert groups(c, LOPSIDED, 4) == []  # nothing over its room: nothing must change


def test_kept_trees_are_held_as_they_were_or_left_at_their_root():
    c = ConfigLP(RING, ROOTS)
    kept = {0: {c.pricer.idx[v] for v in (8, 9, 0)}}  # robot 0 keeps three vertices: room 2 is too small
    assert branch_and_price(c, 2, 30.0, kept=kept).status == "infeasible"
    kept = {0: {c.pricer.idx[v] for v in (0, 1)}}
    r = branch_and_price(c, 2, 30.0, kept=kept)
    # a robot whose set the cover does not need keeps only its root
    assert r.status == "cover" and r.sets[0] in ({0, 1}, {0}) and is_cover(RING, ROOTS, r.sets)


def test_the_search_frees_the_group_and_stops_at_the_lower_bound():
    c = ConfigLP(RING, ROOTS)
    r = price_lns(c, LOPSIDED, seconds=60.0)
    assert r.tries[0] == {**r.tries[0], "level": 3.0, "free": [1, 2, 3, 4], "status": "cover"}
    # then at 2 the trees of 3 and their neighbours: the ten vertices two per robot, the optimum
    assert r.start == 4.0 and r.makespan == 2.0 and is_cover(RING, ROOTS, r.sets)
    assert sorted(len(s) for s in r.sets) == [2] * 5
    # at 1 every tree is over its room: freeing them all is not a neighbourhood
    assert r.stopped == "no group left" and r.to_dict()["improved"] is True
    r = price_lns(c, LOPSIDED, seconds=60.0, lower=3.0)
    assert r.makespan == 3.0 and r.stopped == "lower bound met"
    r = price_lns(c, LOPSIDED, seconds=60.0, bound=lambda: 4.0)
    assert r.sets is None and r.stopped == "lower bound met" and r.tries == []


def test_no_time_changes_nothing():
    r = price_lns(ConfigLP(RING, ROOTS), LOPSIDED, seconds=0.0)
    assert r.sets is None and r.makespan == 4.0 and r.stopped == "time" and r.tries == []


@st.composite
def covered_graphs(draw):
    """A connected graph of 6..10 vertices, 4 or 5 roots, and a cover: each vertex goes to the nearest root's
    tree (a shortest-path tree, so connected), and one tree takes a whole neighbour's tree as well."""
    n = draw(st.integers(6, 10))
    seed = draw(st.integers(0, 2**31 - 1))
    g = nx.connected_watts_strogatz_graph(n, 2, 0.3, seed=seed) if draw(st.booleans()) else \
        nx.random_labeled_tree(n, seed=seed)
    k = draw(st.integers(4, min(5, n)))
    roots = list(draw(st.permutations(sorted(g)))[:k])
    paths = nx.multi_source_dijkstra_path(g, roots)
    sets = [{r} for r in roots]
    for v, p in paths.items():
        sets[roots.index(p[0])].update(p)
    a = draw(st.integers(0, k - 1))
    near = [j for j in range(k) if j != a and any(u in sets[a] for v in sets[j] for u in g[v])]
    if near:
        sets[a] |= sets[near[0]]
    return g, roots, sets


@settings(max_examples=25, deadline=None, derandomize=True)
@given(covered_graphs())
def test_the_search_returns_a_cover_no_heavier_than_its_start_and_never_below_the_optimum(case):
    g, roots, sets = case
    opt = solve_treecover(g, roots, time_limit=20, probe=False, regroup=False)
    assert opt.solver.status == "optimal"
    c = ConfigLP(g, roots)
    r = price_lns(c, sets, seconds=30.0)
    start = max(len(s) for s in sets)
    assert r.start == start and r.makespan <= start
    if r.sets is not None:
        assert is_cover(g, roots, r.sets)
        assert max(len(s) for s in r.sets) == r.makespan < start
    assert r.makespan >= opt.cover.makespan - 1e-9
    for t in r.tries:
        assert len(t["free"]) >= 4 and len(t["free"]) < len(roots)


def test_a_lighter_cover_found_elsewhere_replaces_the_one_searched_from():
    c = ConfigLP(RING, ROOTS)
    three = [{0, 1}, {2, 3}, {4, 5, 6}, {6, 7}, {8, 9}]  # makespan 3
    asked = []

    def better(makespan):
        asked.append(makespan)
        return three if len(asked) == 1 else None

    r = price_lns(c, LOPSIDED, seconds=60.0, better=better)
    # taken before the first try: the search starts at 3, not 4, and ends at the optimum 2
    assert r.taken == 1 and r.tries[0]["level"] == 2.0 and r.makespan == 2.0 and asked[0] == 4.0
    assert r.to_dict()["offers_taken"] == 1 and is_cover(RING, ROOTS, r.sets)
    # one no lighter than the search's own is not taken
    r = price_lns(c, LOPSIDED, seconds=60.0, better=lambda makespan: LOPSIDED)
    assert r.taken == 0 and r.makespan == 2.0


def test_groups_out_of_time_come_back_with_twice_as_long_and_shares_split_the_first_pass(monkeypatch):
    from sweepopt.coverage import price_lns as lns_mod

    calls = []
    clock = [0.0]  # each branching takes all its time, on a clock of its own

    resumed = []

    def slow(clp, level, seconds, **kw):
        calls.append((sorted(kw["barred"]), round(seconds)))
        resumed.append(kw["resume"])
        clock[0] += seconds
        return BranchResult(level, "time", nodes=1, seconds=seconds, pending=[("open", len(calls))])

    monkeypatch.setattr(lns_mod, "branch_and_price", slow)
    monkeypatch.setattr(lns_mod, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(lns_mod, "groups", lambda clp, sets, level: [[1, 2, 3, 4], [0, 1, 2, 3], [0, 2, 3, 4]])
    r = price_lns(ConfigLP(RING, ROOTS), LOPSIDED, seconds=100.0, try_seconds=10.0, share=lambda: (1, 2))
    # first pass: only the groups of odd place (the other search takes the even ones); then every group left,
    # in their order, with twice the time, until the budget ends
    assert calls[:4] == [([0, 1, 2, 3], 10), ([1, 2, 3, 4], 20), ([0, 1, 2, 3], 20), ([0, 2, 3, 4], 20)]
    assert calls[4] == ([1, 2, 3, 4], 30) and r.stopped == "time" and r.sets is None  # 40, cut to the 30 s left
    assert len(calls) == 5
    # a group tried before goes on from the branches it left open; one the other search had starts at its root
    assert resumed == [None, None, [("open", 1)], None, [("open", 2)]]


class _StandInProbe:
    """What the main process's neighbourhood search asks of the bound probe beside it."""

    def __init__(self):
        self.shares, self.offers = [], []

    def bound_now(self) -> float:
        return 1.0

    def lighter(self, makespan):
        return None

    def share(self, j, m):
        self.shares.append((j, m))

    def offer(self, sets):
        self.offers.append(sets)


def test_the_main_search_takes_the_odd_groups_and_offers_what_it_finds():
    from sweepopt.coverage.treecover import _neighbourhoods
    from sweepopt.coverage.trees import cover_from_sets

    probe = _StandInProbe()
    start = cover_from_sets(RING, ROOTS, LOPSIDED, method="milp")
    found, info = _neighbourhoods(RING, ROOTS, None, start, 60.0, 1.0, probe, lambda *a: None)
    # the probe is told to take the even groups while it runs, and all of them after
    assert probe.shares == [(0, 2), (0, 1)]
    assert found is not None and found.makespan == 2.0 and is_cover(RING, ROOTS, [set(s) for s in found.sets])
    assert probe.offers == [found.sets] and info["run"] and info["start"] == 4.0 and info["makespan"] == 2.0


def test_a_search_held_to_its_passes_stops_to_let_its_caller_try_another_cover(monkeypatch):
    from sweepopt.coverage import price_lns as lns_mod

    clock, calls = [0.0], []

    def slow(clp, level, seconds, **kw):
        calls.append(round(seconds))
        clock[0] += seconds
        return BranchResult(level, "time", nodes=1, seconds=seconds)

    monkeypatch.setattr(lns_mod, "branch_and_price", slow)
    monkeypatch.setattr(lns_mod, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(lns_mod, "groups", lambda clp, sets, level: [[1, 2, 3, 4], [0, 1, 2, 3]])
    r = price_lns(ConfigLP(RING, ROOTS), LOPSIDED, seconds=1000.0, try_seconds=10.0, passes=2)
    assert calls == [10, 10, 20, 20] and r.stopped == "passes done" and r.sets is None


def test_a_main_search_that_fails_leaves_the_regrouping_cover_and_says_why(monkeypatch):
    from sweepopt.coverage import price_lns as lns_mod
    from sweepopt.coverage.treecover import _neighbourhoods
    from sweepopt.coverage.trees import cover_from_sets
    from sweepopt.errors import SolverError

    def broken(*a, **k):
        raise SolverError("master LP: HiGHS kNotset")

    monkeypatch.setattr(lns_mod, "price_lns", broken)
    probe = _StandInProbe()
    found, info = _neighbourhoods(RING, ROOTS, None, cover_from_sets(RING, ROOTS, LOPSIDED, method="milp"), 60.0,
                                  1.0, probe, lambda *a: None)
    assert found is None and info == {"run": False, "reason": "SolverError: master LP: HiGHS kNotset"}
    assert probe.shares == [(0, 2), (0, 1)] and probe.offers == []
