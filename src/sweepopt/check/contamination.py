"""Exact contamination simulation of a sweep (DESIGN.md, "Exact semantics").

``S_t`` is the union of the robots' footprints at step ``t``; ``F`` the free cells.

* ``C_0 = F \\ S_0``;
* ``C_{t+1}`` is every cell of ``P_t = F \\ (S_t ∩ S_{t+1})`` that is 4-connected within ``P_t`` to a cell
  of ``C_t``, minus ``S_{t+1}`` (the intruder is arbitrarily fast; a cell blocks only if it is seen at
  both ends of the step);
* a *recontamination* is a cell outside ``C_t`` that is in ``C_{t+1}``;
* the sweep is *secure* when ``C_T`` is empty.

Each step labels ``P_t`` once with :func:`scipy.ndimage.label` and keeps the labels that meet ``C_t``.
Two shortcuts keep it exact: nothing spreads once ``C_t`` is empty, and ``C_{t+1} = C_t`` when
``S_{t+1} = S_t`` (``C_t`` is then already a union of components of ``F \\ S_t``).

Where the line gave way (the *breach*): every clear cell next to ``C_t`` is in ``S_t``, so contamination
leaves ``C_t`` only through cells seen at ``t`` and not at ``t + 1``.  The breach of an event is those
cells, next to ``C_t``, in a component of ``P_t`` that reaches a recontaminated cell; the robots that
saw them at ``t`` are the ones that opened the gap.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import ndimage

from ..grid import GridMap
from ..sensor import Sensor, footprints

__all__ = ["Recontamination", "Contamination", "simulate", "iter_contamination", "sensed_steps", "spread",
           "cleared_unseen"]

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


def cleared_unseen(free: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cells clear and not seen at a step: the area behind the line (flat bool arrays).

    ``C_t`` is a union of components of ``F \\ S_t``, so these cells are never next to ``C_t``: a step
    that contaminates one of them has broken the line; one that contaminates only cells seen at ``t``
    is a flicker at the line's edge.
    """
    return free & ~c & ~s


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
        Cells seen at ``step - 1`` and not at ``step``, next to the contamination, through which it
        spread: where the line was broken.
    robots : tuple of int
        Robots whose footprint at ``step - 1`` held a breach cell.
    """

    step: int
    cells: np.ndarray
    breach: np.ndarray
    robots: tuple[int, ...]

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
        The first ``max_events`` recontamination events, in time order.
    final : ndarray of bool, shape (H, W)
        ``C_T``: the cells still contaminated at the end.
    masks : ndarray of bool, shape (T + 1, H, W), or None
        Every ``C_t``, when ``keep_masks=True``.
    """

    counts: np.ndarray
    new_counts: np.ndarray
    events: tuple[Recontamination, ...]
    final: np.ndarray
    masks: np.ndarray | None = None

    @property
    def secure(self) -> bool:
        """True when nothing is contaminated at the last step."""
        return not bool(self.final.any())

    @property
    def n_events(self) -> int:
        """Number of steps at which some cell was recontaminated (all of them, not only those kept)."""
        return int((self.new_counts > 0).sum())

    @property
    def first(self) -> Recontamination | None:
        """The first recontamination event, or None."""
        return self.events[0] if self.events else None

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


def _core(grid: GridMap, sensor: Sensor, positions: np.ndarray
          ) -> Iterator[tuple[int, np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None]]:
    """Yield ``(t, C_t, S_t, C_{t-1}, S_{t-1}, labels of P_{t-1})`` as flat arrays (None at t = 0).

    ``labels`` is None when it was not needed (no spread computed).
    """
    free = grid.free.ravel()
    h, w = grid.shape
    c_prev = s_prev = p_prev = None
    for t, s in sensed_steps(grid, sensor, positions):
        labels = None
        if t == 0:
            c = free & ~s
        elif not c_prev.any():
            c = c_prev
        elif np.array_equal(p_prev, positions[t]) or np.array_equal(s, s_prev):
            c = c_prev
        else:
            passable = free & ~(s_prev & s)
            lab, n = ndimage.label(passable.reshape(h, w), structure=_CROSS)
            labels = lab.ravel()
            keep = np.zeros(n + 1, dtype=bool)
            keep[labels[c_prev]] = True
            keep[0] = False
            c = keep[labels] & ~s
        yield t, c, s, c_prev, s_prev, labels
        c_prev, s_prev, p_prev = c, s, positions[t]


