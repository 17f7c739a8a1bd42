"""The ``cover`` and ``check`` subcommands through ``sweepopt.cli.main``: exit codes, output, one-line errors."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from sweepopt import __version__, read_plan
from sweepopt.cli import main

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = str(ROOT / "instances" / "default.toml")
OPEN4 = str(ROOT / "instances" / "open-4x4.toml")
DATA = Path(__file__).parent / "data"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    """Run the CLI; argparse's own exits (help, version, usage errors) count as return codes too."""
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as e:
        rc = e.code if isinstance(e.code, int) else 1
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc: int, err: str, *fragments: str) -> None:
    assert rc == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for f in fragments:
        assert f in lines[0], lines[0]


@pytest.fixture(scope="module")
def default_plan(tmp_path_factory) -> dict:
    """``sweepopt cover instances/default.toml --out p.json --plot p.png``, run once."""
    import contextlib
    import io

    d = tmp_path_factory.mktemp("cli")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["cover", DEFAULT, "--out", str(d / "p.json"), "--plot", str(d / "p.png")])
    return {"rc": rc, "out": out.getvalue(), "err": err.getvalue(), "dir": d}


# -- the README's commands -------------------------------------------------------------------------
def test_cover_default_writes_plan_and_figure(default_plan):
    assert default_plan["rc"] == 0
    d = default_plan["dir"]
    assert (d / "p.json").exists() and (d / "p.png").stat().st_size > 1000
    out = default_plan["out"]
    assert "default: 20 robots, R = 2, method heuristic" in out
    assert "checker: PASSED" in out and "coverage:" in out and "makespan:" in out
    assert "timings: decompose" in out and "wrote: " in out
    assert "Traceback" not in default_plan["err"]
    plan = read_plan(d / "p.json")
    assert plan.n_robots == 20 and plan.report["valid"] is True


def test_check_the_written_plan(capsys, default_plan):
    rc, out, err = run(capsys, "check", default_plan["dir"] / "p.json")
    assert rc == 0 and err == ""
    assert "coverage plan, 20 robots, method heuristic" in out
    assert "checker: PASSED" in out and "matches_stored_report: True" in out


def test_check_json_is_one_parseable_object(capsys, default_plan):
    rc, out, _ = run(capsys, "check", default_plan["dir"] / "p.json", "--json")
    assert rc == 0
    assert len(out.strip().splitlines()) == 1
    d = json.loads(out)
    assert d["valid"] is True and d["kind"] == "coverage" and d["matches_stored_report"] is True
    stored = dict(read_plan(default_plan["dir"] / "p.json").report)
    assert d == {**stored, "matches_stored_report": True, "map_matches": True, "report": stored}
    # the same place as cover --json gives it
    rc, out, _ = run(capsys, "cover", DEFAULT, "--json")
    assert rc == 0 and set(json.loads(out)["report"]) == set(d["report"])


def test_cover_json_is_one_parseable_object(capsys, tmp_path):
    rc, out, err = run(capsys, "cover", OPEN4, "--json", "--out", tmp_path / "p.json")
    assert rc == 0 and "Traceback" not in err
    assert len(out.strip().splitlines()) == 1
    d = json.loads(out)
    assert d["instance"] == "open-4x4" and d["method"] == "heuristic" and d["robots"] == 1 and d["range"] == 0
    assert d["report"]["valid"] is True and d["report"]["coverage"] == 1.0 and d["report"]["makespan"] == 15
    assert set(d["timings"]) == {"decompose", "tree", "tour", "split", "check"}
    assert d["written"] == [str(tmp_path / "p.json")]


def test_cover_a_map_file_directly_with_options(capsys, tmp_path):
    rc, out, _ = run(capsys, "cover", DATA / "rooms.txt", "--robots", "2", "--range", "1", "--variant", "improved",
                     "--prefer", "horizontal", "--seed", "3", "--out", tmp_path / "p.json", "--json")
    assert rc == 0
    d = json.loads(out)
    assert d["robots"] == 2 and d["range"] == 1 and d["report"]["valid"]
    plan = read_plan(tmp_path / "p.json")
    assert plan.meta["prefer"] == "horizontal" and plan.meta["seed"] == 3
    assert plan.sensor.range == 1 and plan.map_source == str(DATA / "rooms.txt")


