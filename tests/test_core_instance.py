"""Instances: the bundled TOML files, overrides, and one test per error of an instance file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sweepopt
from sweepopt import GridMap, Instance, InstanceError, Sensor, load_instance

DATA = Path(__file__).parent / "data"


def write_instance(tmp_path: Path, body: str, grid: str = "....\n....\n.#..\n") -> Path:
    (tmp_path / "m.txt").write_text(grid)
    p = tmp_path / "inst.toml"
    p.write_text('map = "m.txt"\n' + body)
    return p


# -- known answers ---------------------------------------------------------------------------------
def test_bundled_default_instance():
    inst = load_instance(sweepopt.bundled_instance("default"))
    assert inst.robots == 20
    assert inst.sensor == Sensor(2, "square", True)
    assert inst.variant == "improved" and inst.prefer == "horizontal" and inst.method == "heuristic"
    assert inst.grid.shape == (40, 60)
    assert inst.name == "default"


def test_bundled_open_4x4():
    inst = load_instance(sweepopt.bundled_instance("open-4x4"))
    assert inst.grid.shape == (4, 4) and inst.grid.n_free == 16
    assert inst.robots == 1 and inst.sensor.range == 0 and inst.variant == "basic"


def test_full_instance_file(tmp_path):
    p = write_instance(tmp_path, """
