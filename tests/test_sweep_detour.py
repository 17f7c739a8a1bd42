"""Sure steps, solo detours, sealed cells and lookouts: the pieces that keep a line where it is narrow."""

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy import ndimage

import sweepopt
from sweepopt import GridMap, Sensor
from sweepopt.check import check
from sweepopt.check.contamination import sealed_cells
from sweepopt.plan import Plan
from sweepopt.sweep.detour import SoloWalk, line_holds, solo_detour
from sweepopt.sweep.executor import LineKeeper
from sweepopt.sweep.lookout import lookout_phases, lookouts

_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], bool)


def _keeper_with_cleared_top(grid: GridMap, sensor: Sensor, cells, k: int) -> LineKeeper:
    """A keeper whose contamination is every unseen component reaching row ``k`` or below; the unseen
    cells above (components wholly above row ``k``) are clear and guarded: a state a sweep can be in."""
    keeper = LineKeeper(grid, sensor, cells)
    h, w = grid.shape
    unseen = (grid.free.ravel() & ~keeper.seen).reshape(h, w)
    lab, _ = ndimage.label(unseen, structure=_CROSS)
    low = np.unique(lab[k:][lab[k:] > 0])
    cont = np.isin(lab, low) & unseen
    keeper.contaminated = cont.ravel()
    keeper.guard = (unseen & ~cont).ravel()
    return keeper


@settings(max_examples=80, derandomize=True, deadline=None)
@given(seed=st.integers(0, 10_000), density=st.floats(0.0, 0.3), radius=st.integers(1, 2),
       reach=st.integers(1, 6))
def test_a_sure_step_keeps_the_line_by_the_checker_rule(seed, density, radius, reach):
    rng = np.random.default_rng(seed)
    grid = GridMap(rng.random((12, 14)) < density)
    free_cells = np.argwhere(grid.free)
    if len(free_cells) < 4:
        return
    cells = [tuple(map(int, free_cells[i])) for i in rng.choice(len(free_cells), 3, replace=False)]
    keeper = _keeper_with_cleared_top(grid, Sensor(radius), cells, int(rng.integers(2, 10)))
    i = int(rng.integers(0, 3))
    walk = SoloWalk(keeper, i, reach)
    p = keeper.pos[i]
    assert walk.sure(p, p)  # waiting is always sure
    for q in ((p[0] + 1, p[1]), (p[0] - 1, p[1]), (p[0], p[1] + 1), (p[0], p[1] - 1)):
        if not (0 <= q[0] < 12 and 0 <= q[1] < 14) or not grid.free[q] or q in keeper.pos:
            continue
        if walk.sure(p, q):
            assert keeper.safe({i: q}) is not None, (p, q)


@settings(max_examples=40, derandomize=True, deadline=None)
@given(seed=st.integers(0, 10_000), density=st.floats(0.0, 0.3), radius=st.integers(1, 2))
def test_every_step_of_a_solo_detour_keeps_the_line(seed, density, radius):
    rng = np.random.default_rng(seed)
    grid = GridMap(rng.random((12, 14)) < density)
    free_cells = np.argwhere(grid.free)
    if len(free_cells) < 5:
        return
    pick = rng.choice(len(free_cells), 4, replace=False)
    cells = [tuple(map(int, free_cells[j])) for j in pick[:3]]
    goal = tuple(map(int, free_cells[pick[3]]))
    keeper = _keeper_with_cleared_top(grid, Sensor(radius), cells, int(rng.integers(2, 10)))
    way = solo_detour(keeper, 0, goal, lambda c: abs(c[0] - goal[0]) + abs(c[1] - goal[1]))
    if way is None:
        return
    assert way[0] == cells[0]
    assert abs(way[-1][0] - goal[0]) + abs(way[-1][1] - goal[1]) < abs(cells[0][0] - goal[0]) + abs(cells[0][1] - goal[1])
    for a, b in zip(way, way[1:]):
        assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1
        state = keeper.safe({0: b})
        assert state is not None, (a, b)
        keeper.apply({0: b}, state)


