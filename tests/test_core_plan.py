"""Plans: positions, the sweepopt.plan/1 file format (write-then-read is the identity), and bad plan files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sweepopt import Plan, PlanFormatError, Sensor, read_plan, write_plan
from sweepopt.plan import PLAN_FORMAT
from sweepopt.registry import Registry
from sweepopt.errors import UnknownOptionError


def small_plan(**kw) -> Plan:
    args = dict(kind="coverage", paths=([[0, 0], [0, 1], [0, 2]], [[1, 0]]), sensor=Sensor(1), map_shape=(2, 3),
                map_source="m.txt", method="heuristic", meta={"trees": [[[[0, 0], [0, 1]]]]}, report={"valid": True})
    args.update(kw)
    return Plan(**args)


# -- known answers ---------------------------------------------------------------------------------
def test_positions_hold_robots_at_their_last_cell():
    p = small_plan()
    assert p.n_robots == 2 and p.horizon == 2
    pos = p.positions()
    assert pos.shape == (3, 2, 2)
    assert pos[:, 1].tolist() == [[1, 0]] * 3
    assert p.positions(4)[4].tolist() == [[0, 2], [1, 0]]
    assert p.cells(0) == [(0, 0), (0, 1), (0, 2)]


def test_paths_are_read_only_int_arrays():
    p = small_plan()
    assert p.paths[0].dtype == np.int64
    with pytest.raises(ValueError):
        p.paths[0][0, 0] = 5


def test_file_format_fields(tmp_path):
    f = tmp_path / "p.json"
    write_plan(small_plan(), f)
    d = json.loads(f.read_text())
    assert d["format"] == PLAN_FORMAT == "sweepopt.plan/1"
    assert d["kind"] == "coverage"
    assert d["map"] == {"source": "m.txt", "height": 2, "width": 3}
    assert d["sensor"] == {"range": 1, "shape": "square", "occlusion": True}
    assert d["paths"] == [[[0, 0], [0, 1], [0, 2]], [[1, 0]]]
    assert d["report"] == {"kind": "coverage", "valid": True, "violations": []}
    assert d["solver"] is None


def test_numpy_values_in_meta_are_written_as_plain_json(tmp_path):
    p = small_plan(meta={"a": np.int64(3), "b": np.float64(0.5), "c": np.array([1, 2]), "d": np.bool_(True)})
    f = tmp_path / "p.json"
    write_plan(p, f)
    assert read_plan(f).meta == {"a": 3, "b": 0.5, "c": [1, 2], "d": True}


# -- properties ------------------------------------------------------------------------------------
cells = st.tuples(st.integers(0, 30), st.integers(0, 30)).map(list)
paths_st = st.lists(st.lists(cells, min_size=1, max_size=12), min_size=1, max_size=5)
meta_st = st.dictionaries(st.text("abcxyz_", min_size=1, max_size=6),
                          st.one_of(st.integers(-5, 5), st.floats(allow_nan=False, allow_infinity=False),
                                    st.text(max_size=5), st.lists(st.integers(0, 9), max_size=4)), max_size=4)


@given(paths_st, st.sampled_from(["coverage", "sweep"]), st.integers(0, 4), st.sampled_from(["square", "disc"]),
       st.booleans(), meta_st, st.one_of(st.none(), st.text(max_size=10)))
def test_write_then_read_is_identity(tmp_path_factory, paths, kind, radius, shape, occ, meta, source):
    plan = Plan(kind=kind, paths=tuple(paths), sensor=Sensor(radius, shape, occ), map_shape=(31, 31),
                map_source=source, method="m", sync=({"row": 3, "robots": [0, 1]},) if kind == "sweep" else (),
                meta=meta, report={"valid": False, "makespan": 4})
    f = tmp_path_factory.mktemp("plans") / "p.json"
    write_plan(plan, f)
    back = read_plan(f)
    assert back == plan
    assert back.to_dict() == json.loads(json.dumps(plan.to_dict()))
    for a, b in zip(back.paths, plan.paths):
        np.testing.assert_array_equal(a, b)


# -- errors ----------------------------------------------------------------------------------------
def test_missing_plan_file(tmp_path):
    with pytest.raises(PlanFormatError, match="plan file not found"):
        read_plan(tmp_path / "none.json")


def test_not_json(tmp_path):
    f = tmp_path / "p.json"
    f.write_text("{not json")
    with pytest.raises(PlanFormatError, match="not JSON"):
        read_plan(f)


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(format="sweepopt.plan/0"), r"'format' must be 'sweepopt.plan/1', got 'sweepopt.plan/0'"),
    (lambda d: d.pop("format"), r"'format' must be"),
    (lambda d: d.pop("paths"), r"missing field 'paths'"),
    (lambda d: d.pop("map"), r"missing field 'map'"),
    (lambda d: d["map"].pop("height"), r"missing field 'height'"),
    (lambda d: d.update(kind="patrol"), r"kind must be one of coverage, sweep"),
    (lambda d: d.update(paths=[]), r"no robot paths"),
    (lambda d: d.update(paths=[[]]), r"path of robot 0 is empty"),
    (lambda d: d.update(paths=[[[0, 0, 0]]]), r"path of robot 0 must be a list of \[row, col\] pairs"),
    (lambda d: d.update(paths=[[[0, 0], [0]]]), r"path of robot 0 must be a list of \[row, col\] pairs"),
    (lambda d: d.update(paths=[[["a", "b"]]]), r"path of robot 0 must hold whole-number"),
    (lambda d: d.update(paths=[[[0, 0]], [[0.5, 1]]]), r"path of robot 1 must hold whole-number"),
    (lambda d: d.update(paths=[[[True, False]]]), r"path of robot 0 must hold whole-number"),
    (lambda d: d.update(paths=[[[0, 0], [True, 1]]]), r"path of robot 0 must hold whole-number"),
    (lambda d: d["sensor"].update(range=-1), r"sensor.range must be >= 0"),
    (lambda d: d["sensor"].update(fov=3), r"plan: "),
])
def test_bad_plan_documents(tmp_path, edit, match):
    d = small_plan().to_dict()
    edit(d)
    f = tmp_path / "p.json"
    f.write_text(json.dumps(d))
    with pytest.raises(PlanFormatError, match=match) as err:
        read_plan(f)
    assert str(f) in str(err.value)


def test_integral_floats_are_cells(tmp_path):
    d = small_plan().to_dict()
    d["paths"] = [[[0.0, 1.0], [0.0, 2.0]]]
    f = tmp_path / "p.json"
    f.write_text(json.dumps(d))
    assert read_plan(f).paths[0].tolist() == [[0, 1], [0, 2]]


def test_plan_document_that_is_not_an_object(tmp_path):
    f = tmp_path / "p.json"
    f.write_text("[1, 2, 3]")
    with pytest.raises(PlanFormatError, match="'format' must be"):
        read_plan(f)


# -- registry --------------------------------------------------------------------------------------
def test_registry_lists_valid_keys_on_unknown_key():
    reg: Registry = Registry("method")
    reg.add("b", 2)
    reg.add("a", 1)
    assert reg["a"] == 1 and "b" in reg and list(reg) == ["a", "b"] and reg.keys() == ["a", "b"]
    assert reg.check("a") == "a"
    with pytest.raises(UnknownOptionError, match=r"^unknown method 'c'; valid: a, b$"):
        reg["c"]
    with pytest.raises(UnknownOptionError):
        reg.check("c")
    with pytest.raises(ValueError, match="registered twice"):
        reg.add("a", 3)


def test_a_lazy_registry_entry_is_imported_when_first_looked_up_and_filled_once_before_the_first_read():
    calls = []
    reg: Registry = Registry("function", fill=lambda: calls.append(1) or reg.add_lazy("join", "os.path:join", "x"))
    assert calls == []  # nothing filled or imported at construction
    assert reg.describe() == {"join": "x"} and calls == [1]
    assert reg["join"]("a", "b") == "a/b" and len(reg) == 1 and calls == [1]
    with pytest.raises(ValueError, match="not 'module:attribute'"):
        reg.add_lazy("bad", "os.path.join", "no colon")


def test_import_and_the_cli_parser_do_not_load_the_planners_until_a_plan_is_made():
    import subprocess
    import sys

    code = ("import sys, sweepopt, sweepopt.cli; sweepopt.cli.build_parser(); "
            "heavy = [m for m in ('networkx', 'scipy.optimize', 'highspy', 'cvxpy') if m in sys.modules]; "
            "loaders = sorted(sweepopt.registry.INSTANCE_LOADERS); "  # the first read fills every registry
            "assert 'milp' in sweepopt.methods('sweep'), 'sweep methods not filled'; "
            "print(heavy, loaders, callable(sweepopt.cover), 'networkx' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["[]", "['.istc.json',", "'.mcpp',", "'.toml']", "True", "True"]


def test_plan_file_finds_its_map_from_another_working_directory(tmp_path, monkeypatch):
    import sweepopt

    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    monkeypatch.chdir(root)
    inst = sweepopt.load_instance("instances/open-4x4.toml")
    plan = sweepopt.cover(inst)
    out = tmp_path / "sub" / "plan.json"
    out.parent.mkdir()
    sweepopt.write_plan(plan, out)
    monkeypatch.chdir(tmp_path)  # the stored source "instances/maps/open-4x4.txt" is not found from here
    again = sweepopt.read_plan(out)
    assert sweepopt.check(again).valid
