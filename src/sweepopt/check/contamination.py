"""Exact contamination simulation of a sweep (DESIGN.md, "Exact semantics").

``S_t`` is the union of the robots' footprints at step ``t``; ``F`` the free cells.

* ``C_0 = F \\ S_0``;
* ``C_{t+1}`` is every cell of ``P_t = F \\ (S_t ∩ S_{t+1})`` that is 4-connected within ``P_t`` to a cell
  of ``C_t``, minus ``S_{t+1}`` (the intruder is arbitrarily fast; a cell blocks only if it is seen at
  both ends of the step): :func:`spread`, the one rule that the checker and the planners share;
* a *recontamination* is a cell outside ``C_t`` that is in ``C_{t+1}``;
* the sweep is *secure* when ``C_T`` holds no cell but *sealed* ones (:func:`sealed_cells`): free cells
  that no robot of the team can reach (they lie in another 4-connected component of ``F``) nor see from
  any cell it can reach.  An intruder there can never leave nor be found, by any plan; the report counts
  such cells apart.  On a map whose free space is one component there are none, and secure means
  ``C_T`` is empty.

**Two kinds of recontamination.**  ``C_t`` is a union of components of ``F \\ S_t`` (true at ``t = 0`` and
kept by the rule), so every free cell next to ``C_t`` is seen at ``t``, and contamination leaves ``C_t``
only through ``D_t = S_t \\ S_{t+1}``, the cells seen at ``t`` and not at ``t + 1``.  An event is a
**breach** when some newly contaminated cell was clear and unseen at ``t`` (:func:`cleared_unseen`):
it lies behind the line, and contamination reached it through a gap.  Otherwise it is a **flicker**:
only cells of ``D_t`` at the line's edge were lost, cells the line sweeps again.

**Replay.**  Footprints are computed once per distinct cell of the plan (one vectorised call) and kept
as a table; a step updates per-cell sensor counts for the robots that moved only.  The same invariant
gives an exact shortcut: when no cell of ``D_t`` is next to ``C_t``, nothing can spread and ``C_{t+1} =
C_t \\ S_{t+1}``; only the other steps label ``P_t`` (:func:`spread`).  Nothing is done at a step where no
robot moves, nor once ``C_t`` is empty.

Where the line gave way: the *gate* of an event (:attr:`Recontamination.breach`) is the cells of ``D_t``
next to ``C_t`` in a component of ``P_t`` that reaches a recontaminated cell; the robots that saw them at
``t`` are the ones that opened the gap.  The gate is worked out only for the events kept in detail.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from ..grid import GridMap
from ..sensor import Sensor, footprints

__all__ = ["Recontamination", "Contamination", "simulate", "iter_contamination", "sensed_steps", "spread", "FootprintTable",
           "spread_lost", "cleared_unseen", "sealed_cells", "Breached", "BREACH", "FLICKER"]

_CROSS = ndimage.generate_binary_structure(2, 1)  # 4-connectivity


def spread(free: np.ndarray, shape: tuple[int, int], c_prev: np.ndarray, s_prev: np.ndarray,
           s_next: np.ndarray) -> np.ndarray:
    """``C_{t+1}`` from ``C_t``, ``S_t`` and ``S_{t+1}`` (flat bool arrays of length H*W): the rule itself.

    Every cell of ``P = F \\ (S_t ∩ S_{t+1})`` 4-connected within ``P`` to a cell of ``C_t``, minus
    ``S_{t+1}``.  Planners that must keep a line (the sweep executor) call this function, so that they
    and the checker apply one rule.

    >>> f = np.ones(4, bool)
    >>> c = np.array([0, 0, 0, 1], bool)
    >>> s0 = np.array([0, 1, 1, 0], bool); s1 = np.array([1, 1, 0, 0], bool)
    >>> spread(f, (1, 4), c, s0, s1).astype(int).tolist()    # (0, 2) is seen only at t: it lets C in
    [0, 0, 1, 1]
    """
    if not c_prev.any():
        return c_prev.copy()
    passable = free & ~(s_prev & s_next)
    lab, n = ndimage.label(passable.reshape(shape), structure=_CROSS)
    labels = lab.ravel()
    keep = np.zeros(n + 1, dtype=bool)
    keep[labels[c_prev]] = True
    keep[0] = False
    return keep[labels] & ~s_next


def sealed_cells(grid: GridMap, sensor: Sensor, starts: npt.ArrayLike) -> np.ndarray:
    """(H, W) mask of the free cells a team on ``starts`` can neither reach nor ever see.

    Reach: the 4-connected components of free space holding a start.  Sight: a cell outside them is
    seen from some reachable cell when it lies in the footprint of one within the sensor's range.

    >>> free = np.array([[1, 1, 0, 1], [1, 1, 0, 1]], bool)        # column 3 is walled off
    >>> sealed_cells(GridMap(~free), Sensor(1), [(0, 0)]).astype(int).tolist()
    [[0, 0, 0, 1], [0, 0, 0, 1]]
    """
    free = grid.free
    lab, _ = ndimage.label(free, structure=_CROSS)
    cells = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
    keep = np.unique(lab[cells[:, 0], cells[:, 1]])
    reach = np.isin(lab, keep[keep > 0])
    outside = free & ~reach
    if not outside.any():
        return outside
    r = sensor.range
    near = ndimage.binary_dilation(outside, structure=np.ones((2 * r + 1, 2 * r + 1), bool)) & reach
    seen = np.zeros(free.size, dtype=bool)
    if near.any():
        _, tgt = footprints(grid, sensor).pairs(np.argwhere(near))
        seen[tgt] = True
    return outside & ~seen.reshape(free.shape)


def cleared_unseen(free: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cells clear and not seen at a step: the area behind the line (flat bool arrays).

    ``C_t`` is a union of components of ``F \\ S_t``, so these cells are never next to ``C_t``: a step
    that contaminates one of them has broken the line; one that contaminates only cells seen at ``t``
    is a flicker at the line's edge.
    """
    return free & ~c & ~s



