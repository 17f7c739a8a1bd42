"""``sweepopt bench`` from the command line: the table, progress with the time left, the summary,
resume after a kill, and every mistake as one line with exit code 2."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import sweepopt
from sweepopt import bench
from sweepopt.cli import main

from .bench_maps import random_map

ROOT = Path(__file__).resolve().parents[1]
OPEN = str(sweepopt.bundled_instance("open-4x4"))
ROOM = str(sweepopt.bundled_instance("room-two-doors"))


def _cli(*args: str, **kw) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-m", "sweepopt", "bench", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


def test_bench_writes_the_table_shows_progress_and_a_summary(tmp_path: Path) -> None:
    out = tmp_path / "s.csv"
    p = _cli(OPEN, ROOM, "--job", "sweep", "--methods", "heuristic,milp", "--ranges", "1,2", "--case-limit", "60",
             "--workers", "2", "--out", str(out))
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 0, stderr
    df = bench.load(out)
    assert len(df) == 8 and df["case"].is_unique and (df["status"] == "ok").all() and df["secure"].all()
    assert (df["case_limit"] == 60).all()
    progress = [ln for ln in stderr.splitlines() if ln.startswith("[")]
    assert len(progress) == 8 and progress[-1].startswith("[8/8]") and "left" in progress[0]
    assert "8 cases in" in stdout and "sweep  heuristic" in stdout and "secure" in stdout


def test_quiet_prints_no_progress(tmp_path: Path) -> None:
    p = _cli(OPEN, "--quiet", "--out", str(tmp_path / "q.csv"))
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 0 and stderr == "" and "1 cases in" in stdout


def test_json_prints_rows_and_summary(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    import json

    assert main(["bench", OPEN, "--robots", "1,2", "--json", "--out", str(tmp_path / "j.csv")]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [r["robots"] for r in doc["rows"]] == [1, 2] and doc["summary"][0]["cases"] == 2


def test_killed_part_way_then_resumed_gives_every_row_exactly_once(tmp_path: Path) -> None:
    m = random_map(tmp_path / "rand-40.map", 40, seed=1)  # a milp sweep of about half a second a case
    out = tmp_path / "k.csv"
    args = [str(m), "--job", "sweep", "--methods", "milp", "--ranges", "1,2", "--seeds", "0,1,2,3", "--workers", "1",
            "--out", str(out)]
    p = _cli(*args)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 3):
        time.sleep(0.05)  # header and two rows
    p.send_signal(signal.SIGKILL)  # no chance to tidy up: what is on disk is all there is
    p.communicate()
    before = bench.load(out)
    assert 2 <= len(before) < 8, "kill the batch part-way"
    q = _cli(*args, "--resume")
    stdout, stderr = q.communicate(timeout=180)
    assert q.returncode in (0, 1), stderr  # 1: some sweep not secure; the batch itself finished
    assert f"resuming: {len(before)} of 8" in stderr
    after = bench.load(out)
    assert len(after) == 8 and after["case"].is_unique
    assert set(before["case"]) < set(after["case"])
    assert (after["status"] == "ok").all()


def test_ctrl_c_stops_the_batch_and_says_how_to_resume(tmp_path: Path) -> None:
    m = random_map(tmp_path / "rand-40.map", 40, seed=1)
    out = tmp_path / "c.csv"
    # a shell that starts the suite in the background (`cmd &`) hands it SIGINT ignored, and Python keeps an
    # ignored SIGINT ignored: give the batch the default disposition, as a terminal would
    p = _cli(str(m), "--job", "sweep", "--methods", "milp", "--ranges", "1,2", "--seeds", "0,1,2,3", "--workers", "1",
             "--out", str(out), preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 2):
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, stderr = p.communicate(timeout=30)
    assert p.returncode == 130 and "--resume runs the rest" in stderr and "Traceback" not in stderr
    assert 1 <= len(bench.load(out)) < 8


# -- every mistake: one line on stderr, exit code 2, no traceback, no table -------------------------------
@pytest.mark.parametrize("argv, says", [
    (["no-such.map"], "no-such.map: file not found"),
    ([OPEN, "--methods", "fastest"], "unknown coverage method 'fastest'"),
    ([OPEN, "--robots", "two"], "expected comma-separated integers"),
    ([OPEN, "--robots", "0"], "robots must be at least 1"),
    ([OPEN, "--seeds", "x"], "expected comma-separated integers"),
    ([OPEN, "--case-limit", "0"], "--case-limit must be a positive number"),
    ([OPEN, "--time-limit", "-5"], "--time-limit must be a positive number"),
    ([OPEN, "--workers", "0"], "--workers must be at least 1"),
    ([OPEN, "--job", "patrol"], "invalid choice: 'patrol'"),
    ([OPEN, "--direction", "best"], "direction is an option of the sweep job"),
    ([OPEN, "--job", "sweep", "--direction", "up"], "unknown direction 'up'"),
    ([OPEN, "--resume", "--overwrite"], "not allowed with argument"),
    ([OPEN, "--variants", "improved,full"], "unknown variant 'full'"),
    ([OPEN, "--job", "sweep", "--variants", "complete"], "variant is an option of the cover job"),
    ([OPEN, "--variants", " , "], "--variants names no variant"),
    ([OPEN, "--robots", ",,"], "expected comma-separated integers, got ',,'"),
], ids=["missing", "method", "robots-text", "robots-zero", "seeds", "case-limit", "time-limit", "workers", "job",
        "direction-cover", "direction-unknown", "resume-and-overwrite", "variant-unknown", "variant-sweep", "variant-empty",
        "robots-empty"])
def test_bad_input_is_one_line_and_exit_2(argv: list[str], says: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "never.csv"
    try:
        code = main(["bench", *argv, "--out", str(out)])
    except SystemExit as e:  # argparse's own usage errors
        code = e.code
    err = capsys.readouterr().err
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_an_existing_table_without_resume_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "t.csv"
    assert main(["bench", OPEN, "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["bench", OPEN, "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists: resume it (--resume) or write it again (--overwrite)" in err and len(bench.load(out)) == 1


def test_resume_of_a_foreign_csv_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "other.csv"
    out.write_text("x,y\n1,2\n")
    assert main(["bench", OPEN, "--resume", "--out", str(out)]) == 2
    assert "not a sweepopt bench table" in capsys.readouterr().err
    assert out.read_text() == "x,y\n1,2\n"


def test_an_unreachable_scheduler_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    pytest.importorskip("dask.distributed")
    from sweepopt.bench import runner

    monkeypatch.setattr(runner, "CONNECT_TIMEOUT", 1.0)
    out = tmp_path / "d.csv"
    assert main(["bench", OPEN, "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_exit_code_is_1_when_a_case_fails(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "f.csv"
    assert main(["bench", OPEN, "--job", "sweep", "--ranges", "0,1", "--quiet", "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "1 not ok" in text and "range=0" in text and ": error:" in text
    assert bench.load(out).sort_values("range")["status"].tolist() == ["error", "ok"]  # the file: in the order cases end


def test_resume_upgrades_a_table_an_older_version_wrote(tmp_path):
    """A table without today's newest column (plan_source) is resumed: its header is rewritten and the
    old rows keep their figures, with the new column empty."""
    from sweepopt.bench.table import COLUMNS

    out = tmp_path / "old.csv"
    assert main(["bench", OPEN, "--robots", "1", "--quiet", "--out", str(out)]) == 0
    lines = out.read_text().splitlines()
    k = COLUMNS.index("plan_source")
    drop = lambda line: ",".join(c for i, c in enumerate(next(csv.reader([line]))) if i != k)  # noqa: E731
    out.write_text("\n".join(drop(x) for x in lines) + "\n")
    assert main(["bench", OPEN, "--robots", "1,2", "--quiet", "--resume", "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == COLUMNS and len(rows) == 2
    assert rows[0]["status"] == "ok" and rows[0]["plan_source"] == ""


def test_bench_regions_option_and_its_errors(tmp_path, capsys):
    split = tmp_path / "split3.txt"
    split.write_text("........#....#...\n" * 4)
    out = tmp_path / "r.csv"
    assert main(["bench", str(split), "--robots", "2", "--ranges", "0", "--regions", "1", "--quiet",
                 "--out", str(out)]) == 0
    rows = list(csv.DictReader(out.open()))
    assert rows[0]["status"] == "ok" and rows[0]["regions"] == "1"
    with pytest.raises(SystemExit) as e:
        main(["bench", str(split), "--regions", "none", "--out", str(tmp_path / "x.csv")])
    assert e.value.code == 2 and "give all, largest or a whole number >= 1" in capsys.readouterr().err
    assert main(["bench", str(split), "--job", "sweep", "--regions", "1", "--out", str(tmp_path / "y.csv")]) == 2
    assert "regions is an option of the cover job" in capsys.readouterr().err
