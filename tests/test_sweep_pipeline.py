"""The sweep pipeline: known answers on hand-drawn maps, every error path, checked plans, plan files."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Sensor, check, load_instance, read_plan, write_plan
from sweepopt.errors import InfeasibleError, InstanceError, NoPathError, TooFewRobotsError, UnknownOptionError
from sweepopt.instance import DIRECTIONS

from .conftest import INSTANCES
from .strategies import grids

MAPS = INSTANCES / "maps"


def sweep(instance, **options):
    """The paper's pipeline (this file's subject), through the dispatcher."""
    return sweepopt.sweep(instance, "heuristic", **options)


def inst(name: str, radius: int = 1, **kw) -> Instance:
    return load_instance(MAPS / name, range=radius, **kw)


def assert_checked(plan, grid):
    """The plan carries the checker's report, is legal and conflict-free, and re-checks the same."""
    assert plan.kind == "sweep" and plan.method == "heuristic"
    assert plan.report is not None
    again = check(plan, grid).to_dict()
    for key in ("valid", "secure", "mission_time", "total_distance", "total_waiting", "conflicts", "swaps"):
        assert again[key] == plan.report[key], key
    assert plan.report["conflicts"] == 0 and plan.report["swaps"] == 0
    assert plan.report["valid"] == plan.report["secure"]


# -- known answers -----------------------------------------------------------------------------------

def test_straight_corridor_2r_plus_1_wide_is_swept_securely_by_one_robot():
    for radius in (1, 2):
        side = 2 * radius + 1
        obs = np.ones((16, side + 2), bool)
        obs[1:-1, 1:-1] = False
        i = Instance(grid=GridMap(obs), sensor=Sensor(radius))
        plan = sweep(i)
        assert plan.n_robots == 1
        assert plan.report["valid"] and plan.report["secure"]
        assert plan.report["recontaminations"] == 0
        assert plan.report["mission_time"] == 13  # straight down the 14 free rows
        assert_checked(plan, i.grid)


def test_corridor_2r_plus_2_wide_needs_two_robots_and_they_suffice():
    i = inst("sweep-corridor-4.txt")
    with pytest.raises(TooFewRobotsError, match=r"row 1 has 1 zone needing 2 = 2 robots; the heuristic needs that many: use --robots 2 or more, or --method milp"):
        sweep(i, robots=1)
    plan = sweep(i)
    assert plan.n_robots == 2 and plan.report["valid"]


def test_t_junction_ends_secure_with_the_default_team():
    i = inst("sweep-tee.txt")
    plan = sweep(i)
    assert plan.n_robots == plan.meta["min_robots"] == 5
    assert plan.report["valid"], plan.report["violations"][:3]
    assert_checked(plan, i.grid)


def test_room_with_two_doors_ends_secure_with_the_default_team():
    i = inst("sweep-room-two-doors.txt")
    plan = sweep(i)
    assert plan.n_robots == plan.meta["min_robots"] == 5
    assert plan.report["valid"], plan.report["violations"][:3]
    assert_checked(plan, i.grid)


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_every_direction_is_secure_on_the_room(direction):
    i = inst("sweep-room-two-doors.txt")
    plan = sweep(i, direction=direction)
    assert plan.meta["direction"] == direction == plan.report["direction"]
    assert plan.n_robots == sweepopt.min_robots(i.grid, i.sensor, direction).count
    assert plan.report["valid"], plan.report["violations"][:3]
    assert_checked(plan, i.grid)
    # starts on the first line the sweep meets
    first = {"top-to-bottom": 1, "bottom-to-top": 12, "left-to-right": 1, "right-to-left": 13}[direction]
    axis = 0 if direction in ("top-to-bottom", "bottom-to-top") else 1
    assert {int(p[0, axis]) for p in plan.paths} == {first}


def test_plan_records_sync_lines_rounds_and_timings():
    i = inst("sweep-tee.txt")
    plan = sweep(i)
    kinds = {s["kind"] for s in plan.sync}
    assert "sync" in kinds
    for s in plan.sync:
        assert set(s) >= {"kind", "line", "cells"}
        for r, c in s["cells"]:
            assert i.grid.is_free((r, c))
    assert isinstance(plan.meta["rounds"], list)
    assert set(plan.meta["timings"]) >= {"setup", "plan", "check", "total"}
    assert plan.meta["min_robots"] == 5


def test_a_pocket_no_robot_can_reach_or_see_is_sealed_not_insecure():
    # a pocket no robot can reach nor see stays contaminated, and no plan could clear it: the checker
    # counts it as sealed, and the sweep of the rest is secure
    g = GridMap(np.array([[ch == "#" for ch in row] for row in [
        "..........#.",
        "..........#.",
        "..........##",
        "............",
        "............",
    ]], bool))
    i = Instance(grid=g, sensor=Sensor(1), max_rounds=2)
    plan = sweep(i)
    assert plan.report["secure"] is True and plan.report["sealed_cells"] == 2
    assert plan.report["contaminated_end"] == 0
    assert plan.meta["unreachable_cells"] == 2
    assert len(plan.meta["rounds"]) <= 2
    assert_checked(plan, g)


