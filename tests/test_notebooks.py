"""Every notebook under notebooks/ runs top to bottom (stored without outputs, executed here)."""

from __future__ import annotations

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_is_stored_without_outputs(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the kernel runs in notebooks/: it must import this checkout's package, not an installed one
    # (a relative PYTHONPATH=src would not reach it)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "store notebooks without outputs"
    # execute() raises CellExecutionError on the first failing cell: that is the check that it runs
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}).execute()
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code), "every code cell ran"
    # each notebook shows its results (a figure, a table or text)
    shown = [o for c in code for o in c.get("outputs", []) if o.get("output_type") in ("display_data", "execute_result", "stream")]
    assert shown, "the notebook shows no result"
    # the library never prints: no solver banner or log lands in a cell (HiGHS writes to the C stdout)
    texts = [o.get("text", "") for o in shown if o.get("output_type") == "stream"]
    assert not any("Running HiGHS" in t for t in texts), "a solver banner reached the notebook"
