"""The bench runner from Python: one row per case, rows appended as cases end, resume without
duplicates, the per-case wall limit, crashes as rows, typed DataFrames."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest

import sweepopt
from sweepopt import bench
from sweepopt.errors import BatchError, InstanceError, UnknownOptionError

from .bench_maps import open_map, random_map, slow_map

OPEN = sweepopt.bundled_instance("open-4x4")
ROOM = sweepopt.bundled_instance("room-two-doors")


def test_a_tiny_batch_gives_one_checked_row_per_case(tmp_path: Path) -> None:
    todo = bench.cases([OPEN, ROOM], methods=["heuristic", "milp"], robots=[1, 2], seeds=[0, 3])
    assert len(todo) == 2 * 2 * 2 * 2
    out = tmp_path / "b.csv"
    df = bench.run_cases(todo, workers=2, out=out)
    assert list(df["case"]) == [c.key for c in todo]  # case order, each once
    assert (df["status"] == "ok").all() and df["valid"].all()  # every plan came back through the checker
    assert list(df["robots"]) == [c.robots for c in todo] and list(df["seed"]) == [c.seed for c in todo]
    assert set(df["instance"]) == {"open-4x4.toml", "room-two-doors.toml"}
    room = df[df["instance"] == "room-two-doors.toml"].iloc[0]
    assert (room["height"], room["width"]) == (14, 15) and 0 < room["free_cells"] < 14 * 15
    assert (df["makespan"] >= df["lower_bound"]).all()
    milp = df[df["method"] == "milp"]
    assert milp["solver_status"].notna().all() and milp["solve_time"].notna().all()
    # whose paths each milp row holds (the solver columns are the model's either way); heuristics: none
    assert milp["plan_source"].notna().all() and set(milp["plan_source"]) <= {"milp", "heuristic", "local-search",
                                                                            "regroup", "probe"}
    assert df[df["method"] == "heuristic"]["plan_source"].isna().all()
    assert (df["seconds"] > 0).all() and (df["peak_memory_mb"] >= df["base_memory_mb"]).all()
    # the file holds the same rows, read back with the same types
    back = bench.load(out)
    assert sorted(back["case"]) == sorted(df["case"])
    assert dict(back.dtypes) == dict(df.dtypes)


def test_sweep_rows_carry_mission_time_waiting_distance_and_both_bounds(tmp_path: Path) -> None:
    todo = bench.cases([ROOM, open_map(tmp_path / "open-6x9.map", 6, 9)], job="sweep",
                       methods=["heuristic", "milp"], ranges=[1, 2])
    df = bench.run_cases(todo, workers=2)
    assert len(df) == 8 and (df["status"] == "ok").all()
    assert df["secure"].all() and df["valid"].all()
    for col in ("mission_time", "waiting", "distance", "row_scan_bound", "assignment_bound", "lower_bound"):
        assert df[col].notna().all(), col
    assert (df["lower_bound"] == df["row_scan_bound"]).all()  # the paper's count is the bound of record
    assert (df["ratio_to_bound"] == df["robots"] / df["lower_bound"]).all()
    assert df["makespan"].isna().all()  # a sweep has a mission time, not a cover makespan
    assert (df.loc[df["method"] == "milp", "solver_status"] == "optimal").all()


def test_load_types_every_column() -> None:
    df = bench.to_frame([dict(case="k", instance="a.map", status="timeout", robots=3, seconds=1.5)])
    assert str(df["robots"].dtype) == "Int64" and str(df["seconds"].dtype) == "Float64"
    assert str(df["valid"].dtype) == "boolean" and str(df["status"].dtype) == "string"
    assert df["makespan"].isna().all()
    assert list(df.columns) == bench.COLUMNS


def test_rows_are_in_the_file_as_soon_as_each_case_ends(tmp_path: Path) -> None:
    out = tmp_path / "grow.csv"
    seen: list[int] = []

    def on_row(row: dict) -> None:  # called as each case ends: the file already has that row
        seen.append(len(bench.load(out)))

    bench.run_cases(bench.cases([OPEN], robots=[1, 2, 3]), workers=1, out=out, on_row=on_row)
    assert seen == [1, 2, 3]


def test_resume_runs_only_the_missing_cases_and_never_duplicates(tmp_path: Path) -> None:
    out = tmp_path / "r.csv"
    first = bench.cases([OPEN], robots=[1, 2])
    bench.run_cases(first, workers=1, out=out)
    ran: list[str] = []
    full = bench.cases([OPEN], robots=[1, 2, 3, 4])
    assert [c.key for c in bench.pending(full, out)] == [c.key for c in full[2:]]
    df = bench.run_cases(full, workers=2, out=out, resume=True, on_row=lambda r: ran.append(r["case"]))
    assert sorted(ran) == sorted(c.key for c in full[2:])
    assert list(df["case"]) == [c.key for c in full] and (df["status"] == "ok").all()
    table = bench.load(out)
    assert len(table) == 4 and table["case"].is_unique
    # resuming a finished batch runs nothing
    again: list[str] = []
    bench.run_cases(full, out=out, resume=True, on_row=lambda r: again.append(r["case"]))
    assert again == [] and len(bench.load(out)) == 4


def test_a_different_limit_is_a_different_case(tmp_path: Path) -> None:
    out = tmp_path / "l.csv"
    bench.run_cases(bench.cases([OPEN]), out=out)
    df = bench.run_cases(bench.cases([OPEN], case_limit=60), out=out, resume=True)
    assert len(df) == 1 and len(bench.load(out)) == 2


def test_resume_drops_a_last_line_cut_short(tmp_path: Path) -> None:
    out = tmp_path / "cut.csv"
    bench.run_cases(bench.cases([OPEN], robots=[1, 2]), out=out)
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])  # killed in the middle of a write
    bench.run_cases(bench.cases([OPEN], robots=[1, 2]), out=out, resume=True)
    table = bench.load(out)
    assert len(table) == 2 and table["case"].is_unique and (table["status"] == "ok").all()


def test_a_case_past_its_limit_is_killed_and_is_a_timeout_row(tmp_path: Path) -> None:
    slow = slow_map(tmp_path)
    todo = bench.cases([slow, OPEN], job="sweep", methods=["heuristic"], ranges=[1], case_limit=1.5)
    t = time.monotonic()
    df = bench.run_cases(todo, workers=1)
    assert time.monotonic() - t < 15  # the heuristic alone runs for half a minute on this map
    row = df.iloc[0]
    assert row["status"] == "timeout" and "1.5 s" in row["error"]
    assert 1.5 <= row["seconds"] < 5
    assert (row["height"], row["width"]) == (56, 56)  # sent ahead by the worker before it was killed
    assert pd.notna(row["peak_memory_mb"]) and pd.isna(row["valid"])
    assert df.iloc[1]["status"] == "ok" and df.iloc[1]["secure"]  # the batch went on, in a new worker


def test_a_worker_that_dies_is_a_crash_row_and_the_batch_finishes(tmp_path: Path) -> None:
    slow = slow_map(tmp_path)
    todo = bench.cases([OPEN, slow, ROOM], job="sweep", methods=["heuristic"], ranges=[1])
    me = psutil.Process()
    killers: list[threading.Timer] = []

    def kill_the_worker(row: dict) -> None:
        # the quick first case has ended: its worker, the only one, is now inside the slow case
        if row["instance"] == "open-4x4.toml":
            (kid,) = me.children()
            killers.append(threading.Timer(1.0, kid.kill))
            killers[-1].start()

    t = time.monotonic()
    df = bench.run_cases(todo, workers=1, on_row=kill_the_worker)
    assert time.monotonic() - t < 20  # the slow case alone runs for half a minute
    assert killers and list(df["status"]) == ["ok", "crash", "ok"]  # the third case ran in a new worker
    assert "killed by signal 9" in df.iloc[1]["error"] and df.iloc[1]["height"] == 56


def test_an_unexpected_exception_is_a_crash_row(monkeypatch: pytest.MonkeyPatch) -> None:
    from sweepopt.bench import case_run

    def broken(case, inst):
        raise RuntimeError("planner bug")

    monkeypatch.setattr(case_run, "_plan", broken)
    row = bench.run_case(bench.cases([OPEN])[0])
    assert row["status"] == "crash" and row["error"] == "RuntimeError: planner bug"
    assert row["height"] == 4  # loaded before it broke


def test_a_sweepopt_error_is_an_error_row_and_the_batch_goes_on(tmp_path: Path) -> None:
    bad = tmp_path / "ragged.map"
    bad.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.\n")
    df = bench.run_cases(bench.cases([bad, OPEN]), workers=1)
    assert list(df["status"]) == ["error", "ok"]
    assert "ragged.map" in df.iloc[0]["error"] or "row" in df.iloc[0]["error"]
    # R = 0 cannot sweep: refused, with the reason
    df = bench.run_cases(bench.cases([OPEN], job="sweep", ranges=[0]), workers=1)
    assert df.iloc[0]["status"] == "error" and df.iloc[0]["error"]


def test_a_random_map_batch_with_seeds(tmp_path: Path) -> None:
    m = random_map(tmp_path / "rand-24.map", 24, seed=3)
    df = bench.run_cases(bench.cases([m], robots=[6], seeds=[0, 1, 2], methods=["heuristic"]), workers=2)
    assert list(df["seed"]) == [0, 1, 2] and df["case"].is_unique


def test_summary_counts_how_cases_ended() -> None:
    rows = [dict(case=str(i), job="sweep", method="milp", status=s, valid=v, secure=v, seconds=1.0 + i)
            for i, (s, v) in enumerate([("ok", True), ("ok", False), ("timeout", None), ("crash", None)])]
    s = bench.summary(bench.to_frame(rows)).iloc[0]
    assert (s["cases"], s["ok"], s["valid"], s["secure"], s["timeout"], s["error"]) == (4, 2, 1, 1, 1, 1)
    assert s["max_s"] == 4.0
    assert "milp" in bench.summary_text(bench.to_frame(rows))


# -- the error paths: a typed exception, before anything runs ----------------------------------------
def test_missing_instance_is_refused() -> None:
    with pytest.raises(InstanceError, match="not-there.map: file not found"):
        bench.cases(["not-there.map"])


def test_empty_folder_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InstanceError, match="no instance or map files"):
        bench.cases([tmp_path])


def test_unknown_method_and_job_list_the_valid_ones() -> None:
    with pytest.raises(UnknownOptionError, match="valid: .*heuristic"):
        bench.cases([OPEN], methods=["fastest"])
    with pytest.raises(UnknownOptionError, match="valid: cover, sweep"):
        bench.cases([OPEN], job="patrol")


def test_bad_numbers_are_refused_with_their_name() -> None:
    with pytest.raises(InstanceError, match="robots must be at least 1"):
        bench.cases([OPEN], robots=[0])
    with pytest.raises(InstanceError, match="case_limit must be a positive number"):
        bench.cases([OPEN], case_limit=-1)
    with pytest.raises(InstanceError, match="seed must be a whole number"):
        bench.Case(str(OPEN), seed=1.5)


def test_direction_is_checked_and_only_for_sweeps() -> None:
    with pytest.raises(UnknownOptionError, match="valid: .*top-to-bottom"):
        bench.cases([OPEN], job="sweep", direction="sideways")
    with pytest.raises(InstanceError, match="sweep job"):
        bench.cases([OPEN], direction="best")


def test_variants_are_an_axis_and_complete_rows_sense_every_visible_cell(tmp_path: Path) -> None:
    shadows = random_map(tmp_path / "shadows-14.map", 14, density=0.2, seed=1)
    todo = bench.cases([shadows], variants=["improved", "complete"], robots=[2], ranges=[2])
    assert [c.variant for c in todo] == ["improved", "complete"] and todo[0].key != todo[1].key
    df = bench.run_cases(todo, workers=1)
    assert (df["status"] == "ok").all() and df["valid"].all()
    by = df.set_index("variant")
    assert by.loc["improved", "coverage_visible"] < 1.0 and by.loc["complete", "coverage_visible"] == 1.0
    s = bench.summary(df).set_index("variant")
    assert (int(s.loc["improved", "complete"]), int(s.loc["complete", "complete"])) == (0, 1)


def test_the_instance_variant_is_written_when_none_is_asked(tmp_path: Path) -> None:
    df = bench.run_cases(bench.cases([OPEN]), workers=1)
    assert df.loc[0, "variant"] == sweepopt.load_instance(OPEN).variant


def test_a_cover_case_killed_at_its_limit_keeps_its_variant(tmp_path: Path) -> None:
    todo = bench.cases([slow_map(tmp_path)], methods=["milp"], robots=[8], time_limit=60, case_limit=1.5)
    row = bench.run_cases(todo, workers=1).iloc[0]
    assert row["status"] == "timeout" and row["variant"] == "improved"  # a bare map's, sent ahead by the worker


def test_summary_reads_tables_from_before_the_variant_axis() -> None:
    df = bench.to_frame([dict(case="a", job="cover", method="heuristic", status="ok", valid=True, seconds=1.0)])
    s = bench.summary(df.drop(columns=["variant", "coverage_visible"]))
    assert (int(s.loc[0, "cases"]), int(s.loc[0, "complete"])) == (1, 0) and pd.isna(s.loc[0, "variant"])


def test_summary_counts_only_passed_plans_as_complete() -> None:
    rows = [dict(case=str(i), job="cover", method="heuristic", variant="complete", status="ok", valid=v,
                 coverage_visible=1.0, seconds=1.0) for i, v in enumerate([True, False])]
    assert int(bench.summary(bench.to_frame(rows)).loc[0, "complete"]) == 1


def test_variant_is_checked_and_only_for_cover() -> None:
    with pytest.raises(UnknownOptionError, match="valid: basic, improved, complete"):
        bench.cases([OPEN], variants=["full"])
    with pytest.raises(InstanceError, match="cover job"):
        bench.cases([OPEN], job="sweep", variants=["complete"])


def test_run_cases_refuses_bad_workers_and_duplicates() -> None:
    with pytest.raises(InstanceError, match="workers"):
        bench.run_cases(bench.cases([OPEN]), workers=0)
    with pytest.raises(InstanceError, match="twice"):
        bench.run_cases(bench.cases([OPEN, OPEN]))
    with pytest.raises(InstanceError, match="Case objects"):
        bench.run_cases([str(OPEN)])


def test_an_existing_table_needs_resume_or_overwrite(tmp_path: Path) -> None:
    out = tmp_path / "t.csv"
    bench.run_cases(bench.cases([OPEN]), out=out)
    with pytest.raises(BatchError, match="--resume"):
        bench.run_cases(bench.cases([OPEN]), out=out)
    bench.run_cases(bench.cases([OPEN], robots=[2]), out=out, overwrite=True)
    assert list(bench.load(out)["robots"]) == [2]


def test_resume_refuses_a_file_that_is_not_a_bench_table(tmp_path: Path) -> None:
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(BatchError, match="not a sweepopt bench table"):
        bench.run_cases(bench.cases([OPEN]), out=other, resume=True)


def test_load_refuses_missing_and_foreign_files(tmp_path: Path) -> None:
    with pytest.raises(BatchError, match="file not found"):
        bench.load(tmp_path / "none.csv")
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(BatchError, match="not a sweepopt bench table"):
        bench.load(other)


def test_an_unwritable_output_is_refused(tmp_path: Path) -> None:
    with pytest.raises(BatchError, match="cannot write"):
        bench.run_cases(bench.cases([OPEN]), out=tmp_path / "no" / "such" / "dir.csv")


def test_the_summary_groups_a_resumed_rows_empty_variant_with_a_fresh_rows_none():
    rows = [dict(case="a", job="sweep", method="milp", status="ok", variant=""),  # read back from the CSV
            dict(case="b", job="sweep", method="milp", status="ok", variant=None)]  # run now
    s = bench.summary(bench.to_frame(rows))
    assert len(s) == 1 and int(s.loc[0, "cases"]) == 2


def test_plan_source_names_the_split_and_the_heuristic_too():
    from sweepopt.bench.case_run import plan_source

    inst = sweepopt.load_instance(OPEN, robots=2)
    split = sweepopt.cover(inst, method="split-milp")
    assert plan_source(split) in ("split-milp", "heuristic")
    assert plan_source(split) == ("heuristic" if split.meta["model_vs_checked"]["kept"] == "heuristic" else "split-milp")
    assert plan_source(sweepopt.cover(inst)) is None


def test_a_region_policy_reaches_every_case_and_its_key(tmp_path: Path) -> None:
    split = tmp_path / "split3.txt"
    split.write_text("........#....#...\n" * 4)  # regions of 32, 16 and 12 cells
    todo = bench.cases([split], methods=["heuristic", "split-milp"], robots=[2], ranges=[0], regions=1)
    assert all(c.key.endswith("|regions=1") for c in todo)
    df = bench.run_cases(todo, workers=1)
    assert (df["status"] == "ok").all() and (df["regions"] == "1").all()
    assert (df["coverage"] == 32 / 60).all()  # both robots in the largest region
    plain = bench.run_cases(bench.cases([split], robots=[2], ranges=[0]), workers=1)
    assert plain["status"].iloc[0] == "error" and "--regions 1" in plain["error"].iloc[0]
    assert bench.Case(str(split)).key.endswith("|variant=")  # no policy asked: the key tables already hold
    with pytest.raises(sweepopt.InstanceError, match="regions is an option of the cover job"):
        bench.cases([split], job="sweep", regions=1)
    with pytest.raises(sweepopt.InstanceError, match="unknown regions policy 0"):
        bench.cases([split], regions=0)
