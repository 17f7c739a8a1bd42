"""Compaction: every move of a secure sweep as early as the line allows (waits pushed to the end).

The executor's plan waits where a robot's chain was not yet in place *as the executor saw it*: it
holds a move back on the first doubt and moves the team stage by stage.  Many of those waits are not
needed.  Compaction pulls moves earlier one step at a time and keeps a pull only when the checker's
own rule (:func:`..check.contamination.spread_lost`) says the plan stays at least as clear:

* a pull at step ``t`` of robot ``i`` (it waits from ``t - 1`` to ``t`` and moves from ``t`` to ``t + 1``)
  makes it move from ``t - 1`` to ``t`` and wait after; only its cell at ``t`` changes;
* it is kept when no two robots then share a cell or swap, and the contaminated sets at ``t`` and
  ``t + 1`` of the changed plan lie inside those of the plan before the pass (``C'_t ⊆ C_t``,
  ``C'_{t+1} ⊆ C_{t+1}``).  The rule is monotone in ``C`` (a larger contaminated set never spreads to
  less) and the positions after ``t + 1`` are unchanged, so ``C'_u ⊆ C_u`` at every later step: the
  plan ends at least as clear (secure stays secure) and no cell is contaminated at a step the
  plan before had it clear.

One forward pass walks the steps once and tries each robot that waits before a move: all of them
together first, then one by one.  A pulled move leaves its wait one step later, where the same pass
may pull the next move, so a wait travels to the end of the robot's walk in one pass; each pass takes
one wait of every run of waits.  Passes repeat until none is pulled or the deadline comes (a pass cut
short is as valid as a whole one: what it did not reach is the plan before it).  Each robot's path then
ends at its last move, so a wait pushed past it is no longer counted (the checker counts the waits before
each robot's last step), and the mission ends at the last move of any robot.

Moves are never added, dropped or reordered: the distance walked, the cells and the sync points stay
the same; the mission time never grows, and the waiting falls by as many steps as the robots' last moves
came earlier.  maze-32-32-4 at R = 2 (right to left, 7 robots): mission 156 -> 154, waiting 552 -> 344,
distance 540 (``benchmarks/bench_sweep_maps.py`` prints both).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..check.contamination import FootprintTable, iter_contamination, spread_lost
from ..grid import GridMap
from ..sensor import Sensor

__all__ = ["compact", "Compaction", "waits"]


@dataclass
class Compaction:
    """What a compaction did: ``paths`` (map cells, each ending at the robot's last move), the passes
    made, the moves pulled earlier, the mission and waiting before and after, and why it stopped:
    ``converged`` (a pass pulled nothing), ``slow`` (see :data:`SLOW_GAIN`), ``time`` or ``passes``."""

    paths: tuple[np.ndarray, ...]
    passes: int = 0
    pulled: int = 0
    mission_before: int = 0
    mission_after: int = 0
    waiting_before: int = 0
    waiting_after: int = 0
    stopped: str = "converged"
    seconds: float = 0.0
    per_pass: list[int] = field(default_factory=list)
    """The waiting after each pass."""

    def summary(self) -> dict:
        return {"passes": self.passes, "pulled": self.pulled, "mission_before": self.mission_before,
                "mission_after": self.mission_after, "waiting_before": self.waiting_before,
                "waiting_after": self.waiting_after, "stopped": self.stopped, "seconds": round(self.seconds, 3)}


def waits(paths: Sequence[np.ndarray]) -> int:
    """The waits before each robot's last step, summed (the checker's ``total_waiting``)."""
    return int(sum((np.abs(np.diff(np.asarray(p), axis=0)).sum(axis=1) == 0).sum() for p in paths if len(p) > 1))


def _waiting(ids: np.ndarray) -> int:
    """:func:`waits` of the paths ``ids`` would give, each ended at its robot's last move."""
    moved = ids[1:] != ids[:-1]
    if not len(moved):
        return 0
    any_move = moved.any(axis=0)
    last = len(moved) - 1 - np.argmax(moved[::-1], axis=0)
    return int(((last + 1) * any_move - moved.sum(axis=0)).sum())


