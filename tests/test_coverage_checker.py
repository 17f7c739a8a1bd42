"""The checker on coverage plans: hand-made bad plans, exact figures on tiny maps, and broken valid plans."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sweepopt import GridMap, Instance, Plan, PlanFormatError, Report, Sensor, check, cover, footprints
from sweepopt.check import revisit_intervals

from .strategies import grids

OPEN3 = GridMap(np.zeros((3, 3), bool))


def plan_of(paths, grid=OPEN3, radius=0, meta=None, source=None) -> Plan:
    return Plan("coverage", tuple(paths), Sensor(radius), grid.shape, map_source=source, meta=meta or {})


def only(report: Report, kind: str):
    found = [v for v in report.violations if v.kind == kind]
    assert len(found) == 1, report.violations
    return found[0]


# -- hand-made bad plans ---------------------------------------------------------------------------
def test_a_jump_is_reported_with_time_robot_and_cells():
    r = check(plan_of([[[0, 0], [0, 1], [2, 1]]]), OPEN3)
    assert r.valid is False
    v = only(r, "jump")
    assert (v.time, v.robots, v.cells, v.rows) == (1, (0,), ((0, 1), (2, 1)), (0, 2))
    assert "robot 0 jumps from [0, 1] to [2, 1] between steps 1 and 2" in v.message


def test_a_diagonal_step_is_a_jump():
    v = only(check(plan_of([[[0, 0], [1, 1]]]), OPEN3), "jump")
    assert v.time == 0 and v.cells == ((0, 0), (1, 1))


def test_a_step_onto_an_obstacle():
    obs = np.zeros((3, 3), bool)
    obs[1, 1] = True
    g = GridMap(obs)
    r = check(plan_of([[[1, 0], [1, 1], [1, 2]]], grid=g), g)
    assert not r.valid
    v = only(r, "obstacle")
    assert (v.time, v.robots, v.cells) == (1, (0,), ((1, 1),))
    assert "obstacle cell [1, 1]" in v.message


def test_off_the_map():
    r = check(plan_of([[[0, 2], [0, 3]]]), OPEN3)
    assert not r.valid
    v = only(r, "off-map")
    assert (v.time, v.robots, v.cells) == (1, (0,), ((0, 3),))
    assert "outside the 3x3 map" in v.message
    assert "coverage" not in r.metrics  # no coverage figures for an illegal plan
    assert r["makespan"] == 1


def test_vertex_conflict_at_its_step():
    r = check(plan_of([[[0, 0], [0, 1], [0, 2]], [[1, 1], [0, 1], [1, 1]]]), OPEN3)
    assert r.valid is True  # coverage plans: conflicts are counted and reported, not fatal
    assert r["conflicts"] == 1 and r["swaps"] == 0
    v = only(r, "conflict")
    assert (v.time, v.robots, v.cells, v.rows) == (1, (0, 1), ((0, 1),), (0,))
    assert "robots 0, 1 share cell [0, 1] at step 1" in v.message


def test_report_text_keeps_a_coverage_plans_conflicts_apart_from_its_violations():
    from sweepopt.cli.common import format_report

    ok = format_report(check(plan_of([[[0, 0], [0, 1], [0, 2]], [[1, 1], [0, 1], [1, 1]]]), OPEN3))
    assert "checker: PASSED" in ok and "violations (" not in ok
    assert "conflicts, counted and not violations of a coverage plan (1 listed):" in ok
    assert "robots 0, 1 share cell [0, 1] at step 1" in ok
    bad = format_report(check(plan_of([[[0, 0], [0, 1], [2, 1]]]), OPEN3))
    assert "checker: FAILED" in bad and "violations (1 listed):" in bad and "jump at step 1" in bad


def test_report_text_says_what_each_bound_holds_for():
    """The STC bound holds only for plans that visit every sub-cell centre, so a shorter makespan beside it must
    not read as a plan below a bound."""
    from sweepopt.cli.common import format_report

    text = format_report(check(plan_of([[[0, 0], [0, 1], [0, 2]], [[1, 1], [0, 1], [1, 1]]]), OPEN3))
    stc = next(line for line in text.splitlines() if line.strip().startswith("stc_bound:"))
    assert "for plans that visit every sub-cell centre" in stc
    low = next(line for line in text.splitlines() if line.strip().startswith("lower_bound:"))
    assert "for any plan that senses every free cell" in low


def test_a_swap():
    r = check(plan_of([[[0, 0], [0, 1]], [[0, 1], [0, 0]]]), OPEN3)
    assert r.valid and r["swaps"] == 1 and r["conflicts"] == 0
    v = only(r, "swap")
    assert v.time == 0 and v.robots == (0, 1) and set(v.cells) == {(0, 0), (0, 1)}
    assert "swap" in v.message


def test_robots_held_at_their_last_cell_conflict_with_later_arrivals():
    # robot 1 stops at (0, 1) after step 0; robot 0 arrives there at step 1
    r = check(plan_of([[[0, 0], [0, 1]], [[0, 1]]]), OPEN3)
    v = only(r, "conflict")
    assert v.time == 1 and v.robots == (0, 1)


# -- exact figures ---------------------------------------------------------------------------------
def test_coverage_and_uncovered_cells_on_a_corridor():
    g = GridMap(np.array([[0, 0, 1, 0, 0]], bool))
    r = check(plan_of([[[0, 0], [0, 0]]], grid=g, radius=1), g)
    assert r["coverage"] == 0.5 and r["covered_cells"] == 2 and r["free_cells"] == 4
    assert r["uncovered"] == [[0, 3], [0, 4]]
    assert r["complete"] is False
    assert r["redundancy"] == 2.0  # each covered cell is sensed at both steps


def test_redundancy_counts_sensings_per_covered_cell():
    g = GridMap(np.zeros((1, 2), bool))
    r = check(plan_of([[[0, 0], [0, 0], [0, 1]]], grid=g), g)
    assert r["redundancy"] == pytest.approx(1.5)
    assert r["steps"] == [2] and r["moves"] == [1] and r["makespan"] == 2


def test_makespan_turns_and_worst_revisit_on_a_2x2_patrol():
    g = GridMap(np.zeros((2, 2), bool))
    cycle = [[0, 0], [0, 1], [1, 1], [1, 0]]
    one = plan_of([cycle], grid=g, meta={"patrol": {"cycles": [cycle], "robots": [[0, 0]]}})
    r = check(one, g)
    assert r["makespan"] == 3 and r["turns"] == [2] and r["coverage"] == 1.0 and r["complete"]
    assert r["worst_revisit"] == 4
    half = plan_of([cycle[:2], cycle[2:]], grid=g, meta={"patrol": {"cycles": [cycle], "robots": [[0, 0], [0, 2]]}})
    assert check(half, g)["worst_revisit"] == 2
    uneven = plan_of([cycle[:1], cycle[1:]], grid=g, meta={"patrol": {"cycles": [cycle], "robots": [[0, 0], [0, 1]]}})
    assert check(uneven, g)["worst_revisit"] == 3


def test_revisit_with_two_cycles_of_different_length():
    g = GridMap(np.zeros((2, 4), bool))
    left = [[0, 0], [0, 1], [1, 1], [1, 0]]
    stay = [[0, 3]]
    worst, per_cell = revisit_intervals(g, plan_of([left, stay], grid=g), {"cycles": [left, stay], "robots": [[0, 0], [1, 0]]})
    assert worst == 4
    assert per_cell[0, 3] == 1 and per_cell[0, 2] == -1  # never sensed while patrolling


def test_a_patrol_cycle_that_is_not_closed_gives_no_revisit_figure():
    g = GridMap(np.zeros((2, 2), bool))
    broken = [[0, 0], [0, 1], [1, 1]]  # (1, 1) -> (0, 0) is not a move
    assert check(plan_of([broken], grid=g, meta={"patrol": {"cycles": [broken], "robots": [[0, 0]]}}), g)["worst_revisit"] is None


def test_turns_ignore_waits():
    r = check(plan_of([[[0, 0], [0, 1], [0, 1], [0, 2], [1, 2], [1, 2], [2, 2], [2, 1]]]), OPEN3)
    assert r["turns"] == [2] and r["moves"] == [5] and r["steps"] == [7]


def test_bounds_on_the_open_4x4():
    g = GridMap(np.zeros((4, 4), bool))
    plan = plan_of([[[0, 0]]], grid=g)
    r = check(plan, g)
    assert r["subcells"] == 16 and r["lower_bound"] == 15 and r["stc_bound"] == 15
    assert r["ratio_to_bound"] == 0.0
    r1 = check(plan_of([[[0, 0]]], grid=g, radius=1), g)
    # R = 1: 4 sub-cells of side 3 (tiled from (0, 0)); a footprint of 9 cells, 3 new per move
    assert r1["subcells"] == 4 and r1["lower_bound"] == 3 and r1["stc_bound"] == 9


def test_weighted_lengths():
    w = np.array([[1.0, 3.0, 5.0]])
    g = GridMap(np.zeros((1, 3), bool), weights=w)
    r = check(plan_of([[[0, 0], [0, 1], [0, 2]]], grid=g), g)
    assert r["weighted_lengths"] == [2.0 + 4.0] and r["weighted_makespan"] == 6.0


def test_report_round_trips_through_a_dict():
    r = check(plan_of([[[0, 0], [2, 2]]]), OPEN3)
    assert Report.from_dict(r.to_dict()) == r
    assert r.get("nothing", 7) == 7 and r["valid"] is False


# -- properties ------------------------------------------------------------------------------------
@given(grids(max_side=12, max_density=0.3), st.integers(0, 1), st.integers(1, 3), st.data())
def test_breaking_one_step_of_a_valid_plan_is_reported(grid, radius, n, data):
    plan = cover(Instance(grid=grid, sensor=Sensor(radius), robots=n))
    assert plan.report["valid"]
    robot = data.draw(st.integers(0, n - 1))
    path = plan.paths[robot].copy()
    how = data.draw(st.sampled_from(["jump", "off-map", "obstacle"]))
    obstacles = np.argwhere(grid.obstacles)
    far = [c for c in np.argwhere(grid.free) if np.abs(c - path[-1]).sum() >= 2]
    if (how == "obstacle" and len(obstacles) == 0) or (how == "jump" and not far):
        how = "off-map"
    t = data.draw(st.integers(0, len(path) - 1))
    if how == "off-map":
        path[t] = [grid.height + t, 0]
    elif how == "obstacle":
        path[t] = obstacles[data.draw(st.integers(0, len(obstacles) - 1))]
    else:  # one more step, to a free cell two or more moves away
        t = len(path) - 1
        path = np.vstack([path, far[data.draw(st.integers(0, len(far) - 1))]])
    paths = list(plan.paths)
    paths[robot] = path
    r = check(plan_of(paths, grid=grid, radius=radius), grid)
    assert not r.valid
    assert any(v.kind == how and v.time == t and v.robots == (robot,) for v in r.violations), r.violations


def brute_force_figures(grid: GridMap, plan: Plan) -> dict:
    """Coverage, conflicts, swaps and steady-state worst revisit, replayed step by step in plain Python."""
    fp = footprints(grid, plan.sensor)
    sensed = lambda c: {int(k) for k in fp.footprint((int(c[0]), int(c[1])))}
    covered = set().union(*(sensed(c) for p in plan.paths for c in p))
    pos = [[tuple(map(int, c)) for c in row] for row in plan.positions()]
    vertex = sum(1 for row in pos for cnt in Counter(row).values() if cnt > 1)
    n = plan.n_robots
    swaps = sum(1 for a, b in zip(pos, pos[1:]) for i in range(n) for j in range(i + 1, n)
                if a[i] == b[j] and a[j] == b[i] and a[i] != a[j])
    out = {"covered_cells": len(covered), "conflicts": vertex, "swaps": swaps}
    patrol = plan.meta.get("patrol")
    if patrol:
        cycles = patrol["cycles"]
        lengths = [len(cycles[k]) for k, _ in patrol["robots"]]
        period = math.lcm(*lengths)
        if period <= 4 * max(lengths):  # the checker is exact there
            seen: dict[int, list[int]] = {}
            for t in range(period, 3 * period):
                for k, off in patrol["robots"]:
                    for q in sensed(cycles[k][(off + t) % len(cycles[k])]):
                        seen.setdefault(q, []).append(t)
            out["worst_revisit"] = max(int(np.diff(sorted(set(ts))).max(initial=0)) for ts in seen.values())
    return out


@settings(max_examples=120)
@given(grids(max_side=12, max_density=0.35, connected=False), st.integers(0, 2), st.sampled_from(["square", "disc"]),
       st.integers(1, 4), st.integers(0, 99))
def test_checker_figures_match_a_step_by_step_replay(grid, radius, shape, n, seed):
    inst = Instance(grid=grid, sensor=Sensor(radius, shape), robots=n, seed=seed)
    plan = cover(inst, regions="largest")
    report = plan.report
    for key, value in brute_force_figures(grid, plan).items():
        assert report[key] == value, key
    assert report["coverage"] == report["covered_cells"] / grid.n_free
    if report["coverage"] == 1.0:  # the lower bound holds for every complete plan
        assert report["makespan"] >= report["lower_bound"]


# -- errors ----------------------------------------------------------------------------------------
def test_check_against_a_map_of_another_size():
    with pytest.raises(PlanFormatError, match=r"plan is for a 3x3 map, the map given is 2x2"):
        check(plan_of([[[0, 0]]]), GridMap(np.zeros((2, 2), bool)))


def test_check_without_a_map():
    with pytest.raises(PlanFormatError, match="names no map source"):
        check(plan_of([[[0, 0]]]))
    with pytest.raises(PlanFormatError, match="is not found: pass the map"):
        check(plan_of([[[0, 0]]], source="/nowhere/x.map"))


def test_check_loads_the_map_named_in_the_plan(tmp_path):
    m = tmp_path / "m.txt"
    m.write_text("...\n...\n...\n")
    r = check(plan_of([[[0, 0], [0, 1]]], source=str(m)))
    assert r.valid and r["makespan"] == 1
