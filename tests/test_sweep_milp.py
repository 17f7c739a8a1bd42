"""The sweep's solver method and the dispatcher: secure plans on hand-drawn maps, the registry, ``best``,
the certified team, and property tests against an independent contamination simulation."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Plan, Sensor, check, load_instance, read_plan, write_plan
from sweepopt.errors import InfeasibleError, InstanceError, SweepoptError, TooFewRobotsError, UnknownOptionError
from sweepopt.sensor import footprints
from sweepopt.sweep import METHODS, certify_team, row_scan_direction

from .conftest import INSTANCES
from .sweep_maps import DEAD_END, POCKET

MAPS = INSTANCES / "maps"



def inst(name: str, radius: int = 1) -> Instance:
    return load_instance(MAPS / name, range=radius)


def inst_of(rows: list[str], radius: int = 1) -> Instance:
    return Instance(grid=GridMap(np.array([[c == "#" for c in r] for r in rows])), sensor=Sensor(radius))


# -- an independent judge: footprints by hand (occlusion off) and the spread rule by breadth-first search

def sensed_by_hand(grid: GridMap, sensor: Sensor, cells: np.ndarray) -> np.ndarray:
    if sensor.occlusion:  # visibility is the sensor module's (tested on its own); the spread below is not
        return footprints(grid, sensor).mask(cells)
    out = np.zeros(grid.shape, dtype=bool)
    r = sensor.range
    for a, b in cells:
        for i in range(max(0, a - r), min(grid.height, a + r + 1)):
            for j in range(max(0, b - r), min(grid.width, b + r + 1)):
                if sensor.shape == "square" or (i - a) ** 2 + (j - b) ** 2 <= r * r:
                    out[i, j] = True
    return out & grid.free


def contamination_by_hand(grid: GridMap, sensor: Sensor, positions: np.ndarray) -> list[set]:
    """``C_t`` for every step, by DESIGN.md's rule, with a plain BFS per step."""
    free = grid.free
    seen = [sensed_by_hand(grid, sensor, positions[t]) for t in range(len(positions))]
    c = {(int(i), int(j)) for i, j in zip(*np.nonzero(free & ~seen[0]))}
    out = [c]
    for t in range(len(positions) - 1):
        open_ = free & ~(seen[t] & seen[t + 1])
        reach, todo = set(c), deque(c)
        while todo:
            i, j = todo.popleft()
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                q = (i + di, j + dj)
                if 0 <= q[0] < grid.height and 0 <= q[1] < grid.width and open_[q] and q not in reach:
                    reach.add(q)
                    todo.append(q)
        c = {q for q in reach if not seen[t + 1][q]}
        out.append(c)
    return out


def hold_back(plan: Plan, robot: int, step: int, wait: int) -> Plan:
    """``robot`` stays on its cell of ``step`` for ``wait`` more steps, the rest of its path shifted."""
    paths = list(plan.paths)
    p = paths[robot]
    paths[robot] = np.vstack([p[: step + 1], np.repeat(p[step: step + 1], wait, axis=0), p[step + 1:]])
    return Plan("sweep", tuple(paths), plan.sensor, plan.map_shape, plan.map_source, method=plan.method,
                meta={"direction": plan.meta["direction"]})


def assert_secure_by_both(plan: Plan, grid: GridMap) -> None:
    assert plan.report["valid"] and plan.report["secure"]
    again = check(plan, grid)
    assert again["secure"] and again["conflicts"] == 0 and again["swaps"] == 0
    assert contamination_by_hand(grid, plan.sensor, plan.positions())[-1] == set()


# -- known answers ----------------------------------------------------------------------------------

