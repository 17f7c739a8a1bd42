"""Bound probes for the tree-cover MILP: prove ``T <= L`` infeasible on the second core while the main MIP searches.

The main model is built for covers no heavier than the incumbent ``U``: its reach fixings (vertices too
far from a root) and flow capacities come from ``U``.  A *probe* builds the same model for ``T <= L``
with ``L`` the smallest whole value not yet excluded, so its fixings and capacities come from ``L``:
a much tighter model, which HiGHS often proves infeasible faster than the main search raises its bound
(maze_medium k = 4: ``T <= 62`` infeasible after 72.5 s beside the main MIP, whose own bound stays at 62
for the whole 120 s).  Every infeasible probe is a global lower bound ``L + 1``; a feasible one is a cover of
weight at most ``L``, optimal because every lighter value was excluded first.

The probe runs in a separate process (HiGHS keeps one thread pool per process):
``python -m sweepopt.coverage.probe``, which reads its problem (pickled) on stdin and writes a line per
settled level on stdout; the owner's covers (:meth:`BoundProbe.offer`) follow the problem on the same stdin, for
the probe's neighbourhood search (:mod:`~sweepopt.coverage.price_lns`).  When no probe runs (fractional weights), processes of the same kind run a
second regrouping with another seed (:class:`RegroupBeside`) and, beside the MIP, the main model's LP
relaxation (:class:`LPBound`), so that the spare core is used and the LP figure costs the main search
nothing.  A fresh interpreter rather than :mod:`multiprocessing` so that it works the same from a script
without a ``__main__`` guard, a notebook or standard input, and copies nothing of the parent's solver
state.  Each job's ``collect`` reads what has arrived and stops its process.
See ``models/treecover.md`` ("Bound probes").
"""

from __future__ import annotations

import base64
import math
import os
import pickle
import queue
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Sequence

import networkx as nx
import numpy as np

__all__ = ["BoundProbe", "LPBound", "RegroupBeside", "ProbeResult", "usable_cores", "probe_levels", "side_core_free"]

#: Shortest budget worth a probe: the child process needs about a second to start and build its model.
MIN_PROBE_SECONDS = 20.0
#: most of the probe's time left that the neighbourhood search from the incumbent may take
LNS_SHARE = 0.9
#: the neighbourhood search takes covers offered two levels above the one the configuration LP cannot exclude,
#: up to this many: farther up the LP is loose and the branching's dives rarely end in a cover (maze_large
#: k = 8, LP-feasible at 73: from 78, seven groups of 15 s each at 77, none), while the owner's regrouping still
#: gains there
LNS_ABOVE = 2.0
#: Whether probes try the configuration LP first where it applies (:func:`~sweepopt.coverage.configlp.applicable`)
USE_CONFIG_LP = True
#: branch-and-price (:mod:`~sweepopt.coverage.branch`) on a level the configuration LP covers, before the MILP
USE_BRANCHING = True
#: at a level the configuration LP covers, first look for lighter covers than the owner's incumbent by
#: branch-and-price on neighbourhoods of it (:mod:`~sweepopt.coverage.price_lns`), when two levels separate
#: them (``LNS_ABOVE``)
USE_PRICE_LNS = True