def _trimmed(flat: np.ndarray, w: int) -> tuple[np.ndarray, ...]:
    """Per robot its cells up to its last move (map cells, ``(k, 2)``)."""
    moved = flat[1:] != flat[:-1]
    out = []
    for i in range(flat.shape[1]):
        steps = np.flatnonzero(moved[:, i])
        end = int(steps[-1]) + 2 if len(steps) else 1
        col = flat[:end, i]
        out.append(np.stack([col // w, col % w], axis=1))
    return tuple(out)


def compact(grid: GridMap, sensor: Sensor, paths: Sequence[np.ndarray], *, deadline: float | None = None,
            max_passes: int | None = None) -> Compaction:
    """Pull every move of ``paths`` (map cells per robot) as early as the line allows; see the module docstring.

    ``deadline``: a ``time.perf_counter()`` time at which to stop (the pass under way stops where it is);
    ``max_passes``: at most so many passes.  The plan should be conflict-free; a plan that is not secure
    is compacted all the same (it ends no more contaminated than before).

    >>> import numpy as np
    >>> from sweepopt import GridMap, Sensor
    >>> g = GridMap(np.zeros((6, 1), bool))           # a corridor one cell wide, one robot at R = 1
    >>> walk = [[0, 0], [0, 0], [0, 0], [1, 0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0]]
    >>> out = compact(g, Sensor(1), [np.array(walk)])
    >>> out.paths[0].tolist()                         # nothing needs the waits: the walk goes straight on
    [[0, 0], [1, 0], [2, 0], [3, 0], [4, 0], [5, 0]]
    >>> (out.mission_before, out.mission_after, out.waiting_before, out.waiting_after)
    (8, 5, 3, 0)
    """
    t_start = time.perf_counter()
    h, w = grid.shape
    n = len(paths)
    horizon = max(len(p) for p in paths) - 1
    pos = np.empty((horizon + 1, n, 2), dtype=np.int64)
    for i, p in enumerate(paths):
        p = np.asarray(p, dtype=np.int64).reshape(-1, 2)
        pos[: len(p), i] = p
        pos[len(p):, i] = p[-1]
    flat = pos[..., 0] * w + pos[..., 1]
    table = FootprintTable(grid, sensor, flat)
    ids = table.index.copy()  # (T + 1, N) distinct-cell index per robot and step; compaction keeps the cells
    out = Compaction(paths=tuple(np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in paths),
                     mission_before=horizon, mission_after=horizon, waiting_before=waits(paths))
    out.waiting_after = out.waiting_before
    if horizon < 2:
        return out  # a wait needs a move after it and a step before: nothing to pull
    while max_passes is None or out.passes < max_passes:
        if deadline is not None and time.perf_counter() >= deadline:
            out.stopped = "time"
            break
        pulled, finished = _pass(grid, sensor, table, ids, deadline)
        out.passes += 1
        out.pulled += pulled
        # the steps after the last move of every robot add nothing
        moving = (ids[1:] != ids[:-1]).any(axis=1)
        last = int(np.flatnonzero(moving)[-1]) + 1 if moving.any() else 0
        ids = ids[: last + 1]
        out.per_pass.append(_waiting(ids))
        if not finished:
            out.stopped = "time"
            break
        if not pulled:
            break
        gains = -np.diff([out.waiting_before] + out.per_pass)[-SLOW_PASSES:]
        if len(gains) == SLOW_PASSES and (gains < SLOW_GAIN * max(out.waiting_before, 1)).all():
            out.stopped = "slow"
            break
    else:
        out.stopped = "passes"
    if out.pulled:
        out.paths = _trimmed(table.cells[ids], w)
        out.mission_after = len(ids) - 1
        out.waiting_after = waits(out.paths)
    out.seconds = time.perf_counter() - t_start
    return out


class _Sensed:
    """Per-cell sensor counts of one step's positions, updated robot by robot (``S_t`` is ``count > 0``)."""

    def __init__(self, table: FootprintTable, row: np.ndarray, size: int) -> None:
        self.table = table
        self.count = np.bincount(table.gather(row), minlength=size).astype(np.int32)
        self.s = self.count > 0

    def copy(self) -> "_Sensed":
        other = object.__new__(_Sensed)
        other.table, other.count, other.s = self.table, self.count.copy(), self.s.copy()
        return other

    def move(self, old: np.ndarray, new: np.ndarray) -> None:
        """Robots leave the distinct cells ``old`` for ``new``."""
        a, b = self.table.gather(old), self.table.gather(new)
        np.subtract.at(self.count, a, 1)
        np.add.at(self.count, b, 1)
        self.s[a] = self.count[a] > 0
        self.s[b] = True


SLOW_PASSES = 3
SLOW_GAIN = 0.002
"""Compaction stops (``stopped = "slow"``) after this many passes in a row that each cut the waiting
by less than this share of the waiting it started with: on lak303d at R = 4 194 passes took 445 s
to cut 34692 to 34165 (1.5 %); most of the time went to passes of a few dozen steps each."""

WINDOW = 8
"""Steps a move may be pulled back at once: a wait of up to this many steps travels past a move in one
pass (one step at a time, den312d at R = 2 took 160 passes and 30 s)."""


def _pass(grid: GridMap, sensor: Sensor, table: FootprintTable, ids: np.ndarray,
          deadline: float | None, window: int = WINDOW) -> tuple[int, bool]:
    """One forward pass over ``ids`` (modified in place); returns the moves pulled and whether it
    reached the end (False: the deadline cut it, the plan is valid all the same).

    At step ``t`` a robot that waits from ``t - j`` to ``t`` and moves from ``t`` to ``t + 1`` may make that
    move from ``t - j`` to ``t - j + 1`` (``j <= window``): its cell at ``t - j + 1 .. t`` changes, and the
    new plan's contamination is worked out again from ``t - j`` and compared with the plan before the
    pass up to ``t + 1``.  ``j`` is tried at its largest, then 1.
    """
    t_end = len(ids) - 1
    free, shape = grid.free.ravel(), grid.shape
    size = free.size
    if t_end < 2:
        return 0, True
    # the plan before the pass, replayed by the checker step by step beside the new one
    cells = table.cells[ids]
    before = (c.ravel() for _, c, _ in iter_contamination(grid, sensor, np.stack([cells // shape[1], cells % shape[1]], -1)))
    old = {0: next(before), 1: next(before)}
    sensed = {0: _Sensed(table, ids[0], size)}              # S_u of the new plan (last window + 2 steps)
    cont = {0: free & ~sensed[0].s}                         # C_u of the new plan
    pulled = 0
    for t in range(1, t_end):
        if deadline is not None and time.perf_counter() >= deadline:
            return pulled, False
        old[t + 1] = next(before)
        sensed[t] = _advance(sensed[t - 1], ids[t - 1], ids[t])
        cont[t] = _step(free, shape, table, cont[t - 1], sensed[t - 1].s, sensed[t].s, ids[t - 1], ids[t])
        nxt = _advance(sensed[t], ids[t], ids[t + 1])
        for i in np.flatnonzero((ids[t - 1] == ids[t]) & (ids[t] != ids[t + 1])):
            a, b = ids[t, i], ids[t + 1, i]
            run = 1
            while run < min(window, t - 1) and ids[t - run - 1, i] == a:
                run += 1
            for j in dict.fromkeys((run, 1)):
                trial = _pull(free, shape, table, ids, sensed, cont, old, nxt, t, i, j, a, b)
                if trial is None:
                    continue
                for u, (sn, cn) in trial.items():
                    ids[u, i] = b
                    sensed[u], cont[u] = sn, cn
                pulled += 1
                break
        for d in (sensed, cont, old):
            d.pop(t - window - 1, None)
    return pulled, True


def _advance(sn: "_Sensed", row_prev: np.ndarray, row_next: np.ndarray) -> "_Sensed":
    """The sensor counts of ``row_next`` from those of ``row_prev``."""
    out = sn.copy()
    moved = np.flatnonzero(row_prev != row_next)
    if len(moved):
        out.move(row_prev[moved], row_next[moved])
    return out


def _pull(free, shape, table, ids, sensed, cont, old, nxt, t, i, j, a, b) -> dict | None:
    """Robot ``i`` on ``b`` from ``t - j + 1`` to ``t`` (it waited on ``a``): the new sensor counts and
    contamination of those steps, or None when that makes robots meet or lets contamination where the
    plan before the pass had none (up to ``t + 1``)."""
    lo = t - j + 1
    others = np.arange(ids.shape[1]) != i
    if (ids[lo:t + 1, others] == b).any():
        return None  # a robot stands on b meanwhile
    if ((ids[lo - 1, others] == b) & (ids[lo, others] == a)).any():
        return None  # one crosses from b to a as i moves
    out = {}
    c, s_prev, row_prev = cont[lo - 1], sensed[lo - 1].s, ids[lo - 1]
    for u in range(lo, t + 1):
        sn = sensed[u].copy()
        sn.move(np.array([a]), np.array([b]))
        row = ids[u].copy()
        row[i] = b
        c = _step(free, shape, table, c, s_prev, sn.s, row_prev, row)
        if (c & ~old[u]).any():
            return None
        out[u] = (sn, c)
        s_prev, row_prev = sn.s, row
    c = _step(free, shape, table, c, s_prev, nxt.s, row_prev, ids[t + 1])
    if (c & ~old[t + 1]).any():
        return None
    return out


def _step(free: np.ndarray, shape: tuple[int, int], table: FootprintTable, c: np.ndarray, s_prev: np.ndarray,
          s_next: np.ndarray, row_prev: np.ndarray, row_next: np.ndarray) -> np.ndarray:
    """C_{t+1} from C_t by the checker's rule, found from the footprints of the robots that moved."""
    moved = np.flatnonzero(row_prev != row_next)
    if not len(moved) or not c.any():
        return c.copy()
    return spread_lost(free, shape, c, s_prev, s_next, table.gather(row_prev[moved]))
