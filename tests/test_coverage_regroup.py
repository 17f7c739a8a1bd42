"""Regrouping (re-solving groups of trees with the MILP): known answers on hand-drawn graphs, a valid cover
that never gets heavier on generated ones, the optional vertices of the sub-model, and its error paths."""

from __future__ import annotations

import time

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt.coverage.local_search import forest_cover
from sweepopt.coverage.regroup import regroup
from sweepopt.coverage.treecover import build_treecover, solve_treecover
from sweepopt.coverage.trees import cover_from_sets
from sweepopt.errors import InstanceError
from sweepopt.solve import solve


def assert_cover(g: nx.Graph, roots, sets) -> None:
    assert set().union(*sets) == set(g.nodes)
    for r, s in zip(roots, sets):
        assert r in s and nx.is_connected(g.subgraph(s))


def test_a_lopsided_path_cover_is_evened_out():
    g = nx.path_graph(9)
    roots = [0, 4, 8]
    r = regroup(g, roots, [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}], time_limit=20)
    assert (r.start, r.makespan) == (4.0, 3.0)
    assert sorted(map(sorted, r.sets)) == [[0, 1, 2], [3, 4, 5], [6, 7, 8]]
    assert r.accepted >= 1 and r.history[-1][1] == 3.0
    assert r.stopped == "lower bound met" or r.stopped == "no group left"


def test_a_pair_alone_cannot_do_it_but_three_trees_can():
    # a path of 16 with robots at 0, 4, 8 and 12; the second tree holds 1..7: pairs stop at 5, a group of
    # three trees evens the path out into fours
    g = nx.path_graph(16)
    roots = [0, 4, 8, 12]
    start = [{0}, set(range(1, 8)), {8, 9, 10, 11}, {12, 13, 14, 15}]
    pairs = regroup(g, roots, start, group=2, time_limit=20)
    triples = regroup(g, roots, start, group=3, time_limit=20)
    assert (pairs.start, pairs.makespan, triples.makespan) == (7.0, 5.0, 4.0)
    assert pairs.stopped == "no group left"
    assert_cover(g, roots, triples.sets)


def test_two_trees_make_no_group():
    g = nx.path_graph(6)
    r = regroup(g, [0, 5], [{0}, {1, 2, 3, 4, 5}], time_limit=10)
    assert r.makespan == r.start == 5.0 and r.tried == 0 and r.stopped == "no group left"


def test_unrooted_trees_are_regrouped_too():
    g = nx.path_graph(16)
    r = regroup(g, [None] * 4, [{0}, set(range(1, 8)), {8, 9, 10, 11}, {12, 13, 14, 15}], group=3, time_limit=20)
    # 7 -> 5: the last shift to fours would need all four trees at once (the main MIP's job)
    assert (r.start, r.makespan) == (7.0, 5.0) and r.stopped == "no group left"
    assert set().union(*r.sets) == set(g) and all(nx.is_connected(g.subgraph(s)) for s in r.sets)


def test_a_rising_bound_stops_the_search_when_the_cover_meets_it():
    g = nx.path_graph(9)
    sets = [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}]
    r = regroup(g, [0, 4, 8], sets, time_limit=10, bound=lambda: 4.0)  # as if a probe had proven 4
    assert r.stopped == "lower bound met" and r.tried == 0 and r.makespan == 4.0
    free = regroup(g, [0, 4, 8], sets, time_limit=10, bound=lambda: 1.0)
    assert free.makespan == 3.0 and free.tried > 0


def test_progress_is_reported_in_seconds_of_the_budget():
    calls = []
    g = nx.path_graph(9)
    regroup(g, [0, 4, 8], [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}], time_limit=10, progress=lambda *a: calls.append(a))
    assert calls and all(stage == "regroup" and total == 10 and 0 <= done <= total for stage, done, total in calls)
    assert calls[-1] == ("regroup", 10, 10)


def test_stops_at_once_when_the_cover_meets_the_bound():
    g = nx.path_graph(6)
    r = regroup(g, [0, 5], [{0, 1, 2}, {3, 4, 5}], lower=3.0)
    assert r.stopped == "lower bound met" and r.tried == 0 and r.makespan == 3.0


def test_offsets_count_in_the_tree_weights():
    # the robot at 0 walks 3 to its root first: its tree is best left at {0} (weight 4)
    g = nx.path_graph(9)
    r = regroup(g, [0, 4, 8], [{0, 1, 2, 3}, {4}, {5, 6, 7, 8}], offsets=[3.0, 0.0, 0.0], time_limit=20)
    assert (r.start, r.makespan) == (7.0, 4.0)
    assert sorted(map(sorted, r.sets)) == [[0], [1, 2, 3, 4], [5, 6, 7, 8]]


