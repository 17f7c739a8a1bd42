"""Loaders of the published coverage benchmarks (.istc.json and .mcpp) and the MIP-MCPP unit."""

from __future__ import annotations

import json

import numpy as np
import pytest

import sweepopt
from sweepopt.errors import InstanceError
from sweepopt.instance import INSTANCE_LOADERS
from sweepopt.io.mcpp import mcpp_costs, mcpp_makespan, parse_istc, parse_mcpp_text
from sweepopt.plan import Plan

# n coarse vertices per instance, from REFERENCE.md
N_COARSE = {
    "floor_small-5x10-k4": 46, "maze_small-10x10-k6": 60, "maze_medium-20x20-k6": 244,
    "floor_medium-20x20-k12": 324, "floor_large-30x30-k4": 760, "maze_large-30x30-k8": 553,
    "terrain_small-10x10-k8": 80, "terrain_medium-20x20-k4": 400, "terrain_large_1-32x32-k4": 739,
    "terrain_large_2-32x32-k4": 824,
}


def test_loaders_are_registered():
    assert ".istc.json" in INSTANCE_LOADERS and ".mcpp" in INSTANCE_LOADERS


@pytest.mark.parametrize("name", sorted(N_COARSE))
def test_istc_fine_grid_matches_reference(mcpp_dir, name):
    path = mcpp_dir / "mip-mcpp" / "instances" / f"{name}.istc.json"
    inst = sweepopt.load_instance(path)
    doc = json.loads(path.read_text())
    n = N_COARSE[name]
    assert inst.grid.n_free == 4 * n
    assert inst.robots == len(doc["roots"]) == len(inst.starts)
    assert inst.sensor.range == 0
    assert inst.extra["unit"] == "mip-mcpp"
    for cell in inst.starts:
        assert inst.grid.is_free(cell)
    # every coarse block is a free, aligned 2x2 square of the fine grid (the R = 0 mega-cells)
    free = inst.grid.free
    blocks = free.reshape(free.shape[0] // 2, 2, free.shape[1] // 2, 2).sum(axis=(1, 3))
    assert set(np.unique(blocks)) <= {0, 4}
    assert int((blocks == 4).sum()) == n
    for v, (i, j) in inst.extra["coarse"]["blocks"].items():
        assert blocks[i, j] == 4
    weighted = name.startswith("terrain")
    assert inst.grid.weighted == weighted


def test_istc_orientation_and_weights(mcpp_dir):
    path = mcpp_dir / "mip-mcpp" / "instances" / "terrain_small-10x10-k8.istc.json"
    inst = sweepopt.load_instance(path)
    doc = json.loads(path.read_text())
    ymax = doc["bbox"][3]
    for node in doc["nodes"][:20]:
        x, y = node["pos"]
        r, c = 2 * (ymax - y), 2 * (x - doc["bbox"][0])  # y up -> row 0 on top
        assert inst.grid.weights[r:r + 2, c:c + 2].tolist() == [[node["terrain_weight"]] * 2] * 2
    # roots: ascii_y_up draws them as R, top line = highest y
    art = doc["ascii_y_up"]
    for (r, c) in inst.starts:
        assert art[r // 2][c // 2] == "R"


def test_robots_k_takes_the_first_k_roots(mcpp_dir):
    path = mcpp_dir / "mip-mcpp" / "instances" / "maze_small-10x10-k6.istc.json"
    full = sweepopt.load_instance(path)
    four = sweepopt.load_instance(path, robots=4)
    assert four.robots == 4 and four.starts == full.starts[:4]
    two = full.replace(robots=2)
    assert two.starts == full.starts[:2]


def test_mcpp_files_load(mcpp_dir):
    inst = sweepopt.load_instance(mcpp_dir / "ls-mcpp" / "instances" / "floor_small.mcpp")
    assert inst.grid.shape == (20, 10) and inst.grid.n_free == 184
    assert inst.starts == ((19, 9), (19, 7), (19, 5), (19, 3))  # [x, y] -> (row, col)
    assert inst.robots == 4 and not inst.grid.weighted and inst.extra["unit"] == "ls-mcpp"


def test_mcpp_known_quirks(mcpp_dir):
    ar = sweepopt.load_instance(mcpp_dir / "ls-mcpp" / "instances" / "AR0205SR.mcpp")
    assert ar.extra["moved_roots"] and all(ar.grid.is_free(c) for c in ar.starts)
    assert len(set(ar.starts)) == len(ar.starts)
    fl = sweepopt.load_instance(mcpp_dir / "ls-mcpp" / "instances" / "floor_large.mcpp")
    assert fl.robots == 12 and any("repeats" in n for n in fl.extra["notes"])


def test_mcpp_weights_from_json(mcpp_dir):
    inst = sweepopt.load_instance(mcpp_dir / "ls-mcpp" / "instances" / "real.mcpp")
    assert inst.grid.weighted
    fe = inst.extra["fine_edges"]
    assert fe["cells"].shape[1] == 4 and len(fe["weight"]) == len(fe["cells"])
    assert np.all(inst.grid.weights[inst.grid.free] > 0)


def test_mcpp_makespan_unit_unweighted(mcpp_dir):
    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / "floor_small-5x10-k4.istc.json", robots=1)
    r, c = inst.starts[0]
    loop = np.array([[r, c], [r, c + 1], [r + 1, c + 1], [r + 1, c], [r, c]])  # one block's closed tour
    plan = Plan(kind="coverage", paths=(loop,), sensor=inst.sensor, map_shape=inst.grid.shape)
    assert mcpp_makespan(inst, plan) == 1.0  # one coarse vertex
    assert mcpp_makespan(inst, {"steps": [8, 4]}) == 2.0


def test_mcpp_makespan_unit_weighted(mcpp_dir):
    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / "terrain_small-10x10-k8.istc.json", robots=1)
    r, c = inst.starts[0]
    w = inst.grid.weights[r, c]
    loop = np.array([[r, c], [r, c + 1], [r + 1, c + 1], [r + 1, c], [r, c]])
    plan = Plan(kind="coverage", paths=(loop,), sensor=inst.sensor, map_shape=inst.grid.shape)
    assert mcpp_costs(inst, plan) == [pytest.approx(w)]  # 4 moves of weight w, / 4