def test_cover_regions_largest_on_a_split_map(capsys, tmp_path):
    m = tmp_path / "split.txt"
    m.write_text("....#..\n....#..\n")
    rc, _, err = run(capsys, "cover", m, "--robots", "1", "--range", "0")
    assert_one_line_error(rc, err, "sweepopt cover: error:", "--regions largest")
    rc, out, _ = run(capsys, "cover", m, "--robots", "1", "--range", "0", "--regions", "largest", "--json")
    assert rc == 0 and json.loads(out)["report"]["coverage"] == pytest.approx(8 / 12)


def test_check_reports_an_invalid_plan_with_exit_1(capsys, tmp_path):
    m = tmp_path / "m.txt"
    m.write_text("...\n...\n")
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"format": "sweepopt.plan/1", "kind": "coverage",
                             "map": {"source": str(m), "height": 2, "width": 3},
                             "sensor": {"range": 0, "shape": "square", "occlusion": True},
                             "paths": [[[0, 0], [1, 2]]]}))
    rc, out, err = run(capsys, "check", p)
    assert rc == 1 and "checker: FAILED" in out and "jump at step 0" in out and err == ""
    rc, out, _ = run(capsys, "check", p, "--json")
    d = json.loads(out)
    assert rc == 1 and d["valid"] is False and d["violations"][0]["kind"] == "jump"


def test_check_against_another_map(capsys, tmp_path):
    p = tmp_path / "p.json"
    assert run(capsys, "cover", OPEN4, "--out", p, "--json")[0] == 0
    rc, _, _ = run(capsys, "check", p, "--map", OPEN4)
    assert rc == 0
    rc, _, err = run(capsys, "check", p, "--map", DATA / "rooms.txt")
    assert_one_line_error(rc, err, "plan is for a 4x4 map, the map given is 4x11")


def test_version(capsys):
    rc, out, _ = run(capsys, "--version")
    assert rc == 0 and out.strip() == f"sweepopt {__version__}"


@pytest.mark.parametrize("argv", [["--help"], ["cover", "--help"], ["check", "--help"]])
def test_help(capsys, argv):
    rc, out, _ = run(capsys, *argv)
    assert rc == 0 and out.startswith("usage: sweepopt")
    if "cover" in argv:
        assert "--robots" in out and "--variant" in out and "--regions" in out and "--json" in out
    if "check" in argv:
        assert "--map" in out and "--json" in out


def test_cover_help_gives_the_completions_own_time(capsys):
    """``--time-limit`` is the method's; the completion's time comes on top, and the help says how much."""
    from sweepopt.coverage.complete import COMPLETE_TIME

    _rc, out, _ = run(capsys, "cover", "--help")
    assert f"min({COMPLETE_TIME:g} s, this)" in " ".join(out.split())


def test_no_command_prints_help_and_exits_2(capsys):
    rc, out, err = run(capsys)
    assert rc == 2 and "usage: sweepopt" in err and out == ""


# -- one-line errors -------------------------------------------------------------------------------
def test_corrupted_plan_file(capsys, tmp_path):
    p = tmp_path / "p.json"
    p.write_text('{"format": "sweepopt.plan/1", "kind": "cover')
    rc, out, err = run(capsys, "check", p)
    assert_one_line_error(rc, err, "sweepopt check: error:", str(p), "not JSON")
    assert out == ""


def test_plan_file_with_a_missing_field(capsys, tmp_path):
    p = tmp_path / "p.json"
    p.write_text('{"format": "sweepopt.plan/1", "kind": "coverage"}')
    rc, _, err = run(capsys, "check", p)
    assert_one_line_error(rc, err, "missing field")


def test_missing_plan_file(capsys, tmp_path):
    rc, _, err = run(capsys, "check", tmp_path / "none.json")
    assert_one_line_error(rc, err, "plan file not found")


