"""End-to-end runs on the real benchmark maps, slower than the default suite (``pytest -m slow``)."""

from __future__ import annotations

import pytest

import sweepopt
from sweepopt.io.mcpp import mcpp_summary

pytestmark = pytest.mark.slow


def test_orz900d_cover_is_complete_at_r0(maps_dir):
    inst = sweepopt.load_instance(maps_dir / "orz900d.map", robots=20, range=0, variant="improved")
    plan = sweepopt.cover(inst)
    rep = plan.report
    assert rep["valid"] and rep["coverage"] == 1.0
    assert rep["lower_bound"] <= rep["makespan"] <= 1.2 * rep["lower_bound"]


@pytest.mark.parametrize("k, optimum", [(2, 25.0), (4, 16.0)])
def test_milp_proves_the_published_floor_small_optima(mcpp_dir, k, optimum):
    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / "floor_small-5x10-k4.istc.json",
                                  robots=k, time_limit=60.0)
    plan = sweepopt.cover(inst, "milp")
    assert plan.report["valid"] and plan.report["complete"]
    assert plan.solver.status == "optimal"
    assert mcpp_summary(inst, plan)["makespan"] == pytest.approx(optimum)


@pytest.mark.parametrize("name", ["den312d.map", "room-64-64-8.map", "random-32-32-20.map"])
def test_heuristic_sweep_of_real_maps_ends_secure_with_the_row_scan_team(maps_dir, name):
    inst = sweepopt.load_instance(maps_dir / name, range=4)
    plan = sweepopt.sweep(inst, "heuristic")
    rep = plan.report
    assert rep["valid"] and rep["secure"] and rep["conflicts"] == 0
    assert plan.n_robots == plan.meta["min_robots"]


@pytest.mark.parametrize("name, radius", [("den312d.map", 2), ("den312d.map", 4), ("room-64-64-8.map", 2),
                                          ("random-64-64-10.map", 2), ("maze-32-32-2.map", 2)])
def test_milp_sweep_of_real_maps_is_secure_within_a_quarter_of_the_row_scan(maps_dir, name, radius):
    inst = sweepopt.load_instance(maps_dir / name, range=radius)
    plan = sweepopt.sweep(inst, direction="best", time_limit=120)
    rep = plan.report
    assert rep["valid"] and rep["secure"] and rep["conflicts"] == 0
    assert plan.n_robots == plan.meta["bounds"]["assignment"]
    assert plan.n_robots <= 1.25 * plan.meta["bounds"]["row_scan"]


@pytest.mark.parametrize("name, radius", [("Boston_0_256.map", 4), ("random-64-64-10.map", 4)])
def test_milp_sweep_keeps_the_line_where_it_used_to_give_way(maps_dir, name, radius):
    # Boston: diagonal streets, where a robot alone at a gap needs a detour or a relief, and 117
    # sealed cells; random-64-64-10 at R = 4: forced moves in every direction before detours
    inst = sweepopt.load_instance(maps_dir / name, range=radius)
    plan = sweepopt.sweep(inst, direction="best", time_limit=120)
    rep = plan.report
    assert rep["valid"] and rep["secure"] and plan.meta["executor"]["forced"] == 0
    assert plan.n_robots <= 1.25 * plan.meta["bounds"]["row_scan"]
    assert rep["sealed_cells"] == (117 if name.startswith("Boston") else 0)
