"""check() on sweep plans: verdict, metrics, violations, sweep frame, chain diagnostic, error paths."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sweepopt import GridMap, Plan, PlanFormatError, Sensor, check, read_plan, write_plan
from sweepopt.check.chain import (DIRECTIONS, broken_lines, grid_index, line_gaps, lines_of, runs)
from sweepopt.errors import InstanceError, UnknownOptionError

from .test_sweepcheck_contamination import two_robot_sweep


def sweep_plan(paths, R, shape, **meta) -> Plan:
    return Plan("sweep", tuple(paths), Sensor(R), shape, meta=meta)


def test_secure_corridor_report():
    g = GridMap(np.zeros((8, 5), bool))
    path = [[r, 2] for r in range(8)]
    r = check(sweep_plan([path], 2, g.shape), g)
    assert r.valid and r["secure"]
    assert r["mission_time"] == 7
    assert r["total_distance"] == 7 and r["total_waiting"] == 0
    assert r["contaminated_end"] == 0 and r["contaminated_cells"] == []
    assert r["recontaminations"] == 0 and r["first_recontamination"] is None
    assert r["broken_lines"] == [] and r.violations == ()
    json.dumps(r.to_dict())


def test_too_wide_corridor_names_rows_and_cells():
    R = 1
    g = GridMap(np.zeros((6, 2 * R + 2), bool))
    r = check(sweep_plan([[[row, R] for row in range(6)]], R, g.shape), g)
    assert not r.valid and not r["secure"]
    for row in range(6):
        assert [row, 2 * R + 1] in r["contaminated_cells"]
    # the line never forms (the far column is never seen): what the robot leaves behind was seen at the
    # step before, so these are flickers by the checker's rule, and the end state is the violation
    assert r["breaches"] == 0 and r["first_recontamination"] is None
    flick = r["first_flicker"]
    assert flick["step"] == R + 1 and flick["rows"] == [0] and flick["lines"] == [0]
    assert r["flickers"] == r["recontaminations"] > 0
    assert [v.kind for v in r.violations] == ["contaminated"]
    end = r.violations[0]
    assert set(end.rows) == set(range(6)) and "still contaminated" in end.message


def test_a_gap_in_the_line_names_line_robot_and_gaps():
    R, j = 1, 5
    g, pos = two_robot_sweep(R, 18, wait_at=j, delay=2 * R + 1)
    r = check(sweep_plan([pos[:, i].tolist() for i in range(2)], R, g.shape), g)
    assert not r.valid and r["breaches"] >= 1
    first = r["first_recontamination"]
    assert first["step"] == j + 2 * R + 2 and first["robots"] == [0]
    k = j + R + 1  # robot 0's rear row passed robot 1's front row: the gap opens on this line
    assert [k, 2 * R] in first["breach"] and k in first["breach_lines"]
    assert first["gaps"][str(k)] == [[0, 2 * R]]  # robot 0's half of the line, unseen
    v = next(v for v in r.violations if v.kind == "recontamination")
    assert v.time == first["step"] and f"line {k} (row {k})" in v.message and "robot 0" in v.message
    assert {"step": first["step"], "line": k, "gaps": [[0, 2 * R]]} in r["broken_lines"]


def test_waiting_and_distance_counts():
    g = GridMap(np.zeros((4, 3), bool))
    path = [[0, 1], [0, 1], [1, 1], [1, 1], [2, 1], [3, 1]]
    r = check(sweep_plan([path], 1, g.shape), g)
    assert r["total_distance"] == 3 and r["total_waiting"] == 2 and r["mission_time"] == 5
    assert r["secure"]


def test_conflict_makes_a_secure_sweep_invalid():
    g = GridMap(np.zeros((5, 4), bool))
    a = [[r, 1] for r in range(5)]
    b = [[1, 2], [1, 1], [1, 2], [2, 2], [3, 2]]  # at step 1 both robots are on (1, 1)
    r = check(sweep_plan([a, b], 1, g.shape), g)
    assert r["conflicts"] == 1
    assert not r.valid
    assert any(v.kind == "conflict" and v.time == 1 for v in r.violations)


def test_illegal_move_is_reported_without_simulating():
    g = GridMap(np.zeros((4, 3), bool))
    r = check(sweep_plan([[[0, 1], [2, 1], [3, 1]]], 1, g.shape), g)
    assert not r.valid and r["secure"] is False and r["contaminated_end"] is None
    assert [v.kind for v in r.violations] == ["jump"]


def test_unknown_direction_is_a_plan_error():
    g = GridMap(np.zeros((3, 3), bool))
    with pytest.raises(PlanFormatError, match="meta.direction"):
        check(sweep_plan([[[1, 1]]], 1, g.shape, direction="diagonal"), g)


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_every_direction_on_a_corridor(direction):
    R, L = 1, 7
    vertical = direction in ("top-to-bottom", "bottom-to-top")
    shape = (L, 3) if vertical else (3, L)
    g = GridMap(np.zeros(shape, bool))
    along = range(L) if direction in ("top-to-bottom", "left-to-right") else range(L - 1, -1, -1)
    path = [[k, 1] if vertical else [1, k] for k in along]
    r = check(sweep_plan([path], R, shape, direction=direction), g)
    assert r.valid and r["direction"] == direction
    assert r["line_axis"] == ("row" if vertical else "column")
    # one more lane column/row makes it insecure; the first event is on the first line of the sweep
    wide = (L, 4) if vertical else (4, L)
    g2 = GridMap(np.zeros(wide, bool))
    r2 = check(sweep_plan([path], R, wide, direction=direction), g2)
    assert not r2.valid
    assert r2["first_flicker"]["lines"] == [0]
    assert r2["first_flicker"]["step"] == R + 1


def test_sweep_frame_helpers():
    assert grid_index(0, (10, 4), "bottom-to-top") == 9
    assert grid_index(0, (10, 4), "right-to-left") == 3
    assert lines_of([(2, 3)], (10, 4), "left-to-right").tolist() == [3]
    assert lines_of([(2, 3)], (10, 4), "bottom-to-top").tolist() == [7]
    assert runs([1, 1, 0, 0, 1]) == [(0, 1), (4, 4)]
    with pytest.raises(UnknownOptionError, match="unknown direction 'sideways'; valid: top-to-bottom"):
        lines_of([(0, 0)], (3, 3), "sideways")


def test_line_gaps_meet_one_obstacle():
    # a line with an obstacle between two robots: ranges that reach the obstacle leave no gap
    obs = np.zeros((3, 7), bool)
    obs[:, 3] = True
    g = GridMap(obs)
    assert line_gaps(g, Sensor(1), [(1, 1), (1, 5)], 1) == []
    assert line_gaps(g, Sensor(1), [(1, 1), (1, 6)], 1) == [(4, 4)]
    assert broken_lines(g, Sensor(1), [(1, 1), (1, 6)]) == {1: [(4, 4)]}
    assert broken_lines(g, Sensor(1), [(1, 1), (1, 5)]) == {}
    with pytest.raises(InstanceError, match="line 5 is outside"):
        line_gaps(g, Sensor(1), [(1, 1)], 5)


def test_report_survives_write_then_read(tmp_path):
    g = GridMap(np.zeros((6, 4), bool))
    plan = sweep_plan([[[r, 1] for r in range(6)]], 1, g.shape, direction="top-to-bottom")
    rep = check(plan, g)
    out = tmp_path / "s.json"
    write_plan(plan.with_report(rep.to_dict()), out)
    back = read_plan(out)
    assert back.report["first_recontamination"] == json.loads(json.dumps(rep.to_dict()))["first_recontamination"]
    assert check(back, g).to_dict() == rep.to_dict()


def test_range_zero_train_is_secure_and_one_walker_is_not():
    """At R = 0 a cell blocks when it is seen at both ends of a step, so a robot that steps onto the cell
    the one ahead of it leaves holds that cell: two robots in a train sweep a corridor (the planners
    refuse R = 0, the checker judges such plans)."""
    g = GridMap(np.zeros((4, 1), bool))
    one = check(sweep_plan([[[r, 0] for r in range(4)]], 0, g.shape), g)
    assert not one["secure"] and one["recontaminations"] > 0
    head = [[r, 0] for r in (1, 2, 3)]
    tail = [[r, 0] for r in (0, 1, 2)]
    two = check(sweep_plan([head, tail], 0, g.shape), g)
    assert two.valid and two["secure"] and two["recontaminations"] == 0