def test_unknown_method_lists_valid_methods(capsys):
    rc, out, err = run(capsys, "cover", OPEN4, "--method", "magic")
    assert_one_line_error(rc, err, "unknown coverage method 'magic'", "valid:", "heuristic")
    assert out == ""


def test_negative_range(capsys):
    rc, _, err = run(capsys, "cover", OPEN4, "--range", "-1")
    assert_one_line_error(rc, err, "error: --range must be >= 0, got -1")


def test_a_bad_value_from_the_instance_file_keeps_its_file_name(capsys, tmp_path):
    """The error names the option the user typed, or the field of the file the value came from."""
    m = tmp_path / "m.txt"
    m.write_text("....\n....\n")
    inst = tmp_path / "i.toml"
    inst.write_text(f'map = "{m.name}"\nrobots = 1\n[sensor]\nrange = -1\n')
    rc, _, err = run(capsys, "cover", inst)
    assert_one_line_error(rc, err, "i.toml: sensor.range must be >= 0, got -1")


def test_zero_robots(capsys):
    rc, _, err = run(capsys, "cover", OPEN4, "--robots", "0")
    assert_one_line_error(rc, err, "robots must be at least 1, got 0")


def test_no_team_size_for_a_bare_map(capsys):
    rc, _, err = run(capsys, "cover", DATA / "rooms.txt")
    assert_one_line_error(rc, err, "--robots N")


def test_unknown_variant_choice(capsys):
    rc, _, err = run(capsys, "cover", OPEN4, "--variant", "fancy")
    assert_one_line_error(rc, err, "invalid choice: 'fancy'", "--help")


def test_non_integer_robots(capsys):
    rc, _, err = run(capsys, "cover", OPEN4, "--robots", "many")
    assert_one_line_error(rc, err, "invalid int value")


def test_missing_instance_file(capsys, tmp_path):
    rc, _, err = run(capsys, "cover", tmp_path / "gone.toml")
    assert_one_line_error(rc, err, "gone.toml: file not found")


@pytest.mark.parametrize("name, fragment", [
    ("ragged.txt", "ragged map"),
    ("badchar.txt", "unknown character 'x' at row 1, column 1"),
    ("allwall.txt", "has no free cell"),
    ("noheader.map", "no 'map' line"),
])
def test_bad_maps(capsys, name, fragment):
    rc, _, err = run(capsys, "cover", DATA / name, "--robots", "1")
    assert_one_line_error(rc, err, "sweepopt cover: error:", fragment)


def test_start_on_an_obstacle_in_an_instance_file(capsys, tmp_path):
    (tmp_path / "m.txt").write_text("..#\n...\n")
    (tmp_path / "i.toml").write_text('map = "m.txt"\nrobots = 1\nstarts = [[0, 2]]\n')
    rc, _, err = run(capsys, "cover", tmp_path / "i.toml")
    assert_one_line_error(rc, err, "i.toml", "starts[0] = [0, 2] is on an obstacle")


def test_bad_toml(capsys, tmp_path):
    (tmp_path / "i.toml").write_text("robots = [\n")
    rc, _, err = run(capsys, "cover", tmp_path / "i.toml")
    assert_one_line_error(rc, err, "not valid TOML")


@pytest.mark.parametrize("flag, name", [("--out", "p.json"), ("--plot", "p.png")])
def test_output_into_a_missing_folder(capsys, tmp_path, flag, name):
    target = tmp_path / "no" / "such" / name
    rc, _, err = run(capsys, "cover", OPEN4, flag, target)
    assert_one_line_error(rc, err, f"cannot write {target}: No such file or directory")


def test_plan_path_that_is_a_folder(capsys, tmp_path):
    rc, _, err = run(capsys, "check", tmp_path)
    assert_one_line_error(rc, err, "cannot read the plan file")


def test_instance_path_that_is_a_folder(capsys, tmp_path):
    d = tmp_path / "inst.toml"
    d.mkdir()
    rc, _, err = run(capsys, "cover", d)
    assert_one_line_error(rc, err, "cannot read the instance file")


def test_instance_file_that_is_not_text(capsys, tmp_path):
    f = tmp_path / "bin.toml"
    f.write_bytes(b"\xff\xfe\x00")
    rc, _, err = run(capsys, "cover", f)
    assert_one_line_error(rc, err, "not valid TOML")


