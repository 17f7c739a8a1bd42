"""The same batch on a Dask cluster (a LocalCluster bound to 127.0.0.1): rows, the per-case limit and
the table are the local runner's."""

from __future__ import annotations

from pathlib import Path

import pytest

import sweepopt
from sweepopt import bench
from sweepopt.cli import main

from .bench_maps import slow_map

distributed = pytest.importorskip("dask.distributed")

OPEN = str(sweepopt.bundled_instance("open-4x4"))
ROOM = str(sweepopt.bundled_instance("room-two-doors"))


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as c:
        yield c


def test_a_batch_on_dask_keeps_the_case_limit(cluster, tmp_path: Path) -> None:
    slow = slow_map(tmp_path)
    todo = bench.cases([slow, OPEN, ROOM], job="sweep", methods=["heuristic"], ranges=[1], case_limit=2)
    out = tmp_path / "dask.csv"
    df = bench.run_cases(todo, scheduler=cluster.scheduler_address, out=out)
    assert list(df["case"]) == [c.key for c in todo]
    assert list(df["status"]) == ["timeout", "ok", "ok"]
    assert df.iloc[1:]["secure"].all()
    assert len(bench.load(out)) == 3


def test_the_cli_on_a_scheduler_address_and_resume(cluster, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "cli.csv"
    addr = cluster.scheduler_address
    assert addr.startswith("tcp://127.0.0.1:")
    assert main(["bench", OPEN, ROOM, "--robots", "1,2", "--scheduler", addr, "--quiet", "--out", str(out)]) == 0
    assert main(["bench", OPEN, ROOM, "--robots", "1,2,3", "--scheduler", addr, "--resume", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "resuming: 4 of 6" in err and sum(ln.startswith("[") for ln in err.splitlines()) == 2
    df = bench.load(out)
    assert len(df) == 6 and df["case"].is_unique and df["valid"].all()


def test_run_cases_takes_a_client(cluster) -> None:
    with distributed.Client(cluster) as client:
        df = bench.run_cases(bench.cases([OPEN], robots=[1, 2]), scheduler=client)
        assert list(df["robots"]) == [1, 2]
        assert client.status == "running"  # a client the caller passed is the caller's to close