BREACH = "breach"
FLICKER = "flicker"
_KIND_CODE = {FLICKER: 1, BREACH: 2}


@dataclass(frozen=True, eq=False)
class Recontamination:
    """One recontamination event: cells cleared before ``step`` that are contaminated at ``step``.

    Attributes
    ----------
    step : int
        The step ``t + 1`` at which the cells are contaminated again (the gap opened between
        ``step - 1`` and ``step``).
    cells : ndarray, shape (k, 2)
        Every recontaminated cell, ``(row, col)``, in row-major order.
    breach : ndarray, shape (m, 2)
        The gate: cells seen at ``step - 1`` and not at ``step``, next to the contamination, through
        which it spread (where the line was broken, for a breach; the line's edge, for a flicker).
    robots : tuple of int
        Robots whose footprint at ``step - 1`` held a gate cell.
    kind : str
        ``"breach"`` (a cell clear and unseen at ``step - 1``, behind the line, was reached) or
        ``"flicker"`` (only cells seen at ``step - 1`` were lost).
    """

    step: int
    cells: np.ndarray
    breach: np.ndarray
    robots: tuple[int, ...]
    kind: str = BREACH

    @property
    def rows(self) -> tuple[int, ...]:
        """Grid rows of the recontaminated cells, sorted, without repetition."""
        return tuple(int(r) for r in np.unique(self.cells[:, 0]))