@pytest.mark.parametrize("name, radius, robots, mission_time", [
    # 14 rows: the robots step down a line a step and stop once the last row is in view (R rows ahead)
    ("sweep-corridor-3.txt", 1, 1, 12),
    ("sweep-corridor-4.txt", 1, 2, 12),
    ("sweep-corridor-4.txt", 2, 1, 11),
    ("sweep-tee.txt", 1, 5, None),
    ("sweep-tee.txt", 2, 3, None),
    ("sweep-room-two-doors.txt", 1, 5, None),
    ("sweep-room-two-doors.txt", 2, 3, None),
])
def test_milp_sweeps_the_hand_drawn_maps_securely_with_the_bound(name, radius, robots, mission_time):
    i = inst(name, radius)
    plan = sweepopt.sweep(i, method="milp")
    assert plan.method == "milp" and plan.n_robots == robots
    assert plan.meta["bounds"]["assignment"] == robots == plan.meta["bounds"]["row_scan"]
    assert_secure_by_both(plan, i.grid)
    assert plan.meta["stopped"] == "secure" and plan.meta["executor"]["forced"] == 0
    assert plan.meta["assignment"]["status"] == "optimal"
    if mission_time is not None:  # a straight corridor: one line a step, no waiting
        assert plan.report["mission_time"] == mission_time and plan.report["total_waiting"] == 0


def test_milp_is_the_default_method():
    plan = sweepopt.sweep(inst("sweep-corridor-3.txt"))
    assert plan.method == "milp"
    assert sweepopt.sweep is sweepopt.sweep.__globals__["sweep"]  # the package's name is the dispatcher


@pytest.mark.parametrize("rows, robots", [(DEAD_END, 2), (POCKET, 3)])
def test_milp_dead_end_and_pocket(rows, robots):
    i = inst_of(rows)
    plan = sweepopt.sweep(i, "milp")
    assert plan.n_robots == robots
    assert_secure_by_both(plan, i.grid)


def test_dead_end_robot_walks_back_behind_the_line(monkeypatch):
    from sweepopt.sweep import solver

    def dead_end_robot(plan):
        left = [k for k, p in enumerate(plan.paths) if any(r == 3 and c <= 2 for r, c in p.tolist())]
        assert len(left) == 1
        return plan.paths[left[0]]

    # with every robot on a zone linked to the others, the robot that takes the dead end (column <= 2 at
    # frame line 3) walks back and stands in the widened corridor with the other before the line goes on
    monkeypatch.setattr(solver, "COVER_LINKS", False)
    plan = sweepopt.sweep(inst_of(DEAD_END), "milp")
    path = dead_end_robot(plan)
    assert path[-1][0] >= 5 and path[-1][1] >= 4
    assert plan.meta["assignment"]["transfers"] == 1
    assert (plan.report["secure"], plan.report["mission_time"]) == (True, 15)
    assert plan.meta["compaction"]["mission_before"] == 17  # the executor's; compaction pulls moves earlier
    # with the spares unlinked the other robot does not wait for it: one robot at R = 1 sees the
    # two-row corridor's height, and the map is clear at step 9 while the first is still on its way
    # back (out of the dead end, towards the corridor)
    monkeypatch.setattr(solver, "COVER_LINKS", True)
    plan = sweepopt.sweep(inst_of(DEAD_END), "milp")
    path = dead_end_robot(plan)
    assert (plan.report["secure"], plan.report["mission_time"], plan.meta["links"]) == (True, 9, "cover")
    assert path[-1][1] >= 3 and path[-1][0] < 3
    assert plan.meta["assignment"]["transfers"] == 1


@pytest.mark.parametrize("direction", ["top-to-bottom", "bottom-to-top", "left-to-right", "right-to-left"])
def test_milp_every_direction_on_the_room(direction):
    i = inst("sweep-room-two-doors.txt")
    plan = sweepopt.sweep(i, "milp", direction=direction)
    assert plan.meta["direction"] == direction
    assert_secure_by_both(plan, i.grid)


