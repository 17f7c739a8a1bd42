"""Bound probes beside the tree-cover MILP: the probe process, how its result is folded into the solver's,
when it runs, and its error path."""

from __future__ import annotations

import time

import networkx as nx
import pytest

import sweepopt
from sweepopt.coverage.probe import BoundProbe, ProbeResult, probe_levels
from sweepopt.coverage.treecover import _use_probe, build_treecover, solve_treecover
from sweepopt.coverage.trees import cover_from_sets
from sweepopt.errors import InstanceError
from sweepopt.results import SolveResult

ROW = nx.path_graph([(0, j) for j in range(6)])  # six mega-cells in a row, robots at both ends: optimum 3


def test_levels_run_from_the_bound_up_to_below_the_incumbent():
    assert probe_levels(61.2, 64) == [62.0, 63.0]
    assert probe_levels(62, 62) == []


def test_every_level_infeasible_raises_the_bound_past_them():
    r = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30).start().collect(wait=30)
    assert [lv for lv, _s, _how in r.infeasible] == [1.0, 2.0] and r.bound == 3.0
    assert r.cover_sets is None and r.stopped == "levels"


def test_first_feasible_level_is_an_optimal_cover():
    r = BoundProbe(ROW, [(0, 0), (0, 5)], None, [2.0, 3.0, 4.0], seconds=30).start().collect(wait=30)
    assert r.bound == 3.0 and r.cover_level == 3.0 and r.stopped == "cover found"
    assert sorted(len(s) for s in r.cover_sets) == [3, 3]
    assert set().union(*r.cover_sets) == set(ROW)


def _until(cond, seconds: float = 30.0) -> bool:
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        if cond():
            return True
        time.sleep(0.05)
    return False


def test_a_probe_says_when_it_has_settled_the_optimum_without_being_collected():
    every = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0], seconds=30).start()
    assert _until(every.settled)  # every level infeasible: the incumbent it started from (3) is optimal
    assert every.bound_now() == 3.0 and every.collect().bound == 3.0  # collect keeps what settled() read
    found = BoundProbe(ROW, [(0, 0), (0, 5)], None, [2.0, 3.0, 4.0], seconds=30).start()
    assert _until(found.settled)  # a cover just above the infeasible levels
    assert found.collect().cover_level == 3.0


def test_a_probe_bound_short_of_the_incumbent_is_not_settled():
    p = BoundProbe(ROW, [(0, 0), (0, 5)], None, [1.0, 2.0, 3.0], seconds=30)  # not started: no messages
    p._res.bound = 2.0  # as if level 1 were proven infeasible and level 2 still running
    assert p.bound_now() == 2.0
    assert not p.settled(incumbent=4.0) and not p.settled()
    assert p.settled(incumbent=2.0)


def test_a_probe_stopped_early_proves_nothing():
    r = BoundProbe(ROW, [(0, 0), (0, 5)], None, [2.0], seconds=30).start().collect(wait=0.0)
    assert r.bound is None and r.stopped in ("not finished", "levels")


def _folded(probe: ProbeResult, *, objective=64.0, bound=62.0, status="feasible"):
    g = nx.path_graph([(0, j) for j in range(8)])
    roots = [(0, 0), (0, 7)]
    tcm = build_treecover(g, roots)
    best = cover_from_sets(g, roots, [set(list(g)[:6]), set(list(g)[5:])], method="milp")  # 6 and 3
    res = SolveResult(status, objective=objective, bound=bound, gap=(objective - bound) / objective,
                      limit="time" if status == "feasible" else None)
    bounds: dict = {}
    return _use_probe(probe, g, roots, None, tcm, best, "milp", res, bounds, 1e-4), bounds, g


def test_probe_bound_lowers_the_gap_but_is_not_called_optimal_short_of_it():
    (best, source, res), bounds, _ = _folded(ProbeResult(bound=63.0, infeasible=[(62.0, 70.0, "milp")]))
    assert res.bound == 63.0 and res.gap == pytest.approx(1 / 64) and res.status == "feasible"
    assert bounds == {"probe": 63.0} and source == "milp" and res.limit == "time"


def test_probe_bound_at_the_objective_proves_it_optimal():
    (_, _, res), _, _ = _folded(ProbeResult(bound=64.0, infeasible=[(63.0, 90.0, "config-lp")]))
    assert res.status == "optimal" and res.gap == 0.0 and res.limit is None
    assert "probe" in res.message


def test_solver_bound_above_the_probe_is_kept():
    (_, _, res), _, _ = _folded(ProbeResult(bound=61.0, infeasible=[(60.0, 1.0, "milp")]))
    assert res.bound == 62.0