@dataclass(frozen=True, eq=False)
class Contamination:
    """The result of :func:`simulate`.

    Attributes
    ----------
    counts : ndarray, shape (T + 1,)
        Contaminated free cells at each step.
    new_counts : ndarray, shape (T + 1,)
        Recontaminated cells at each step (0 at step 0).
    events : tuple of Recontamination
        The events kept in detail (see :func:`simulate`), in time order.
    final : ndarray of bool, shape (H, W)
        ``C_T``: the cells still contaminated at the end.
    sealed : ndarray of bool, shape (H, W), or None
        The sealed cells (:func:`sealed_cells`): never reached nor seen; :attr:`left` leaves them out.
    masks : ndarray of bool, shape (T + 1, H, W), or None
        Every ``C_t``, when ``keep_masks=True``.
    kinds : ndarray of int8, shape (T + 1,), or None
        Per step: 0 no event, 1 a flicker, 2 a breach (every event, kept in detail or not).
    """

    counts: np.ndarray
    new_counts: np.ndarray
    events: tuple[Recontamination, ...]
    final: np.ndarray
    masks: np.ndarray | None = None
    kinds: np.ndarray | None = None

    sealed: np.ndarray | None = None

    @property
    def left(self) -> np.ndarray:
        """``C_T`` without the sealed cells: what a plan could have cleared and did not."""
        return self.final if self.sealed is None else self.final & ~self.sealed

    @property
    def secure(self) -> bool:
        """True when nothing but sealed cells is contaminated at the last step."""
        return not bool(self.left.any())

    @property
    def n_events(self) -> int:
        """Number of steps at which some cell was recontaminated (all of them, not only those kept)."""
        return int((self.new_counts > 0).sum())

    @property
    def breach_steps(self) -> np.ndarray:
        """Every step at which a breach happened."""
        return np.flatnonzero(self.kinds == _KIND_CODE[BREACH])

    @property
    def flicker_steps(self) -> np.ndarray:
        """Every step at which only a flicker happened."""
        return np.flatnonzero(self.kinds == _KIND_CODE[FLICKER])

    @property
    def n_breaches(self) -> int:
        return int(len(self.breach_steps))

    @property
    def n_flickers(self) -> int:
        return int(len(self.flicker_steps))

    @property
    def first(self) -> Recontamination | None:
        """The first recontamination event kept in detail, or None."""
        return self.events[0] if self.events else None

    @property
    def first_breach(self) -> Recontamination | None:
        """The first breach kept in detail, or None."""
        return next((ev for ev in self.events if ev.kind == BREACH), None)

    @property
    def last_step(self) -> int:
        return len(self.counts) - 1


def sensed_steps(grid: GridMap, sensor: Sensor, positions: npt.ArrayLike, chunk: int = 128
                 ) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(t, S_t)`` with ``S_t`` a flat bool array (H*W), computing the footprints in chunks."""
    pos = np.asarray(positions, dtype=np.int64)
    fp = footprints(grid, sensor)
    for s in range(0, len(pos), chunk):
        masks = fp.step_masks(pos[s : s + chunk])
        for k in range(len(masks)):
            yield s + k, masks[k]


class FootprintTable:
    """The footprint of every distinct cell of a plan, computed in one vectorised call (CSR layout)."""

    def __init__(self, grid: GridMap, sensor: Sensor, flat_positions: np.ndarray) -> None:
        w = grid.width
        self.cells, self.index = np.unique(flat_positions, return_inverse=True)
        self.index = self.index.reshape(flat_positions.shape)
        owner, target = footprints(grid, sensor).pairs(np.stack([self.cells // w, self.cells % w], axis=1))
        if len(owner) > 1 and (np.diff(owner) < 0).any():
            order = np.argsort(owner, kind="stable")
            owner, target = owner[order], target[order]
        self.target = target
        self.start = np.searchsorted(owner, np.arange(len(self.cells) + 1))

    def gather(self, ids: np.ndarray) -> np.ndarray:
        """Flat cells sensed from the distinct cells ``ids`` (with repetition where footprints overlap)."""
        lo, hi = self.start[ids], self.start[ids + 1]
        lens = hi - lo
        total = int(lens.sum())
        if total == 0:
            return self.target[:0]
        offs = np.repeat(lo - np.cumsum(lens) + lens, lens) + np.arange(total)
        return self.target[offs]


def _neighbours(idx: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The 4-neighbours on the map of flat cells ``idx``, as flat indices (no wrapping at row ends)."""
    h, w = shape
    col = idx % w
    parts = (idx[idx >= w] - w, idx[idx < (h - 1) * w] + w, idx[col > 0] - 1, idx[col < w - 1] + 1)
    return np.concatenate(parts)


_FLOOD_ROUNDS = 12
"""Frontier rounds a local flood may take before :func:`spread` labels the whole map instead."""


