"""Compaction of secure sweeps (``sweep/compact.py``): moves pulled as early as the line allows, known
answers on a hand-drawn corridor and properties on generated maps, judged by the checker."""

from __future__ import annotations

import importlib
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sweepopt import GridMap, Instance, Plan, Sensor, check
from sweepopt.check.contamination import iter_contamination
from sweepopt.errors import InstanceError, SweepoptError
from sweepopt.sweep.solver import sweep_milp

from .strategies import grids

compact_module = importlib.import_module("sweepopt.sweep.compact")  # ``sweepopt.sweep.compact`` is not the function
compact = compact_module.compact

HALL = GridMap(np.zeros((8, 6), bool))  # 8 rows, 6 columns: two robots at R = 1 see a row whole


def plan_of(*paths) -> Plan:
    return Plan("sweep", tuple(np.array(p) for p in paths), Sensor(1), HALL.shape)


def moves(path: np.ndarray) -> list:
    """The cells a path visits, its waits left out."""
    keep = np.r_[True, (np.diff(path, axis=0) != 0).any(axis=1)]
    return path[keep].tolist()


def test_waits_nothing_needs_go_and_the_robots_walk_straight_down():
    # two robots side by side wait two steps at every row; or both wait six steps at the top
    for a, b in (([[r, 1] for r in range(8) for _ in range(3)], [[r, 4] for r in range(8) for _ in range(3)]),
                 ([[0, 1]] * 7 + [[r, 1] for r in range(1, 8)], [[0, 4]] * 7 + [[r, 4] for r in range(1, 8)])):
        before = check(plan_of(a, b), HALL)
        assert before["secure"] and before["total_waiting"] > 0
        out = compact(HALL, Sensor(1), plan_of(a, b).paths)
        assert [p[:, 0].tolist() for p in out.paths] == [list(range(8))] * 2
        after = check(plan_of(*out.paths), HALL)
        assert after["secure"] and (after["mission_time"], after["total_waiting"]) == (7, 0)
        assert (out.mission_before, out.waiting_before) == (before["mission_time"], before["total_waiting"])


def test_a_wait_the_line_needs_is_kept():
    """B steps sideways and back (columns 4, 5, 4, 5, 4) before it goes down; at column 5 it leaves
    column 3 unseen at rows 0-1, and contamination comes up it from row 2.  A may go down to row 1 (it
    still sees row 0 beside column 3) but not to row 2 (row 0's first three cells would touch the
    contaminated column): of its four waits at the top three stay, at row 1."""
    b = [[0, 4], [0, 5], [0, 4], [0, 5], [0, 4]] + [[r, 4] for r in range(1, 8)]
    a = [[0, 1]] * 5 + [[r, 1] for r in range(1, 8)]
    assert check(plan_of(a, b), HALL)["secure"]
    out = compact(HALL, Sensor(1), plan_of(a, b).paths)
    assert out.paths[0].tolist() == [[0, 1]] + [[1, 1]] * 4 + [[r, 1] for r in range(2, 8)]
    assert out.paths[1].tolist() == b  # B never waited
    rep = check(plan_of(*out.paths), HALL)
    assert rep["secure"] and (rep["mission_time"], rep["total_waiting"], rep["waiting"]) == (11, 3, [3, 0])


def test_a_pull_that_uncovers_a_cell_the_plan_had_clear_is_refused():
    """As above, but B first waits five steps at the top while A waits too.  Stepping aside sooner
    would uncover column 3 at steps where the plan had it clear, so B's waits stay, and A's with them,
    although the plan of the test above (B steps aside at once) is secure and five steps shorter."""
    b = [[0, 4]] * 6 + [[0, 5], [0, 4], [0, 5], [0, 4]] + [[r, 4] for r in range(1, 8)]
    a = [[0, 1]] * 10 + [[r, 1] for r in range(1, 8)]
    out = compact(HALL, Sensor(1), plan_of(a, b).paths)
    assert out.paths[1].tolist() == b and out.paths[0].tolist() == [[0, 1]] + [[1, 1]] * 9 + [[r, 1] for r in range(2, 8)]
    assert (out.mission_after, out.waiting_before, out.waiting_after) == (16, 14, 13)