def test_a_lighter_cover_from_the_probe_replaces_the_incumbent():
    g = nx.path_graph([(0, j) for j in range(8)])
    sets = [set(list(g)[:4]), set(list(g)[4:])]
    (best, source, res), _, _ = _folded(ProbeResult(bound=4.0, cover_sets=sets, cover_level=4.0),
                                        objective=6.0, bound=4.0)
    assert source == "probe" and best.makespan == 4.0
    assert res.objective == 4.0 and res.status == "optimal"


def test_automatic_probe_needs_a_budget_and_is_off_in_bench_workers(monkeypatch):
    short = solve_treecover(ROW, [(0, 0), (0, 5)], time_limit=5)
    assert short.model_info["probe"] == {"run": False}
    monkeypatch.setenv("SWEEPOPT_PROBE", "0")
    off = solve_treecover(ROW, [(0, 0), (0, 5)], time_limit=60)
    assert off.model_info["probe"] == {"run": False}


def notched() -> nx.Graph:
    """A 3 x 3 grid without its bottom middle cell; robots at (0, 0) and (1, 0).  Eight cells: every
    bound here says 4, the optimum is 5."""
    g = nx.grid_2d_graph(3, 3)
    g.remove_node((2, 1))
    return g


def test_forced_probe_runs_from_the_bound_and_reports():
    res = solve_treecover(notched(), [(0, 0), (1, 0)], time_limit=10, probe=True)
    assert res.bounds["bottleneck"] == 4.0 and res.cover.makespan == 5.0
    assert res.model_info["probe"]["run"] is True and res.model_info["probe"]["levels"] == [4.0, 4.0]
    assert res.solver.status == "optimal"


def test_probe_option_must_be_a_bool():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"))
    with pytest.raises(InstanceError, match="probe must be"):
        sweepopt.cover(inst, "milp", probe="yes")


def test_cli_line_says_what_the_probe_settled():
    from sweepopt.cli.cover_cmd import _probe_line

    line = _probe_line({"run": True, "levels": [62.0, 64.0], "infeasible": [[62.0, 72.54, "milp"]],
                        "cover_level": None, "stopped": "not finished", "seconds": 112.4})
    assert line == ("bound probe (second core): levels 62 to 64; T <= 62 infeasible at 72.5 s (milp) "
                    "(not finished, 112.4 s)")
    none = _probe_line({"run": True, "levels": [71.0, 78.0], "infeasible": [], "stopped": "not finished",
                        "seconds": 110.0})
    assert "none settled" in none


def _lp_beside(monkeypatch, *, quick: float = 0.0, start_fails: bool = False):
    """``solve_treecover`` on :func:`notched` with the spare core free, no probe, and the quick simplex
    given ``quick`` seconds (0: none, so that the relaxation goes to the side process)."""
    from sweepopt.coverage import probe as probe_mod
    from sweepopt.coverage import treecover

    monkeypatch.setattr(probe_mod, "side_core_free", lambda time_limit: True)
    monkeypatch.setattr(treecover, "LP_QUICK_SECONDS", quick)
    monkeypatch.setattr(treecover, "LP_WAIT_SECONDS", 60.0)
    if start_fails:
        def refuse(self):
            raise OSError("no process to spare")

        monkeypatch.setattr(probe_mod.LPBound, "start", refuse)
    return solve_treecover(notched(), [(0, 0), (1, 0)], time_limit=30, probe=False, regroup=False)


def test_lp_bound_is_solved_beside_the_mip_when_no_probe_has_the_core(monkeypatch):
    inline = solve_treecover(notched(), [(0, 0), (1, 0)], time_limit=10, probe=False, regroup=False)
    beside = _lp_beside(monkeypatch)
    assert beside.model_info["lp_solver"].endswith("beside the MIP")
    assert beside.bounds["lp"] == pytest.approx(inline.bounds["lp"], abs=1e-5)
    assert beside.bounds["lp"] <= beside.cover.makespan == 5.0


def test_a_quick_lp_needs_no_side_process(monkeypatch):
    res = _lp_beside(monkeypatch, quick=5.0)
    assert res.model_info["lp_solver"] == "simplex" and res.bounds["lp"] is not None


def test_lp_bound_is_solved_here_when_no_process_can_start(monkeypatch):
    res = _lp_beside(monkeypatch, start_fails=True)
    assert res.bounds["lp"] is not None and "beside" not in res.model_info["lp_solver"]


def test_lp_side_process_gives_its_bound():
    from sweepopt.coverage.probe import LPBound

    model = build_treecover(notched(), [(0, 0), (1, 0)]).model
    value, how = LPBound(model, seconds=30).start().collect(wait=60)
    assert how in ("simplex", "pdlp") and 4.0 - 1e-6 <= value <= 5.0  # W / k <= LP <= the optimum