class Breached(Exception):
    """Raised by :func:`spread_lost` when contamination reaches a cell of its ``stop`` mask."""


def _flood(free: np.ndarray, shape: tuple[int, int], c_prev: np.ndarray, s_prev: np.ndarray,
           s_next: np.ndarray, lost: np.ndarray, stop: np.ndarray | None = None) -> np.ndarray | None:
    """The cells that :func:`spread` adds to ``C_t``, found from the cells lost next to it, or None.

    Exact by the invariant of the module docstring: ``C_t`` spreads only into cells of ``D_t`` (``lost``)
    next to it and on through ``P_t \\ C_t``.  Returns the flat cells of ``P_t \\ C_t`` so reached (some
    may be in ``S_{t+1}``), or None when the flood is still growing after ``_FLOOD_ROUNDS`` rounds (a
    wide breach: the caller labels the map instead).
    """
    # a lost cell seeds the flood if one of its neighbours is contaminated
    k = len(lost)
    h, w = shape
    col = lost % w
    has = np.zeros(k, dtype=bool)
    for ok, d in ((lost >= w, -w), (lost < (h - 1) * w, w), (col > 0, -1), (col < w - 1, 1)):
        j = np.flatnonzero(ok)
        has[j[c_prev[lost[j] + d]]] = True
    frontier = np.unique(lost[has])
    if not len(frontier):
        return frontier
    if stop is not None and (stop[frontier] & ~s_next[frontier]).any():
        raise Breached
    reached = [frontier]
    mark = np.zeros(free.shape, dtype=bool)
    mark[frontier] = True
    for _ in range(_FLOOD_ROUNDS):
        cand = _neighbours(frontier, shape)
        cand = cand[free[cand] & ~(s_prev[cand] & s_next[cand]) & ~c_prev[cand] & ~mark[cand]]
        if not len(cand):
            return np.concatenate(reached)
        frontier = np.unique(cand)
        if stop is not None and (stop[frontier] & ~s_next[frontier]).any():
            raise Breached
        mark[frontier] = True
        reached.append(frontier)
    return None


def spread_lost(free: np.ndarray, shape: tuple[int, int], c_prev: np.ndarray, s_prev: np.ndarray,
                s_next: np.ndarray, lost: np.ndarray, stop: np.ndarray | None = None) -> np.ndarray:
    """:func:`spread`, found from the cells lost at the step: the same ``C_{t+1}``, usually much faster.

    ``lost`` holds the flat cells of ``S_t \\ S_{t+1}`` (or a superset of them among ``S_t``): the only
    cells through which contamination can leave ``C_t``.  A local flood from them decides the step;
    a flood that keeps growing (a wide breach) falls back to labelling the whole map.  With ``stop`` (a
    flat mask), raises :class:`Breached` as soon as the flood reaches a cell of it not seen at ``t + 1``
    (a planner that only wants moves keeping ``stop`` clear need not finish the flood).

    >>> f = np.ones(4, bool)
    >>> c = np.array([0, 0, 0, 1], bool)
    >>> s0 = np.array([0, 1, 1, 0], bool); s1 = np.array([1, 1, 0, 0], bool)
    >>> spread_lost(f, (1, 4), c, s0, s1, np.array([2])).astype(int).tolist()
    [0, 0, 1, 1]
    """
    if not c_prev.any():
        return c_prev.copy()
    lost = np.asarray(lost, dtype=np.int64)
    lost = lost[s_prev[lost] & ~s_next[lost]]
    added = _flood(free, shape, c_prev, s_prev, s_next, lost, stop)
    if added is None:
        out = spread(free, shape, c_prev, s_prev, s_next)
        if stop is not None and (out & stop).any():
            raise Breached
        return out
    out = c_prev.copy()
    out[added] = True
    out &= ~s_next
    return out


@dataclass
class _Step:
    """What the replay knows after step ``t``.  ``c`` and ``s`` are the replay's own arrays: copy to keep.

    ``c_prev``, ``s_prev`` and ``labelled`` are set only at a step where :func:`spread` was applied (the
    only steps at which cells can be recontaminated), with ``added``, the flat cells of ``C_{t+1} \\ C_t``.
    """

    t: int
    c: np.ndarray
    s: np.ndarray
    n_contaminated: int
    c_prev: np.ndarray | None = None
    s_prev: np.ndarray | None = None
    labelled: bool = False
    added: np.ndarray | None = None