def test_a_robot_alone_at_a_gap_is_not_free_to_go():
    # a 1-wide corridor: the robot at its mouth is all that keeps the cleared top from the rest
    obstacles = np.ones((7, 3), bool)
    obstacles[:, 1] = False
    grid = GridMap(obstacles)
    keeper = _keeper_with_cleared_top(grid, Sensor(1), [(3, 1)], 4)
    assert keeper.guard.reshape(7, 3)[:2, 1].all()  # rows 0-1 are clear and unseen
    assert line_holds(keeper, set())
    assert not line_holds(keeper, {0})
    walk = SoloWalk(keeper, 0, 3)
    assert walk.sure((3, 1), (2, 1))  # towards the cleared part: rows 2-3 are seen at both ends
    # away from it the test is careful: row 2, seen now, is clear, but a way that left it unseen with
    # rows 3-4 open could have let contamination in, so the step is not sure, although the rule allows it
    assert not walk.sure((3, 1), (4, 1))
    assert keeper.safe({0: (4, 1)}) is not None
    assert not walk.sure((4, 1), (5, 1))


def _walled_room() -> tuple[GridMap, np.ndarray]:
    """A 6 x 9 map: an open room on the left, a 2 x 2 room walled off on the right."""
    obstacles = np.zeros((6, 9), bool)
    obstacles[:, 5] = True
    obstacles[:, 6:] = True
    obstacles[2:4, 7:9] = False
    return GridMap(obstacles), obstacles


def test_cells_no_robot_can_reach_or_see_are_sealed():
    grid, _ = _walled_room()
    sealed = sealed_cells(grid, Sensor(2), [(0, 0)])
    assert sealed.sum() == 4 and sealed[2:4, 7:9].all()
    # seen through the wall (no occlusion), the room is not sealed: it can be looked at
    assert not sealed_cells(grid, Sensor(4, occlusion=False), [(0, 0)]).any()


def test_a_sweep_of_the_reachable_room_is_secure_and_counts_the_sealed_cells():
    grid, _ = _walled_room()
    walk = [[r, 2] for r in range(6)]
    plan = Plan("sweep", (walk,), Sensor(2), grid.shape)
    report = check(plan, grid)
    assert report["secure"] and report["sealed_cells"] == 4 and report["contaminated_end"] == 0
    short = Plan("sweep", (walk[:3],), Sensor(2), grid.shape)  # stops half-way: the room is not clear
    assert not check(short, grid)["secure"]


def test_lookouts_see_a_pocket_behind_a_wall_once_and_the_sweep_then_is_secure():
    grid, _ = _walled_room()
    sensor = Sensor(4, occlusion=False)
    free = grid.free
    swept = free.copy()
    swept[:, 6:] = False
    look = lookouts(grid, sensor, swept)
    assert look.pockets == 1 and look.blind == 0 and len(look.cells) == 1
    r, c = look.cells[0]
    assert swept[r, c] and c == 4  # the only column within range 4 of the room's far cells
    assert lookout_phases(look.cells, [(0, 0)]) == [[(r, c)]]
    plan = sweepopt.sweep(sweepopt.Instance(grid=grid, sensor=sensor), "milp", robots=1, direction="left-to-right")
    assert plan.report["secure"] and plan.report["sealed_cells"] == 0
    assert plan.meta["lookouts"]["cells"] == 1


def test_lookout_phases_keep_one_target_per_robot():
    phases = lookout_phases([(0, 5), (1, 5), (2, 5)], [(0, 0), (0, 9)])
    assert [len(p) for p in phases] == [2, 2]
    assert all(len(set(p)) == 2 for p in phases)
    assert {c for p in phases for c in p} >= {(0, 5), (1, 5), (2, 5)}


def test_lookouts_with_nothing_off_the_swept_area():
    grid = GridMap(np.zeros((3, 3), bool))
    look = lookouts(grid, Sensor(1), grid.free.copy())
    assert look.cells == [] and look.blind == 0 and look.pockets == 0