def test_core_fixing_keeps_a_valid_cover():
    g = nx.grid_2d_graph(6, 6)
    roots = [(0, 0), (0, 5), (5, 0)]
    start = forest_cover(g, roots, rounds=0, time_limit=1).sets
    r = regroup(g, roots, start, core_above=0, core_depth=1, time_limit=20)
    assert r.makespan <= r.start and r.makespan >= 12.0
    assert_cover(g, roots, r.sets)


@pytest.mark.parametrize("kwargs, match", [({"group": 1}, "group must be at least 2"),
                                           ({"patience": 0}, "patience must be at least 1"),
                                           ({"ring": -1}, "ring must be"), ({"sub_time": 0}, "sub_time"),
                                           ({"time_limit": 0.5}, "time_limit must be at least 1")])
def test_bad_arguments_are_instance_errors(kwargs, match):
    g = nx.path_graph(4)
    with pytest.raises(InstanceError, match=match):
        regroup(g, [0, 3], [{0, 1}, {2, 3}], **kwargs)


def test_optional_vertices_need_no_tree():
    g = nx.path_graph(3)
    for v in g:
        g.nodes[v]["weight"] = 1.0
    tcm = build_treecover(g, [0], optional={1, 2})
    res = solve(tcm.model, time_limit=10)
    assert res.status == "optimal" and res.objective == 1.0
    assert tcm.decode(res.values) == [{0}]
    # without them the one tree holds all three
    res = solve(build_treecover(g, [0]).model, time_limit=10)
    assert res.objective == 3.0


def test_an_optional_vertex_may_still_be_passed_through():
    # 0 - 1 - 2, robot at 0, vertex 2 required and 1 optional: the tree must use 1 to reach 2
    g = nx.path_graph(3)
    tcm = build_treecover(g, [0], optional={1})
    res = solve(tcm.model, time_limit=10)
    assert res.objective == 3.0 and tcm.decode(res.values) == [{0, 1, 2}]


@st.composite
def covers(draw):
    rows, cols = draw(st.integers(2, 5)), draw(st.integers(2, 5))
    g = nx.grid_2d_graph(rows, cols)
    for v in list(g):
        if draw(st.integers(0, 5)) == 0 and g.number_of_nodes() > 4:
            g.remove_node(v)
    g = g.subgraph(max(nx.connected_components(g), key=len)).copy()
    for v in g:
        g.nodes[v]["weight"] = draw(st.sampled_from([1.0, 1.0, 2.0, 1.5]))
    nodes = sorted(g)
    k = draw(st.integers(2, min(4, len(nodes))))
    roots = [draw(st.sampled_from(nodes)) for _ in range(k)]
    return g, roots


@settings(max_examples=25, deadline=None)
@given(covers())
def test_regrouping_keeps_a_cover_and_never_gets_heavier(case):
    g, roots = case
    start = forest_cover(g, roots, rounds=0, time_limit=1).sets
    r = regroup(g, roots, start, group=3, sub_time=2, time_limit=10)
    assert_cover(g, roots, r.sets)
    assert r.makespan <= r.start + 1e-9
    assert r.weights == pytest.approx([sum(g.nodes[v]["weight"] for v in s) for s in r.sets])


def test_solve_treecover_says_why_it_did_not_regroup():
    g = nx.path_graph(12)
    res = solve_treecover(g, [0, 4, 8], time_limit=30, regroup=True, probe=False)
    assert res.cover.makespan == 4.0 and res.solver.status == "optimal"
    info = res.model_info["regroup"]
    # the local search reaches 4 already: nothing to regroup, and the report says why
    assert info["run"] is False and "meets the lower bound" in info["reason"]


def test_regroup_is_off_for_short_budgets():
    g = nx.grid_2d_graph(3, 4)
    res = solve_treecover(g, [(0, 0), (2, 3)], time_limit=5, probe=False)
    assert res.model_info["regroup"]["run"] is False


def test_regroup_option_must_be_a_bool():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"))
    with pytest.raises(InstanceError, match="regroup must be"):
        sweepopt.cover(inst, "milp", regroup="yes")


def test_cli_line_says_what_regrouping_did():
    from sweepopt.cli.cover_cmd import _regroup_line

    line = _regroup_line({"run": True, "start": 79.0, "makespan": 75.0, "tried": 16, "proven": 15, "accepted": 6,
                          "stopped": "time", "seconds": 65.1})
    assert line == ("regroup (MILP on groups of trees): 79 -> 75, 16 sub-models (15 proven), 6 accepted, "
                    "stopped: time (65.1 s)")
    line = _regroup_line({"run": True, "start": 79.0, "makespan": 75.0, "tried": 12, "proven": 12, "accepted": 6,
                          "stopped": "its makespan did not fall in 14 s", "seconds": 46.0,
                          "lns": {"run": True, "start": 75.0, "makespan": 74.0, "tried": 9, "stopped": "time",
                                  "seconds": 52.3}})
    assert line.endswith("stopped: its makespan did not fall in 14 s (46.0 s); then branch-and-price on "
                         "neighbourhoods of its cover: 75 -> 74 (9 tried, stopped: time, 52.3 s)")


