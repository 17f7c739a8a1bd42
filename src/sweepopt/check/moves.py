"""Step legality and conflicts, shared by every plan kind (vectorised)."""

from __future__ import annotations

import numpy as np

from ..grid import GridMap
from .report import Violation

__all__ = ["step_violations", "conflicts", "move_counts", "turn_counts", "weighted_lengths"]

MAX_LISTED = 50


def step_violations(grid: GridMap, paths: tuple[np.ndarray, ...]) -> list[Violation]:
    """Every position off the map or on an obstacle, and every step that is not a 4-move or a wait."""
    out: list[Violation] = []
    h, w = grid.shape
    for i, p in enumerate(paths):
        inb = (p[:, 0] >= 0) & (p[:, 0] < h) & (p[:, 1] >= 0) & (p[:, 1] < w)
        for t in np.flatnonzero(~inb)[:MAX_LISTED]:
            cell = (int(p[t, 0]), int(p[t, 1]))
            out.append(Violation("off-map", int(t), (i,), (cell,), (cell[0],),
                                 f"robot {i} at step {t} is at {list(cell)}, outside the {h}x{w} map"))
        q = np.where(inb[:, None], p, 0)
        on_obs = inb & grid.obstacles[q[:, 0], q[:, 1]]
        for t in np.flatnonzero(on_obs)[:MAX_LISTED]:
            cell = (int(p[t, 0]), int(p[t, 1]))
            out.append(Violation("obstacle", int(t), (i,), (cell,), (cell[0],),
                                 f"robot {i} at step {t} is on obstacle cell {list(cell)}"))
        if len(p) > 1:
            jump = np.abs(np.diff(p, axis=0)).sum(axis=1) > 1
            for t in np.flatnonzero(jump)[:MAX_LISTED]:
                a = (int(p[t, 0]), int(p[t, 1]))
                b = (int(p[t + 1, 0]), int(p[t + 1, 1]))
                out.append(Violation("jump", int(t), (i,), (a, b), tuple(sorted({a[0], b[0]})),
                                     f"robot {i} jumps from {list(a)} to {list(b)} between steps {t} and {t + 1}"))
    return out


def conflicts(positions: np.ndarray, width: int, limit: int = MAX_LISTED) -> tuple[int, int, list[Violation]]:
    """Vertex and swap conflicts of ``positions`` (T + 1, N, 2).

    Returns ``(vertex_count, swap_count, first violations)``; a vertex conflict is counted once per
    step and cell (however many robots share it), a swap once per pair and step.
    """
    t1, n = positions.shape[:2]
    if n < 2:
        return 0, 0, []
    flat = positions[..., 0].astype(np.int64) * width + positions[..., 1]  # (T+1, N)
    hw = int(flat.max()) + 1
    keys = (np.arange(t1)[:, None] * hw + flat).ravel()
    uniq, counts = np.unique(keys, return_counts=True)
    dup = uniq[counts > 1]
    out: list[Violation] = []
    for k in dup[:limit]:
        t, cell = divmod(int(k), hw)
        robots = tuple(int(r) for r in np.flatnonzero(flat[t] == cell))
        rc = divmod(cell, width)
        out.append(Violation("conflict", t, robots, (rc,), (rc[0],),
                             f"robots {', '.join(map(str, robots))} share cell {list(rc)} at step {t}"))
    n_swap = 0
    if t1 > 1:
        a, b = flat[:-1], flat[1:]
        moving = a != b
        tt, rr = np.nonzero(moving)
        fwd = (tt * hw + a[tt, rr]) * hw + b[tt, rr]
        rev = (tt * hw + b[tt, rr]) * hw + a[tt, rr]
        hit = np.isin(fwd, rev)
        n_swap = int(hit.sum()) // 2
        seen = set()
        for j in np.flatnonzero(hit):
            if len(out) >= 2 * limit:
                break
            t, r = int(tt[j]), int(rr[j])
            pair = [int(x) for x in np.flatnonzero((a[t] == b[t, r]) & (b[t] == a[t, r]))]
            key = (t, *sorted([r, *pair]))
            if key in seen:
                continue
            seen.add(key)
            ca, cb = divmod(int(a[t, r]), width), divmod(int(b[t, r]), width)
            out.append(Violation("swap", t, tuple(sorted([r, *pair])), (ca, cb), tuple(sorted({ca[0], cb[0]})),
                                 f"robots {r} and {pair[0] if pair else '?'} swap {list(ca)} and {list(cb)} between steps {t} and {t + 1}"))
    return int(len(dup)), n_swap, out


def move_counts(paths: tuple[np.ndarray, ...]) -> list[int]:
    """Moves (steps that change cell) per robot."""
    return [int((np.abs(np.diff(p, axis=0)).sum(axis=1) > 0).sum()) if len(p) > 1 else 0 for p in paths]


def turn_counts(paths: tuple[np.ndarray, ...]) -> list[int]:
    """Direction changes between consecutive moves (waits ignored) per robot."""
    out = []
    for p in paths:
        d = np.diff(p, axis=0)
        d = d[np.abs(d).sum(axis=1) > 0]
        out.append(int(np.any(d[1:] != d[:-1], axis=1).sum()) if len(d) > 1 else 0)
    return out


def weighted_lengths(grid: GridMap, paths: tuple[np.ndarray, ...]) -> list[float]:
    """Per robot, the sum of step costs (mean of the two cells' weights; a wait costs its cell's weight)."""
    if grid.weights is None:
        return [float(len(p) - 1) for p in paths]
    w = grid.weights
    out = []
    for p in paths:
        if len(p) < 2:
            out.append(0.0)
            continue
        a = w[p[:-1, 0], p[:-1, 1]]
        b = w[p[1:, 0], p[1:, 1]]
        out.append(float(0.5 * (a + b).sum()))
    return out