def test_a_milp_plan_survives_its_file(tmp_path):
    i = inst("sweep-tee.txt")
    plan = sweepopt.sweep(i)
    write_plan(plan, tmp_path / "s.json")
    back = read_plan(tmp_path / "s.json")
    assert back.method == "milp" and back.report["secure"] is True
    assert [p.tolist() for p in back.paths] == [p.tolist() for p in plan.paths]
    assert check(back, i.grid)["mission_time"] == plan.report["mission_time"]


# -- errors -----------------------------------------------------------------------------------------

def test_too_few_robots_names_the_line_for_both_methods():
    i = inst("sweep-tee.txt")
    with pytest.raises(TooFewRobotsError, match=r"at row 1 .*needing 5 robots; use 5 or more"):
        sweepopt.sweep(i, "milp", robots=4)
    with pytest.raises(TooFewRobotsError, match=r"row 1 has 1 zone needing 5"):
        sweepopt.sweep(i, "heuristic", robots=4)
    with pytest.raises(TooFewRobotsError, match=r"at column \d+"):
        sweepopt.sweep(i, "milp", robots=1, direction="left-to-right")


def test_dispatcher_errors():
    i = inst("sweep-corridor-3.txt")
    with pytest.raises(UnknownOptionError, match=r"unknown sweep method 'fast'; valid: best, heuristic, milp"):
        sweepopt.sweep(i, "fast")
    with pytest.raises(UnknownOptionError, match=r"unknown direction 'up'; valid: top-to-bottom.*, best"):
        sweepopt.sweep(i, direction="up")
    with pytest.raises(UnknownOptionError, match=r"sweep method 'milp' has no option\(s\) max_rounds"):
        sweepopt.sweep(i, "milp", max_rounds=3)
    with pytest.raises(InstanceError, match="robots must be a whole number >= 1"):
        sweepopt.sweep(i, robots=0)
    with pytest.raises(InstanceError, match="time_limit must be > 0"):
        sweepopt.sweep(i, time_limit=0)
    with pytest.raises(InfeasibleError, match="R = 0"):
        sweepopt.sweep(inst("sweep-corridor-3.txt", radius=0))
    with pytest.raises(InstanceError, match="needs an Instance"):
        sweepopt.sweep(i.grid)
    assert METHODS.keys() == ["best", "heuristic", "milp"]


# -- best and direction best ------------------------------------------------------------------------

def test_best_runs_both_and_keeps_the_checked_best():
    i = inst("sweep-room-two-doors.txt")
    plan = sweepopt.sweep(i, "best")
    cands = plan.meta["candidates"]
    assert [c["method"] for c in cands] == ["milp", "heuristic"]
    for c in cands:
        assert set(c) >= {"method", "secure", "robots", "mission_time", "total_distance", "total_waiting", "seconds"}
        assert c["secure"] is True and c["error"] is None
    win = min((c for c in cands if c["secure"]), key=lambda c: (c["mission_time"], c["robots"]))
    assert plan.meta["chosen"] == win["method"] and plan.method == f"best:{win['method']}"
    assert plan.report["mission_time"] == win["mission_time"]
    assert check(plan, i.grid)["secure"]


def test_best_lists_a_failing_candidate_and_keeps_the_other():
    # 4 robots: the heuristic's row scan says 5 are needed (too few); so does milp's assignment bound
    i = inst("sweep-tee.txt")
    with pytest.raises(TooFewRobotsError):
        sweepopt.sweep(i, "best", robots=4)
    plan = sweepopt.sweep(i, "best", robots=6)
    assert {c["method"] for c in plan.meta["candidates"]} == {"milp", "heuristic"}
    assert plan.n_robots == 6