def _regrouped_beside(monkeypatch, *, main_idle: bool = False):
    """``_regrouped`` on the lopsided path of the first test with the spare core free (no probe): a second
    regrouping runs in a side process.  ``main_idle``: the main one returns its start unchanged."""
    from sweepopt.coverage import probe as probe_mod
    from sweepopt.coverage import regroup as regroup_mod
    from sweepopt.coverage.treecover import _regrouped

    monkeypatch.setattr(probe_mod, "side_core_free", lambda time_limit: True)
    if main_idle:
        def idle(graph, roots, sets, **kw):
            out = regroup_mod.RegroupResult([set(s) for s in sets], [float(len(s)) for s in sets], start=4.0,
                                            stopped="idle")
            out.cover = cover_from_sets(graph, list(roots), out.sets, method="milp")
            return out

        monkeypatch.setattr(regroup_mod, "regroup", idle)
    g = nx.path_graph(9)
    roots = [0, 4, 8]
    heur = cover_from_sets(g, roots, [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}], method="milp")
    tcm = build_treecover(g, roots, upper=4.0)
    cover, new, _ = _regrouped(g, roots, None, heur, tcm, 30.0, time.perf_counter(), 0, 1, lambda *a: None,
                               beside=True)
    return cover, new.info["regroup"]


def test_a_regrouping_that_meets_the_bound_does_not_wait_for_the_one_beside(monkeypatch):
    cover, info = _regrouped_beside(monkeypatch)
    assert cover.makespan == 3.0 and info["makespan"] == 3.0 and info["stopped"] == "lower bound met"
    # not waited for: the side process, which reaches 3 as soon as it has started, is stopped unheard
    assert info["beside"] == {"stopped": "not finished"} and "kept" not in info


def test_the_side_regrouping_is_kept_when_it_is_lighter(monkeypatch):
    cover, info = _regrouped_beside(monkeypatch, main_idle=True)
    assert info["kept"] == "beside" and info["main_makespan"] == 4.0
    assert cover.makespan == info["makespan"] == 3.0
    assert_cover(nx.path_graph(9), [0, 4, 8], cover.sets)


def test_cli_line_says_what_the_search_beside_did():
    from sweepopt.cli.cover_cmd import _regroup_line

    base = {"run": True, "start": 79.0, "tried": 16, "proven": 15, "accepted": 6, "stopped": "time", "seconds": 65.1}
    kept = _regroup_line({**base, "makespan": 75.0, "main_makespan": 76.0, "kept": "beside",
                          "beside": {"makespan": 75.0, "tried": 12, "stopped": "time"}})
    assert kept.startswith("regroup (MILP on groups of trees): 79 -> 76, 16 sub-models")
    assert kept.endswith("; beside it, another seed: 75, 12 sub-models, stopped: time, its cover kept")
    failed = _regroup_line({**base, "makespan": 76.0, "beside": {"stopped": "not finished"}})
    assert failed.endswith("; the search beside it gave nothing (not finished)")


def test_a_stalled_makespan_near_the_bound_hands_the_time_over():
    g = nx.path_graph(9)
    sets = [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}]
    quick = regroup(g, [0, 4, 8], sets, time_limit=10, stall=1e-6)  # no bound to be near: any stall counts
    assert quick.stopped.startswith("its makespan did not fall in") and quick.tried == 0 and quick.makespan == 4.0
    # 4 is two above the bound 2: a stall there does not stop the search, which evens the path out to 3; there,
    # one above the bound, it does
    far = regroup(g, [0, 4, 8], sets, time_limit=10, stall=1e-6, stall_within=1.0, lower=2.0)
    assert far.makespan == 3.0 and far.tried > 0 and far.stopped.startswith("its makespan did not fall in")
    with pytest.raises(InstanceError, match="stall must be > 0"):
        regroup(g, [0, 4, 8], sets, stall=0.0)


PATH9, PATH9_ROOTS = nx.path_graph(9), [0, 4, 8]
PATH9_START = [{0}, {1, 2, 3, 4}, {5, 6, 7, 8}]  # makespan 4 (the optimum is 3)


def _regrouping_result(sets, stopped: str):
    """A :class:`RegroupResult` of the sets ``sets`` of PATH9, weighed, that stopped for ``stopped``."""
    from sweepopt.coverage import regroup as regroup_mod

    out = regroup_mod.RegroupResult([set(s) for s in sets], [], start=4.0, stopped=stopped)
    out.cover = cover_from_sets(PATH9, PATH9_ROOTS, out.sets, method="milp")
    out.weights = list(out.cover.weights)
    return out


