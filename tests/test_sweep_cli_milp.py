"""``sweepopt sweep`` with the solver method and ``best``, ``min-robots --certify``, and the error paths."""

from __future__ import annotations

import json
import re

import pytest

from sweepopt import read_plan
from sweepopt.cli import main

from .conftest import INSTANCES

MAPS = INSTANCES / "maps"
TEE = str(MAPS / "sweep-tee.txt")
ROOM = str(MAPS / "sweep-room-two-doors.txt")


def test_sweep_default_is_milp_and_reports_bounds_model_solver_executor(tmp_path, capsys):
    out, png, zones = tmp_path / "s.json", tmp_path / "s.png", tmp_path / "z.png"
    code = main(["sweep", ROOM, "--range", "1", "--out", str(out), "--plot", str(png), "--plot-zones", str(zones)])
    text = capsys.readouterr().out
    assert code == 0
    assert "SECURE sweep top-to-bottom, R = 1, method milp" in text
    assert "robots: 5 (row-scan bound 5, assignment bound 5 at row 1 (the line, stage 0))" in text
    assert re.search(r"mission time: \d+, distance: \d+, waiting: \d+", text)
    assert re.search(r"assignment MILP \((ordered|flow)\): ", text) and " columns (" in text and " rows, " in text and "status optimal" in text
    assert "executor: " in text and "holds " in text and "forced 0" in text
    assert "stopped: secure" in text and "timings: " in text and "checker: PASSED" in text
    assert png.stat().st_size > 0 and zones.stat().st_size > 0
    plan = read_plan(out)
    assert plan.method == "milp" and plan.report["secure"] is True
    assert any(s["kind"] == "sync" and "stage" in s for s in plan.sync)
    assert main(["check", str(out), "--map", ROOM]) == 0


