"""Balanced path splitting (coverage method "split-milp"): known answers, exhaustive search, properties."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Sensor
from sweepopt.coverage import METHODS, stc_tour
from sweepopt.coverage.split_milp import FORMULATIONS, greedy_split, split_cycle
from sweepopt.errors import InstanceError, TooFewRobotsError, UnknownOptionError
from sweepopt.paths.astar import bfs_distances

from .strategies import grids


def open_instance(h: int = 6, w: int = 6, robots: int = 3, starts=None, weights=None) -> Instance:
    grid = GridMap(np.zeros((h, w), bool), name=f"open-{h}x{w}", weights=weights)
    return Instance(grid=grid, sensor=Sensor(range=0), robots=robots, starts=starts)


def brute_force(cycle: np.ndarray, grid: GridMap, starts: list, n: int) -> int:
    """Exhaustive search over every set of n cut points and every robot-to-part assignment (steps)."""
    K = len(cycle)
    d = bfs_distances(grid, starts)[:, cycle[:, 0], cycle[:, 1]]
    best = math.inf
    for cuts in itertools.combinations(range(K), n):
        lengths = [((cuts[(j + 1) % n] - cuts[j]) % K or K) - 1 for j in range(n)]
        for perm in itertools.permutations(range(n)):
            val = max(d[r, cuts[j]] + lengths[j] for r, j in enumerate(perm))
            best = min(best, val)
    return int(best)


def test_registered():
    assert "split-milp" in METHODS


def test_no_starts_matches_the_equal_split_and_is_proven():
    inst = open_instance(robots=3)
    heur = sweepopt.cover(inst, "heuristic")
    plan = sweepopt.cover(inst, "split-milp")
    assert plan.report["valid"] and plan.report["complete"]
    assert plan.report["makespan"] == heur.report["makespan"] == math.ceil(36 / 3) - 1
    assert plan.solver.status == "optimal"
    assert plan.method == "split-milp"


@pytest.mark.parametrize("robots", [2, 4])
def test_all_robots_at_one_cell_never_worse_than_the_equal_split(robots):
    starts = [(0, c) for c in range(robots)]  # side by side in one corner: near-equal starts
    inst = open_instance(6, 8, robots=robots, starts=starts)
    heur = sweepopt.cover(inst, "heuristic")
    plan = sweepopt.cover(inst, "split-milp", time_limit=20)
    assert plan.report["valid"] and plan.report["coverage"] == 1.0
    assert plan.report["makespan"] <= heur.report["makespan"]
    assert plan.report["makespan"] <= plan.meta["split"]["equal_makespan"]


def test_one_shared_start_cell_via_split_cycle():
    inst = open_instance(6, 6)
    tour = stc_tour(inst)
    out = split_cycle(tour.grid, tour.cells, 3, [(2, 2)] * 3, candidates=1000, refine=0)
    assert out["makespan"] <= out["equal"]["makespan"]
    assert out["makespan"] == brute_force(tour.cells, tour.grid, [(2, 2)] * 3, 3)


@pytest.mark.parametrize("formulation", FORMULATIONS)
@pytest.mark.parametrize("starts", [[(0, 0), (5, 5)], [(0, 5), (3, 0), (5, 3)], [(0, 0), (0, 1), (1, 0)]])
def test_optimum_equals_exhaustive_search(formulation, starts):
    inst = open_instance(6, 6, robots=len(starts), starts=starts)
    tour = stc_tour(inst)
    out = split_cycle(tour.grid, tour.cells, len(starts), starts, candidates=1000, refine=0,
                      formulation=formulation, time_limit=30)
    assert out["full_candidates"]
    assert out["result"].status == "optimal"
    assert out["makespan"] == brute_force(tour.cells, tour.grid, starts, len(starts))


def test_far_apart_starts_beat_the_equal_split():
    inst = open_instance(6, 10, robots=3, starts=[(0, 0), (0, 1), (5, 9)])
    heur = sweepopt.cover(inst, "heuristic")
    plan = sweepopt.cover(inst, "split-milp", time_limit=20)
    assert plan.report["valid"] and plan.report["complete"]
    assert plan.report["makespan"] < heur.report["makespan"]
    split = plan.meta["split"]
    assert split["makespan"] == plan.report["makespan"]  # the model's makespan is the checker's
    assert plan.solver.bound <= split["makespan"]
    assert plan.solver.bounds["trivial"] <= plan.solver.bound


def test_patrol_offsets_point_at_each_part():
    starts = [(0, 0), (5, 5), (0, 5)]
    inst = open_instance(robots=3, starts=starts)
    plan = sweepopt.cover(inst, "split-milp")
    cycle = np.array(plan.meta["patrol"]["cycles"][0])
    for path, (ci, off) in zip(plan.paths, plan.meta["patrol"]["robots"]):
        assert ci == 0
        d = bfs_distances(GridMap(np.zeros((6, 6), bool)), tuple(int(v) for v in path[0]))
        travel = int(d[tuple(cycle[off])])
        assert tuple(path[travel]) == tuple(cycle[off])
    assert plan.report["worst_revisit"] is not None
    assert plan.meta["trees"] and plan.solver.backend == "highs"


def test_weighted_objective_is_the_weighted_makespan():
    rng = np.random.default_rng(0)
    w = rng.uniform(1, 3, (6, 6)).round(2)
    inst = open_instance(robots=2, starts=[(0, 0), (5, 0)], weights=w)
    heur = sweepopt.cover(inst, "heuristic")
    plan = sweepopt.cover(inst, "split-milp", time_limit=20)
    assert plan.meta["split"]["objective"] == "cost"
    assert plan.report["valid"] and plan.report["complete"]
    assert plan.report["weighted_makespan"] <= heur.report["weighted_makespan"] + 1e-9
    assert plan.meta["split"]["makespan"] == pytest.approx(plan.report["weighted_makespan"])


def test_tiny_time_limit_still_gives_a_labelled_checked_plan():
    starts = [(0, 0), (0, 1), (7, 7), (3, 4)]
    inst = open_instance(8, 8, robots=4, starts=starts)
    plan = sweepopt.cover(inst, "split-milp", time_limit=0.01)
    assert plan.report["valid"] and plan.report["complete"]
    solver = plan.solver
    assert solver.status in ("feasible", "optimal")
    if solver.status == "feasible":
        assert solver.bound <= solver.objective
    assert plan.report["makespan"] <= plan.meta["split"]["equal_makespan"]


def test_thinned_candidates_report_an_all_cuts_bound():
    starts = [(0, 0), (7, 7)]
    inst = open_instance(8, 8, robots=2, starts=starts)
    plan = sweepopt.cover(inst, "split-milp", candidates=10, refine=1)
    split = plan.meta["split"]
    assert split["stride"] > 1 and split["bound_scope"] == "candidate cut points only"
    assert plan.solver.bound <= plan.report["makespan"]
    assert plan.report["valid"] and plan.report["complete"]


def test_greedy_split_without_starts_is_the_equal_split():
    K, n = 50, 4
    cuts, assign, val = greedy_split(np.ones(K), None, n)
    assert val == math.ceil(K / n) - 1 and assign is None and len(cuts) == n


@pytest.mark.parametrize("opts, word", [({"objective": "time"}, "objective"), ({"formulation": "x"}, "formulation"),
                                        ({"candidates": 1}, "candidates"), ({"refine": -1}, "refine")])
def test_bad_options_name_the_option(opts, word):
    inst = open_instance(robots=2)
    with pytest.raises(InstanceError, match=word):
        sweepopt.cover(inst, "split-milp", **opts)


def test_unknown_option_lists_the_valid_ones():
    with pytest.raises(UnknownOptionError, match="candidates"):
        sweepopt.cover(open_instance(robots=2), "split-milp", stride=3)


def test_more_robots_than_tour_cells():
    inst = open_instance(2, 2, robots=5)
    with pytest.raises(InstanceError, match="robots"):
        sweepopt.cover(inst, "split-milp")


def test_two_regions_get_a_split_each():
    obs = np.zeros((4, 6), bool)
    obs[:, 2:4] = True
    inst = Instance(grid=GridMap(obs), sensor=Sensor(range=0), robots=2)
    plan = sweepopt.cover(inst, "split-milp")
    assert plan.report.valid and plan.report["coverage"] == 1.0
    assert [r["robots"] for r in plan.meta["split"]["regions"]] == [1, 1]
    assert plan.report["makespan"] == 7  # each robot walks its 4 x 2 region's 8-cell tour: 7 moves
    # one robot cannot reach both: the heuristic's sharing refuses, with the way out
    with pytest.raises(TooFewRobotsError, match="regions"):
        sweepopt.cover(inst.replace(robots=1), "split-milp")


@settings(max_examples=12)
@given(grid=grids(min_side=4, max_side=8, max_density=0.2), data=st.data())
def test_never_above_the_heuristic(grid, data):
    free = [tuple(map(int, c)) for c in np.argwhere(grid.free)]
    n = data.draw(st.integers(1, min(3, len(free))))
    idx = data.draw(st.lists(st.integers(0, len(free) - 1), min_size=n, max_size=n, unique=True))
    inst = Instance(grid=grid, sensor=Sensor(range=0), robots=n, starts=[free[i] for i in idx])
    try:
        heur = sweepopt.cover(inst, "heuristic")
    except InstanceError:
        return  # several regions, or too few cells for a mega-cell: not this method's case
    if len(heur.meta.get("regions", [])) != 1 or n > len(heur.meta["patrol"]["cycles"][0]):
        return
    plan = sweepopt.cover(inst, "split-milp", time_limit=10)
    event("compared with the heuristic")
    assert plan.report["valid"]
    assert plan.report["makespan"] <= heur.report["makespan"]
    assert plan.report["coverage"] == heur.report["coverage"]