def test_mcpp_makespan_needs_a_published_instance():
    inst = sweepopt.Instance(grid=sweepopt.GridMap(np.zeros((2, 2), bool)))
    with pytest.raises(InstanceError, match="not a published"):
        mcpp_makespan(inst, {"steps": [1]})


def test_parse_mcpp_text_continuation_lines():
    doc = parse_mcpp_text("map: m\nroot: [[1, 2],\n      [3, 4]]\nweighted: True\nweight_range: [0.5, 1.0]\n")
    assert doc == {"map": "m", "root": [[1, 2], [3, 4]], "weighted": True, "weight_range": [0.5, 1.0]}


def test_malformed_mcpp_line(tmp_path):
    p = tmp_path / "bad.mcpp"
    p.write_text("map floor_small\n")
    with pytest.raises(InstanceError, match="expected 'key: value'"):
        sweepopt.load_instance(p)


def test_mcpp_missing_map(tmp_path):
    p = tmp_path / "bad.mcpp"
    p.write_text("map: nowhere\nroot: [[0, 0]]\n")
    with pytest.raises(InstanceError, match="not found"):
        sweepopt.load_instance(p)


def test_mcpp_bad_roots(tmp_path, mcpp_dir):
    p = tmp_path / "bad.mcpp"
    p.write_text(f"map: {mcpp_dir / 'ls-mcpp' / 'maps' / 'floor_small.map'}\nroot: [1, 2]\n")
    with pytest.raises(InstanceError, match="root"):
        sweepopt.load_instance(p)