def usable_cores() -> int:
    """CPU cores this process may run on (the affinity mask where the platform has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def side_core_free(time_limit: float | None) -> bool:
    """Whether a side process (a probe, a second regrouping, the LP bound) is worth starting: a budget of at least
    ``MIN_PROBE_SECONDS``, two cores free to this process, and ``SWEEPOPT_PROBE`` not ``0`` (bench workers
    set it: they run a case per core)."""
    return (time_limit is not None and time_limit >= MIN_PROBE_SECONDS and usable_cores() >= 2
            and os.environ.get("SWEEPOPT_PROBE", "1") != "0")


@dataclass
class ProbeResult:
    """What the probe settled: ``bound`` (every cover weighs at least this; ``None`` if nothing was
    proven), the levels proven infeasible, and a cover of weight at most ``cover_level`` if one was found."""

    bound: float | None = None
    infeasible: list = field(default_factory=list)  # (level, seconds, "config-lp" or "milp")
    cover_sets: list | None = None
    cover_level: float | None = None
    stopped: str = ""
    seconds: float = 0.0
    #: the search under way when the probe last reported (branch-and-price: its level, nodes and open branches)
    progress: str = ""
    #: the neighbourhood search from the owner's incumbent (:meth:`PriceLNSResult.to_dict`), if it ran
    lns: dict | None = None

    def to_dict(self) -> dict:
        return {"bound": self.bound, "infeasible": [[lv, round(s, 3), how] for lv, s, how in self.infeasible],
                "cover_level": self.cover_level, "stopped": self.stopped, "progress": self.progress,
                "seconds": round(self.seconds, 3), "lns": self.lns}


def probe_levels(start: float, stop: float) -> list[float]:
    """The whole levels a probe tries, lightest first: ``ceil(start) .. stop - 1`` (``stop`` is the
    incumbent, which needs no proof)."""
    lo = math.ceil(start - 1e-6)
    return [float(v) for v in range(lo, int(math.floor(stop + 1e-6)))]


def _send(out, *msg) -> None:
    out.write(base64.b64encode(pickle.dumps(msg)).decode() + "\n")
    out.flush()


def add_entry_cuts(tcm, clp, level: float) -> int:
    """Add the configuration LP's entry cuts at ``level`` to the tree-cover model ``tcm`` built for
    ``T <= level``: ``sum_{i in I} y[i, a] >= m``, each valid for every cover of makespan at most ``level``
    (``models/treecover.md``, "Configuration LP").  They do not move the configuration LP at a level it
    cannot exclude, but they cut the MILP's much weaker relaxation: maze_large k = 8 at ``T <= 73``, 5277
    rows.  Returns how many were added (none when a side cannot be filled: the MILP then proves it alone)."""
    cuts = clp.entry_cuts(level)
    if not cuts:
        return 0
    col = {v: j for j, v in enumerate(tcm.nodes)}
    added = 0
    for cut in cuts:
        a = col.get(clp.pricer.nodes[cut.a])
        members = [i for i in range(clp.k) if cut.members[i]]
        if a is None or not members:
            continue
        tcm.model.add_row((np.array([tcm.y[i][a] for i in members]), np.ones(len(members))), lb=float(cut.m),
                          name=f"entry_{a}_{added}")
        added += 1
    tcm.info["entry_cuts"] = added
    return added


def _node_reporter(out, level: float, t0: float):
    """A ``progress`` callback for :func:`~sweepopt.coverage.branch.branch_and_price` that sends a line per node,
    so that an owner who stops the probe can still say how far the branching got."""
    count = [0, 0]

    def node(r, left: int) -> None:
        count[0] += 1
        count[1] += r.status == "infeasible"
        _send(out, "progress", level, f"{count[0]} nodes, {count[1]} closed, {left} open",
              time.perf_counter() - t0)

    return node


def _levels_worker(graph: nx.Graph, roots: list, offsets, levels: list[float], seconds: float, out) -> None:
    """The probe process: the configuration LP (:mod:`~sweepopt.coverage.configlp`) on the lightest levels
    where its exact pricing applies, while it proves them infeasible; then, for each level left, the model
    for ``T <= level`` (one thread)."""
    from ..solve import solve
    from .treecover import build_treecover

    t0 = time.perf_counter()
    levels = list(levels)
    clp = None
    if levels and USE_CONFIG_LP:
        from .branch import branch_and_price
        from .configlp import ConfigLP, applicable

        usable, _why = applicable(graph, roots, offsets)
        try:
            clp = ConfigLP(graph, roots, offsets) if usable else None
            while clp is not None and levels:
                left = seconds - (time.perf_counter() - t0)
                if left <= 0.5:
                    _send(out, "stopped", levels[0], "time", time.perf_counter() - t0)
                    return
                # the level's LP is not cut off for an offer: the bound first (a search that took the core before
                # 72 was proven left maze_large k = 8 at bound 72, models/treecover.md)
                r = clp.level(levels[0], left)
                if r.status == "infeasible":
                    _send(out, "infeasible", levels.pop(0), "config-lp", time.perf_counter() - t0)
                    continue
                if r.status == "cover":
                    _send(out, "feasible", levels[0], r.sets, time.perf_counter() - t0)
                    return
                if r.status != "lp-feasible" or not USE_BRANCHING:
                    break  # the MILP takes the level on
                # the LP covers everything: branch on it, which both closes the level and dives toward a cover;
                # an incumbent two levels above first gets the neighbourhood search, and the branching gives way
                # to it whenever the owner offers a new one
                while True:
                    _lighter_than_incumbent(clp, levels[0], seconds - (time.perf_counter() - t0), t0, out)
                    b = branch_and_price(clp, levels[0], seconds - (time.perf_counter() - t0),
                                         progress=_node_reporter(out, levels[0], t0),
                                         stop=lambda: _search_waiting(clp, levels[0]))
                    if not (b.status == "time" and _search_waiting(clp, levels[0])):
                        break
                if b.status == "infeasible":
                    _send(out, "infeasible", levels.pop(0), "branch-price", time.perf_counter() - t0)
                elif b.status == "cover":
                    _send(out, "feasible", levels[0], b.sets, time.perf_counter() - t0)
                    return
                elif b.status == "time":
                    _send(out, "stopped", levels[0], f"time ({b.nodes} nodes, {b.open} open)", time.perf_counter() - t0)
                    return
                else:
                    break
        except Exception:  # noqa: BLE001 - whatever stopped the LP, the MILP still takes the levels left
            clp = None
    for level in levels:
        left = seconds - (time.perf_counter() - t0)
        if left <= 0.5:
            _send(out, "stopped", level, "time", time.perf_counter() - t0)
            return
        tcm = build_treecover(graph, roots, upper=level, offsets=offsets)
        if clp is not None:
            add_entry_cuts(tcm, clp, level)
        # any cover of weight at most `level` will do: stop at the first
        res = solve(tcm.model, time_limit=left, threads=1, options={"mip_max_improving_sols": 1})
        if res.status == "infeasible":
            _send(out, "infeasible", level, "milp", time.perf_counter() - t0)
            continue
        if res.values is not None:
            _send(out, "feasible", level, tcm.decode(res.values), time.perf_counter() - t0)
        else:
            _send(out, "stopped", level, res.limit or res.status, time.perf_counter() - t0)
        return
    _send(out, "stopped", None, "levels", time.perf_counter() - t0)


#: the last cover the owner offered while the probe runs (:meth:`BoundProbe.offer`), read from stdin by a
#: thread, with a serial number, and the serial of the last one the neighbourhood search took
_OFFER: dict = {"serial": 0, "sets": None, "taken": 0}
#: which of the neighbourhood search's groups are the probe's (:func:`~sweepopt.coverage.price_lns.price_lns`,
#: ``share``): all, until the owner searches beside it (:meth:`BoundProbe.share`)
_SHARE: dict = {"share": (0, 1)}


def _read_offers(stream) -> None:
    """The probe process's reader: each pickled ``("incumbent", sets)`` after the payload becomes ``_OFFER``,
    each ``("share", (j, m))`` the probe's share of the neighbourhoods (``_SHARE``)."""
    while True:
        try:
            kind, data = pickle.load(stream)
        except (EOFError, OSError, pickle.UnpicklingError, ValueError, TypeError):
            return
        if kind == "incumbent":
            _OFFER["sets"], _OFFER["serial"] = data, _OFFER["serial"] + 1
        elif kind == "share":
            _SHARE["share"] = tuple(data)