name = "t"
robots = 2
seed = 7
starts = [[0, 0], [2, 3]]
[sensor]
range = 2
shape = "disc"
occlusion = false
[coverage]
variant = "basic"
prefer = "vertical"
method = "heuristic"
[sweep]
direction = "left-to-right"
max_rounds = 3
[solver]
time_limit = 5.0
gap = 0.05
""")
    inst = load_instance(p)
    assert inst.name == "t" and inst.robots == 2 and inst.seed == 7
    assert inst.starts == ((0, 0), (2, 3))
    assert inst.sensor == Sensor(2, "disc", False)
    assert (inst.variant, inst.prefer, inst.direction, inst.max_rounds) == ("basic", "vertical", "left-to-right", 3)
    assert (inst.time_limit, inst.gap) == (5.0, 0.05)
    assert inst.grid.obstacles[2, 1] and inst.grid.source == str(tmp_path / "m.txt")


def test_map_path_is_relative_to_the_instance_file(tmp_path, monkeypatch):
    p = write_instance(tmp_path, "robots = 1\n")
    monkeypatch.chdir("/")
    assert load_instance(p).grid.shape == (3, 4)


def test_bare_map_gets_defaults_and_overrides():
    inst = load_instance(DATA / "rooms.txt", robots=3, range=2, shape="disc", occlusion=False, seed=None)
    assert inst.robots == 3 and inst.sensor == Sensor(2, "disc", False) and inst.seed == 0
    assert inst.grid.shape == (4, 11)


def test_starts_imply_robots_and_overriding_robots_drops_starts(tmp_path):
    p = write_instance(tmp_path, "starts = [[0, 0], [0, 1]]\n")
    inst = load_instance(p)
    assert inst.robots == 2
    assert load_instance(p, robots=1).starts == ((0, 0),)
    assert load_instance(p, robots=3).starts is None


# -- errors ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("body, match", [
    ("robots = 1\ncolour = 'red'\n", r"unknown key\(s\) colour; valid:"),
    ("robots = 1\n[coverage]\nspeed = 2\n", r"unknown key\(s\) in \[coverage\]: speed"),
    ("robots = 1\n[sensor]\nfov = 2\n", r"sensor: unknown key\(s\) fov"),
    ("robots = 1\n[sensor]\nrange = -1\n", r"sensor.range must be >= 0, got -1"),
    ("robots = 1\n[sensor]\nrange = 1.5\n", r"sensor.range must be an integer"),
    ("robots = 1\n[sensor]\nshape = 'star'\n", r"sensor.shape must be one of square, disc"),
    ("robots = 0\n", r"robots must be at least 1, got 0"),
    ("robots = -3\n", r"robots must be at least 1"),
    ("robots = 'two'\n", r"robots must be a whole number"),
    ("robots = 1\nstarts = [[2, 1]]\n", r"starts\[0\] = \[2, 1\] is on an obstacle"),
    ("robots = 1\nstarts = [[9, 0]]\n", r"starts\[0\] = \[9, 0\] is outside the 3x4 map"),
    ("robots = 1\nstarts = [[0, -1]]\n", r"outside the 3x4 map"),
    ("robots = 2\nstarts = [[0, 0]]\n", r"starts: 1 cells given for 2 robots"),
    ("robots = 2\nstarts = [[0, 0], [0, 0]]\n", r"two robots share a cell"),
    ("robots = 1\nstarts = [0, 0]\n", r"starts must be a list of \[row, col\] pairs"),
    ("robots = 1\n[coverage]\nvariant = 'fancy'\n", r"unknown variant 'fancy'; valid: basic, improved"),
    ("robots = 1\n[coverage]\nprefer = 'diagonal'\n", r"unknown prefer 'diagonal'; valid: none, horizontal, vertical"),
    ("robots = 1\n[sweep]\ndirection = 'up'\n", r"unknown direction 'up'; valid: top-to-bottom"),
    ("robots = 1\n[solver]\ntime_limit = 0\n", r"time_limit must be > 0"),
    ("robots = 1\n[solver]\ngap = 1.5\n", r"gap must be in \[0, 1\)"),
    ("robots = 1\nseed = 'x'\n", r"seed must be a whole number >= 0, got 'x'"),
    ("robots = 1\nseed = -4\n", r"seed must be a whole number >= 0, got -4"),
    ("robots = 1\ncoverage = 3\n", r"\[coverage\] must be a table"),
    ("robots = 1\n[solver]\ntime_limit = 'fast'\n", r"time_limit must be > 0 seconds, got 'fast'"),
    ("robots = 1\n[solver]\ngap = 'x'\n", r"gap must be in \[0, 1\), got 'x'"),
    ("robots = 1\n[sweep]\nmax_rounds = true\n", r"max_rounds must be a whole number"),
    ("robots = 1\nname = 3\n", r"name must be a string, got 3"),
])
def test_instance_file_errors(tmp_path, body, match):
    p = write_instance(tmp_path, body)
    with pytest.raises(InstanceError, match=match) as err:
        load_instance(p)
    assert str(p) in str(err.value)  # the message says which file
    assert "\n" not in str(err.value)


def test_map_that_is_not_a_path(tmp_path):
    p = tmp_path / "i.toml"
    p.write_text("map = 3\nrobots = 1\n")
    with pytest.raises(InstanceError, match=r"'map' must be the path of the map file as a string, got 3"):
        load_instance(p)


def test_bad_toml(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('map = "m.txt"\nrobots = = 2\n')
    with pytest.raises(InstanceError, match=r"bad.toml: not valid TOML"):
        load_instance(p)


def test_missing_map_key(tmp_path):
    p = tmp_path / "nomap.toml"
    p.write_text("robots = 2\n")
    with pytest.raises(InstanceError, match="missing 'map'"):
        load_instance(p)


def test_missing_map_file_named_in_instance(tmp_path):
    p = tmp_path / "i.toml"
    p.write_text('map = "nowhere.map"\n')
    with pytest.raises(InstanceError, match="nowhere.map: map file not found"):
        load_instance(p)


def test_missing_instance_file(tmp_path):
    with pytest.raises(InstanceError, match="file not found"):
        load_instance(tmp_path / "gone.toml")


def test_bad_override():
    with pytest.raises(InstanceError, match="robots must be at least 1"):
        load_instance(DATA / "rooms.txt", robots=0)
    with pytest.raises(InstanceError, match="sensor.range must be >= 0"):
        load_instance(DATA / "rooms.txt", range=-2)
    with pytest.raises(InstanceError, match="unknown instance option"):
        load_instance(DATA / "rooms.txt", colour="red")


def test_require_robots():
    inst = Instance(GridMap(np.zeros((2, 2), bool)))
    with pytest.raises(InstanceError, match="--robots N"):
        inst.require_robots()


def test_unknown_bundled_instance():
    with pytest.raises(InstanceError, match=r"no bundled instance 'nope'; available: .*default"):
        sweepopt.bundled_instance("nope")


def test_bundled_default_fits_the_documented_sweeps():
    """The README's sweep command: 8 robots sweep the default terrain left to right (row-scan bound 8)."""
    from sweepopt.sweep import min_robots

    inst = load_instance(sweepopt.bundled_instance("default"))
    assert min_robots(inst.grid, inst.sensor, "left-to-right").count == 8
    assert min_robots(inst.grid, inst.sensor, "top-to-bottom").count == 12


def test_a_bare_bundled_name_is_the_bundled_instance_unless_such_a_file_is_there(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    inst = sweepopt.load_instance("default")
    assert inst.robots == 20 and inst.source.endswith("default.toml")
    with pytest.raises(InstanceError, match="nowhere: file not found"):
        sweepopt.load_instance("nowhere")
    (tmp_path / "default").write_text("....\n.#..\n")  # a bare map of that name wins
    assert sweepopt.load_instance("default").source == "default"
