"""Region policies on maps whose free space falls into separate regions: all, largest, the M largest."""

from __future__ import annotations

import json

import numpy as np
import pytest

import sweepopt
from sweepopt import GridMap, Instance, Sensor, TooFewRobotsError, cover
from sweepopt.coverage.stc import kept_regions

from .test_cli_cover import assert_one_line_error, run


def three_regions(robots: int, starts=None) -> Instance:
    """Regions of 32, 16 and 12 free cells: columns 0-7, 9-12 and 14-16 of a 4 x 17 map."""
    obs = np.zeros((4, 17), bool)
    obs[:, [8, 13]] = True
    return Instance(grid=GridMap(obs), sensor=Sensor(0), robots=robots, starts=starts)


def region_of(cell) -> int:
    return 0 if cell[1] < 8 else 1 if cell[1] < 13 else 2


def test_kept_regions_orders_and_counts():
    assert kept_regions([5, 9, 2], 3, "all") is None
    assert kept_regions([5, 9, 2], 2, "largest") == [1, 0]
    assert kept_regions([5, 9, 2], 3, "largest") is None
    assert kept_regions([5, 9, 2], 4, 1) == [1]
    assert kept_regions([5, 9, 2], 3, 5) is None  # no more regions than asked: every one
    with pytest.raises(TooFewRobotsError, match="--regions 2 needs at least 2 robots"):
        kept_regions([5, 9, 2], 1, 2)
    with pytest.raises(TooFewRobotsError, match="--regions 5 needs at least 3 robots"):
        kept_regions([5, 9, 2], 1, 5)


def test_one_region_takes_the_whole_team():
    plan = cover(three_regions(4), regions=1)
    assert plan.report.valid and plan.report["regions"] == 3 and plan.report["regions_reached"] == 1
    assert {region_of(p[0]) for p in plan.paths} == {0}
    assert plan.report["covered_cells"] == 32 and [r["robots"] for r in plan.meta["regions"]] == [4, 0, 0]
    # "largest" with four robots covers all three regions, so its makespan is the one robot's in region 1
    every = cover(three_regions(4), regions="largest")
    assert every.report["regions_reached"] == 3 and every.report["covered_cells"] == 60
    assert plan.report.makespan < every.report.makespan


def test_two_regions_share_the_team_by_tour_length():
    plan = cover(three_regions(5), regions=2)
    assert plan.report["regions_reached"] == 2 and plan.report["covered_cells"] == 48
    assert sorted(region_of(p[0]) for p in plan.paths) == [0, 0, 0, 1, 1]


def test_a_region_count_above_the_team_is_refused():
    with pytest.raises(TooFewRobotsError, match="--regions 3 needs at least 3 robots .* give --robots 3 or more"):
        cover(three_regions(2), regions=3)


def test_with_starts_robots_outside_the_kept_regions_stay_idle():
    plan = cover(three_regions(3, starts=((0, 0), (1, 10), (3, 3))), regions=1)
    assert plan.report.valid and plan.report["regions_reached"] == 2  # the idle robot stands in its region
    assert len(plan.paths[1]) == 1 and plan.meta["idle_robots"] == [1]
    assert plan.report["covered_cells"] == 33  # region 0, and the idle robot's own cell


@pytest.mark.parametrize("method", ["split-milp", "forest", "milp"])
def test_every_method_takes_a_region_count_and_milp_stays_at_or_below_the_heuristic(method):
    inst = three_regions(4).replace(time_limit=5)
    heur = cover(inst, regions=1)
    plan = cover(inst, method=method, regions=1)
    assert plan.report.valid and plan.report["regions_reached"] == 1 and plan.report["covered_cells"] == 32
    if method != "forest":
        assert plan.report.makespan <= heur.report.makespan


def test_cli_region_count_and_its_errors(capsys, tmp_path):
    m = tmp_path / "split.txt"
    m.write_text("........#....#...\n" * 4)
    rc, out, _ = run(capsys, "cover", m, "--robots", "4", "--range", "0", "--regions", "1", "--json")
    rep = json.loads(out)["report"]
    assert rc == 0 and rep["regions"] == 3 and rep["regions_reached"] == 1
    for bad in ("0", "two"):
        rc, _, err = run(capsys, "cover", m, "--robots", "4", "--range", "0", "--regions", bad)
        assert_one_line_error(rc, err, "give all, largest or a whole number >= 1")
    rc, _, err = run(capsys, "cover", m, "--robots", "2", "--range", "0", "--regions", "3")
    assert_one_line_error(rc, err, "--regions 3 needs at least 3 robots")
    rc, _, err = run(capsys, "cover", m, "--robots", "2", "--range", "0")
    assert_one_line_error(rc, err, "--regions 1 to put every robot in the largest (53.3 % of the tour cells)")


