"""Flickers apart from breaches: hand-drawn maps with known answers, the report's keys, bounded detail."""

from __future__ import annotations

import numpy as np
from hypothesis import given

from sweepopt import GridMap, Plan, Sensor, check, footprints
from sweepopt.check.contamination import BREACH, FLICKER, simulate
from sweepopt.check.sweep import MAX_EVENTS

from .test_sweepcheck_contamination import reference, two_robot_sweep, walks

# One robot at R = 1 down a corridor 3 wide; at row 3 it steps right and back.  With a one-cell pillar at
# (2, 0) the cells it loses on the left, (3, 0) and (4, 0), touch only the contamination ahead and the
# pillar: a flicker at the line's edge, swept again next step.  Without the pillar, (2, 0) is lost too and
# opens the cleared rows behind: a breach.
SIDESTEP = [(0, 1), (1, 1), (2, 1), (3, 1), (3, 2), (3, 1), (4, 1), (5, 1)]


def corridor(pillar: bool) -> GridMap:
    obs = np.zeros((6, 3), bool)
    obs[2, 0] = pillar
    return GridMap(obs)


def plan_of(paths, R, shape, **meta) -> Plan:
    return Plan("sweep", tuple(paths), Sensor(R), shape, meta=meta)


def test_a_sidestep_past_a_pillar_is_a_flicker():
    g = corridor(pillar=True)
    res = simulate(g, Sensor(1), [[c] for c in SIDESTEP], max_events=10)
    assert res.secure
    assert res.kinds.tolist() == [0, 0, 0, 0, 1, 0, 0, 0]
    assert res.n_flickers == 1 and res.n_breaches == 0 and res.n_events == 1
    (ev,) = res.events
    assert ev.kind == FLICKER and ev.step == 4
    assert ev.cells.tolist() == [[3, 0], [4, 0]]  # seen at step 3, lost at step 4: at the line's edge


def test_the_same_sidestep_in_an_open_corridor_is_a_breach():
    g = corridor(pillar=False)
    res = simulate(g, Sensor(1), [[c] for c in SIDESTEP], max_events=10)
    assert not res.secure
    assert res.n_breaches == 1 and res.breach_steps.tolist() == [4]
    ev = res.first_breach
    assert ev.kind == BREACH and ev.step == 4
    # the cleared rows 0 and 1, unseen at step 3, are reached through the gap at (2, 0)
    assert {(0, 0), (1, 0), (1, 1)} <= set(map(tuple, ev.cells.tolist()))
    assert ev.robots == (0,)


def test_a_delayed_robot_leaves_a_gap_in_the_line():
    R, j = 1, 5
    g, pos = two_robot_sweep(R, 18, wait_at=j, delay=2 * R + 1)
    res = simulate(g, Sensor(R), pos, max_events=0, max_breaches=5)
    assert res.n_breaches >= 1
    first = res.first_breach
    assert first.step == j + 2 * R + 2 and first.robots == (0,)
    assert all(ev.kind == BREACH for ev in res.events)


def test_secure_report_lists_no_flicker_as_a_violation():
    g = corridor(pillar=True)
    r = check(plan_of([SIDESTEP], 1, g.shape), g)
    assert r.valid and r["secure"]
    assert r["recontaminations"] == 1 and r["flickers"] == 1 and r["breaches"] == 0
    assert r["first_recontamination"] is None and r["broken_lines"] == []
    assert r["first_flicker"] == {"step": 4, "cells": [[3, 0], [4, 0]], "n_cells": 2, "rows": [3, 4], "lines": [3, 4]}
    assert r.violations == ()


def test_breach_report():
    g = corridor(pillar=False)
    r = check(plan_of([SIDESTEP], 1, g.shape), g)
    assert not r.valid and not r["secure"]
    assert r["breaches"] == 1 and r["recontaminations"] == r["breaches"] + r["flickers"]
    first = r["first_recontamination"]
    assert first["step"] == 4 and first["robots"] == [0] and first["breach"] == [[4, 0]]
    rec = [v for v in r.violations if v.kind == "recontamination"]
    assert len(rec) == 1 and rec[0].time == 4 and "robot 0" in rec[0].message
    assert r["first_flicker"]["step"] == 6  # after the breach, losses at the rear count as flickers


def test_report_keys_on_an_illegal_plan():
    g = corridor(pillar=False)
    r = check(plan_of([[(0, 1), (2, 1)]], 1, g.shape), g)
    for key in ("recontaminations", "breaches", "flickers", "first_recontamination", "first_flicker"):
        assert r[key] is None


def pocket_shuttle(passes: int = 12) -> tuple[GridMap, np.ndarray]:
    """A corridor 3 wide with a door at row 10 to a pocket no robot sees; one robot (R = 1) runs up and
    down it: every pass past the door lets the pocket into the cleared rows behind, a breach a pass."""
    obs = np.ones((20, 7), bool)
    obs[:, 0:3] = False
    obs[8:13, 4:7] = False
    obs[10, 3] = False
    down = [(r, 1) for r in range(20)]
    walk = down + (down[::-1][1:] + down[1:]) * (passes // 2)
    return GridMap(obs), np.array([[c] for c in walk])


def test_a_broken_plan_details_only_the_first_breaches():
    g, pos = pocket_shuttle()
    res = simulate(g, Sensor(1), pos, max_events=0, max_breaches=MAX_EVENTS)
    assert res.n_breaches > MAX_EVENTS
    assert [ev.step for ev in res.events] == res.breach_steps[:MAX_EVENTS].tolist()
    r = check(plan_of([pos[:, 0].tolist()], 1, g.shape), g)
    assert r["breaches"] == res.n_breaches and r["recontaminations"] == res.n_events
    assert r["breaches"] + r["flickers"] == r["recontaminations"]
    assert len([v for v in r.violations if v.kind == "recontamination"]) == MAX_EVENTS
    assert r["first_recontamination"]["step"] == int(res.breach_steps[0])


@given(walks())
def test_kinds_match_the_definition(case):
    g, sensor, pos = case
    ref = reference(g, sensor, pos)
    fp = footprints(g, sensor)
    free = {tuple(c) for c in np.argwhere(g.free).tolist()}
    res = simulate(g, sensor, pos)
    for t in range(len(ref) - 1):
        new = ref[t + 1] - ref[t]
        seen = {tuple(c) for c in np.argwhere(fp.mask(pos[t])).tolist()}
        behind = free - ref[t] - seen  # cleared and unseen at t
        want = 0 if not new else (2 if new & behind else 1)
        assert res.kinds[t + 1] == want, f"step {t + 1}"