def _replay(grid: GridMap, sensor: Sensor, positions: np.ndarray) -> Iterator[_Step]:
    """Step through the contamination rule (module docstring), exactly, with the shortcuts it allows."""
    h, w = grid.shape
    size = h * w
    free = grid.free.ravel()
    n_steps, n = positions.shape[:2]
    if n_steps == 0:
        return
    flat = positions[..., 0] * w + positions[..., 1]
    table = FootprintTable(grid, sensor, flat)
    ids = table.index
    moved = ids[1:] != ids[:-1]  # (T, N): robot i changes cell between steps t and t + 1
    any_moved = moved.any(axis=1)
    # near[k]: flat neighbours of cell k (wrapping at row ends is a harmless false alarm, see below)
    shifts = np.array([-w, -1, 1, w], dtype=np.int64)

    counts = np.bincount(table.gather(ids[0]), minlength=size).astype(np.int32)
    s = counts > 0
    c = free & ~s
    n_c = int(np.count_nonzero(c))
    yield _Step(0, c, s, n_c)
    for t in range(1, n_steps):
        if not n_c or not any_moved[t - 1]:
            yield _Step(t, c, s, n_c)  # nothing spreads: C empty, or S_{t+1} = S_t
            continue
        who = np.flatnonzero(moved[t - 1])
        old = table.gather(ids[t - 1, who])
        new = table.gather(ids[t, who])
        s_prev = s.copy()
        np.add.at(counts, np.concatenate([old, new]), np.repeat(np.array([-1, 1], np.int32), [len(old), len(new)]))
        s[old] = counts[old] > 0
        s[new] = True
        lost = old[~s[old]]  # D_t = S_t \ S_{t+1}: only old footprint cells can leave S
        # Exact shortcut: C_t is a union of components of F \ S_t, so it can spread only through a cell
        # of D_t next to it.  A false neighbour (across a row end) only costs a label, never exactness.
        touching = False
        if len(lost):
            nb = (lost[:, None] + shifts[None, :]).ravel()
            nb = nb[(nb >= 0) & (nb < size)]
            touching = bool(c[nb].any())
        if not touching:
            hit = new[c[new]]
            if len(hit):
                c[hit] = False
                n_c = int(np.count_nonzero(c))
            yield _Step(t, c, s, n_c)
            continue
        c_prev = c
        reached = _flood(free, (h, w), c_prev, s_prev, s, lost)
        if reached is None:
            c = spread(free, (h, w), c_prev, s_prev, s)
            added = np.flatnonzero(c & ~c_prev)
        else:
            c = c_prev.copy()
            added = reached[~s[reached]]  # reached cells lie outside C_t; those seen at t + 1 stay clear
            c[added] = True
            c[new] = False
        n_c = int(np.count_nonzero(c))
        yield _Step(t, c, s, n_c, c_prev=c_prev, s_prev=s_prev, labelled=True, added=added)


def iter_contamination(grid: GridMap, sensor: Sensor, positions: npt.ArrayLike
                       ) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """Yield ``(t, contaminated (H, W), sensed (H, W))`` step by step (fresh arrays, the plan's masks not stored).

    >>> g = GridMap(np.zeros((1, 4), bool))
    >>> [int(c.sum()) for _, c, _ in iter_contamination(g, Sensor(1), [[(0, 1)], [(0, 2)]])]
    [1, 0]
    """
    pos = np.asarray(positions, dtype=np.int64)
    shape = grid.shape
    for st in _replay(grid, sensor, pos):
        yield st.t, st.c.reshape(shape).copy(), st.s.reshape(shape).copy()


