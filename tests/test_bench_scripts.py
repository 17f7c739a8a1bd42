"""The benchmark scripts under ``benchmarks/`` refuse a wrong maps folder in one line, exit code 2."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ["bench_sweep_maps.py", "bench_cover_complete.py", "bench_solver_maps.py", "bench_sweep_time_limit.py"]


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args], capture_output=True,
                          text=True, env=env, timeout=120)


@pytest.mark.parametrize("script", SCRIPTS)
def test_a_missing_maps_folder_is_one_line_and_exit_2(tmp_path: Path, script: str) -> None:
    p = _run(script, str(tmp_path / "nowhere"))
    assert p.returncode == 2 and p.stdout.count("runs secure") == 0
    assert p.stderr.strip().splitlines() == [f"error: {tmp_path / 'nowhere'}: no such folder; give the MovingAI "
                                             f"maps folder, such as ../shared/benchmarks/maps"]


def test_a_folder_without_maps_and_a_selection_of_none_are_refused(tmp_path: Path) -> None:
    p = _run("bench_sweep_maps.py", str(tmp_path))
    assert p.returncode == 2 and "no .map file in this folder" in p.stderr and "Traceback" not in p.stderr
    (tmp_path / "tiny.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    p = _run("bench_sweep_maps.py", str(tmp_path), "--only", "other")
    assert p.returncode == 2 and "none of its 1 maps is selected" in p.stderr


def test_a_malformed_map_names_its_file(tmp_path: Path) -> None:
    (tmp_path / "bad.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n")
    p = _run("bench_sweep_maps.py", str(tmp_path))
    assert p.returncode == 2 and "bad.map" in p.stderr and "Traceback" not in p.stderr


def test_a_tiny_folder_runs_end_to_end(tmp_path: Path) -> None:
    (tmp_path / "tiny.map").write_text("type octile\nheight 3\nwidth 5\nmap\n.....\n.@...\n.....\n")
    p = _run("bench_sweep_maps.py", str(tmp_path), "--ranges", "1", "--time-limit", "30")
    assert p.returncode == 0, p.stderr
    assert "tiny" in p.stdout and "1 of 1 runs secure" in p.stdout


def test_the_time_limit_benchmark_times_the_whole_command(tmp_path: Path) -> None:
    (tmp_path / "tiny.map").write_text("type octile\nheight 3\nwidth 5\nmap\n.....\n.@...\n.....\n")
    p = _run("bench_sweep_time_limit.py", str(tmp_path), "--only", "tiny", "--ranges", "1", "--limits", "20")
    assert p.returncode == 0, p.stderr
    row = next(ln for ln in p.stdout.splitlines() if ln.startswith("tiny"))
    assert row.split()[:3] == ["tiny", "1", "20"] and row.split()[4:6] == ["yes", "yes"]
    assert "every run within 10 % of its limit plus the start-up" in p.stdout
