"""Sweep figures: return the axes, draw what they promise, write files, leave no pyplot state."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from sweepopt import InstanceError, load_instance, sweep
from sweepopt.plotting.sweep import SYNC, SYNC_LABELS, animate_sweep, plot_sweep, plot_sweep_step, save_sweep_figure

from .conftest import INSTANCES


@pytest.fixture(scope="module")
def swept():
    inst = load_instance(INSTANCES / "maps" / "sweep-tee.txt", range=1)
    return inst.grid, sweep(inst)


def test_plot_sweep_draws_paths_and_sync_points_without_pyplot_state(swept, tmp_path):
    grid, plan = swept
    before = plt.get_fignums()
    ax = plot_sweep(plan, grid)
    assert plt.get_fignums() == before
    colours = [line.get_color() for line in ax.get_lines()]
    assert SYNC in colours
    # one path line per robot, plus start and goal markers
    assert len(ax.get_lines()) >= 3 * plan.n_robots
    assert "secure" in ax.get_title()
    out = save_sweep_figure(ax, tmp_path / "s.png")
    assert out.stat().st_size > 0


def test_plot_sweep_uses_the_given_axes(swept):
    grid, plan = swept
    ax = Figure().add_subplot()
    assert plot_sweep(plan, grid, ax=ax) is ax
    ax2 = Figure().add_subplot()
    assert plot_sweep_step(plan, grid, 0, ax=ax2) is ax2
    assert len(ax2.get_images()) == 1 and ax2.get_images()[0].get_array().shape[:2] == grid.shape


def test_plot_sweep_step_shows_contamination_shrinking(swept):
    grid, plan = swept
    first = plot_sweep_step(plan, grid, 0)
    last = plot_sweep_step(plan, grid, plan.horizon)
    red = (0.93, 0.25, 0.22)

    def n_red(ax):
        img = ax.get_images()[0].get_array()
        return int(np.all(np.isclose(img, red), axis=2).sum())

    assert n_red(first) > 0 and n_red(last) == 0
    assert "step 0" in first.get_title()


def test_animate_sweep_writes_a_gif_with_at_most_max_frames(swept, tmp_path):
    from PIL import Image

    grid, plan = swept
    path = animate_sweep(plan, grid, tmp_path / "s.gif", fps=5, max_frames=6)
    with Image.open(path) as im:
        assert im.format == "GIF"
        assert 2 <= im.n_frames <= 6
    with pytest.raises(InstanceError, match="fps"):
        animate_sweep(plan, grid, tmp_path / "x.gif", fps=0)


def test_plot_sweep_draws_each_stop_once_and_dense_stops_small():
    from sweepopt import GridMap, Plan, Sensor
    from sweepopt.plotting.sweep import DENSE_MARKERS

    grid = GridMap(np.zeros((20, 20), dtype=bool))
    free = np.argwhere(grid.free)

    snake = np.array([(r, c if r % 2 == 0 else 19 - c) for r in range(20) for c in range(20)])  # passes every cell

    def with_sync(cells_per_stage):
        sync = tuple({"kind": "sync", "line": 0, "cells": [list(map(int, c)) for c in cells]} for cells in cells_per_stage)
        return Plan("sweep", (snake,), Sensor(1), grid.shape, None, sync=sync, meta={"direction": "top-to-bottom"})

    def sync_line(ax):
        return next(ln for ln in ax.get_lines() if ln.get_color() == SYNC)

    few = sync_line(plot_sweep(with_sync([free[:3], free[:3], free[1:4]]), grid))
    assert len(few.get_xdata()) == 4  # a stop taken on several stages is one marker
    n = DENSE_MARKERS + 10
    dense = sync_line(plot_sweep(with_sync([free[:n], free[:n]]), grid))
    assert len(dense.get_xdata()) == n and dense.get_markersize() < few.get_markersize()


def test_the_sweep_figure_has_a_key_and_the_direction_arrow(swept):
    grid, plan = swept
    ax = plot_sweep(plan, grid)
    names = [t.get_text() for t in ax.get_legend().get_texts()]
    assert names[:4] == ["obstacle", "robot path (a colour each)", "start", "end of path"]
    assert SYNC_LABELS.get(plan.meta.get("pacing"), SYNC_LABELS[None]) in names
    assert ax.get_title().startswith(f"sweep {plan.meta['direction']} \u2193")
    step = plot_sweep_step(plan, grid, 0)
    assert [t.get_text() for t in step.get_legend().get_texts()] == ["obstacle", "seen now", "contaminated", "clear",
                                                                     "robot"]


def _stops_plan(pacing=None):
    """Two robots walking down the two columns of a 5 x 2 room, with a stop on every row: the last row's stops
    are past the paths' ends (a plan secure before its last stage ends there)."""
    from sweepopt import GridMap, Plan, Sensor

    grid = GridMap(np.zeros((5, 2), dtype=bool))
    paths = (np.array([[r, 0] for r in range(4)]), np.array([[r, 1] for r in range(4)]))
    sync = tuple({"kind": "sync", "line": r, "cells": [[r, 0], [r, 1]]} for r in range(5))
    meta = {"direction": "top-to-bottom", **({"pacing": pacing} if pacing else {})}
    return grid, Plan("sweep", paths, Sensor(1), grid.shape, None, sync=sync, meta=meta)


def test_stops_no_path_reaches_are_not_drawn():
    grid, plan = _stops_plan()
    ax = plot_sweep(plan, grid)
    stops = next(ln for ln in ax.get_lines() if ln.get_color() == SYNC)
    assert sorted(zip(stops.get_ydata(), stops.get_xdata())) == [(r, c) for r in range(4) for c in range(2)]


def test_the_key_says_how_robots_wait_at_the_stops():
    for pacing, name in ((None, "sync point (robots wait for each other)"),
                         ("relay", "stop (a robot waits for its neighbours)")):
        grid, plan = _stops_plan(pacing)
        names = [t.get_text() for t in plot_sweep(plan, grid).get_legend().get_texts()]
        assert name in names


def test_every_cell_left_contaminated_is_red_when_the_report_lists_only_some(monkeypatch):
    """A report lists at most ``MAX_CELLS`` contaminated cells; the figure shows all of them."""
    from sweepopt import GridMap, Plan, Sensor
    from sweepopt.check import sweep as check_mod

    grid = GridMap(np.zeros((6, 6), dtype=bool))
    plan = Plan("sweep", (np.array([[0, 0], [0, 1]]),), Sensor(1), grid.shape, None,
                meta={"direction": "top-to-bottom"})  # one robot that stops at once: most cells stay contaminated
    monkeypatch.setattr(check_mod, "MAX_CELLS", 3)
    report = check_mod.check_sweep(plan, grid)
    assert report["contaminated_cells_truncated"] and len(report["contaminated_cells"]) == 3
    n_left = report["contaminated_end"]
    assert n_left > 3
    img = plot_sweep(plan.with_report(report), grid).get_images()[0].get_array()
    red = (0.93, 0.25, 0.22)
    assert int(np.all(np.isclose(img[..., :3], red), axis=2).sum()) == n_left