def _untaken_offer():
    """The owner's latest cover, when the neighbourhood search has not taken it (and no set is empty), else
    ``None``."""
    sets = _OFFER["sets"]
    return sets if _OFFER["serial"] > _OFFER["taken"] and sets and all(sets) else None


def _offer_waiting(clp, level: float) -> bool:
    """Whether the owner has offered a cover the neighbourhood search has not taken, two levels above
    ``level`` (``LNS_ABOVE`` at most)."""
    sets = _untaken_offer()
    return sets is not None and level + 2.0 - 1e-9 <= float(clp.costs(sets).max()) <= level + LNS_ABOVE + 1e-9


def _search_waiting(clp, level: float) -> bool:
    """Whether the neighbourhood search has an offer to take (:func:`_offer_waiting`): the branching at the
    level then gives way to it (never, with the search turned off: ``USE_PRICE_LNS``)."""
    return USE_PRICE_LNS and _offer_waiting(clp, level)


def _lighter_than_incumbent(clp, level: float, seconds: float, t0: float, out) -> None:
    """At ``level``, which the configuration LP covers: when the owner's latest cover is two levels above it
    (``LNS_ABOVE``), the neighbourhood search (:func:`~sweepopt.coverage.price_lns.price_lns`) looks for lighter
    covers down to ``level + 1`` (``level`` itself is the branching's), and sends each as ``"cover"``; its
    summary goes as ``"lns"``.  A lighter cover the owner offers meanwhile replaces the one it searches from,
    and the owner's own search takes a share of the groups (``_SHARE``).  It takes at most ``LNS_SHARE`` of
    ``seconds``: the branching at ``level`` gets the rest."""
    if not USE_PRICE_LNS or not _offer_waiting(clp, level):
        return
    from .price_lns import price_lns

    sets, _OFFER["taken"] = _OFFER["sets"], _OFFER["serial"]

    def tried(rec: dict) -> None:
        _send(out, "progress", rec["level"], f"neighbourhood of robots {rec['free']}: {rec['status']}, "
              f"{rec['nodes']} nodes", time.perf_counter() - t0)

    def better(makespan: float):
        """The owner's latest cover, when it has not been taken and is lighter than the search's."""
        got = _untaken_offer()
        if got is None or float(clp.costs(got).max()) >= makespan - 1e-9:
            return None
        _OFFER["taken"] = _OFFER["serial"]
        return got

    r = price_lns(clp, sets, seconds=LNS_SHARE * seconds, lower=level + 1.0, progress=tried, better=better,
                  share=lambda: _SHARE["share"])
    if r.sets is not None:
        _send(out, "cover", r.makespan, r.sets, time.perf_counter() - t0)
        _OFFER["sets"], _OFFER["taken"] = r.sets, _OFFER["serial"]  # the search's own cover is its incumbent now
    _send(out, "lns", level, r.to_dict(), time.perf_counter() - t0)


