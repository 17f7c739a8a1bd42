"""The results table: its columns and their types, a CSV that grows one row at a time, and
:func:`load`, which reads it back as a typed pandas DataFrame.

A row is written (and flushed to disk) the moment its case ends, so that an interrupted batch keeps
every finished run; :func:`done_keys` tells a resumed batch which cases are already there.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import BatchError

__all__ = ["COLUMNS", "DTYPES", "STATUSES", "Table", "load", "done_keys", "to_frame"]

STATUSES = ("ok", "error", "crash", "timeout")
"""How a case ended: ``ok`` (a plan came back and the checker judged it: see ``valid``), ``error``
(sweepopt refused or could not plan it: see ``error``), ``crash`` (an unexpected exception, or the
worker process died), ``timeout`` (stopped at ``case_limit``)."""

# name -> pandas dtype; the order is the CSV's
DTYPES: dict[str, str] = {
    "case": "string",             # Case.key: what resume matches on
    "instance": "string",         # file name
    "height": "Int64", "width": "Int64", "free_cells": "Int64",
    "job": "string", "method": "string",
    "robots": "Int64",            # the team of the plan (asked, or the default it resolved to)
    "range": "Int64", "seed": "Int64", "direction": "string",
    "time_limit": "Float64", "case_limit": "Float64",
    "variant": "string",          # cover: the decomposition (asked, or the instance's)
    "regions": "string",          # cover: the region policy asked (all, largest or a count); empty: all
    "status": "string",           # STATUSES
    "valid": "boolean",           # the checker's verdict
    "coverage": "Float64",        # cover: share of free cells sensed
    "coverage_visible": "Float64",  # cover: share of the free cells some free cell sees (1 for a complete plan)
    "secure": "boolean",          # sweep
    "makespan": "Int64",          # cover: steps until the last robot finishes
    "mission_time": "Int64",      # sweep: steps until the line is through
    "waiting": "Int64", "distance": "Int64",    # sweep: total over robots
    "lower_bound": "Float64",     # cover: steps no plan beats; sweep: the row-scan team (the paper's estimate)
    "ratio_to_bound": "Float64",  # makespan (cover) or robots (sweep) over lower_bound
    "row_scan_bound": "Int64", "assignment_bound": "Int64",     # sweep: the two team bounds
    "weighted_makespan": "Float64",
    "solver_status": "string", "objective": "Float64", "bound": "Float64", "gap": "Float64",
    "plan_source": "string",      # cover, solver methods: whose paths the plan is (meta["source"]: the model's,
                                  # "heuristic" when its plan was shorter, "local-search", ...); the solver
                                  # columns are the model's either way
    "solve_time": "Float64",      # seconds in the solver
    "seconds": "Float64",         # wall time of the case
    "peak_memory_mb": "Float64",  # peak resident memory of the worker process during the case
    "base_memory_mb": "Float64",  # its resident memory when the case began
    "error": "string",
}
COLUMNS = list(DTYPES)


def _cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


class Table:
    """A bench CSV opened for appending rows: ``Table(path, resume=...)``, then ``append(row)``.

    A new table (or ``overwrite=True``) starts with the header; ``resume=True`` keeps the rows there
    (a last line cut short by a kill is dropped) and appends after them.  Without either, an existing
    file is refused, so that a batch never writes over another's results by accident.
    """

    def __init__(self, path: str | Path, *, resume: bool = False, overwrite: bool = False) -> None:
        self.path = Path(path)
        self.keys: dict[str, dict[str, str]] = {}
        exists = self.path.exists() and self.path.stat().st_size > 0
        if exists and not (resume or overwrite):
            raise BatchError(f"{self.path} exists: resume it (--resume) or write it again (--overwrite)")
        try:
            if exists and resume:
                self.keys = _repair_and_read(self.path, upgrade=True)
                self._fh = open(self.path, "a", newline="")
            else:
                self._fh = open(self.path, "w", newline="")
                self._write_line(COLUMNS)
        except OSError as e:
            raise BatchError(f"cannot write {self.path}: {e.strerror or e}") from None

    def _write_line(self, cells: Iterable[Any]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(list(cells))
        self._fh.write(buf.getvalue())  # one write per line: a kill leaves whole lines, or a cut last one
        self._fh.flush()
        os.fsync(self._fh.fileno())

    def append(self, row: Mapping[str, Any]) -> None:
        self._write_line(_cell(row.get(c)) for c in COLUMNS)
        self.keys[str(row["case"])] = {c: "" if row.get(c) is None else str(row.get(c)) for c in COLUMNS}

    def close(self) -> None:
        self._fh.close()

    def __enter__(self) -> "Table":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _repair_and_read(path: Path, *, upgrade: bool = False) -> dict[str, dict[str, str]]:
    """The rows of a table by case key; a last line without its newline (a write cut short) is removed.

    A table an older version wrote, whose columns are all among today's, is read with the new columns
    empty; with ``upgrade`` it is rewritten with today's header first, so that rows appended to it line
    up.  Columns this version does not know are an error.
    """
    text = path.read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
        path.write_text(text)
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames is None or "case" not in reader.fieldnames:
        raise BatchError(f"{path}: not a sweepopt bench table (no 'case' column); write to a new --out")
    names = list(reader.fieldnames)
    unknown = [c for c in names if c not in COLUMNS]
    if unknown:
        raise BatchError(f"{path}: written by another version of sweepopt bench (columns it has and this one does "
                         f"not: {', '.join(unknown)}); write to a new --out")
    rows = {r["case"]: {c: r.get(c) or "" for c in COLUMNS} for r in reader}
    if names != COLUMNS and upgrade:
        buf = io.StringIO()
        out = csv.writer(buf, lineterminator="\n")
        out.writerow(COLUMNS)
        for r in rows.values():
            out.writerow([r[c] for c in COLUMNS])
        path.write_text(buf.getvalue())
    return rows


def done_keys(path: str | Path) -> set[str]:
    """The case keys already in the table at ``path`` (none when it does not exist)."""
    p = Path(path)
    if not p.exists() or p.stat().st_size == 0:
        return set()
    return set(_repair_and_read(p))


def _pandas():
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover - pandas is a dependency
        raise BatchError("DataFrames need pandas: pip install pandas") from None
    return pd


def _typed(df):
    pd = _pandas()
    for c, t in DTYPES.items():
        if c not in df.columns:
            continue
        col = df[c]
        if t == "boolean":
            col = col.map({True: True, False: False, "True": True, "False": False, "true": True, "false": False},
                          na_action="ignore")
        elif t in ("Int64", "Float64"):
            col = pd.to_numeric(col, errors="coerce")
        elif t == "string":  # a resumed row's empty cell is "not given", as a fresh row's None is
            col = col.mask(col.astype(object) == "")
        df[c] = col.astype(t)
    return df


def to_frame(rows: Iterable[Mapping[str, Any]]):
    """Rows (dicts with the table's columns) as a DataFrame with the table's column types."""
    pd = _pandas()
    df = pd.DataFrame([{c: r.get(c) for c in COLUMNS} for r in rows], columns=COLUMNS)
    return _typed(df)


def load(path: str | Path):
    """Read a bench table as a pandas DataFrame with typed columns.

    Whole numbers are ``Int64``, measures ``Float64``, verdicts ``boolean`` and names ``string``, all
    nullable (an empty cell, such as the makespan of a timeout, is ``<NA>``).  Raises
    :class:`~sweepopt.errors.BatchError` for a missing file or one that is not a bench table.
    """
    pd = _pandas()
    p = Path(path)
    if not p.exists():
        raise BatchError(f"{p}: file not found")
    try:
        df = pd.read_csv(p, dtype=str, keep_default_na=False, na_values=[""])
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise BatchError(f"{p}: not a CSV table ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    if "case" not in df.columns or "status" not in df.columns:
        raise BatchError(f"{p}: not a sweepopt bench table (no 'case' and 'status' columns)")
    return _typed(df)