def test_keep_better_does_not_take_a_shorter_plan_that_senses_fewer_cells():
    """A solver plan is kept only when it is no worse than the heuristic's on coverage and makespan."""
    from sweepopt import Plan
    from sweepopt.coverage.keep import keep_better

    inst = Instance(grid=GridMap(np.zeros((4, 6), bool)), sensor=Sensor(0), robots=2)
    still = Plan("coverage", (np.array([[0, 0]]), np.array([[3, 5]])), inst.sensor, inst.grid.shape)
    kept = keep_better(inst, still, objective=0.0, unit=1.0, unit_name="steps", bound_for="steps")
    assert kept.meta["source"] == "heuristic" and kept.report["covered_cells"] == 24
    mvc = kept.meta["model_vs_checked"]
    assert mvc["checked"] == 0 and mvc["covered"] == 2 and mvc["heuristic_covered"] == 24
    assert mvc["reason"] == "the model's plan: it senses 22 fewer free cells (it is shorter by 11; it replaces the heuristic's only when no worse on both)"
    same = cover(inst)  # the heuristic's own paths as the model's: a tie keeps the model's
    assert keep_better(inst, same, objective=0.0, unit=1.0, unit_name="steps",
                       bound_for="steps").meta["model_vs_checked"]["kept"] == "model"


@pytest.mark.parametrize("method", ["heuristic", "split-milp", "forest", "milp"])
def test_a_count_with_starts_takes_the_largest_regions_the_robots_start_in(method):
    # nobody starts in the largest region (columns 0-7): the largest region with a robot is the middle one
    inst = three_regions(2, starts=((0, 10), (0, 15))).replace(time_limit=5)
    plan = cover(inst, method=method, regions=1)
    assert plan.report.valid and plan.report["covered_cells"] >= 16
    mid = [i for i, p in enumerate(plan.paths) if region_of(p[0]) == 1]
    assert mid == [0] and len(plan.paths[0]) > 1  # robot 0 covers the middle region, robot 1 waits


CORRIDOR = "....#....\n....#....\n....#....\n....#....\n.........\n"
"""One free region whose basic-variant mega-cells (2 x 2 at R = 0) fall into two components."""


@pytest.mark.parametrize("method", ["heuristic", "split-milp", "forest", "milp"])
def test_basic_variant_counts_the_mega_cell_regions_for_every_method(method, tmp_path):
    m = tmp_path / "corr.txt"
    m.write_text(CORRIDOR)
    inst = sweepopt.load_instance(m, robots=2, range=0, variant="basic").replace(time_limit=5)
    opts = {"keep_better": False} if method in ("milp", "split-milp") else {}
    one = cover(inst, method=method, regions=1, **opts)
    every = cover(inst, method=method, **opts)
    assert one.report.valid and every.report.valid
    assert one.report["covered_cells"] == 16 and every.report["covered_cells"] == 24  # 4 x 4 left, 2 x 4 right


def test_milp_itself_honours_a_region_count():
    inst = three_regions(4).replace(time_limit=5)
    plan = cover(inst, method="milp", regions=1, keep_better=False)
    assert plan.meta.get("source") != "heuristic"
    assert plan.report["regions_reached"] == 1 and plan.report["covered_cells"] == 32


def test_keep_better_keeps_the_baseline_when_the_model_is_longer_at_equal_coverage():
    from sweepopt import Plan
    from sweepopt.coverage.keep import keep_better

    inst = Instance(grid=GridMap(np.zeros((4, 6), bool)), sensor=Sensor(0), robots=2)
    heur = cover(inst)
    # the heuristic's paths with a detour added at the end: as many cells, 6 steps longer
    longer = Plan("coverage", (np.vstack([heur.paths[0], heur.paths[0][-2::-1][:6]]), heur.paths[1]), inst.sensor,
                  inst.grid.shape)
    kept = keep_better(inst, longer, objective=0.0, unit=1.0, unit_name="steps", bound_for="steps")
    mvc = kept.meta["model_vs_checked"]
    assert mvc["kept"] == "heuristic" and mvc["reason"] == "the model's plan: its makespan is longer by 6"