def _lp_worker(model, seconds: float, out) -> None:
    """The LP job: the relaxation's optimum within ``seconds`` (see ``treecover.lp_relaxation_bound``)."""
    from .treecover import lp_relaxation_bound

    t0 = time.perf_counter()
    value, how = lp_relaxation_bound(model, seconds)
    _send(out, "lp", value, how, time.perf_counter() - t0)


def _regroup_worker(graph: nx.Graph, roots: list, sets: list, options: dict, out) -> None:
    """The regroup job: :func:`~sweepopt.coverage.regroup.regroup` with ``options``; sends its sets."""
    from .regroup import regroup

    t0 = time.perf_counter()
    r = regroup(graph, roots, sets, **options)
    _send(out, "regroup", r.sets, r.to_dict(), time.perf_counter() - t0)


class _SideProcess:
    """A job in a fresh interpreter (``python -m sweepopt.coverage.probe``): its pickled arguments go in
    on stdin, its messages (a pickled tuple per line) come back on stdout and wait in a queue."""

    #: whether the job's stdin stays open after the payload, for later messages (:meth:`BoundProbe.offer`)
    _listens = False

    def __init__(self, payload: tuple):
        self._payload = pickle.dumps(payload)
        self._lines: queue.Queue = queue.Queue()
        self._proc: subprocess.Popen | None = None
        self._t0 = 0.0
        self._outbox: queue.Queue = queue.Queue()

    def _tell(self, msg: tuple) -> None:
        """Send ``msg`` to a job that listens, by a writer thread, so that a job busy in a solver that holds its
        interpreter never makes the owner wait on a full pipe; a job that has ended is not told."""
        if self._listens and self._proc is not None and self._proc.poll() is None:
            self._outbox.put(pickle.dumps(msg))

    def _write_out(self, stdin) -> None:
        while True:
            data = self._outbox.get()
            if data is None:
                return
            try:
                stdin.write(data)
                stdin.flush()
            except (BrokenPipeError, OSError, ValueError):
                return

    def start(self):
        self._t0 = time.perf_counter()
        # the job's own models never probe; it stops when this process is gone
        env = {**os.environ, "SWEEPOPT_PROBE": "0", "SWEEPOPT_PROBE_PARENT": str(os.getpid())}
        self._proc = subprocess.Popen([sys.executable, "-m", "sweepopt.coverage.probe"], stdin=subprocess.PIPE,
                                      stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.write(self._payload)
        if self._listens:
            self._proc.stdin.flush()
            threading.Thread(target=self._write_out, args=(self._proc.stdin,), daemon=True).start()
        else:
            self._proc.stdin.close()
        stdout = self._proc.stdout

        def read() -> None:
            for line in stdout:
                self._lines.put(pickle.loads(base64.b64decode(line)))
            self._lines.put(("stopped", None, "exited", 0.0))

        threading.Thread(target=read, daemon=True).start()
        return self

    def _next(self, deadline: float):
        """The next message, or ``None`` when none arrives before ``deadline`` (a past deadline: only a message
        already there)."""
        try:
            left = deadline - time.perf_counter()
            return self._lines.get(timeout=left) if left > 0 else self._lines.get_nowait()
        except queue.Empty:
            return None

    def _final(self, kind: str, wait: float):
        """The job's one result message (a tuple starting with ``kind``), waiting ``wait`` seconds at most,
        then the process is stopped: ``None`` when none came, ``"ended"`` when it ended without one."""
        msg = self._next(time.perf_counter() + wait)
        self.stop()
        if msg is None:
            return None
        return msg if msg[0] == kind else "ended"

    def stop(self) -> None:
        if self._proc is not None:
            self._outbox.put(None)  # the writer thread, if any, ends
            if self._proc.poll() is None:
                self._proc.terminate()
            try:
                self._proc.wait(5)
            except subprocess.TimeoutExpired:  # pragma: no cover - a solver that ignores SIGTERM
                self._proc.kill()
                self._proc.wait()
            if self._proc.stdin is not None and not self._proc.stdin.closed:
                try:
                    self._proc.stdin.close()
                except (OSError, ValueError):  # pragma: no cover - the writer thread holds it or it is gone
                    pass
        self._proc = None

    def __del__(self) -> None:  # a side job never outlives its owner
        try:
            self.stop()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass


class LPBound(_SideProcess):
    """The LP relaxation of ``model`` solved in a side process; :meth:`collect` gives ``(value, how)``:
    the bound (``None`` if it was not solved in time) and which solver gave it, or why there is none.

    >>> from sweepopt.solve import LinearModel
    >>> m = LinearModel("half")
    >>> x = m.add_vars("x", 2, ub=1, integer=True, cost=[1, 1])
    >>> _ = m.add_row((x, [2, 2]), lb=1, name="cover")
    >>> LPBound(m, seconds=30).start().collect(wait=30)
    (0.5, 'simplex')
    """

    def __init__(self, model, seconds: float):
        self.seconds = float(seconds)
        super().__init__(("lp", model, self.seconds))

    def collect(self, wait: float = 0.0) -> tuple[float | None, str]:
        msg = self._final("lp", wait)
        if msg is None:
            return None, f"not solved beside the MIP ({time.perf_counter() - self._t0:.0f} s)"
        if msg == "ended":
            return None, "the side process ended without a result"
        _kind, value, how, _secs = msg
        return value, how


class RegroupBeside(_SideProcess):
    """A regrouping of ``sets`` in a side process (``options`` as for
    :func:`~sweepopt.coverage.regroup.regroup`, another seed than the main one); :meth:`collect` gives its
    sets and summary, or ``(None, {"stopped": why})``."""

    def __init__(self, graph: nx.Graph, roots: Sequence, sets: Sequence[set], options: dict):
        super().__init__(("regroup", graph, list(roots), [set(x) for x in sets], dict(options)))

    def collect(self, wait: float = 0.0) -> tuple[list[set] | None, dict]:
        msg = self._final("regroup", wait)
        if msg is None:
            return None, {"stopped": "not finished"}
        if msg == "ended":
            return None, {"stopped": "the side process ended without a result"}
        _kind, sets, info, _secs = msg
        return sets, info


class BoundProbe(_SideProcess):
    """A probe process over ``levels``; start it, let the main MIP run, then :meth:`collect`.

    >>> g = nx.path_graph([(0, j) for j in range(6)])
    >>> p = BoundProbe(g, [(0, 0), (0, 5)], None, probe_levels(2, 4), seconds=30).start()
    >>> r = p.collect(wait=30)
    >>> r.bound, r.cover_level, [level for level, _s, _how in r.infeasible]
    (3.0, 3.0, [2.0])
    """

    _listens = True

    def __init__(self, graph: nx.Graph, roots: Sequence, offsets, levels: list[float], seconds: float):
        self.levels = list(levels)
        self._offered: list | None = None
        self._given: float | None = None  # the level of the last cover :meth:`lighter` gave
        self.seconds = float(seconds)
        self._res = ProbeResult()
        self._done = False
        self._weights = {v: float(graph.nodes[v].get("weight", 1.0)) for v in graph}
        self._offsets = [0.0] * len(roots) if offsets is None else [float(o) for o in offsets]
        super().__init__(("levels", graph, list(roots), None if offsets is None else list(offsets), self.levels,
                          self.seconds))

    def _take(self, deadline: float) -> None:
        """Fold the messages that arrive before ``deadline`` into the result, up to the final one."""
        res = self._res
        while not self._done:
            msg = self._next(deadline)
            if msg is None:
                return
            kind, level, data, secs = msg
            if kind == "infeasible":
                res.infeasible.append((level, secs, data))
                res.bound = level + 1.0
                res.progress = ""  # a settled level's branching is no longer under way
            elif kind == "feasible":
                res.cover_sets, res.cover_level = [set(s) for s in data], level
                res.stopped, self._done = "cover found", True
            elif kind == "cover":  # a lighter cover than the owner offered; no level is settled by it
                if res.cover_level is None or level < res.cover_level:
                    res.cover_sets, res.cover_level = [set(s) for s in data], level
            elif kind == "lns":
                res.lns = data
            elif kind == "progress":
                res.progress = f"branch-and-price at T <= {level:g}: {data} after {secs:.1f} s"
            else:
                res.stopped, self._done = str(data), True

    def offer(self, sets: Sequence[set]) -> None:
        """Give the probe a cover (node sets per robot) as the incumbent its neighbourhood search starts from;
        one no lighter than the last offered (trees' weights sorted heaviest first, lexicographically) is not
        sent."""
        from .regroup import _lighter

        weights = [o + sum(self._weights.get(v, 1.0) for v in s) for o, s in zip(self._offsets, sets)]
        if self._offered is not None and not _lighter(weights, self._offered):
            return
        self._offered = weights
        self._tell(("incumbent", [set(s) for s in sets]))

    def share(self, j: int, m: int) -> None:
        """Leave the probe's neighbourhood search the groups whose place is ``j`` modulo ``m``: the owner searches
        the others (:func:`~sweepopt.coverage.price_lns.price_lns`, ``share``)."""
        self._tell(("share", (int(j), int(m))))

    def lighter(self, makespan: float) -> list[set] | None:
        """The probe's lightest cover so far (node sets per robot), without waiting, when it is lighter than
        ``makespan`` and was not given before; else ``None`` (a neighbourhood search's ``better``)."""
        self._take(0.0)
        res = self._res
        if res.cover_sets is None or res.cover_level is None or res.cover_level >= makespan - 1e-9:
            return None
        if self._given is not None and self._given <= res.cover_level + 1e-9:
            return None
        self._given = res.cover_level
        return [set(s) for s in res.cover_sets]

    def bound_now(self) -> float:
        """The probe's bound so far (without waiting): one above the levels it has proven infeasible."""
        self._take(0.0)
        return -math.inf if self._res.bound is None else self._res.bound

    def settled(self, incumbent: float = math.inf) -> bool:
        """Whether the probe has proven the optimum (without waiting): its bound meets ``incumbent``, every
        level it was given is infeasible (so the incumbent it started from is optimal), or it found a cover
        at the level just above the infeasible ones.  The main MIP can then stop."""
        res = self._res
        return self.bound_now() >= incumbent - 1e-9 or (
            res.bound is not None and (res.stopped == "levels" or res.cover_level == res.bound))

    def collect(self, wait: float = 0.0) -> ProbeResult:
        """What the probe has settled; ``wait`` seconds at most for its final message, then it is stopped."""
        self._take(time.perf_counter() + wait)
        if not self._done:
            self._res.stopped = "not finished" + (f"; {self._res.progress}" if self._res.progress else "")
        self.stop()
        self._res.seconds = time.perf_counter() - self._t0
        return self._res


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:  # the solve that started us is gone: nobody will read our lines
            os._exit(0)


def _die_with_parent() -> None:
    """On Linux, ask the kernel for SIGTERM when the parent dies: HiGHS holds the interpreter while it
    solves, so the watching thread alone would only notice between levels."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - a libc without prctl
        pass


def main() -> None:
    parent = int(os.environ.get("SWEEPOPT_PROBE_PARENT", os.getppid()))
    _die_with_parent()
    if os.getppid() != parent:  # the parent died before we asked
        return
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    kind, *args = pickle.load(sys.stdin.buffer)
    if kind == "levels":  # the owner may offer incumbents later on the same stream
        threading.Thread(target=_read_offers, args=(sys.stdin.buffer,), daemon=True).start()
    out = os.fdopen(os.dup(1), "w")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # a solver's banner goes nowhere, not into the messages
    {"lp": _lp_worker, "regroup": _regroup_worker, "levels": _levels_worker}[kind](*args, out)


if __name__ == "__main__":
    main()
