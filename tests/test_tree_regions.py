"""The tree methods (``forest``, ``milp``) on free space in several regions: one region at a time.

A mega-cell of the improved decomposition may hold cells of two regions; planned on the whole map, a
tree through it had a tour that could not be walked (``forest`` failed, ``milp`` fell back to the
heuristic with a model that joined the regions).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

import sweepopt
from sweepopt import GridMap, Instance, Sensor
from sweepopt.errors import NoPathError, TooFewRobotsError

from .strategies import grids

# Region A: the top rows and (2, 4); region B: (3, 5) and the 2 x 2 block below it.  The 2 x 2 mega-cell
# at rows 2-3, columns 4-5 holds (2, 4) of A and (3, 5) of B, which touch only at a corner.
DIAGONAL = """\
......
......
.....#
....#.
####..
####..
"""


def _grid() -> GridMap:
    return GridMap(np.array([[ch == "#" for ch in row] for row in DIAGONAL.splitlines()]), name="diagonal")


def _one_region_each(grid: GridMap, plan) -> bool:
    lab, _ = ndimage.label(grid.free)
    return all(len({int(lab[r, c]) for r, c in np.asarray(p)}) == 1 for p in plan.paths)


@pytest.mark.parametrize("method", ["forest", "milp"])
def test_a_mega_cell_shared_by_two_regions_gets_a_walkable_plan(method):
    grid = _grid()
    plan = sweepopt.cover(Instance(grid=grid, sensor=Sensor(0), robots=2, time_limit=5.0), method)
    assert plan.report["valid"] and plan.report["coverage"] == 1.0
    assert _one_region_each(grid, plan)
    assert len(plan.meta["regions"]) == 2 and [r["robots"] for r in plan.meta["regions"]] == [1, 1]
    if method == "milp":
        mvc = plan.meta["model_vs_checked"]
        assert mvc["checked"] is not None  # the model's own plan was walked and checked
        assert "2 region(s) solved one by one" in plan.solver.message
        assert "sharing of the robots" in mvc["bound_for"]
        # no starts: the regions' bounds hold for the heuristic's sharing only, so the joined bound is the
        # one that holds for any: the regions' weights over both robots.  Each region's one tree holds all
        # of it (5.5 and 1.5 route units), so that is (5.5 + 1.5) / 2
        s = plan.solver
        model = sweepopt.cover(Instance(grid=grid, sensor=Sensor(0), robots=2, time_limit=5.0), method,
                               keep_better=False)
        assert [r["objective"] for r in model.meta["regions"]] == [5.5, 1.5] == model.meta["tree_weights"]
        assert s.status == "feasible" and s.bounds["trivial"] == pytest.approx(3.5)
        assert s.bound == max(s.bounds.values()) == 3.5 and s.objective == 5.5


def test_milp_with_starts_has_a_bound_for_every_plan():
    # a robot cannot leave the region it starts in, so the regions' bounds hold for every plan
    inst = Instance(grid=_grid(), sensor=Sensor(0), robots=2, starts=((0, 0), (5, 5)), time_limit=5.0)
    plan = sweepopt.cover(inst, "milp")
    assert plan.report["valid"] and plan.report["coverage"] == 1.0
    assert [tuple(p[0]) for p in plan.paths] == [(0, 0), (5, 5)]
    assert "every plan" in plan.meta["model_vs_checked"]["bound_for"]
    # the region of robot 0 (21 cells, 6 mega-cells) is the heavier one; its optimum is the objective
    assert plan.solver.status == "optimal" and plan.solver.gap <= 1e-4 and plan.solver.limit is None
    assert plan.solver.objective == max(plan.meta["tree_weights"])


def test_too_few_robots_for_the_regions_is_a_typed_error():
    with pytest.raises(TooFewRobotsError, match="--regions largest"):
        sweepopt.cover(Instance(grid=_grid(), sensor=Sensor(0), robots=1, time_limit=2.0), "forest")


@settings(max_examples=25, deadline=None)
@given(grids(max_side=12, max_density=0.4, connected=False), st.integers(1, 4), st.integers(0, 1),
       st.sampled_from(["forest", "milp"]), st.sampled_from(["improved", "complete"]))
def test_tree_methods_plan_every_region(grid, k, r, method, variant):
    regions = ndimage.label(grid.free)[1]
    inst = Instance(grid=grid, sensor=Sensor(r), robots=min(regions + k - 1, grid.n_free), time_limit=2.0,
                    variant=variant)
    plan = sweepopt.cover(inst, method)
    assert plan.report["valid"], plan.report["violations"][:3]
    if variant == "improved" and r == 0:  # at R = 0 every free cell is on some tree's tour
        assert plan.report["coverage"] == 1.0
    if plan.meta.get("source") != "heuristic":
        assert _one_region_each(grid, plan)
    if variant == "complete":
        assert plan.report["coverage_visible"] == 1.0


def test_cli_says_why_the_models_plan_was_not_walked(capsys, monkeypatch):
    from sweepopt.cli import main
    from sweepopt.coverage import treecover

    def unwalkable(*_args, **_kw):
        raise NoPathError("no path from [0, 0] to [3, 3]: they are not connected")
    monkeypatch.setattr(treecover, "cover_plan", unwalkable)
    rc = main(["cover", str(Path(__file__).resolve().parents[1] / "instances" / "open-4x4.toml"), "--method", "milp", "--time-limit", "5"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "checked makespan of the model's plan - (no path from [0, 0] to [3, 3]" in out
    assert "plan kept: heuristic's" in out


WALLED = "......#....\n" * 4  # two regions: 4 x 6 and 4 x 4


def test_joined_tree_weights_follow_the_robots_and_bounds_are_the_largest():
    grid = GridMap(np.array([[ch == "#" for ch in row] for row in WALLED.splitlines()]))
    inst = Instance(grid=grid, sensor=Sensor(0), robots=3, starts=((0, 10), (0, 0), (1, 0)), time_limit=5.0)
    plan = sweepopt.cover(inst, "forest")
    sizes = [len(t) for t in plan.meta["tree_nodes"]]
    weights = plan.meta["tree_weights"]
    # robot 0 alone holds the 4 x 4 region; robots 1 and 2 share the 4 x 6 one: each weight is its robot's tree's
    assert all((sizes[i] > sizes[j]) <= (weights[i] >= weights[j]) for i in range(3) for j in range(3))
    assert plan.meta["makespan_mcpp"] == max(weights)
    assert plan.meta["trivial_bound"] == max(r["trivial_bound"] for r in plan.meta["regions"])


def test_a_region_with_no_model_leaves_the_source_with_the_local_search():
    grid = GridMap(np.array([[ch == "#" for ch in row] for row in WALLED.splitlines()]))
    inst = Instance(grid=grid, sensor=Sensor(0), robots=3, starts=((0, 10), (0, 0), (1, 0)), time_limit=3.0)
    plan = sweepopt.cover(inst, "milp", max_columns=5, keep_better=False)
    assert plan.meta["source"] == "local-search"
    assert [r["status"] for r in plan.meta["regions"]] == ["no-solution", "no-solution"]
    assert plan.solver.objective == plan.meta["makespan_mcpp"]  # the covers exist, solved or not


def test_forest_takes_the_regions_policy_its_error_offers():
    grid = GridMap(np.array([[ch == "#" for ch in row] for row in ("..#..#..\n" * 2).splitlines()]))
    inst = Instance(grid=grid, sensor=Sensor(0), robots=2, time_limit=2.0)
    with pytest.raises(TooFewRobotsError, match="--regions largest"):
        sweepopt.cover(inst, "forest")
    plan = sweepopt.cover(inst, "forest", regions="largest")
    assert plan.report["valid"] and len(plan.meta["regions"]) == 2


def test_a_kept_heuristic_plan_carries_the_heuristics_regions():
    grid = GridMap(np.array([[ch == "#" for ch in row] for row in ("......#...#.\n" * 4).splitlines()]))
    inst = Instance(grid=grid, sensor=Sensor(0), robots=2, time_limit=3.0)
    plan = sweepopt.cover(inst, "milp", regions="largest")
    heur = sweepopt.cover(inst, "heuristic", regions="largest")
    # the model's closed tours (24 steps) lose to the heuristic's open paths (23): its plan is kept
    assert plan.meta["source"] == "heuristic" and plan.report["makespan"] == heur.report["makespan"] == 23
    assert plan.meta["regions"] == heur.meta["regions"]  # the paths' own regions, the one left out too
    assert [r["robots"] for r in plan.meta["regions"]] == [1, 1, 0]
