"""Batches: instances x methods x robots x ranges x seeds to a table, each case in a worker process
under its own wall limit, on local cores or a Dask cluster; the table read back as a pandas DataFrame.

>>> import sweepopt, sweepopt.bench as bench
>>> todo = bench.cases([sweepopt.bundled_instance("open-4x4")], methods=["heuristic"], robots=[1, 2])
>>> df = bench.run_cases(todo, workers=1)
>>> df["robots"].tolist(), df["status"].tolist(), bool(df["valid"].all())
([1, 2], ['ok', 'ok'], True)
"""

from .case_run import run_case
from .cases import JOBS, Case, cases
from .isolate import run_isolated
from .runner import pending, run_cases
from .summary import summary, summary_text
from .table import COLUMNS, DTYPES, STATUSES, Table, load, to_frame

__all__ = ["Case", "cases", "run_case", "run_isolated", "run_cases", "pending", "load", "to_frame", "summary",
           "summary_text", "Table", "COLUMNS", "DTYPES", "STATUSES", "JOBS"]
