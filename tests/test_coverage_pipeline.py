"""The coverage pipeline end to end: known answers, properties of every plan, regions, seeds and errors."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sweepopt
from sweepopt import (GridMap, Instance, InstanceError, Sensor, TooFewRobotsError, UnknownOptionError, check,
                      cover, read_plan, write_plan)
from sweepopt.coverage import METHODS

from .strategies import grids


def open_instance(h: int, w: int, **kw) -> Instance:
    return Instance(grid=GridMap(np.zeros((h, w), bool)), **kw)


def assert_legal(grid: GridMap, plan) -> None:
    """An independent replay: every position free, every step a 4-move or a wait."""
    for p in plan.paths:
        assert all(grid.is_free((int(r), int(c))) for r, c in p)
        if len(p) > 1:
            assert (np.abs(np.diff(p, axis=0)).sum(axis=1) <= 1).all()


def trees_of(plan) -> list[frozenset]:
    return [frozenset(frozenset(map(tuple, e)) for e in edges) for edges in plan.meta["trees"]]


# -- known answers ---------------------------------------------------------------------------------
def test_open_4x4_one_robot_covers_everything_in_15_steps():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"))
    plan = cover(inst)
    r = plan.report
    assert r["valid"] is True and r["coverage"] == 1.0 and r["makespan"] == 15
    assert r["uncovered"] == [] and r["subcells"] == 16 and r["robots"] == 1
    assert r["worst_revisit"] == 16  # patrolling the 16-cycle, each cell comes back every 16 steps
    assert len(plan.paths) == 1 and len({tuple(c) for c in plan.paths[0]}) == 16
    assert plan.kind == "coverage" and plan.method == "heuristic"
    assert set(plan.meta["timings"]) == {"decompose", "tree", "tour", "split", "check"}
    cycle = plan.meta["patrol"]["cycles"][0]
    assert len(cycle) == 16 and plan.meta["patrol"]["robots"] == [[0, 0]]
    assert len(plan.meta["trees"]) == 1 and len(plan.meta["trees"][0]) == 3


def test_open_4x4_four_robots_split_the_tour_evenly():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"), robots=4)
    plan = cover(inst, prefer="horizontal")
    assert plan.report["coverage"] == 1.0 and plan.report["makespan"] == 3
    assert [len(p) for p in plan.paths] == [4, 4, 4, 4]
    assert plan.report["conflicts"] == 0
    offsets = sorted(o for _, o in plan.meta["patrol"]["robots"])
    assert offsets == [0, 4, 8, 12]
    assert plan.report["worst_revisit"] == 4


def test_open_8x8_at_range_1_covers_from_sub_cell_centres():
    plan = cover(open_instance(12, 12, sensor=Sensor(1), robots=2, variant="basic"))
    assert plan.report["coverage"] == 1.0
    # 16 sub-cells of side 3, 3 moves apart: a 48-move tour cut in two halves of 24 cells
    assert plan.report["makespan"] == 23 and plan.report["subcells"] == 16


def test_default_instance_is_valid_and_almost_complete():
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"))
    plan = cover(inst)
    assert plan.report["valid"] and plan.n_robots == 20
    assert plan.report["coverage"] > 0.95
    assert plan.report["makespan"] >= plan.report["lower_bound"]


def test_given_starts_are_where_robots_begin():
    inst = open_instance(8, 8, robots=3, starts=((7, 7), (0, 5), (4, 4)))
    plan = cover(inst)
    assert [tuple(p[0]) for p in plan.paths] == [(7, 7), (0, 5), (4, 4)]
    assert plan.report["coverage"] == 1.0 and plan.report["valid"]


def test_disconnected_map_shares_robots_per_region():
    obs = np.zeros((4, 13), bool)
    obs[:, 8] = True  # left region 4 x 8 (tour of 32), right region 4 x 4 (tour of 16)
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=3)
    plan = cover(inst)
    assert plan.report["coverage"] == 1.0 and plan.report["valid"]
    assert plan.meta["regions"] == [{"moves": 32, "robots": 2}, {"moves": 16, "robots": 1}]
    left = [p for p in plan.paths if p[0][1] < 8]
    assert len(left) == 2
    for p in plan.paths:  # nobody crosses the wall
        assert len({c < 8 for c in p[:, 1]}) == 1


def test_robots_with_starts_cover_the_region_they_start_in():
    obs = np.zeros((4, 13), bool)
    obs[:, 8] = True
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=3, starts=((3, 12), (0, 0), (3, 7)))
    plan = cover(inst)
    assert plan.report["valid"] and plan.report["coverage"] == 1.0
    assert [tuple(p[0]) for p in plan.paths] == [(3, 12), (0, 0), (3, 7)]
    assert all(c > 8 for c in plan.paths[0][:, 1]) and all((plan.paths[i][:, 1] < 8).all() for i in (1, 2))
    assert [r["robots"] for r in plan.meta["regions"]] == [2, 1]


def test_too_few_robots_for_the_regions():
    obs = np.zeros((4, 13), bool)
    obs[:, 8] = True
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=1)
    with pytest.raises(TooFewRobotsError, match=r"2 separate regions .* --robots 2 or more, --regions largest to cover the 1 largest, or --regions 1 to put every robot in the largest \(66\.7 % of the tour cells\)"):
        cover(inst)
    plan = cover(inst, regions="largest")
    assert plan.report["valid"] and plan.report["coverage"] == pytest.approx(32 / 48)
    assert plan.meta["regions"][1]["robots"] == 0


def test_too_few_robots_starting_in_a_region():
    obs = np.zeros((4, 13), bool)
    obs[:, 8] = True
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=2, starts=((0, 0), (3, 3)))
    with pytest.raises(TooFewRobotsError, match="needs a robot that starts in it"):
        cover(inst)
    plan = cover(inst, regions="largest")
    assert plan.report["valid"] and plan.report["coverage"] == pytest.approx(32 / 48)
    assert [tuple(p[0]) for p in plan.paths] == [(0, 0), (3, 3)]


def test_more_robots_than_tour_cells():
    plan = cover(open_instance(4, 4, sensor=Sensor(0), robots=16))
    assert plan.report["valid"] and plan.report["coverage"] == 1.0 and plan.n_robots == 16
    assert "idle_robots" not in plan.meta
    # one robot per tour cell: all 16 patrol, each cell is revisited every step
    assert len(plan.meta["patrol"]["robots"]) == 16 and plan.report["worst_revisit"] == 1
    # more robots than free cells: said at once, not a plan with robots stacked on cells
    with pytest.raises(InstanceError, match="20 robots for 16 free cells"):
        cover(open_instance(4, 4, sensor=Sensor(0), robots=20))


def test_same_seed_same_plan_and_seeds_vary_trees():
    inst = open_instance(16, 16, sensor=Sensor(0), robots=3)
    a, b = cover(inst, seed=11), cover(inst, seed=11)
    assert [p.tolist() for p in a.paths] == [p.tolist() for p in b.paths]
    assert a.meta["trees"] == b.meta["trees"]
    trees = {trees_of(cover(inst, seed=s))[0] for s in range(6)}
    assert len(trees) > 1


def test_instance_seed_is_the_default_seed():
    inst = open_instance(16, 16, sensor=Sensor(0), robots=2, seed=4)
    assert trees_of(cover(inst)) == trees_of(cover(inst, seed=4))
    assert cover(inst).meta["seed"] == 4


def test_plan_from_cover_survives_write_then_read(tmp_path):
    inst = sweepopt.load_instance(sweepopt.bundled_instance("default"), robots=5)
    plan = cover(inst)
    f = tmp_path / "p.json"
    write_plan(plan, f)
    back = read_plan(f)
    assert back == plan
    assert check(back, inst.grid).to_dict() == plan.report
    assert check(back).to_dict() == plan.report  # the map named in the plan, loaded again


def test_progress_callback_reaches_the_total():
    calls = []
    cover(open_instance(8, 8, sensor=Sensor(0), robots=2), progress=lambda s, d, t: calls.append((s, d, t)))
    assert calls and calls[-1][1] == calls[-1][2]


def test_heuristic_is_registered():
    assert "heuristic" in METHODS


# -- properties ------------------------------------------------------------------------------------
@st.composite
def instances(draw):
    grid = draw(grids(max_side=16, max_density=0.35, connected=draw(st.booleans())))
    radius = draw(st.integers(0, 2))
    n = draw(st.integers(1, 6))
    free = np.argwhere(grid.free)
    starts = None
    if draw(st.booleans()) and len(free) >= n:
        idx = draw(st.lists(st.integers(0, len(free) - 1), min_size=n, max_size=n, unique=True))
        starts = tuple(tuple(map(int, free[i])) for i in idx)
    return Instance(grid=grid, sensor=Sensor(radius, draw(st.sampled_from(["square", "disc"]))), robots=n,
                    starts=starts, variant="improved", prefer=draw(st.sampled_from(["none", "horizontal", "vertical"])),
                    seed=draw(st.integers(0, 100)))


@settings(max_examples=120)
@given(instances())
def test_every_plan_passes_the_checker(tmp_path_factory, inst):
    plan = cover(inst, regions="largest")
    assert plan.report["valid"], plan.report["violations"][:3]
    f = tmp_path_factory.mktemp("plan") / "p.json"
    write_plan(plan, f)
    assert read_plan(f) == plan  # write-then-read is the identity
    assert plan.report == check(plan, inst.grid).to_dict()
    assert_legal(inst.grid, plan)
    assert plan.n_robots == inst.robots
    if inst.starts is not None:
        assert [tuple(p[0]) for p in plan.paths] == list(inst.starts)
    assert 0 < plan.report["coverage"] <= 1


@given(instances())
def test_all_regions_covers_every_region_or_says_too_few(inst):
    try:
        plan = cover(inst)
    except TooFewRobotsError as e:
        assert "--regions largest" in str(e)
        return
    assert plan.report["valid"]
    # every region has a robot: each free component meets some path's footprint
    from scipy import ndimage

    lab, n = ndimage.label(inst.grid.free)
    fp = sweepopt.footprints(inst.grid, inst.sensor)
    seen = fp.mask(np.concatenate(plan.paths))
    assert set(np.unique(lab[seen])) - {0} == set(range(1, n + 1))


@given(grids(max_side=16, max_density=0.4, connected=False), st.integers(0, 50), st.sampled_from(["none", "horizontal"]))
def test_improved_variant_at_range_0_visits_every_free_cell(grid, seed, prefer):
    # at R = 0 every free cell is a sub-cell centre on the tour: enough robots for every region cover all
    from scipy import ndimage

    n_regions = ndimage.label(grid.free)[1]
    plan = cover(Instance(grid=grid, sensor=Sensor(0), robots=n_regions + 1, seed=seed, prefer=prefer))
    assert plan.report["valid"] and plan.report["coverage"] == 1.0


@st.composite
def mega_cell_maps(draw):
    """Maps made of whole free mega-cells (2s x 2s blocks) whose mega-cell graph is connected."""
    radius = draw(st.integers(0, 2))
    s = 2 * radius + 1
    bh, bw = draw(st.integers(1, 4)), draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    blocks = rng.random((bh, bw)) < draw(st.floats(0.3, 1.0))
    blocks[rng.integers(bh), rng.integers(bw)] = True
    g = nx.grid_2d_graph(bh, bw).subgraph([tuple(b) for b in np.argwhere(blocks)])
    keep = max(nx.connected_components(g), key=len)
    obs = np.ones((bh * 2 * s + draw(st.integers(0, 2)), bw * 2 * s + draw(st.integers(0, 2))), bool)
    for i, j in keep:
        obs[i * 2 * s:(i + 1) * 2 * s, j * 2 * s:(j + 1) * 2 * s] = False
    n = draw(st.integers(1, 4))
    return Instance(grid=GridMap(obs), sensor=Sensor(radius), robots=n, variant="basic", seed=seed % 1000,
                    prefer=draw(st.sampled_from(["none", "horizontal", "vertical"])))


@settings(max_examples=120)
@given(mega_cell_maps())
def test_basic_variant_covers_maps_of_whole_mega_cells_completely(inst):
    plan = cover(inst)
    assert plan.report["valid"] and plan.report["coverage"] == 1.0 and plan.report["uncovered"] == []
    assert plan.report["complete"] is True
    # one closed tour through every sub-cell centre, s moves apart
    s = inst.sensor.side
    assert plan.meta["regions"][0]["moves"] == s * plan.report["subcells"]


# -- errors ----------------------------------------------------------------------------------------
def test_unknown_method_lists_the_valid_ones():
    with pytest.raises(UnknownOptionError, match=r"unknown coverage method 'magic'; valid: .*heuristic"):
        cover(open_instance(4, 4, robots=1), method="magic")


def test_unknown_option_of_a_method():
    with pytest.raises(UnknownOptionError, match=r"method 'heuristic' has no option\(s\) colour; valid: .*regions"):
        cover(open_instance(4, 4, robots=1), colour="red")


def test_unknown_regions_policy():
    with pytest.raises(InstanceError, match=r"unknown regions policy 'some'; valid: all, largest, or a whole number"):
        cover(open_instance(4, 4, robots=1), regions="some")


@pytest.mark.parametrize("bad", [0, -1, True, 1.5, "2"])
def test_region_count_must_be_a_whole_number_of_at_least_one(bad):
    with pytest.raises(InstanceError, match="unknown regions policy"):
        cover(open_instance(4, 4, robots=1), regions=bad)


def test_unknown_variant_and_preference_as_options():
    with pytest.raises(InstanceError, match="unknown variant"):
        cover(open_instance(4, 4, robots=1), variant="fancy")
    with pytest.raises(InstanceError, match="unknown prefer 'diagonal'"):
        cover(open_instance(4, 4, robots=1), prefer="diagonal")


def test_no_team_size():
    with pytest.raises(InstanceError, match="--robots N"):
        cover(open_instance(4, 4))


def test_basic_variant_with_no_whole_mega_cell():
    with pytest.raises(InstanceError, match=r"no mega-cell of side 6 fits .* --variant improved or a smaller --range"):
        cover(open_instance(5, 5, sensor=Sensor(1), robots=1, variant="basic"))


# -- real maps (slow) ------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name, radius", [("den520d", 0), ("den520d", 2), ("maze-32-32-2", 1),
                                          ("room-64-64-8", 1), ("warehouse-10-20-10-2-1", 2), ("Berlin_1_256", 1)])
def test_real_maps_give_valid_plans(maps_dir, name, radius):
    inst = sweepopt.load_instance(maps_dir / f"{name}.map", robots=20, range=radius)
    plan = cover(inst, regions="largest")
    assert plan.report["valid"] and plan.report["coverage"] > 0.85  # warehouse at R = 2: 0.895
    assert plan.report["makespan"] >= plan.report["lower_bound"]
    assert plan.report == check(plan, inst.grid).to_dict()
