"""Positions that make one line intact (the paper's figure 8), and the choice of the line to repair.

For a line (a frame row) with zones ``z_1 .. z_Z`` left to right, the robots, taken in left-to-right
order of where they are now, are given to the zones in that order, each zone at least its need
``ceil(w / (2R + 1))``; the split is the one of least lateral travel (a small dynamic programme).
Inside a zone, ``need`` robots are spread evenly, so that neighbouring footprints meet and the end
ones reach the zone's ends; robots beyond the need keep (as near as they can) their current position.
A robot whose position would coincide with another's gets that cell as a plain waypoint instead of a
sync point.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import TooFewRobotsError
from .zones import Zone, row_zones

__all__ = ["LinePositions", "line_positions", "spread", "assign_to_zones"]


@dataclass(frozen=True)
class LinePositions:
    """Per robot (in the caller's robot order): its column on the line and whether it syncs there."""

    cols: tuple[int, ...]
    sync: tuple[bool, ...]
    zones: tuple[Zone, ...]


def spread(zone: Zone, k: int) -> list[int]:
    """``k`` columns spread evenly over ``zone`` so that ``k >= need`` footprints cover it.

    >>> spread(Zone(0, 8, 3), 3), spread(Zone(4, 12, 3), 3), spread(Zone(0, 1, 1), 1)
    ([1, 4, 7], [5, 8, 11], [0])
    """
    step = zone.width / k
    return [zone.start + int(np.floor(step * (j + 0.5) - 0.5 + 1e-9)) if step >= 1 else zone.start + j
            for j in range(k)]


def _interval_distance(x: float, zone: Zone) -> float:
    return max(zone.start - x, 0.0, x - zone.end)


def assign_to_zones(xs: Sequence[float], zones: Sequence[Zone], line: int | None = None) -> list[int]:
    """Zone index per robot for robots at sorted positions ``xs``, in order, each zone its need.

    Minimises the summed distance from each robot to its zone.  Raises :class:`TooFewRobotsError`
    when the robots are fewer than the line needs.

    >>> assign_to_zones([0, 1, 2, 9], [Zone(0, 2, 1), Zone(4, 12, 3)])
    [0, 1, 1, 1]
    """
    n, z_count = len(xs), len(zones)
    total = sum(z.need for z in zones)
    if n < total:
        where = f" on line {line}" if line is not None else ""
        raise TooFewRobotsError(f"{n} robots cannot hold the {total} positions needed{where}: use --robots {total} or more")
    inf = float("inf")
    # state: (zone index, count in zone capped at need) -> cost; back-pointers per robot
    cost: dict[tuple[int, int], float] = {(0, 1): _interval_distance(xs[0], zones[0])}
    back: list[dict[tuple[int, int], tuple[int, int]]] = [{}]
    for i in range(1, n):
        nxt: dict[tuple[int, int], float] = {}
        bp: dict[tuple[int, int], tuple[int, int]] = {}
        remaining = n - i  # robots i..n-1 still to place
        for (z, k), c in cost.items():
            options = [(z, min(k + 1, zones[z].need))]
            if k >= zones[z].need and z + 1 < z_count:
                options.append((z + 1, 1))
            for zz, kk in options:
                # prune states that cannot satisfy the zones still ahead
                ahead = max(zones[zz].need - kk, 0) + sum(q.need for q in zones[zz + 1:])
                if ahead > remaining - 1:
                    continue
                cc = c + _interval_distance(xs[i], zones[zz])
                if cc < nxt.get((zz, kk), inf):
                    nxt[(zz, kk)] = cc
                    bp[(zz, kk)] = (z, k)
        cost = nxt
        back.append(bp)
    final = (z_count - 1, zones[-1].need)
    if final not in cost:  # pragma: no cover - excluded by the count check above
        raise TooFewRobotsError("no assignment of robots to zones")
    out = [0] * n
    state = final
    for i in range(n - 1, -1, -1):
        out[i] = state[0]
        if i:
            state = back[i][state]
    return out


def _place_zone(zone: Zone, xs: list[float]) -> tuple[list[int], list[bool]]:
    """Columns for the robots at sorted ``xs`` in ``zone`` (``need`` spread slots, extras stay near),
    and which robots hold a slot."""
    m, need = len(xs), zone.need
    slots = spread(zone, need)
    if m == need:
        return slots, [True] * m
    # DP: robots in order either take the next slot or stay (extra); all slots are used
    inf = float("inf")
    f = np.full((m + 1, need + 1), inf)
    f[0, 0] = 0.0
    take = np.zeros((m + 1, need + 1), dtype=bool)
    for j in range(1, m + 1):
        for k in range(0, need + 1):
            best, tk = f[j - 1, k], False  # robot j-1 is an extra
            if k and f[j - 1, k - 1] + abs(xs[j - 1] - slots[k - 1]) < best:
                best, tk = f[j - 1, k - 1] + abs(xs[j - 1] - slots[k - 1]), True
            f[j, k], take[j, k] = best, tk
    cols = [0] * m
    is_slot = [False] * m
    k = need
    for j in range(m, 0, -1):
        if take[j, k]:
            cols[j - 1] = slots[k - 1]
            is_slot[j - 1] = True
            k -= 1
        else:
            cols[j - 1] = int(min(max(round(xs[j - 1]), zone.start), zone.end))
    return cols, is_slot


def _keep_if_intact(free_row: np.ndarray, radius: int, current: Sequence[float],
                    zones: Sequence[Zone]) -> tuple[int, ...] | None:
    """``current`` as cells, when they are distinct free cells of the line that sense all of it."""
    cols = tuple(int(round(x)) for x in current)
    w = len(free_row)
    if len(set(cols)) != len(cols) or any(not (0 <= c < w) or not free_row[c] for c in cols):
        return None
    seen = np.zeros(w, dtype=bool)
    for z in zones:
        inside = [c for c in cols if z.start <= c <= z.end]
        for c in inside:
            seen[max(z.start, c - radius): min(z.end, c + radius) + 1] = True
    return cols if bool(seen[np.asarray(free_row, bool)].all()) else None


def line_positions(free_row: np.ndarray, radius: int, current: Sequence[float],
                   line: int | None = None) -> LinePositions:
    """Columns on one line that make it intact, for robots now at lateral positions ``current``.

    ``free_row`` is the line's mask of cells the team can stand on.  Robots are given to zones in
    left-to-right order of ``current``; the result is in the caller's robot order.  When the robots
    already stand on distinct cells of the line that sense all of it, they keep them.

    >>> p = line_positions(np.array([1, 1, 1, 0] + [1] * 9, bool), 1, [0, 3, 6, 12])
    >>> p.cols, p.sync
    ((1, 5, 8, 11), (True, True, True, True))
    """
    zones = row_zones(free_row, radius)
    n = len(current)
    kept = _keep_if_intact(free_row, radius, current, zones)
    if kept is not None:
        return LinePositions(cols=kept, sync=(True,) * n, zones=tuple(zones))
    order = sorted(range(n), key=lambda i: (current[i], i))
    xs = [float(current[i]) for i in order]
    zone_of = assign_to_zones(xs, zones, line)
    cols_sorted: list[int] = []
    slot_sorted: list[bool] = []
    for z, zone in enumerate(zones):
        members = [x for x, zz in zip(xs, zone_of) if zz == z]
        if members:
            c, s = _place_zone(zone, members)
            cols_sorted += c
            slot_sorted += s
    cols = [0] * n
    for rank, i in enumerate(order):
        cols[i] = cols_sorted[rank]
    # distinct cells: slots first; a coinciding extra moves to the nearest unused cell of its zone,
    # and where its zone is full it gets its cell as a plain waypoint (no sync)
    used = {cols_sorted[rank] for rank in range(n) if slot_sorted[rank]}
    sync = [True] * n
    for rank, i in enumerate(order):
        if slot_sorted[rank]:
            continue
        c = cols[i]
        if c in used:
            zone = zones[zone_of[rank]]
            spare = [k for k in range(zone.start, zone.end + 1) if k not in used]
            if spare:
                c = min(spare, key=lambda k: (abs(k - c), k))
                cols[i] = c
            else:
                sync[i] = False
                continue
        used.add(c)
    # keep the left-to-right order inside each zone: the same cells, handed out in order of where the
    # robots are now, so that no two robots cross (and none has to step back to let another pass)
    for z in range(len(zones)):
        ranks = [rank for rank in range(n) if zone_of[rank] == z and sync[order[rank]]]
        held = sorted(cols[order[rank]] for rank in ranks)
        for rank, c in zip(ranks, held):
            cols[order[rank]] = c
    return LinePositions(cols=tuple(int(c) for c in cols), sync=tuple(sync), zones=tuple(zones))