def test_given_starts_and_goals_are_used():
    i = inst("sweep-corridor-3.txt")
    i = replace(i, starts=((1, 1),), goals=((14, 3),), robots=1)
    plan = sweep(i)
    assert plan.cells(0)[0] == (1, 1) and plan.cells(0)[-1] == (14, 3)
    assert plan.report["valid"]


def test_more_robots_than_the_bound_still_secure():
    i = inst("sweep-room-two-doors.txt")
    plan = sweep(i, robots=7)
    assert plan.n_robots == 7 and plan.report["valid"]
    assert_checked(plan, i.grid)


# -- errors ----------------------------------------------------------------------------------------

def test_range_zero_is_infeasible_with_a_reason():
    with pytest.raises(InfeasibleError, match=r"R = 0 a robot blocks only the cell it stands on.*R >= 1"):
        sweep(inst("sweep-corridor-3.txt", radius=0))


def test_too_few_robots_names_the_line():
    with pytest.raises(TooFewRobotsError, match=r"row 1 has 1 zone needing 5 = 5 robots"):
        sweep(inst("sweep-tee.txt"), robots=4)
    with pytest.raises(TooFewRobotsError, match=r"column 7 has 1 zone needing 5 = 5 robots"):
        sweep(inst("sweep-tee.txt"), robots=1, direction="left-to-right")


def test_unknown_direction():
    with pytest.raises(UnknownOptionError, match="valid: top-to-bottom, bottom-to-top"):
        sweep(inst("sweep-corridor-3.txt"), direction="diagonal")


def test_bad_arguments():
    i = inst("sweep-corridor-3.txt")
    with pytest.raises(InstanceError, match="robots"):
        sweep(i, robots=0)
    with pytest.raises(InstanceError, match="max_rounds"):
        sweep(i, max_rounds=-1)
    with pytest.raises(InstanceError, match="spacing"):
        sweep(i, spacing=0)
    with pytest.raises(InstanceError, match="Instance"):
        sweep(i.grid)
    with pytest.raises(InstanceError, match="starts"):
        sweep(replace(i, starts=((1, 1),), robots=1), robots=2)


# -- plan files and properties ------------------------------------------------------------------------

def test_write_then_read_of_a_sweep_plan_is_the_identity(tmp_path):
    i = inst("sweep-room-two-doors.txt")
    plan = sweep(i)
    path = tmp_path / "s.json"
    write_plan(plan, path)
    back = read_plan(path)
    assert back == plan
    assert back.sync == plan.sync and back.meta["rounds"] == plan.meta["rounds"]
    assert check(back, i.grid).valid == plan.report["valid"]


@settings(max_examples=12)
@given(grids(min_side=4, max_side=10, max_density=0.25), st.integers(1, 2), st.sampled_from(DIRECTIONS))
def test_every_returned_sweep_plan_is_checked_and_conflict_free(grid, radius, direction):
    i = Instance(grid=grid, sensor=Sensor(radius), max_rounds=3)
    try:
        plan = sweep(i, direction=direction)
    except NoPathError:
        assume(False)
    assert_checked(plan, grid)
    if plan.report["valid"]:
        assert plan.report["contaminated_end"] == 0


def test_repair_rounds_turn_an_insecure_first_plan_secure(maps_dir):
    i = load_instance(maps_dir / "random-32-32-10.map", range=4)
    first = sweep(i, max_rounds=0)
    assert first.report["valid"] is False and first.meta["rounds"] == []
    assert first.meta["stopped"] == "rounds"
    plan = sweep(i, max_rounds=20)
    assert plan.report["valid"], plan.meta["rounds"]
    assert plan.meta["stopped"] == "secure"
    rounds = plan.meta["rounds"]
    assert rounds and [r["round"] for r in rounds] == list(range(1, len(rounds) + 1))
    assert rounds[-1]["secure"] is True and all(r["secure"] is False for r in rounds[:-1])
    assert all(r["kind"] in ("line", "handover", "stage", "partial") for r in rounds)
    # handovers pin their routes with waypoints, which the plan lists
    assert any(s["kind"] == "waypoint" for s in plan.sync)
    assert_checked(plan, i.grid)


def test_time_limit_stops_the_repair_loop_honestly(maps_dir):
    i = load_instance(maps_dir / "random-32-32-10.map", range=4)
    plan = sweep(i, time_limit=1e-6)
    assert plan.meta["stopped"] == "time" and plan.meta["rounds"] == []
    assert plan.report["valid"] is False
    with pytest.raises(InstanceError, match="time_limit"):
        sweep(i, time_limit=0)
    with pytest.raises(UnknownOptionError, match="valid: zones, needs"):
        sweep(i, lines_at="everywhere")