class _Probe:
    """A bound probe that only says its bound and takes offers."""

    def __init__(self, bound: float):
        self.bound = bound

    def bound_now(self):
        return self.bound

    def offer(self, sets):
        pass


def _regrouped_with(monkeypatch, regroup, search, bound: float):
    """``treecover._regrouped`` on PATH9 from PATH9_START with 60 s, the regrouping and the neighbourhood search
    replaced by ``regroup`` and ``search``, beside a probe whose bound is ``bound``."""
    from sweepopt.coverage import regroup as regroup_mod
    from sweepopt.coverage import treecover as tc

    monkeypatch.setattr(regroup_mod, "regroup", regroup)
    monkeypatch.setattr(tc, "_neighbourhoods", search)
    monkeypatch.setattr(tc, "_config_lp_applies", lambda *a: True)
    heur = cover_from_sets(PATH9, PATH9_ROOTS, PATH9_START, method="milp")
    tcm = build_treecover(PATH9, PATH9_ROOTS, upper=4.0)
    return tc._regrouped(PATH9, PATH9_ROOTS, None, heur, tcm, 60.0, time.perf_counter(), 0, 1, lambda *a: None,
                         prober=_Probe(bound))


def test_a_stalled_regrouping_alternates_with_the_neighbourhood_search(monkeypatch):
    """The regrouping stalls near the probe's bound: the neighbourhood search takes over; when it has settled
    every group, the regrouping goes on from the cover for another of the same makespan, and the search again."""
    from sweepopt.coverage import treecover as tc

    covers = [PATH9_START, [{0, 1}, {2, 3, 4}, {5, 6, 7, 8}], [{0, 1, 2}, {3, 4, 5}, {6, 7, 8}]]
    calls, searched = [], []

    def stalled(graph, roots, sets, **kw):
        calls.append(kw.get("stall"))
        return _regrouping_result(covers[len(calls)], "its makespan did not fall in 12 s")

    def search(graph, roots, offsets, cover, seconds, lower, prober, progress):
        searched.append(sorted(len(s) for s in cover.sets))
        stopped = "no group left" if len(searched) == 1 else "time"
        return None, {"run": True, "start": 4.0, "makespan": 4.0, "tried": 3, "stopped": stopped, "seconds": 1.0}

    cover, new, _ = _regrouped_with(monkeypatch, stalled, search, bound=3.0)
    assert calls == [tc.LNS_STALL_SECONDS, tc.LNS_STALL_SECONDS]  # the first regrouping and the one between
    assert searched == [[2, 3, 4], [3, 3, 3]] and new.info["regroup"]["lns_rounds"] == 2
    assert cover.makespan == 3.0 and "lns_makespan" not in new.info["regroup"]  # the regrouping's, not the search's


def test_a_regrouping_with_no_group_left_hands_the_time_to_the_neighbourhood_search(monkeypatch):
    """Every small group tried far above the bound (a local optimum of the regrouping, maze_large k = 8 with
    seed 1 at 79 against 73): the neighbourhood search takes the time left, and its lighter cover is kept."""
    lighter = [{0, 1, 2}, {3, 4, 5}, {6, 7, 8}]
    searched = []

    def stuck(graph, roots, sets, **kw):
        return _regrouping_result(sets, "no group left")

    def search(graph, roots, offsets, cover, seconds, lower, prober, progress):
        searched.append(cover.makespan)
        found = cover_from_sets(graph, list(roots), lighter, method="milp")
        return found, {"run": True, "start": 4.0, "makespan": 3.0, "tried": 2, "stopped": "lower bound met",
                       "seconds": 1.0}

    # a bound far below: the regrouping's stall rule would never hand over
    cover, new, _ = _regrouped_with(monkeypatch, stuck, search, bound=1.0)
    assert searched == [4.0] and cover.makespan == 3.0
    assert new.info["regroup"]["lns_makespan"] == 3.0 and new.info["regroup"]["lns_rounds"] == 1


def test_a_regrouping_with_no_group_left_is_not_run_again_on_the_same_cover(monkeypatch):
    """The search after a regrouping that tried every group finds nothing lighter: regrouping that same cover
    again would only try the same groups, so the time goes to the MIP."""
    regroups, searches = [], []

    def stuck(graph, roots, sets, **kw):
        regroups.append(1)
        return _regrouping_result(sets, "no group left")

    def search(graph, roots, offsets, cover, seconds, lower, prober, progress):
        searches.append(1)
        return None, {"run": True, "start": 4.0, "makespan": 4.0, "tried": 2, "stopped": "passes done",
                      "seconds": 1.0}

    _regrouped_with(monkeypatch, stuck, search, bound=1.0)
    assert (len(regroups), len(searches)) == (1, 1)