def test_malformed_istc_json(tmp_path):
    p = tmp_path / "bad.istc.json"
    p.write_text("{not json")
    with pytest.raises(InstanceError, match="not valid JSON"):
        sweepopt.load_instance(p)


@pytest.mark.parametrize(
    "doc, word",
    [({"edges": [], "roots": [0]}, "nodes"),
     ({"nodes": [{"id": 0, "pos": [0, 0]}], "edges": [], "roots": [5]}, "root 5"),
     ({"nodes": [{"id": 0, "pos": [0, 0]}, {"id": 1, "pos": [2, 0]}], "edges": [[0, 1, 1]], "roots": [0]},
      "not 4-adjacent"),
     ({"nodes": [{"id": 0, "pos": [0, 0]}], "edges": [], "roots": []}, "roots"),
     ({"nodes": [{"id": 0}], "edges": [], "roots": [0]}, "pos")],
)
def test_istc_errors_name_the_field(doc, word):
    with pytest.raises(InstanceError, match=word):
        parse_istc(doc, "x.istc.json")


def test_istc_tiny_hand_made():
    doc = {"nodes": [{"id": 0, "pos": [0, 0], "terrain_weight": 1}, {"id": 1, "pos": [0, 1], "terrain_weight": 1},
                     {"id": 2, "pos": [1, 1], "terrain_weight": 1}],
           "edges": [[0, 1, 1.0], [1, 2, 1.0]], "roots": [0, 2]}
    inst = parse_istc(doc, "t.istc.json")
    # y up: pos (0, 1) is the top-left block, (0, 0) below it
    assert inst.grid.free.astype(int).tolist() == [[1, 1, 1, 1], [1, 1, 1, 1], [1, 1, 0, 0], [1, 1, 0, 0]]
    assert inst.starts == ((2, 0), (0, 2))
    assert inst.grid.weights is None


@pytest.mark.parametrize("name", ["maze_small-10x10-k6", "terrain_large_2-32x32-k4"])
def test_decomposition_mega_cells_are_the_coarse_blocks(mcpp_dir, name):
    from sweepopt.coverage import decompose

    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / f"{name}.istc.json")
    d = decompose(inst.grid, inst.sensor)
    coarse = inst.extra["coarse"]
    blocks = coarse["blocks"]
    assert set(d.graph.nodes) == set(blocks.values())
    for u, v, _ in coarse["edges"]:
        assert d.graph.has_edge(blocks[u], blocks[v])
    for r, start in zip(coarse["roots"], inst.starts):
        assert d.mega_of(start) == blocks[r]
    # edges the coarse graph leaves out are the only extra ones of the fine grid
    extra = d.graph.number_of_edges() - len(coarse["edges"])
    assert extra == len(coarse["unjoined"])


def test_mcpp_summary_of_a_checked_plan(mcpp_dir):
    from sweepopt.io.mcpp import mcpp_summary

    inst = sweepopt.load_instance(mcpp_dir / "mip-mcpp" / "instances" / "floor_small-5x10-k4.istc.json", robots=2)
    plan = sweepopt.cover(inst, "heuristic")
    s = mcpp_summary(inst, plan)
    assert s["unit"] == "mip-mcpp" and s["open_makespan"] == plan.report["makespan"] / 4
    assert len(s["costs"]) == 2
    # closed routes: each robot is charged its shortest way back to its start
    back = [len(sweepopt.astar(inst.grid, tuple(p[-1]), tuple(p[0]))) - 1 for p in plan.paths]
    assert s["costs"] == [(len(p) - 1 + b) / 4 for p, b in zip(plan.paths, back)]
    assert s["makespan"] >= s["open_makespan"]
    from_report = mcpp_summary(inst, plan.report)  # from the report alone: only the open figure is known
    assert from_report["open_makespan"] == s["open_makespan"]
    assert mcpp_summary(sweepopt.Instance(grid=inst.grid), plan) is None
