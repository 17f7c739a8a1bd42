"""Coverage figures (Agg backend): they draw what the plan says and write a non-empty PNG."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sweepopt  # noqa: E402
from sweepopt import GridMap, Instance, Sensor, cover  # noqa: E402
from sweepopt.plotting import plot_coverage, plot_map, save_figure  # noqa: E402
from sweepopt.plotting.coverage import OBSTACLE, SENSED, UNSENSED  # noqa: E402


def test_plot_map_colours_sensed_unsensed_and_obstacles():
    obs = np.zeros((2, 3), bool)
    obs[0, 2] = True
    g = GridMap(obs)
    sensed = np.array([[True, False, False], [True, True, False]])
    ax = plot_map(g, sensed=sensed, unsensed=~sensed)
    img = ax.images[0].get_array()
    assert tuple(img[0, 0]) == SENSED and tuple(img[0, 1]) == UNSENSED and tuple(img[0, 2]) == OBSTACLE
    plt.close(ax.figure)


def test_plot_coverage_draws_tree_paths_and_title(tmp_path):
    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"), robots=2)
    plan = cover(inst)
    fig, ax = plt.subplots()
    out = plot_coverage(plan, inst.grid, ax=ax)
    assert out is ax
    # 3 tree edges, then per robot a path line and a start marker
    assert len(ax.lines) == 3 + 2 * 2
    assert "makespan 7" in ax.get_title() and "coverage 100.0 %" in ax.get_title()
    f = tmp_path / "fig.png"
    save_figure(ax, f)
    assert f.stat().st_size > 1000 and f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_title_says_whose_paths_a_plan_keeps():
    """A solver method that keeps the heuristic's paths (or its local search's trees) says so in the title."""
    from dataclasses import replace

    inst = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"), robots=2)
    plan = cover(inst)
    assert "paths from" not in plot_coverage(plan, inst.grid).get_title()
    kept = replace(plan, method="best:milp", meta={**plan.meta, "source": "heuristic"})
    assert plot_coverage(kept, inst.grid).get_title().startswith("best:milp (paths from heuristic): 2 robots")
    own = replace(plan, method="milp", meta={**plan.meta, "source": "milp"})
    assert plot_coverage(own, inst.grid).get_title().startswith("milp: 2 robots")


def test_plot_coverage_marks_never_sensed_cells_red():
    obs = np.zeros((4, 9), bool)
    obs[:, 5] = True  # left region 4 x 5, right region 4 x 3: one robot covers the left only
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=1)
    plan = cover(inst, regions="largest")
    ax = plot_coverage(plan, inst.grid, tree=False, paths=False)
    img = ax.images[0].get_array()
    assert all(tuple(px) == SENSED for px in img[:, :5].reshape(-1, 3))
    assert all(tuple(px) == OBSTACLE for px in img[:, 5].reshape(-1, 3))
    assert all(tuple(px) == UNSENSED for px in img[:, 6:].reshape(-1, 3))
    plt.close(ax.figure)


def test_the_legend_names_what_the_figure_shows():
    obs = np.zeros((4, 9), bool)
    obs[:, 5] = True
    inst = Instance(grid=GridMap(obs), sensor=Sensor(0), robots=1)
    ax = plot_coverage(cover(inst, regions="largest"), inst.grid)
    names = [t.get_text() for t in ax.get_legend().get_texts()]
    assert names == ["obstacle", "sensed", "never sensed", "spanning tree (mega-cell centres)",
                     "robot path (a colour each)", "start"]
    plt.close(ax.figure)
    full = sweepopt.load_instance(sweepopt.bundled_instance("open-4x4"), robots=2)
    ax = plot_coverage(cover(full), full.grid, legend=True)
    assert "never sensed" not in [t.get_text() for t in ax.get_legend().get_texts()]  # nothing red to explain
    plt.close(ax.figure)
    assert plot_coverage(cover(full), full.grid, legend=False).get_legend() is None
