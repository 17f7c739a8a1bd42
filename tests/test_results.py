"""One Report and one SolveResult for every method, the registries, and typed errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import sweepopt
from sweepopt import GridMap, Instance, Plan, Report, Sensor, SolveResult, check, read_plan, write_plan
from sweepopt.cli import main
from sweepopt.errors import ModelError, ResultFormatError, SweepoptError, UnknownOptionError
from sweepopt.solve import LinearModel

COVER_SOLVERS = ("split-milp", "milp")


def open_instance(h=6, w=8, **kw):
    return Instance(grid=GridMap(np.zeros((h, w), bool)), sensor=Sensor(0), **kw)


@pytest.mark.parametrize("method", ["heuristic", "forest", "split-milp", "milp", "best"])
def test_plan_report_is_the_checkers_report_and_survives_the_file(method, tmp_path):
    inst = open_instance(robots=2, starts=((0, 0), (5, 7)))
    plan = sweepopt.cover(inst, method, time_limit=10)
    assert isinstance(plan.report, Report)
    assert plan.report == check(plan, inst.grid)
    f = tmp_path / "p.json"
    write_plan(plan, f)
    back = read_plan(f)
    assert isinstance(back.report, Report) and back.report == plan.report
    assert back.report == check(back, inst.grid)  # nothing edited: the stored report is the checker's
    assert back == plan
    assert back.solver == plan.solver


def test_a_split_bound_a_hair_below_a_whole_makespan_proves_it_optimal(monkeypatch):
    """HiGHS proves a bound to within its tolerance (26.999999 for an optimum of 27 once in CI); on
    whole step costs the split rounds it up and calls the plan optimal with no gap."""
    from dataclasses import replace

    import sweepopt.coverage.split_milp as sm

    real = sm.solve

    def shy(*a, **k):
        r = real(*a, **k)
        return replace(r, bound=r.bound - 1e-7) if r.bound is not None else r

    monkeypatch.setattr(sm, "solve", shy)
    plan = sweepopt.cover(open_instance(robots=2, starts=((0, 0), (5, 7))), "split-milp", time_limit=10)
    s = plan.solver
    assert s.status == "optimal" and s.gap == 0.0 and s.bound == s.objective == round(s.objective)


@pytest.mark.parametrize("method", COVER_SOLVERS)
def test_every_solver_method_gives_one_solve_result_with_named_bounds(method):
    inst = open_instance(robots=2, starts=((0, 0), (5, 7)))
    plan = sweepopt.cover(inst, method, time_limit=10)
    s = plan.solver
    assert isinstance(s, SolveResult) and s.status == "optimal" and s.gap == pytest.approx(0.0, abs=1e-9)
    assert s.model and s.bound is not None and s.bound <= s.objective + 1e-9
    assert set(s.to_dict()["bounds"]) == {"lp", "trivial", "bottleneck", "vertex", "probe", "solver"}
    assert s.bounds["trivial"] <= s.bound + 1e-9
    assert "solver" not in plan.meta and "bounds" not in plan.meta


def test_milp_solver_result_names_its_model_size():
    plan = sweepopt.cover(open_instance(robots=2), "milp", time_limit=10)
    assert plan.solver.columns > 0 and plan.solver.rows > 0 and plan.solver.bounds["lp"] is not None


@pytest.mark.parametrize("method", ["heuristic", "forest"])
def test_heuristics_have_no_solver_result(method):
    assert sweepopt.cover(open_instance(robots=2), method).solver is None


def test_report_mapping_view_is_the_json_form():
    plan = sweepopt.cover(open_instance(robots=2))
    rep = plan.report
    assert dict(rep) == rep.to_dict() and rep["valid"] is rep.valid is True
    assert rep["violations"] == [] and rep.violations == ()
    bad = Plan("coverage", ([[0, 0], [0, 2]],), Sensor(0), (6, 8))
    r = check(bad, open_instance().grid)
    assert r.violations[0].kind == "jump" and r["violations"][0]["kind"] == "jump"
    assert r != rep and Report.from_dict(json.loads(json.dumps(r.to_dict()))) == r


def test_old_plan_files_still_read():
    old = {
        "format": "sweepopt.plan/1", "kind": "coverage", "map": {"source": None, "height": 1, "width": 3},
        "sensor": {"range": 0, "shape": "square", "occlusion": True}, "method": "milp",
        "paths": [[[0, 0], [0, 1], [0, 2]]], "sync": [],
        "meta": {"solver": {"status": "optimal", "objective": 2.0, "bound": 2.0, "gap": 0.0, "time": 0.1,
                            "nodes": 0, "backend": "highs", "model": "treecover", "limit": None, "message": ""},
                 "bounds": {"trivial": 1.5, "lp": 1.75}, "seed": 0},
        "report": {"valid": True, "makespan": 2, "violations": []},
    }
    plan = Plan.from_dict(old)
    assert plan.report.kind == "coverage" and plan.report["makespan"] == 2
    assert plan.solver.status == "optimal" and plan.solver.bounds == {"trivial": 1.5, "lp": 1.75, "solver": 2.0}
    assert plan.meta == {"seed": 0}


def test_bad_results_are_typed_errors():
    with pytest.raises(ResultFormatError, match="status"):
        SolveResult("great")
    with pytest.raises(ResultFormatError, match="bounds"):
        SolveResult("optimal", bounds={"magic": 1.0})
    with pytest.raises(ResultFormatError, match="valid"):
        Report.from_dict({"kind": "coverage"})


def test_linear_model_errors_are_sweepopt_errors():
    m = LinearModel("m")
    with pytest.raises(ModelError, match="lb > ub"):
        m.add_vars("x", 2, lb=1.0, ub=0.0)
    assert issubclass(ModelError, SweepoptError)


def test_methods_are_listed_with_descriptions():
    cover = sweepopt.methods("cover")
    assert {"heuristic", "split-milp", "forest", "milp", "best"} <= set(cover)
    assert all(isinstance(d, str) and d and "\n" not in d for d in cover.values())
    assert "heuristic" in sweepopt.methods("sweep")
    with pytest.raises(UnknownOptionError, match="valid: cover, sweep"):
        sweepopt.methods("paint")


def test_cover_help_lists_the_methods(capsys):
    with pytest.raises(SystemExit):
        main(["cover", "--help"])
    out = capsys.readouterr().out
    for name, about in sweepopt.methods("cover").items():
        assert f"{name}" in out and about in out


def test_best_takes_the_options_of_the_methods_it_runs():
    inst = open_instance(robots=2)
    plan = sweepopt.cover(inst, "best", time_limit=5, gap=0.01, regions="all")
    assert plan.report.valid and plan.method.startswith("best:")
    with pytest.raises(UnknownOptionError, match="no candidate takes"):
        sweepopt.cover(inst, "best", colour="red")


def test_more_robots_than_free_cells_is_a_clear_error():
    inst = open_instance(2, 3, robots=1_000_000)
    with pytest.raises(sweepopt.InstanceError, match="1000000 robots for 6 free cells"):
        sweepopt.cover(inst)
    assert sweepopt.cover(open_instance(2, 3, robots=6)).report.valid


@pytest.mark.parametrize("shape", ["square", "disc"])
def test_a_range_far_beyond_the_map_costs_no_more_than_the_map(shape):
    import time

    t = time.perf_counter()
    for R in (50, 1000):
        plan = sweepopt.cover(Instance(grid=GridMap(np.zeros((3, 2), bool)), sensor=Sensor(R, shape), robots=1))
        assert plan.report.valid and plan.report["coverage"] == 1.0
    assert time.perf_counter() - t < 10


def test_a_result_stopped_at_a_loose_gap_target_is_not_called_optimal():
    from sweepopt.results import OPTIMAL_GAP, SolveResult

    loose = SolveResult("optimal", objective=16.1458, bound=12.3538, message="HiGHS Optimal")
    assert loose.status == "feasible" and loose.limit == "gap" and not loose.proven_optimal
    assert "not proven optimal" in loose.message and loose.message.startswith("HiGHS Optimal")
    tight = SolveResult("optimal", objective=25.1944, bound=25.1933)  # within HiGHS's default 1e-4
    assert tight.status == "optimal" and tight.gap < OPTIMAL_GAP
    near_zero = SolveResult("optimal", objective=2e-7, bound=0.0)  # HiGHS's absolute gap, 1e-6, proves it
    assert near_zero.status == "optimal" and near_zero.gap == 1.0


def test_a_known_bound_within_a_loose_gap_target_does_not_prove_optimality():
    from sweepopt.coverage.treecover import _with_known_bound

    res = SolveResult("feasible", objective=10.0, bound=None, limit="time")
    out = _with_known_bound(res, {"trivial": 8.0}, 0.0, 0.3, whole=True)
    assert out.bound == 8.0 and out.gap == pytest.approx(0.2) and out.status == "feasible"
    assert _with_known_bound(res, {"trivial": 10.0}, 0.0, 0.3, whole=True).status == "optimal"


def test_report_figures_are_attributes_too():
    plan = sweepopt.cover(sweepopt.load_instance(sweepopt.bundled_instance("open-4x4")))
    assert plan.report.makespan == plan.report["makespan"] and plan.report.coverage == 1.0
    with pytest.raises(AttributeError, match="has no figure 'makspan'; figures: .*makespan"):
        plan.report.makspan


def test_cover_sweep_and_check_take_paths(tmp_path):
    from sweepopt import PlanFormatError, InstanceError

    root = Path(__file__).resolve().parents[1] / "instances"
    plan = sweepopt.cover(root / "open-4x4.toml")
    assert plan.report.valid
    f = tmp_path / "p.json"
    sweepopt.write_plan(plan, f)
    assert sweepopt.check(str(f)) == plan.report
    assert sweepopt.sweep(str(root / "room-two-doors.toml")).report["secure"]
    with pytest.raises(InstanceError, match="cover needs an Instance .* got int"):
        sweepopt.cover(3)
    with pytest.raises(PlanFormatError, match="check needs the map as a GridMap"):
        sweepopt.check(plan, "map.txt")


def test_plans_record_the_digest_of_their_map():
    root = Path(__file__).resolve().parents[1] / "instances"
    inst = sweepopt.load_instance(root / "open-4x4.toml")
    assert sweepopt.cover(inst).meta["map_digest"] == inst.grid.digest
    room = sweepopt.load_instance(root / "room-two-doors.toml")
    assert sweepopt.sweep(room).meta["map_digest"] == room.grid.digest
    other = GridMap(np.array(inst.grid.obstacles), name="a copy", source=None)
    assert other.digest == inst.grid.digest  # the same terrain, whatever its name or source
    blocked = np.array(inst.grid.obstacles)
    blocked[0, 0] = True
    assert GridMap(blocked).digest != inst.grid.digest


def test_reprs_are_short_and_say_the_verdict():
    plan = sweepopt.cover(open_instance(robots=2))
    text = repr(plan)
    assert text.startswith("Plan('coverage', method='heuristic', robots=2") and "checked: valid" in text
    assert "coverage=1" in text and len(text) < 300
    rep = repr(plan.report)
    assert rep.startswith("Report('coverage', valid=True, coverage=1") and "steps=<2>" in rep and "violations=<0>" in rep