def iter_contamination(grid: GridMap, sensor: Sensor, positions: npt.ArrayLike
                       ) -> Iterator[tuple[int, np.ndarray, np.ndarray]]:
    """Yield ``(t, contaminated (H, W), sensed (H, W))`` step by step, storing nothing.

    >>> g = GridMap(np.zeros((1, 4), bool))
    >>> [int(c.sum()) for _, c, _ in iter_contamination(g, Sensor(1), [[(0, 1)], [(0, 2)]])]
    [1, 0]
    """
    pos = np.asarray(positions, dtype=np.int64)
    shape = grid.shape
    for t, c, s, *_ in _core(grid, sensor, pos):
        yield t, c.reshape(shape), s.reshape(shape)


def _breach(grid: GridMap, sensor: Sensor, positions: np.ndarray, t: int, new: np.ndarray,
            c_prev: np.ndarray, s_prev: np.ndarray, s: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
    """Breach cells and responsible robots of the event at step ``t`` (flat arrays in, (m, 2) out)."""
    h, w = grid.shape
    near = ndimage.binary_dilation(c_prev.reshape(h, w), structure=_CROSS).ravel()
    hit = np.zeros(labels.max() + 1, dtype=bool)
    hit[labels[new]] = True
    hit[0] = False
    cand = s_prev & ~s & grid.free.ravel() & near & ~c_prev & hit[labels]
    flat = np.flatnonzero(cand)
    owner, target = footprints(grid, sensor).pairs(positions[t - 1])
    robots = [int(i) for i in np.unique(owner[cand[target]])]
    cells = np.stack([flat // w, flat % w], axis=1) if len(flat) else np.zeros((0, 2), np.int64)
    return cells, tuple(robots)


def simulate(grid: GridMap, sensor: Sensor, positions: npt.ArrayLike, *, keep_masks: bool = False,
             max_events: int = 100) -> Contamination:
    """Simulate contamination over a sweep's positions.

    Parameters
    ----------
    grid, sensor
        The map and the robots' sensor.
    positions : array_like, shape (T + 1, N, 2)
        Robot cells per step (as :meth:`sweepopt.plan.Plan.positions`); assumed legal (free cells).
    keep_masks : bool
        Keep every step's contaminated mask in :attr:`Contamination.masks` (for figures).
    max_events : int
        Keep the details (cells, breach, robots) of at most this many events; all are counted.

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
    counts = np.zeros(n_steps, dtype=np.int64)
    new_counts = np.zeros(n_steps, dtype=np.int64)
    masks = np.zeros((n_steps, h, w), dtype=bool) if keep_masks else None
    events: list[Recontamination] = []
    c = np.zeros(h * w, dtype=bool)
    for t, c, s, c_prev, s_prev, labels in _core(grid, sensor, pos):
        counts[t] = int(c.sum())
        if masks is not None:
            masks[t] = c.reshape(h, w)
        if labels is None:
            continue
        new = c & ~c_prev
        k = int(new.sum())
        if not k:
            continue
        new_counts[t] = k
        if len(events) < max_events:
            flat = np.flatnonzero(new)
            cells = np.stack([flat // w, flat % w], axis=1)
            breach, robots = _breach(grid, sensor, pos, t, new, c_prev, s_prev, s, labels)
            events.append(Recontamination(step=t, cells=cells, breach=breach, robots=robots))
    return Contamination(counts=counts, new_counts=new_counts, events=tuple(events),
                         final=c.reshape(h, w).copy(), masks=masks)
