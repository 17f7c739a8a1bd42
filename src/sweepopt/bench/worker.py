"""``python -m sweepopt.bench.worker``: a bench worker process (see :mod:`sweepopt.bench.isolate`).

Reads one case a line (JSON) on stdin; writes ``{"ready": pid}`` once, then per case
``{"sizes": {...}}`` and ``{"row": {...}}`` on its original stdout.  It ends at the end of its
input, or when the process that started it is gone.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import threading
import time


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:  # the batch was killed: nobody will read our rows
            os._exit(0)


def main() -> None:
    channel = os.fdopen(os.dup(1), "w")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # a solver's banner or any print goes nowhere, not into the messages
    sys.stdout = open(os.devnull, "w")
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()
    # a batch runs a case per core: the tree cover's bound probe would take a core from another case
    os.environ.setdefault("SWEEPOPT_PROBE", "0")

    from ..results import json_default  # importing the package filled its registries
    from .case_run import run_case
    from .cases import Case

    for name in ("sweepopt.coverage", "sweepopt.sweep", "highspy", "cvxpy"):  # before any case, so that the
        try:                                                                # memory a case adds is its own
            importlib.import_module(name)
        except ImportError:
            pass

    def send(msg: dict) -> None:
        channel.write(json.dumps(msg, default=json_default) + "\n")
        channel.flush()

    send({"ready": os.getpid()})
    for line in sys.stdin:
        if not line.strip():
            continue
        case = Case(**json.loads(line))
        send({"row": run_case(case, loaded=lambda sizes: send({"sizes": sizes}))})


if __name__ == "__main__":
    main()