def test_plans_too_short_to_pull_anything_come_back_as_they_were():
    for paths in ([np.array([[0, 0]])], [np.array([[0, 0], [1, 0]]), np.array([[0, 4]])]):
        out = compact(HALL, Sensor(1), paths)
        assert out.passes == out.pulled == 0 and [p.tolist() for p in out.paths] == [p.tolist() for p in paths]
        assert out.mission_after == out.mission_before == max(len(p) for p in paths) - 1


def test_no_time_no_change():
    a = [[r, 1] for r in range(8) for _ in range(2)]
    b = [[r, 4] for r in range(8) for _ in range(2)]
    out = compact(HALL, Sensor(1), plan_of(a, b).paths, deadline=time.perf_counter() - 1)
    assert out.stopped == "time" and out.passes == 0 and out.pulled == 0
    assert [p.tolist() for p in out.paths] == [a, b]
    # waits of 12 steps at every row: one pass pulls each move back by at most 8 (the window)
    a = [[r, 1] for r in range(8) for _ in range(13)]
    b = [[r, 4] for r in range(8) for _ in range(13)]
    one = compact(HALL, Sensor(1), plan_of(a, b).paths, max_passes=1)
    assert compact_module.WINDOW == 8 and one.passes == 1 and one.stopped == "passes" and 0 < one.waiting_after < one.waiting_before
    assert check(plan_of(*one.paths), HALL)["secure"]


def test_the_solver_reports_its_compaction_and_can_leave_it_out():
    i = Instance(grid=GridMap(np.zeros((9, 7), bool)), sensor=Sensor(1))
    raw = sweep_milp(i, compact=False)
    done = sweep_milp(i)
    assert "compaction" not in raw.meta and raw.report["secure"] and done.report["secure"]
    comp = done.meta["compaction"]
    assert comp["mission_before"] == raw.report["mission_time"] >= done.report["mission_time"]
    assert comp["waiting_before"] == raw.report["total_waiting"] >= done.report["total_waiting"]
    assert done.report["total_distance"] == raw.report["total_distance"]
    with pytest.raises(InstanceError, match="compact must be True or False"):
        sweep_milp(i, compact="no")


@settings(max_examples=15, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(grid=grids(min_side=4, max_side=11, max_density=0.25), radius=st.integers(1, 2), occlusion=st.booleans())
def test_compaction_keeps_the_moves_and_never_lets_contamination_where_the_plan_had_none(grid, radius, occlusion):
    i = Instance(grid=grid, sensor=Sensor(radius, occlusion=occlusion))
    try:
        plan = sweep_milp(i, compact=False)
    except SweepoptError:
        assume(False)
    assume(plan.report["secure"])
    out = compact(grid, i.sensor, plan.paths)
    new = Plan("sweep", out.paths, i.sensor, grid.shape, meta=plan.meta)
    rep = check(new, grid)
    assert rep.valid and rep["secure"]  # conflict-free, and secure by the checker
    assert [moves(p) for p in new.paths] == [moves(p) for p in plan.paths]
    assert rep["total_distance"] == plan.report["total_distance"]
    assert rep["mission_time"] <= plan.report["mission_time"] and rep["total_waiting"] <= plan.report["total_waiting"]
    assert (rep["mission_time"], rep["total_waiting"]) == (out.mission_after, out.waiting_after)
    # step by step, the compacted plan is contaminated nowhere the plan before it was clear
    horizon = plan.horizon
    old = [c for _, c, _ in iter_contamination(grid, i.sensor, plan.positions())]
    for t, c, _ in iter_contamination(grid, i.sensor, new.positions(horizon)):
        assert not (c & ~old[t]).any()