def test_direction_best_for_every_method():
    i = inst("sweep-room-two-doors.txt")
    # left to right the room needs 4 robots (3 + 1 on column 1), top to bottom 5
    assert row_scan_direction(i) == "left-to-right"
    for method in ("milp", "heuristic", "best"):
        plan = sweepopt.sweep(i, method, direction="best")
        assert plan.meta["direction"] == "left-to-right" and plan.n_robots == 4, method
        assert plan.report["secure"], method
    assert sweepopt.sweep(i, "heuristic", direction="best").meta["direction_chosen_by"].startswith("row_scan")
    assert sweepopt.sweep(i, "milp", direction="best").meta["direction_chosen_by"] == "assignment"


def test_heuristic_plans_carry_both_bounds_under_the_milp_names():
    plan = sweepopt.sweep(inst("sweep-tee.txt"), "heuristic")
    assert plan.meta["bounds"]["row_scan"] == 5 and plan.meta["bounds"]["assignment"] == 5
    assert plan.meta["bounds"]["assignment_set_by"]["row"] == 1


# -- the certified team -----------------------------------------------------------------------------

def test_certify_team_finds_the_bound_on_the_room():
    c = certify_team(inst("sweep-room-two-doors.txt"), "top-to-bottom")
    assert (c.row_scan, c.assignment, c.start, c.robots, c.stopped) == (5, 5, 5, 5, "found")
    assert c.cap == 8 and len(c.tries) == 1 and c.tries[0]["secure"]
    assert c.plan is not None and check(c.plan, c.plan and inst("sweep-room-two-doors.txt").grid)["secure"]
    d = c.to_dict()
    assert "plan" not in d and d["robots"] == 5
    best = certify_team(inst("sweep-room-two-doors.txt"), "best")
    assert best.direction == "left-to-right" and best.robots == 4


def test_certify_team_reports_the_cap_and_time():
    i = inst("sweep-tee.txt")
    c = certify_team(i, max_robots=4, start=3)      # below what the model admits: every try refused
    assert c.robots is None and c.stopped == "cap"
    assert [t["stopped"] for t in c.tries] == ["too few", "too few"]
    with pytest.raises(InstanceError, match="time_limit"):
        certify_team(i, time_limit=-1)
    with pytest.raises(InstanceError, match="max_robots"):
        certify_team(i, max_robots=0)


# -- property tests on generated maps ---------------------------------------------------------------

@st.composite
def small_maps(draw):
    """A small boolean grid, drawn cell by cell, with one 4-connected free component kept."""
    from scipy import ndimage

    h = draw(st.integers(3, 10))
    w = draw(st.integers(3, 10))
    cells = draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))
    obs = np.array(cells, dtype=bool).reshape(h, w)
    obs &= np.array(draw(st.lists(st.booleans(), min_size=h * w, max_size=h * w))).reshape(h, w)  # ~25 % walls
    lab, n = ndimage.label(~obs)
    assume(n >= 1)
    sizes = ndimage.sum(np.ones_like(lab), lab, index=range(1, n + 1))
    obs = lab != 1 + int(np.argmax(sizes))
    return GridMap(obs)


