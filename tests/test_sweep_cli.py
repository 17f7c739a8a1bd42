"""``sweepopt min-robots`` and ``sweepopt sweep``: output and exit codes (0 secure, 1 not, 2 bad input)."""

from __future__ import annotations

import json

from pathlib import Path

import pytest

from sweepopt import read_plan
from sweepopt.cli import main

from .conftest import INSTANCES

MAPS = INSTANCES / "maps"
TEE = str(MAPS / "sweep-tee.txt")
ROOM = str(MAPS / "sweep-room-two-doors.txt")


def test_min_robots_prints_count_line_and_zones(capsys):
    assert main(["min-robots", TEE, "--range", "1"]) == 0
    out = capsys.readouterr().out
    assert "5 robots at R = 1 for a top-to-bottom sweep" in out
    assert "set by row 1: 1 zone (cols) 1-15 (width 15, needs 5)" in out


def test_min_robots_json_and_direction(capsys):
    assert main(["min-robots", ROOM, "--range", "1", "--direction", "left-to-right", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["axis"] == "column" and d["direction"] == "left-to-right"
    assert d["count"] == max(d["counts"])
    assert sum(z["need"] for z in d["zones"]) == d["count"]


def test_sweep_secure_exits_0_and_writes_outputs(tmp_path, capsys):
    out, png, gif = tmp_path / "s.json", tmp_path / "s.png", tmp_path / "s.gif"
    code = main(["sweep", TEE, "--range", "1", "--method", "heuristic", "--out", str(out), "--plot", str(png),
                 "--animate", str(gif)])
    text = capsys.readouterr().out
    assert code == 0
    assert "SECURE sweep top-to-bottom, R = 1" in text
    assert "robots: 5 (row-scan bound 5, assignment bound 5" in text and "method heuristic" in text
    assert "repair rounds:" in text and "mission time:" in text and "waiting:" in text
    assert out.exists() and png.stat().st_size > 0 and gif.read_bytes()[:3] == b"GIF"
    plan = read_plan(out)
    assert plan.kind == "sweep" and plan.report["valid"]
    # the one checker agrees from the file alone
    assert main(["check", str(out), "--map", TEE]) == 0


def test_sweep_json_payload(capsys):
    assert main(["sweep", ROOM, "--range", "1", "--robots", "6", "--direction", "bottom-to-top", "--json",
                 "--method", "heuristic"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["robots"] == 6 and d["min_robots"] == 5 and d["direction"] == "bottom-to-top"
    assert d["report"]["secure"] is True and isinstance(d["rounds"], list)


def test_a_seed_given_to_the_sweep_is_said_to_change_nothing(capsys):
    """The sweep's planners draw no random numbers, so ``--seed`` is noted, not silently taken."""
    argv = ["sweep", TEE, "--range", "1", "--method", "heuristic"]
    assert main(argv) == 0
    assert "--seed" not in capsys.readouterr().out
    assert main(argv + ["--seed", "3"]) == 0
    assert "note: --seed does not apply to the sweep (its planners draw no random numbers)" in capsys.readouterr().out


def test_sweep_not_secure_exits_1(capsys):
    default = Path(__file__).resolve().parents[1] / "instances" / "maps" / "default.txt"
    assert main(["sweep", str(default), "--range", "1", "--max-rounds", "0", "--method", "heuristic"]) == 1
    assert "NOT SECURE" in capsys.readouterr().out


def test_a_sealed_pocket_is_reported_and_does_not_make_the_sweep_insecure(tmp_path, capsys):
    # column 7, rows 0-1: walled in on every side, out of sight at R = 1: no plan can reach or see it
    pocket = tmp_path / "pocket.txt"
    pocket.write_text("......#.\n......#.\n......##\n........\n")
    assert main(["sweep", str(pocket), "--range", "1", "--max-rounds", "1", "--method", "heuristic"]) == 0
    out = capsys.readouterr().out
    assert "SECURE" in out and "NOT SECURE" not in out
    assert "unreachable free cells (not in the robots' area): 2" in out and "sealed_cells: 2" in out
    assert "sealed cells: 2 (no robot can reach or see them" in out


def test_sweep_bad_input_exits_2_with_one_line(capsys):
    assert main(["sweep", TEE, "--range", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "R = 0 a robot blocks only the cell it stands on" in err
    assert main(["sweep", TEE, "--range", "1", "--robots", "2", "--method", "heuristic"]) == 2
    err = capsys.readouterr().err
    assert "too few" in err and "row 1" in err and "--robots 5" in err
    assert main(["sweep", str(MAPS / "missing.txt")]) == 2
    assert "not found" in capsys.readouterr().err


def test_unknown_direction_is_a_usage_error():
    with pytest.raises(SystemExit) as e:
        main(["sweep", TEE, "--direction", "diagonal"])
    assert e.value.code == 2
    with pytest.raises(SystemExit) as e:
        main(["min-robots", TEE, "--direction", "up"])
    assert e.value.code == 2


def test_an_instance_team_the_sweep_does_not_take_is_noted(capsys, tmp_path):
    inst = tmp_path / "i.toml"
    inst.write_text(f'map = "{ROOM}"\nrobots = 9\n[sensor]\nrange = 1\n')
    assert main(["sweep", str(inst)]) == 0
    out = capsys.readouterr().out
    assert "note: the instance's robots = 9 is its coverage team; the sweep took the team it needs (5)" in out
    assert main(["sweep", str(inst), "--robots", "9"]) == 0
    assert "coverage team" not in capsys.readouterr().out


def test_a_team_the_heuristic_cannot_route_is_no_plan_with_exit_1(capsys, tmp_path):
    m = tmp_path / "open.txt"
    m.write_text("........\n" * 8)
    assert main(["sweep", str(m), "--robots", "20", "--method", "heuristic"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("sweepopt sweep: no plan: cooperative A*")
    assert err.endswith("try another team size (--robots), another --direction or --method milp")
    assert main(["sweep", str(m), "--robots", "20", "--method", "heuristic", "--json"]) == 1
    import json
    out = json.loads(capsys.readouterr().out)
    assert out["secure"] is False and out["plan"] is None and out["error"].startswith("cooperative A*")


def test_a_sweep_from_starts_at_the_far_side_says_which_way_the_line_went(capsys, tmp_path):
    m = tmp_path / "open.txt"
    m.write_text("................\n" * 16)
    inst = tmp_path / "st.toml"
    inst.write_text(f'map = "{m}"\nrobots = 4\nstarts = [[15, 0], [15, 5], [15, 10], [15, 15]]\n[sensor]\nrange = 2\n')
    assert main(["sweep", str(inst)]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert "SECURE sweep top-to-bottom (the line went bottom-to-top: the clearing starts from the given starts" in head
    assert main(["sweep", str(inst), "--json"]) == 0
    import json
    assert json.loads(capsys.readouterr().out)["swept"] == "bottom-to-top"
    assert main(["sweep", str(m), "--range", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["swept"] == "top-to-bottom"


def test_an_option_of_another_subcommand_is_named_with_this_one(capsys):
    import pytest as _pytest

    with _pytest.raises(SystemExit) as e:
        main(["sweep", "instances/default.toml", "--variant", "basic"])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and err == ("sweepopt sweep: error: unrecognized arguments: --variant basic "
                                         "(see sweepopt sweep --help)")