def test_readme_commands_from_the_project_root(capsys, tmp_path, monkeypatch):
    # relative paths, as a user types them: the plan names its map relative to where cover ran
    monkeypatch.chdir(ROOT)
    rc, _, err = run(capsys, "cover", "instances/default.toml", "--out", tmp_path / "p.json",
                     "--plot", tmp_path / "p.png", "--quiet")
    assert rc == 0 and "Traceback" not in err
    assert read_plan(tmp_path / "p.json").map_source == "instances/maps/default.txt"
    rc, out, _ = run(capsys, "check", tmp_path / "p.json")
    assert rc == 0 and "checker: PASSED" in out


def test_console_script_runs():
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("sweepopt")
    if not exe.exists():
        pytest.skip("the sweepopt console script is not installed beside this Python")
    res = subprocess.run([str(exe), "--version"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.strip() == f"sweepopt {__version__}"
    res = subprocess.run([str(exe), "cover", OPEN4, "--range", "-1"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


@pytest.mark.parametrize("body, fragment", [
    ('map = "m.txt"\nrobots = 1\nspeed = 3\n', "unknown key(s) speed"),
    ('map = "gone.map"\nrobots = 1\n', "gone.map: map file not found"),
    ('map = "m.txt"\nrobots = 1\n[coverage]\nvariant = "fancy"\n', "unknown variant 'fancy'"),
])
def test_instance_file_errors_through_the_cli(capsys, tmp_path, body, fragment):
    (tmp_path / "m.txt").write_text("...\n...\n")
    (tmp_path / "i.toml").write_text(body)
    rc, _, err = run(capsys, "cover", tmp_path / "i.toml")
    assert_one_line_error(rc, err, "sweepopt cover: error:", fragment)


def test_check_notes_a_stored_report_that_differs(capsys, tmp_path):
    p = tmp_path / "p.json"
    assert run(capsys, "cover", OPEN4, "--out", p, "--json")[0] == 0
    d = json.loads(p.read_text())
    d["report"]["makespan"] = 3  # someone edited the figures
    p.write_text(json.dumps(d))
    rc, out, _ = run(capsys, "check", p)
    assert rc == 0 and "matches_stored_report: False" in out and "differs from this check" in out
    rc, out, _ = run(capsys, "check", p, "--json")
    assert json.loads(out)["matches_stored_report"] is False and json.loads(out)["makespan"] == 15


def test_cover_says_when_highs_ran_past_its_time_limit(capsys, monkeypatch):
    import time as _time

    from sweepopt.solve import highs as backend

    run_within = backend._run_within

    def long_step(h, time_limit, t0):
        run_within(h, time_limit, t0)
        if time_limit is not None:  # a step HiGHS cannot stop in, to 1 s past the limit
            _time.sleep(max(0.0, time_limit - (_time.perf_counter() - t0)) + 1.0)

    monkeypatch.setattr(backend, "_run_within", long_step)
    rc, out, _ = run(capsys, "cover", OPEN4, "--method", "milp", "--time-limit", "2")
    assert rc == 0
    notes = [ln for ln in out.splitlines() if ln.startswith("note: HiGHS ran ")]
    assert len(notes) == 1 and "time limit" in notes[0], out


def test_cover_best_lists_every_candidate_with_its_share_of_the_time_limit(capsys):
    rc, out, _ = run(capsys, "cover", DATA / "rooms.txt", "--robots", "2", "--range", "1", "--method", "best",
                     "--time-limit", "6")
    assert rc == 0
    assert "candidates: time limit 6 s shared out" in out
    rows = [line for line in out.splitlines() if line.startswith("candidate ")]
    assert [r.split(":")[0].split(" (")[0] for r in rows] == ["candidate heuristic", "candidate split-milp",
                                                               "candidate milp"]
    # milp's trees come from its local search here, and the row says whose paths they are
    assert rows[2].startswith("candidate milp (paths from local-search): ")
    # the heuristic takes no time limit, so it has no share of it
    assert [" of its " in r for r in rows] == [False, True, True] and sum("<- chosen" in r for r in rows) == 1


def test_negative_seed(capsys):
    rc, _, err = run(capsys, "cover", OPEN4, "--seed", "-1")
    assert_one_line_error(rc, err, "seed must be a whole number >= 0, got -1")


@pytest.mark.parametrize("flag", ["--plot", "--out"])
def test_a_figure_extension_matplotlib_cannot_write_is_refused_before_planning(capsys, tmp_path, flag):
    out = tmp_path / "p.json"
    args = ["--plot", tmp_path / "p.txt", "--out", out] if flag == "--plot" else ["--out", tmp_path]
    rc, _, err = run(capsys, "cover", OPEN4, *args)
    assert_one_line_error(rc, err, *(["--plot", "p.txt", ".png"] if flag == "--plot" else ["it is a folder"]))
    assert not out.exists()  # refused before any planning: nothing half-written


def test_robots_that_the_starts_do_not_fit_drop_them_with_a_note(capsys, tmp_path):
    m = tmp_path / "m.txt"
    m.write_text("....\n....\n")
    inst = tmp_path / "i.toml"
    inst.write_text(f'map = "{m}"\nrobots = 2\nstarts = [[0, 0], [1, 3]]\n')
    rc, out, err = run(capsys, "cover", inst, "--robots", "3", "--json")
    assert rc == 0 and json.loads(out)["robots"] == 3
    assert "note: the instance gives 2 starts and --robots is 3: planned without starts" in err
    rc, _, err = run(capsys, "cover", inst, "--robots", "2")
    assert rc == 0 and err == ""


def test_check_a_stored_report_of_the_other_kind_does_not_match(capsys, tmp_path):
    p = tmp_path / "p.json"
    assert run(capsys, "cover", OPEN4, "--out", p, "--json")[0] == 0
    d = json.loads(p.read_text())
    d["report"] = {"kind": "sweep", "valid": True, "secure": True, "mission_time": 4, "violations": []}
    p.write_text(json.dumps(d))
    rc, out, _ = run(capsys, "check", p, "--json")
    assert rc == 0 and json.loads(out)["matches_stored_report"] is False


def test_check_says_when_the_map_is_not_the_one_the_plan_was_made_on(capsys, tmp_path):
    m = tmp_path / "m.txt"
    m.write_text("....\n....\n....\n")
    p = tmp_path / "p.json"
    assert run(capsys, "cover", m, "--robots", "1", "--range", "0", "--out", p)[0] == 0
    rc, out, _ = run(capsys, "check", p, "--json")
    assert rc == 0 and json.loads(out)["map_matches"] is True
    m.write_text("....\n..#.\n....\n")  # the map edited after the plan was made
    rc, out, _ = run(capsys, "check", p)
    assert "map_matches: False" in out and "is not the one the plan was made on" in out


def test_outputs_never_overwrite_the_input_nor_each_other(capsys, tmp_path):
    m = tmp_path / "mymap.map"
    m.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    before = m.read_text()
    rc, _, err = run(capsys, "cover", m, "--out", m)
    assert_one_line_error(rc, err, f"--out {m} is the instance this command reads")
    rc, _, err = run(capsys, "cover", m, "--out", tmp_path / "same.json", "--plot", tmp_path / "same.json")
    assert_one_line_error(rc, err, "--plot and --out are the same file")
    rc, _, err = run(capsys, "cover", m, "--out", tmp_path / "plan.png")
    assert_one_line_error(rc, err, "a plan is written as sweepopt.plan/1 JSON; give a .json file name")
    assert m.read_text() == before and not (tmp_path / "plan.png").exists() and not (tmp_path / "same.json").exists()


def test_a_legal_plan_that_senses_little_says_so_beside_passed(capsys):
    rc, out, _ = run(capsys, "cover", DEFAULT, "--variant", "basic", "--range", "1")
    assert rc == 0
    assert "checker: PASSED (every move legal; senses 16.6 % of the free cells, 16.6 % of those a robot can see)" in out  # 0.1669: rounded down
    rc, out, _ = run(capsys, "cover", DEFAULT, "--variant", "complete")
    assert rc == 0 and "\nchecker: PASSED\n" in out  # every visible cell sensed: nothing to add


def test_a_plan_file_given_as_the_instance_points_to_check(capsys, tmp_path):
    p = tmp_path / "p.json"
    assert run(capsys, "cover", OPEN4, "--out", p)[0] == 0
    rc, _, err = run(capsys, "cover", p)
    assert_one_line_error(rc, err, f"{p} is a sweepopt plan, not a map or an instance", f"sweepopt check {p}")


def test_a_time_limit_given_to_the_heuristic_gets_a_note(capsys):
    rc, out, _ = run(capsys, "cover", OPEN4, "--time-limit", "5", "--gap", "0.1")
    assert rc == 0 and "note: --time-limit and --gap do not apply to the heuristic (it solves no model)" in out
    rc, out, _ = run(capsys, "cover", OPEN4, "--time-limit", "5", "--method", "split-milp")
    assert rc == 0 and "do not apply" not in out and "does not apply" not in out


def test_outputs_never_overwrite_the_map_an_instance_names(capsys, tmp_path):
    m = tmp_path / "m.txt"
    m.write_text("....\n....\n")
    inst = tmp_path / "p.toml"
    inst.write_text(f'map = "{m.name}"\nrobots = 1\n')
    rc, _, err = run(capsys, "cover", inst, "--out", tmp_path / "p.json", "--plot", m)
    assert_one_line_error(rc, err, f"--plot {m} is the map the instance names this command reads")
    os.link(m, tmp_path / "hard.txt")
    rc, _, err = run(capsys, "cover", inst, "--plot", tmp_path / "hard.txt")
    assert_one_line_error(rc, err, "is the map the instance names")
    assert m.read_text() == "....\n....\n" and not (tmp_path / "p.json").exists()


def test_cover_json_carries_the_probe_and_regroup_summaries(capsys, monkeypatch):
    """What the text report says of the side searches (regrouping, the bound probe) is in ``--json`` too, so a
    notebook reading the JSON can see how far the probe got."""
    import sweepopt.coverage as coverage

    real = coverage.cover
    probe = {"run": True, "levels": [71.0, 78.0], "bound": 73.0, "infeasible": [[71.0, 17.6, "config-lp"]],
             "cover_level": None, "stopped": "not finished; branch-and-price at T <= 73: 3 nodes, 1 closed, 2 open "
             "after 90.0 s", "progress": "branch-and-price at T <= 73: 3 nodes, 1 closed, 2 open after 90.0 s",
             "seconds": 110.0}

    def with_probe(inst, **kw):
        plan = real(inst, **kw)
        plan.meta.setdefault("model", {})["probe"] = probe
        return plan

    monkeypatch.setattr(coverage, "cover", with_probe)
    rc, out, _ = run(capsys, "cover", OPEN4, "--json")
    payload = json.loads(out)
    assert rc == 0 and payload["probe"] == probe and "regroup" not in payload
    rc, out, _ = run(capsys, "cover", OPEN4)
    assert "(not finished; branch-and-price at T <= 73: 3 nodes, 1 closed, 2 open after 90.0 s, 110.0 s)" in out


def test_a_missing_lp_bound_says_why(capsys, monkeypatch):
    """When the LP relaxation gave no bound (its side process cut short, a time cap), the report says so rather
    than leaving the line out."""
    from dataclasses import replace

    import sweepopt.coverage as coverage

    real = coverage.cover

    def without_lp(inst, **kw):
        plan = real(inst, **kw)
        bounds = {k: v for k, v in plan.solver.bounds.items() if k != "lp"}
        plan.meta.setdefault("model", {})["lp_solver"] = "the side process ended without a result"
        return replace(plan, solver=replace(plan.solver, bounds=bounds))

    rc, out, _ = run(capsys, "cover", OPEN4, "--method", "milp")
    assert rc == 0 and "bound (lp): none" not in out
    monkeypatch.setattr(coverage, "cover", without_lp)
    rc, out, _ = run(capsys, "cover", OPEN4, "--method", "milp")
    assert rc == 0 and "bound (lp): none (the side process ended without a result)" in out