def _gate(grid: GridMap, sensor: Sensor, positions: np.ndarray, t: int, new: np.ndarray,
          c_prev: np.ndarray, s_prev: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """Gate cells and responsible robots of the event at step ``t`` (flat arrays in, (m, 2) out)."""
    h, w = grid.shape
    free = grid.free.ravel()
    lab, _ = ndimage.label((free & ~(s_prev & s)).reshape(h, w), structure=_CROSS)
    labels = lab.ravel()
    near = ndimage.binary_dilation(c_prev.reshape(h, w), structure=_CROSS).ravel()
    hit = np.zeros(labels.max() + 1, dtype=bool)
    hit[labels[new]] = True
    hit[0] = False
    cand = s_prev & ~s & free & near & ~c_prev & hit[labels]
    flat = np.flatnonzero(cand)
    owner, target = footprints(grid, sensor).pairs(positions[t - 1])
    robots = [int(i) for i in np.unique(owner[cand[target]])]
    cells = np.stack([flat // w, flat % w], axis=1) if len(flat) else np.zeros((0, 2), np.int64)
    return cells, tuple(robots)


def simulate(grid: GridMap, sensor: Sensor, positions: npt.ArrayLike, *, keep_masks: bool = False,
             max_events: int = 100, max_breaches: int = 0, max_flickers: int = 0) -> Contamination:
    """Simulate contamination over a sweep's positions.

    Parameters
    ----------
    grid, sensor
        The map and the robots' sensor.
    positions : array_like, shape (T + 1, N, 2)
        Robot cells per step (as :meth:`sweepopt.plan.Plan.positions`); assumed legal (free cells).
    keep_masks : bool
        Keep every step's contaminated mask in :attr:`Contamination.masks` (for figures).
    max_events, max_breaches, max_flickers : int
        Which events are kept in detail (cells, gate, robots): an event is kept when it is one of the
        first ``max_events`` events, one of the first ``max_breaches`` breaches or one of the first
        ``max_flickers`` flickers.
        Every event is counted and classified (:attr:`Contamination.kinds`) whatever these are.

    Returns
    -------
    Contamination

    Examples
    --------
    A 3-wide corridor swept by one robot at range 1 is secure:

    >>> g = GridMap(np.zeros((5, 3), bool))
    >>> walk = [[(r, 1)] for r in range(5)]
    >>> simulate(g, Sensor(1), walk).secure
    True
    """
    pos = np.asarray(positions, dtype=np.int64)
    h, w = grid.shape
    n_steps = len(pos)
    free = grid.free.ravel()
    counts = np.zeros(n_steps, dtype=np.int64)
    new_counts = np.zeros(n_steps, dtype=np.int64)
    kinds = np.zeros(n_steps, dtype=np.int8)
    masks = np.zeros((n_steps, h, w), dtype=bool) if keep_masks else None
    events: list[Recontamination] = []
    seen = {BREACH: 0, FLICKER: 0}  # events of each kind before the current one
    extra = {BREACH: max_breaches, FLICKER: max_flickers}
    c = free & False
    for st in _replay(grid, sensor, pos):
        t, c = st.t, st.c
        counts[t] = st.n_contaminated
        if masks is not None:
            masks[t] = c.reshape(h, w)
        if not st.labelled:
            continue
        added = st.added
        k = len(added)
        if not k:
            continue
        new_counts[t] = k
        behind = cleared_unseen(free[added], st.c_prev[added], st.s_prev[added])
        kind = BREACH if behind.any() else FLICKER
        kinds[t] = _KIND_CODE[kind]
        detail = seen[BREACH] + seen[FLICKER] < max_events or seen[kind] < extra[kind]
        seen[kind] += 1
        if detail:
            new = np.zeros(h * w, dtype=bool)
            new[added] = True
            flat = np.flatnonzero(new)  # row-major order
            cells = np.stack([flat // w, flat % w], axis=1)
            gate, robots = _gate(grid, sensor, pos, t, new, st.c_prev, st.s_prev, st.s)
            events.append(Recontamination(step=t, cells=cells, breach=gate, robots=robots, kind=kind))
    sealed = sealed_cells(grid, sensor, pos[0]) if n_steps and pos.shape[1] else None
    return Contamination(counts=counts, new_counts=new_counts, events=tuple(events),
                         final=c.reshape(h, w).copy(), masks=masks, kinds=kinds, sealed=sealed)
