"""Complete coverage (variant "complete"): viewpoints for the cells no route senses, inserted into routes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import GridMap, Instance, Sensor
from sweepopt.check.moves import step_violations
from sweepopt.cli import main
from sweepopt.coverage.complete import choose_viewpoints, greedy_cover, missed_cells
from sweepopt.coverage.insertion import _travel_length
from sweepopt.coverage.retour import retour
from sweepopt.errors import InstanceError
from sweepopt.sensor import footprints

from .strategies import grids

# open ground above, a dead-end corridor (column 9) running down behind a wall
NOOK = [
    "............",
    "............",
    "............",
    "............",
    "............",
    "............",
    "#########.##",
    "#########.##",
    "#########.##",
    "#########.##",
]


def _grid(rows: list[str]) -> GridMap:
    return GridMap(np.array([[c == "#" for c in r] for r in rows]), name="hand-drawn")


def _nook(robots: int = 1, **kw) -> Instance:
    return Instance(grid=_grid(NOOK), sensor=Sensor(range=1), robots=robots, **kw)


def test_nook_behind_a_wall_gets_the_one_viewpoint_that_sees_it_and_the_route_walks_there():
    inst = _nook()
    improved = sweepopt.cover(inst, variant="improved")
    # the tour runs along row 5 above the corridor and senses (6, 9) only
    assert improved.report["uncovered"] == [[7, 9], [8, 9], [9, 9]]
    plan = sweepopt.cover(inst, variant="complete")
    c = plan.meta["complete"]
    # (8, 9) is the only cell whose 3 x 3 footprint holds (7, 9) and (9, 9): one viewpoint, that one
    assert c["missed"] == 3 and c["viewpoints"] == [[8, 9]] and c["robot_of_viewpoint"] == [0]
    assert c["set_cover"]["status"] == "optimal" and round(c["set_cover"]["objective"]) == 1
    # the detour leaves the tour at (5, 9) and walks down to (8, 9) and back; the patrol cycle keeps it
    cyc = plan.meta["patrol"]["cycles"][0]
    i = cyc.index([5, 9])
    assert cyc[i:i + 9] == [[5, 9], [6, 9], [7, 9], [8, 9], [7, 9], [6, 9], [5, 9], [5, 8], [5, 7]]
    assert len(cyc) == len(improved.meta["patrol"]["cycles"][0]) + 6
    # but the robot need not walk the cycle's way back up: it starts in the nook and walks the tour on,
    # leaving out the corridor below the tour's top row (its cells are sensed from (1, 9) and (1, 10))
    path = plan.paths[0].tolist()
    assert path[:5] == [[8, 9], [7, 9], [6, 9], [5, 9], [5, 8]] and path[-1] == [4, 10]
    assert c["retour"][0]["open_parts"]
    assert plan.report.valid and plan.report["complete"] and plan.report["complete_visible"]
    assert plan.report["makespan"] == improved.report["makespan"] + 2 == c["makespan_after"] == 27
    assert plan.meta["variant"] == "complete"
    _assert_paths_follow_their_patrol(plan)


def test_nook_with_a_shared_tour_the_detour_is_shared_out_by_cutting_the_longer_tour_again():
    inst = _nook(robots=2)
    improved = sweepopt.cover(inst, variant="improved")
    plan = sweepopt.cover(inst, variant="complete")
    assert plan.meta["complete"]["viewpoints"] == [[8, 9]]
    assert plan.report["complete"] and plan.report.valid
    # 6 more cells on a tour of 26, cut in two parts that leave out what the other part senses: one
    # robot starts in the nook, and the makespan is the improved one's (equal cuts gave each part 3 more)
    assert plan.report["makespan"] == improved.report["makespan"] == 12
    assert [8, 9] in [p[0].tolist() for p in plan.paths]
    cyc = plan.meta["patrol"]["cycles"][0]
    assert len(cyc) == len(improved.meta["patrol"]["cycles"][0]) + 6 and [8, 9] in cyc
    assert plan.report["worst_revisit"] is not None
    _assert_paths_follow_their_patrol(plan)


def test_retour_of_an_open_strip_finds_the_shortest_covering_walk():
    # 3 x 7, no obstacle, R = 1: a walk must stand in column <= 1 (to see column 0) and in column >= 5
    # (to see column 6), so a closed walk has at least 2 x 4 = 8 moves; row 1 out and back has 8
    grid = GridMap(np.zeros((3, 7), bool))
    ring = [(0, c) for c in range(7)] + [(1, 6), (2, 6)] + [(2, c) for c in range(5, -1, -1)] + [(1, 0)]
    sensor = Sensor(range=1)
    walk, info = retour(grid, sensor, np.array(ring), np.flatnonzero(grid.free.ravel()), time_limit=2.0)
    assert info["moves_before"] == 16 and len(walk) == 8 == info["moves_after"]
    assert not step_violations(grid, (np.vstack([walk, walk[:1]]),))
    assert footprints(grid, sensor).mask(walk)[grid.free].all()
    # nothing shorter than the given cycle: None, and the figures say what was tried
    again, info = retour(grid, sensor, walk, np.flatnonzero(grid.free.ravel()), time_limit=1.0)
    assert again is None and info["moves_before"] == 8


# two rows of shelves: the improved tour's lanes run over the shelves' ends and miss the aisles
SHELVES = [
    "............",
    ".####.####..",
    "............",
    ".####.####..",
    "............",
    ".####.####..",
    "............",
    "............",
]


def test_shelves_the_retour_walks_the_aisles_and_beats_the_out_and_back_detours():
    inst = Instance(grid=_grid(SHELVES), sensor=Sensor(range=1), robots=2)
    improved = sweepopt.cover(inst, variant="improved")
    plan = sweepopt.cover(inst, variant="complete")
    c = plan.meta["complete"]
    inserted = min(r["makespan"] for r in c["covers"] if "makespan" in r)
    # measured: the insertion gives 36 steps (improved: 27); the re-tour's walk of 50 moves cut in two
    # gave 24, and two parts that leave out what the other part senses 20
    assert (improved.report["makespan"], inserted, plan.report["makespan"]) == (27, 36, 20)
    assert c["retour"][0]["moves_after"] == len(plan.meta["patrol"]["cycles"][0]) == 50
    assert c["retour"][0]["open_parts"] and sum(len(p) for p in plan.paths) < 50
    assert plan.report.valid and plan.report["complete"] and c["makespan_after"] == 20
    _assert_paths_follow_their_patrol(plan)
    for v, r in zip(c["viewpoints"], c["robot_of_viewpoint"]):
        assert v in plan.paths[r].tolist()


def test_a_region_no_robot_reaches_is_named_not_an_exception():
    rows = ["......#...", "......#...", "......#...", "......#..."]
    inst = Instance(grid=_grid(rows), sensor=Sensor(range=1), robots=1, starts=((0, 0),))
    plan = sweepopt.cover(inst, variant="complete", regions="largest")
    rep = plan.report
    behind = sorted([r, c] for r in range(4) for c in range(7, 10))
    assert sorted(rep["unseeable"]) == behind == sorted(plan.meta["complete"]["unseeable"])
    assert rep["coverage_visible"] == 1.0 and rep["complete_visible"] and not rep["complete"]
    assert rep["visible_cells"] == 24


@pytest.mark.parametrize("method", ["heuristic", "split-milp", "forest", "milp"])
def test_every_method_is_completed_and_its_patrol_stays_a_closed_walk(method):
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default")).replace(robots=6, time_limit=5.0)
    improved = sweepopt.cover(inst, method, variant="improved")
    assert not improved.report["complete"]
    plan = sweepopt.cover(inst, method, variant="complete")
    rep = plan.report
    assert rep.valid and rep["complete_visible"] and rep["coverage"] == 1.0
    grid = inst.grid
    for cyc in plan.meta["patrol"]["cycles"]:
        walk = np.asarray(cyc + cyc[:1])
        assert not step_violations(grid, (walk,))
    assert rep["worst_revisit"] is not None
    _assert_paths_follow_their_patrol(plan)
    # the viewpoints are on the routes of the robots said to visit them
    c = plan.meta["complete"]
    for v, r in zip(c["viewpoints"], c["robot_of_viewpoint"]):
        assert v in plan.paths[r].tolist()


def _assert_paths_follow_their_patrol(plan):
    """Each patrolling robot's path, after its travel, walks its cycle from its offset (the patrol the
    checker's revisit figures are for is the plan's own)."""
    patrol = plan.meta["patrol"]
    idle = set(plan.meta.get("idle_robots", ()))
    robots = [r for r in range(plan.n_robots) if r not in idle]
    assert len(robots) == len(patrol["robots"])
    for r, (ci, off) in zip(robots, patrol["robots"]):
        cyc = np.asarray(patrol["cycles"][ci])
        assert _travel_length(plan.paths[r], cyc, off) >= 0, f"robot {r} leaves its patrol cycle"


@pytest.mark.parametrize("method", ["heuristic", "forest"])
def test_with_start_cells_the_travel_is_kept_and_the_detour_goes_into_the_patrol(method):
    inst = _nook(robots=2, starts=((0, 0), (0, 11)), time_limit=3.0)
    plan = sweepopt.cover(inst, method, variant="complete")
    assert plan.report["complete"] and plan.report.valid
    assert [p[0].tolist() for p in plan.paths] == [[0, 0], [0, 11]]
    assert plan.meta["complete"]["viewpoints"] == [[8, 9]]
    assert any([8, 9] in c for c in plan.meta["patrol"]["cycles"])
    _assert_paths_follow_their_patrol(plan)


@pytest.mark.parametrize("prefer,seed", [("vertical", 0), ("horizontal", 3)])
def test_alternate_trees_and_edge_preferences_are_completed(prefer, seed):
    inst = _nook(robots=2)
    plan = sweepopt.cover(inst, variant="complete", prefer=prefer, seed=seed)
    assert plan.report["complete"] and plan.meta["prefer"] == prefer and plan.meta["seed"] == seed


@settings(max_examples=30, deadline=None, derandomize=True)
@given(grid=grids(min_side=4, max_side=14, max_density=0.35), robots=st.integers(1, 3),
       radius=st.integers(0, 2), method=st.sampled_from(["heuristic", "forest"]))
def test_complete_plans_sense_every_visible_free_cell(grid, robots, radius, method):
    robots = min(robots, grid.n_free)
    inst = Instance(grid=grid, sensor=Sensor(range=radius), robots=robots, time_limit=2.0)
    plan = sweepopt.cover(inst, method, variant="complete")
    rep = plan.report
    assert rep.valid
    # independent of the report: the union of footprints holds every free cell (one region, so all visible)
    sensed = footprints(grid, inst.sensor).mask(np.concatenate(plan.paths))
    assert sensed[grid.free].all()
    assert rep["complete"] and rep["unseeable"] == []
    if "patrol" in plan.meta:
        _assert_paths_follow_their_patrol(plan)


def test_greedy_and_milp_covers_cover_and_the_milp_is_no_larger():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"))
    plan = sweepopt.cover(inst, variant="improved")
    missed, _ = missed_cells(inst.grid, inst.sensor, plan.paths)
    vps, res, info = choose_viewpoints(inst.grid, inst.sensor, plan.paths, missed, time_limit=10, gap=0)
    assert res.status == "optimal" and len(vps) <= info["greedy"]
    sensed = footprints(inst.grid, inst.sensor).mask(np.column_stack(np.divmod(vps, inst.grid.width)))
    assert sensed.ravel()[missed].all()
    import scipy.sparse as sp

    A = sp.csr_matrix(np.array([[1, 1, 0], [0, 1, 1], [0, 0, 1]]))
    assert sorted(greedy_cover(A, np.ones(3)).tolist()) == [1, 2]


def test_unknown_viewpoint_objective_is_refused():
    with pytest.raises(InstanceError, match="unknown viewpoint objective 'most'; valid: fewest, nearest"):
        choose_viewpoints(_grid(NOOK), Sensor(1), [np.array([[0, 0]])], np.array([5]), time_limit=1, gap=0,
                          objective="most")


def test_best_with_complete_lists_every_candidate_and_keeps_the_shortest_complete_plan():
    inst = _nook(robots=2, time_limit=5.0)
    plan = sweepopt.cover(inst, "best", variant="complete")
    cands = plan.meta["candidates"]
    assert [c["method"] for c in cands] == ["heuristic", "split-milp", "milp"]
    assert all(c["complete"] and c["valid"] and c["viewpoints"] >= 1 for c in cands)
    assert plan.report["makespan"] == min(c["makespan"] for c in cands)
    assert plan.report["complete"]


def test_best_puts_complete_plans_before_shorter_incomplete_ones():
    from sweepopt.coverage.best import best_cover

    inst = _nook(robots=1, time_limit=5.0)
    plan = best_cover(inst.replace(variant="complete"), candidates=("heuristic",))
    assert plan.meta["candidates"][0]["complete"]
    short = sweepopt.cover(inst, variant="improved")
    assert plan.meta["candidates"][0]["makespan"] > short.report["makespan"]


def test_cli_complete_writes_plan_and_figure_and_names_what_was_added(tmp_path, capsys):
    out, fig = tmp_path / "p.json", tmp_path / "p.png"
    inst = tmp_path / "nook.toml"
    (tmp_path / "nook.txt").write_text("\n".join(NOOK) + "\n")
    inst.write_text('map = "nook.txt"\nrobots = 1\n[sensor]\nrange = 1\n')
    code = main(["cover", str(inst), "--variant", "complete", "--out", str(out), "--plot", str(fig)])
    text = capsys.readouterr().out
    assert code == 0 and out.exists() and fig.stat().st_size > 0
    assert "3 cells missed by the routes, 1 viewpoints added" in text and "makespan 25 -> 27" in text
    # the cycle of 32 cells (26 and the nook's 6) is walked only as far as the parts need
    assert "cycle 0 (32 cells); its robots walk 28 of them" in text
    plan = sweepopt.read_plan(out)
    assert plan.meta["complete"]["viewpoints"] == [[8, 9]] and plan.report["complete"]


def test_cli_unknown_variant_is_one_line_and_exit_code_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["cover", str(sweepopt.bundled_instance("open-4x4")), "--variant", "full"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'full'" in err and "complete" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(InstanceError, match="unknown variant 'full'; valid: basic, improved, complete"):
        sweepopt.cover(_nook(), variant="full")


def test_figure_marks_the_added_viewpoints():
    import matplotlib

    matplotlib.use("Agg")
    from sweepopt.plotting import plot_coverage

    plan = sweepopt.cover(_nook(), variant="complete")
    ax = plot_coverage(plan, _grid(NOOK))
    marks = [c for c in ax.collections if c.get_label().endswith("viewpoints added")]
    assert len(marks) == 1 and marks[0].get_offsets().tolist() == [[9.0, 8.0]]  # (x = col, y = row)
    assert "1 viewpoints added" in ax.get_title()
    import matplotlib.pyplot as plt

    plt.close(ax.figure)


@pytest.mark.slow
@pytest.mark.parametrize("name, radius, limit", [("den312d", 2, 1.10), ("room-64-64-8", 2, 1.06),
                                                 ("Berlin_1_256", 1, 1.02)])
def test_real_maps_complete_within_30_s_and_close_to_the_improved_makespan(maps_dir, name, radius, limit):
    import time

    inst = sweepopt.load_instance(maps_dir / f"{name}.map", robots=20, range=radius)
    improved = sweepopt.cover(inst, variant="improved")
    t = time.perf_counter()
    plan = sweepopt.cover(inst, variant="complete")
    assert time.perf_counter() - t < 30
    assert plan.report.valid and plan.report["complete"]
    # measured: 42 / 71, 57 / 107 (re-toured: below the improved tour), 2281 / 2238 (too long to re-tour)
    assert plan.report["makespan"] <= limit * improved.report["makespan"]


def test_two_regions_each_viewpoint_goes_to_the_robot_of_its_own_region():
    rows = [r + "#" + r[::-1] for r in NOOK]  # the nook map, a wall, its mirror image
    inst = Instance(grid=_grid(rows), sensor=Sensor(range=1), robots=2)
    plan = sweepopt.cover(inst, variant="complete")
    c = plan.meta["complete"]
    assert sorted(c["viewpoints"]) == [[8, 9], [8, 15]]
    for v, r in zip(c["viewpoints"], c["robot_of_viewpoint"]):
        side = plan.paths[r][:, 1]
        assert (side < 12).all() == (v[1] < 12) and (side > 12).all() == (v[1] > 12)
    assert plan.report.valid and plan.report["complete"]