@settings(max_examples=20, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                                  HealthCheck.filter_too_much])
@given(grid=small_maps(), radius=st.integers(1, 2), occlusion=st.booleans(), data=st.data())
def test_every_secure_milp_plan_is_secure_and_holding_a_robot_back_is_judged_right(grid, radius, occlusion, data):
    i = Instance(grid=grid, sensor=Sensor(radius, occlusion=occlusion))
    try:
        plan = sweepopt.sweep(i, "milp")
    except SweepoptError:
        assume(False)
    by_hand = contamination_by_hand(grid, i.sensor, plan.positions())
    assert plan.report["secure"] == (by_hand[-1] == set())
    assume(plan.report["secure"])
    assert_secure_by_both(plan, grid)
    # hold each robot back at a few steps in the middle of the sweep: the checker's verdict is the
    # independent one, nothing changes before the step where the plan was changed, and where the line
    # breaks the checker says so after that step, with the cells left contaminated
    assume(plan.horizon >= 2)
    wait = data.draw(st.integers(2, 8), label="wait")
    broke = 0
    for robot in range(plan.n_robots):
        for step in range(1, plan.horizon, max(1, plan.horizon // 3)):
            late = hold_back(plan, robot, step, wait)
            rep = check(late, grid)
            late_hand = contamination_by_hand(grid, i.sensor, late.positions())
            assert late_hand[: step + 1] == by_hand[: step + 1]
            assert rep["secure"] == (late_hand[-1] == set())
            assert {tuple(c) for c in rep["contaminated_cells"]} == late_hand[-1]
            if not rep["secure"]:
                broke += 1
                assert rep["contaminated_end"] > 0
                if plan.report["breaches"] == 0 and rep["first_recontamination"] is not None:
                    first = rep["first_recontamination"]
                    assert first["step"] > step and first["cells"]
    event("holding a robot back broke the line" if broke else "the line held whoever was held back")


@pytest.mark.parametrize("name", ["sweep-corridor-4.txt", "sweep-room-two-doors.txt"])
def test_holding_a_robot_back_breaks_the_line_after_the_change_where_the_checker_says(name):
    """Robots side by side: one held back for six steps while its neighbours go on opens a gap.  At
    every robot and step, the checker agrees with the independent simulation, and wherever the line
    breaks, the first breach comes after the change and cells are left contaminated."""
    i = inst(name)
    plan = sweepopt.sweep(i, "milp")
    assert plan.report["secure"] and plan.report["breaches"] == 0
    broke = 0
    for robot in range(plan.n_robots):
        for step in range(1, plan.horizon, 2):
            late = hold_back(plan, robot, step, wait=6)
            rep = check(late, i.grid)
            hand = contamination_by_hand(i.grid, i.sensor, late.positions())
            assert rep["secure"] == (hand[-1] == set())
            if not rep["secure"]:
                broke += 1
                first = rep["first_recontamination"]
                assert first is not None and first["step"] > step and first["cells"]
                assert {tuple(c) for c in rep["contaminated_cells"]} == hand[-1] != set()
    assert broke > 0


def test_heuristic_direction_best_plans_every_direction_of_the_least_count_and_keeps_the_best():
    # an open 6 x 6 room: every direction needs the same team, so all four are planned and compared
    i = Instance(grid=GridMap(np.zeros((6, 6), bool)), sensor=Sensor(1))
    plan = sweepopt.sweep(i, "heuristic", direction="best")
    tried = plan.meta["directions_tried"]
    assert [t["direction"] for t in tried] == ["top-to-bottom", "bottom-to-top", "left-to-right", "right-to-left"]
    assert plan.meta["direction_chosen_by"] == "row_scan, then the checker"
    best = min((not t["secure"], t["robots"], t["mission_time"]) for t in tried)
    assert (not plan.report["secure"], plan.n_robots, plan.report["mission_time"]) == best
    assert plan.meta["direction"] == next(t["direction"] for t in tried
                                          if (not t["secure"], t["robots"], t["mission_time"]) == best)


@pytest.mark.parametrize("method", ["milp", "heuristic", "best"])
def test_more_robots_than_free_cells_is_refused_by_every_method(method):
    i = Instance(grid=GridMap(np.zeros((3, 3), bool)), sensor=Sensor(1))
    with pytest.raises(InstanceError, match="robots: 10 robots for 9 free cells"):
        sweepopt.sweep(i, method, robots=10)


def test_a_team_the_plan_cannot_use_whole_is_reported():
    # two regions; the sweep covers the larger (21 cells), the other is sealed: 26 robots cannot all be placed
    rows = ["......", "......", ".....#", "....#.", "####..", "####.."]
    plan = sweepopt.sweep(inst_of(rows), "milp", robots=26)
    assert plan.report["secure"] and plan.n_robots < 26 and plan.meta["robots_asked"] == 26
    assert "robots_asked" not in sweepopt.sweep(inst_of(rows), "milp", robots=3).meta
