"""One sweep frame: the planners' Frame and the checker's line helpers agree in every direction."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sweepopt import GridMap, Plan, Sensor, check, read_plan
from sweepopt import frame as shared
from sweepopt import instance
from sweepopt.check import chain
from sweepopt.errors import InstanceError, UnknownOptionError
from sweepopt.sweep import frame as sweep_frame

SHAPE = (5, 7)


def test_one_definition():
    assert sweep_frame.Frame is shared.Frame
    assert sweep_frame.DIRECTIONS is shared.DIRECTIONS is chain.DIRECTIONS is instance.DIRECTIONS
    assert sweep_frame.check_direction is shared.check_direction is chain.check_direction


@pytest.mark.parametrize("direction", shared.DIRECTIONS)
def test_sweep_frame_and_check_lines_agree(direction):
    f = sweep_frame.Frame(direction, SHAPE)
    cells = np.argwhere(np.ones(SHAPE, bool))
    assert chain.line_axis(direction) == f.axis
    assert chain.n_lines(SHAPE, direction) == f.frame_shape[0]
    # a cell's line in the checker is its frame row in the planner
    assert (chain.lines_of(cells, SHAPE, direction) == f.to_frame_cells(cells)[:, 0]).all()
    index = np.arange(SHAPE[0] * SHAPE[1]).reshape(SHAPE)
    framed = f.to_frame(index)
    for k in range(f.frame_shape[0]):
        assert chain.grid_index(k, SHAPE, direction) == f.map_line(k)
        # the checker's line slice is the planner's frame row, indexed along the line the same way
        assert (chain.line_values(index, k, direction) == framed[k]).all()
    # and the frame's cells map back
    assert (f.to_map_cells(f.to_frame_cells(cells)) == cells).all()
    assert f.cross_axis == ("row" if f.axis == "column" else "column")


def test_axis_names():
    assert {shared.line_axis(d) for d in shared.DIRECTIONS} == set(shared.AXES) == {"row", "column"}
    assert shared.axis_name("col") == "column"  # reports written before the shared frame
    with pytest.raises(UnknownOptionError, match="valid: row, column"):
        shared.axis_name("diagonal")


@pytest.mark.parametrize("bad", ["up", "", None])
def test_unknown_direction_lists_the_valid_ones(bad):
    for call in (lambda: shared.check_direction(bad), lambda: shared.Frame(bad, SHAPE),
                 lambda: chain.lines_of([(0, 0)], SHAPE, bad)):
        with pytest.raises(UnknownOptionError, match="valid: top-to-bottom, bottom-to-top, left-to-right, "
                                                     "right-to-left"):
            call()
    assert issubclass(UnknownOptionError, InstanceError)


def test_an_old_plan_file_with_col_still_reads_and_checks(tmp_path):
    g = GridMap(np.zeros((3, 5), bool))
    path = [[1, c] for c in range(5)]
    plan = Plan("sweep", (path,), Sensor(1), g.shape, meta={"direction": "left-to-right"})
    d = plan.to_dict()
    d["report"] = {"valid": True, "secure": True, "mission_time": 4, "line_axis": "col"}
    p = tmp_path / "old.json"
    p.write_text(json.dumps(d))
    back = read_plan(p)
    assert shared.axis_name(back.report["line_axis"]) == "column"
    r = check(back, g)
    assert r.valid and r["line_axis"] == "column"


def test_swept_direction_reads_the_order_the_lines_were_passed_last():
    from sweepopt.frame import swept_direction

    up = [np.array([[15 - t, c] for t in range(14)]) for c in (0, 5)]  # from row 15 to row 2
    assert swept_direction(up, (16, 16), "top-to-bottom") == "bottom-to-top"
    # walk to the first line, then sweep down, ending short of the start: still top to bottom
    approach = [np.array([[15 - t, c] for t in range(16)] + [[t, c] for t in range(1, 14)]) for c in (0, 5)]
    assert swept_direction(approach, (16, 16), "top-to-bottom") == "top-to-bottom"
    assert swept_direction([np.array([[3, 0], [3, 0], [4, 0]])], (16, 16), "top-to-bottom") == "top-to-bottom"
    across = [np.array([[r, 15 - t] for t in range(16)]) for r in (0, 8)]  # columns right to left
    assert swept_direction(across, (16, 16), "left-to-right") == "right-to-left"
    assert swept_direction(across, (16, 16), "right-to-left") == "right-to-left"