def test_sweep_json_has_the_report_fields(capsys):
    assert main(["sweep", TEE, "--range", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["method"] == "milp" and d["secure"] is True and d["robots"] == 5
    assert d["bounds"]["row_scan"] == 5 and d["bounds"]["assignment"] == 5
    for key in ("mission_time", "total_distance", "total_waiting", "assignment", "executor", "stopped", "timings"):
        assert key in d, key
    assert {"columns", "rows", "status", "time", "gap"} <= set(d["assignment"])
    assert {"holds", "forced"} <= set(d["executor"])


def test_sweep_best_prints_both_candidates_side_by_side(capsys):
    assert main(["sweep", ROOM, "--range", "1", "--method", "best", "--direction", "best"]) == 0
    text = capsys.readouterr().out
    assert "SECURE sweep left-to-right" in text and "method best:" in text
    assert "candidates (chosen: " in text
    rows = [ln.split() for ln in text.splitlines() if ln.startswith("    milp ") or ln.startswith("    heuristic ")]
    assert [r[0] for r in rows] == ["milp", "heuristic"] and all(r[1] == "yes" and r[2] == "4" for r in rows)
    assert main(["sweep", ROOM, "--range", "1", "--method", "best", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [c["method"] for c in d["candidates"]] == ["milp", "heuristic"] and d["chosen"] in ("milp", "heuristic")


def test_sweep_time_limit_bounds_the_command(capsys):
    assert main(["sweep", ROOM, "--range", "1", "--time-limit", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["timings"]["total"] < 5


@pytest.mark.parametrize("argv, message", [
    (["--method", "fastest"], "unknown sweep method 'fastest'; valid: best, heuristic, milp"),
    (["--robots", "0"], "robots must be"),
    (["--range", "0"], "R = 0"),
    (["--robots", "4"], "too few"),
    (["--time-limit", "0"], "--time-limit must be > 0"),
])
def test_sweep_bad_input_exits_2_with_one_line(argv, message, capsys):
    base = ["sweep", TEE] + ([] if "--range" in argv else ["--range", "1"])
    assert main(base + argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.count("\n") == 0 and message in err and "Traceback" not in err
    assert captured.out == ""


def test_sweep_bad_direction_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["sweep", TEE, "--direction", "diagonal"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "best" in err


def test_min_robots_prints_both_bounds_and_where_they_are_set(capsys):
    assert main(["min-robots", ROOM, "--range", "1"]) == 0
    text = capsys.readouterr().out
    assert "5 robots at R = 1 for a top-to-bottom sweep (row scan)" in text
    assert "set by row 1: 1 zone (cols) 1-13 (width 13, needs 5)" in text
    assert "assignment bound: 5 robots over" in text and "set by row 1 (the line, stage 0)" in text
    assert main(["min-robots", ROOM, "--range", "1", "--direction", "best", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["direction"] == "left-to-right" and d["row_scan"] == 4 and d["assignment"] == 4
    assert d["assignment_set_by"]["column"] == 1


def test_min_robots_certify(capsys):
    assert main(["min-robots", ROOM, "--range", "1", "--certify"]) == 0
    text = capsys.readouterr().out
    assert "certified: 5 robots, a secure milp plan (mission time " in text and "tried: 5 secure" in text
    assert main(["min-robots", TEE, "--range", "1", "--certify", "--json", "--time-limit", "30"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["certify"]["robots"] == 5 and d["certify"]["stopped"] == "found" and d["certify"]["cap"] == 8


def test_min_robots_certify_says_when_the_cap_is_below_the_assignment_bound(capsys):
    assert main(["min-robots", ROOM, "--range", "1", "--certify", "--max-robots", "2"]) == 1
    text = capsys.readouterr().out
    assert "not certified: no secure milp plan up to the cap of 2 robots, which is below the assignment bound of 5" in text
    assert "give --max-robots 5 or more" in text


def test_min_robots_certify_bad_input(capsys):
    assert main(["min-robots", TEE, "--range", "0", "--certify"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "range is 0" in err
    assert main(["min-robots", TEE, "--range", "1", "--certify", "--max-robots", "0"]) == 2
    assert "max_robots" in capsys.readouterr().err


def test_sweep_report_shows_the_timing_lp_and_the_pacing(capsys, monkeypatch):
    from sweepopt.sweep import solver

    monkeypatch.setattr(solver, "WALK_DETOUR", 0.0)  # the walk's tries whatever the walls
    assert main(["sweep", ROOM, "--range", "1"]) == 0
    text = capsys.readouterr().out
    assert re.search(r"timing LP: \d+ columns, \d+ rows; status optimal, [\d.e-]+ s, mission time of every stop \d+", text)
    assert "  pacing: relay" in text
    assert main(["sweep", ROOM, "--range", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["pacing"] == "relay" and d["timing"]["status"] == "optimal"
    # the LP times every stop; the executor stops as soon as nothing is contaminated, which may be sooner
    assert d["executor"]["cleared_at"] == d["mission_time"] or d["timing"]["mission_time_bound"] <= d["mission_time"]
    # a secure relay stops the pacings; both of its lanes, chained the three ways, are tried (time is
    # ample), then the secure ones again with the spare robots unlinked where a zone holds more than it needs
    assert [(p["pacing"], p["lanes"], p["chain"]) for p in d["paced"] if p["links"] == "all"] == [
        ("relay", "steady", "manhattan"), ("relay", "aligned", "manhattan"), ("relay", "steady", "walk"),
        ("relay", "aligned", "walk"), ("relay", "steady", "timed"), ("relay", "aligned", "timed")]
    assert {p["links"] for p in d["paced"]} <= {"all", "cover"}
    assert d["lanes"] in ("aligned", "steady") and d["chain"] in solver.CHAINS and d["links"] in ("all", "cover")

    def named(p) -> str:
        return (f"relay, {p['lanes']} lanes" + (", chained by the walk" if p["chain"] == "walk" else "")
                + (", spares unlinked" if p["links"] == "cover" else ""))
    assert f"  pacing: {named(d)}" in text
    # every try gives its waiting; the kept one's is the checker's before compaction, which only pulls
    # moves earlier (the distance stays; the waiting and the mission time never grow)
    kept = next(p for p in d["paced"] if named(p) == named(d))
    comp = d["compaction"]
    before = comp["waiting_before"] if comp.get("kept") else d["total_waiting"]
    assert kept["waiting"] == before >= d["total_waiting"] and all(p["waiting"] >= 0 for p in d["paced"])
    assert kept["mission_time"] >= d["mission_time"]
    assert ("  compaction: " + (f"{comp['passes']} passes" if comp.get("kept") else "nothing pulled")) in text
    assert all(t["waiting"] >= 0 for t in d["teams"])
    other = next(p for p in d["paced"] if named(p) != named(d))
    assert (f"{named(other)}: {'secure' if other['secure'] else 'not secure'}, mission time {other['mission_time']}, "
            f"waiting {other['waiting']}") in text.split("  pacing: ", 1)[1].split("\n", 1)[0]


def test_the_readme_shows_the_report_the_cli_prints(capsys):
    """The README's sample sweep report is what ``sweepopt sweep instances/room-two-doors.toml`` prints
    (solver times aside)."""
    readme = (INSTANCES.parent / "README.md").read_text()
    block = readme.split("sweepopt sweep instances/room-two-doors.toml`):", 1)[1].split("```", 2)[1]
    shown = [ln for ln in block.splitlines() if ln.strip()]
    assert main(["sweep", str(INSTANCES / "room-two-doors.toml")]) == 0
    printed = capsys.readouterr().out.splitlines()

    def untimed(line: str) -> str:
        return re.sub(r"[\d.e-]+ s\b", "<t> s", line)

    assert [untimed(ln) for ln in shown] == [untimed(ln) for ln in printed[:len(shown)]]


def test_report_leaves_out_empty_fields_and_says_a_stall_after_the_area_was_clear(maps_dir, capsys):
    assert main(["sweep", ROOM, "--range", "1"]) == 0
    text = capsys.readouterr().out
    assert ": None" not in text and "_truncated" not in text
    # room-32-32-4 at R = 4: the relay jams in a corner on its last stops, after everything is clear
    assert main(["sweep", str(maps_dir / "room-32-32-4.map"), "--range", "4"]) == 0
    text = capsys.readouterr().out
    executor = next(ln for ln in text.splitlines() if ln.startswith("  executor:"))
    if "stalled" in executor:  # (other tries' stalls are named on the pacing line)
        assert "stalled (after the area was clear: the checker finds it secure)" in executor
    assert "stopped: secure" in text and "checker: PASSED" in text


def test_min_robots_names_a_one_cell_zone_by_its_cell(tmp_path, capsys):
    path = tmp_path / "gaps.txt"
    path.write_text(".#.#.\n.#...\n.....\n")
    assert main(["min-robots", str(path), "--range", "1"]) == 0
    assert "set by row 0: 3 zones (cols) 0 (width 1, needs 1), 2 (width 1, needs 1), 4 (width 1, needs 1)" in \
        capsys.readouterr().out


def test_a_time_limit_ranks_only_the_directions_it_affords_and_says_so(capsys, monkeypatch):
    """With ``--direction best`` the directions after the instance's own are ranked only within a
    share of the time limit; with none left, one direction is planned and the report names it."""
    from sweepopt.sweep import solver

    monkeypatch.setattr(solver, "RANK_SHARE", 0.0)
    assert main(["sweep", ROOM, "--range", "1", "--direction", "best", "--time-limit", "30", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["directions_ranked"] == ["top-to-bottom"] and d["direction"] == "top-to-bottom"
    assert main(["sweep", ROOM, "--range", "1", "--direction", "best", "--time-limit", "30"]) == 0
    assert ("direction best: 1 of the 4 directions ranked within the time limit (top-to-bottom); give more "
            "time to rank all four") in capsys.readouterr().out
    monkeypatch.setattr(solver, "RANK_SHARE", 0.25)
    assert main(["sweep", ROOM, "--range", "1", "--direction", "best", "--time-limit", "30", "--json"]) == 0
    assert sorted(json.loads(capsys.readouterr().out)["directions_ranked"]) == sorted(
        ["top-to-bottom", "bottom-to-top", "left-to-right", "right-to-left"])


def test_a_relay_whose_timing_lp_would_not_fit_leaves_the_time_to_the_stage_pacing(capsys, monkeypatch):
    from sweepopt.sweep import solver

    monkeypatch.setattr(solver, "LP_SECONDS_PER_ROW", 1e6)  # every LP would take longer than any limit
    assert main(["sweep", ROOM, "--range", "1", "--time-limit", "30", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["secure"] and d["pacing"] in ("stages", "ahead") and d["relay_skipped"]
    assert all(p["pacing"] != "relay" for p in d["paced"])
    assert main(["sweep", ROOM, "--range", "1", "--time-limit", "30"]) == 0
    assert "; the relay was skipped: its timing LP did not fit in the time limit" in capsys.readouterr().out
    # without a time limit (from Python), or with the relay asked for, the relay runs whatever its LP costs
    import sweepopt

    inst = sweepopt.load_instance(ROOM).replace(range=1)
    plan = sweepopt.sweep(inst)
    assert plan.meta["relay_skipped"] is None and plan.meta["paced"][0]["pacing"] == "relay"
    assert sweepopt.sweep(inst, time_limit=30, pacing="relay").meta["pacing"] == "relay"


def test_min_robots_says_when_certify_options_are_given_without_it(capsys):
    assert main(["min-robots", TEE, "--range", "1", "--time-limit", "5", "--max-robots", "3"]) == 0
    assert "note: --max-robots and --time-limit apply only with --certify" in capsys.readouterr().out


def test_the_compaction_line_says_in_words_why_it_stopped():
    from dataclasses import replace

    from sweepopt import load_instance, sweep
    from sweepopt.cli.sweep_cmd import report_lines

    inst = load_instance(TEE, range=1)
    plan = sweep(inst)
    for why, words in (("slow", "stopped: its last passes gained little"), ("time", "stopped by the time limit")):
        comp = {"kept": True, "passes": 3, "pulled": 5, "mission_before": 14, "mission_after": 13,
                "waiting_before": 6, "waiting_after": 3, "stopped": why, "seconds": 0.181}
        text = "\n".join(report_lines(replace(plan, meta={**plan.meta, "compaction": comp}), inst))
        assert f"waiting 6 -> 3 ({words}, 0.181 s)" in text
