"""Stops: the cells robots take at the end of every wave, from the assignment's robots per zone.

A zone held by ``h`` robots gets ``min(h, width)`` cells on its run, spread evenly
(:func:`.repair.spread`): neighbouring footprints meet or reach the zone's ends (an obstacle or the
border), so the run is seen whole.  Robots beyond the run's cells wait behind it, on the nearest
cleared cells.  A wave's stops are one cell per robot; robots are identical, so the executor matches
them to the cells as it goes.  The guard of a wave is the set of cells cleared before it: the cells
the executor must keep clear while the robots take the wave's stops.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .repair import spread
from .waves import Waves
from .zonegraph import ZoneGraph
from .zones import Zone

__all__ = ["ClearedMasks", "Stops", "wave_stops"]


class ClearedMasks(Sequence):
    """``masks[p]``: the flat mask of the cells cleared by waves ``0..p``, made when asked for.

    One array of the wave that clears each cell stands for all the masks (orz900d: 3033 waves of a
    978 000-cell map were 3 GB of masks per set of stops, and 9 s of copies).
    """

    def __init__(self, first: np.ndarray, waves: int) -> None:
        self.first = first  # per flat cell: the wave that clears it (waves: never)
        self.waves = waves

    def __len__(self) -> int:
        return self.waves

    def __getitem__(self, p):
        if isinstance(p, slice):
            return [self[q] for q in range(*p.indices(self.waves))]
        if p < 0:
            p += self.waves
        if not 0 <= p < self.waves:
            raise IndexError(f"wave {p} of {self.waves}")
        return self.first <= p


@dataclass(frozen=True, eq=False)
class Stops:
    """Per wave, one cell per robot (frame cells), and the cells cleared once the wave is done.

    ``cleared[p]`` is a flat (H*W) mask of the zones cleared by waves ``0..p``; ``required[p]`` the
    number of leading cells of ``cells[p]`` that guard (the rest are where idle robots stood before).
    """

    cells: tuple[tuple[tuple[int, int], ...], ...]
    cleared: Sequence[np.ndarray]
    behind: int
    required: tuple[int, ...] = ()

    def __len__(self) -> int:
        return len(self.cells)


def _zone(zg: ZoneGraph, v) -> Zone:
    d = zg.graph.nodes[v]
    return Zone(d["start"], d["end"], d["need"])


def steady(zone: Zone, k: int, radius: int, before: Sequence[int],
           start: Sequence[int] | None = None) -> list[int]:
    """``k`` columns on ``zone`` whose footprints (``radius`` each way) cover it, as near as the cover
    allows to ``before`` (the columns robots stood on, on the line next to it, one stage before): a
    robot whose lane goes on keeps it instead of shifting to an even spread.  The moves start from
    ``start`` (a cover of the zone) or else the even spread (:func:`.repair.spread`); without exactly
    ``k`` such columns, that is what comes back.

    A run of 8 cells at R = 2 held by two robots: the even spread is columns 1 and 5; robots that
    came along columns 1 and 6 keep them, robots at 4 and 5 get as near as the cover allows.

    >>> z = Zone(0, 7, 2)
    >>> steady(z, 2, 2, []), steady(z, 2, 2, [1, 6]), steady(z, 2, 2, [4, 5])
    ([1, 5], [1, 6], [2, 5])
    """
    base = list(start) if start is not None else spread(zone, k)
    if len(before) != k or k == 0:
        return base
    reach, step = radius, 2 * radius + 1
    pos = list(base)
    want = sorted(before)
    for _ in range(3 * k):  # coordinate moves towards the wanted columns, the cover kept
        moved = False
        for j in range(k):
            lo = max(zone.start, pos[j - 1] + 1 if j else zone.start, (pos[j + 1] - step) if j + 1 < k else zone.end - reach)
            hi = min(zone.end, pos[j + 1] - 1 if j + 1 < k else zone.end, (pos[j - 1] + step) if j else zone.start + reach)
            if lo > hi:
                continue
            c = min(max(want[j], lo), hi)
            if c != pos[j]:
                pos[j], moved = c, True
        if not moved:
            break
    return pos


def passage_spread(zone: Zone, k: int, radius: int, passages: Sequence[np.ndarray]) -> list[int] | None:
    """``k`` columns whose footprints (``radius`` each way) cover ``zone``, the farthest of them from a
    free cell of a neighbouring line as near as a cover allows (robots as far left as that allows);
    ``passages`` holds per neighbouring line the mask of its free cells, indexed by column.  ``None``
    when ``k`` is not the zone's need (robots beyond it overlap anyway) or no neighbouring line is
    narrowed by an obstacle within the zone's run (the even spread is as good).

    Where the line ahead is cut into gaps (a shelf row), a robot that stands in the middle of a shelf
    walks to a gap and back: on warehouse-10-20-10-2-2 at R = 4 the even spread of an aisle's 19 robots
    leaves two of them 5 columns from a gap, this cover none more than 4 (a stage of 14 steps, 12 with it).

    >>> ahead = np.array([True, False, False, False, False, False, False, True, True])
    >>> passage_spread(Zone(0, 8, 2), 2, 2, [ahead])   # each robot within 1 of a free cell ahead
    [1, 6]
    >>> passage_spread(Zone(0, 8, 2), 2, 2, [np.ones(9, bool)]) is None   # nothing narrows the line
    True
    """
    if k != zone.need or k == 0:
        return None
    x = np.arange(zone.width)
    far = np.zeros(zone.width, dtype=np.int64)  # per column of the run: the farthest neighbour line's free cell
    narrowed = False
    for free in passages:
        run = free[zone.start: zone.end + 1]
        if run.all() or not run.any():
            continue
        narrowed = True
        at = np.flatnonzero(run)
        i = np.clip(np.searchsorted(at, x), 0, len(at) - 1)
        far = np.maximum(far, np.minimum(np.abs(x - at[i]), np.abs(x - at[np.maximum(i - 1, 0)])))
    if not narrowed:
        return None

    def cover(limit: int) -> list[int] | None:
        """The greedy cover by columns within ``limit`` of a passage (each as far right as still covers
        the first column not yet seen), or ``None``: the greedy cover uses the fewest columns."""
        ok = far <= limit
        out: list[int] = []
        first = zone.start  # the first column not yet seen
        while first <= zone.end:
            lo = max(first - radius, zone.start, out[-1] + 1 if out else zone.start)
            c = next((c for c in range(min(first + radius, zone.end), lo - 1, -1) if ok[c - zone.start]), None)
            if c is None or len(out) == k:
                return None
            out.append(c)
            first = c + radius + 1
        return out if len(out) == k else None

    # the least bound with a cover, by bisection (a cover within a bound is one within every larger
    # bound; within the largest, every column may stand, and the need is the fewest that cover)
    lo, hi = 0, int(far.max())
    while lo < hi:
        mid = (lo + hi) // 2
        if cover(mid) is None:
            lo = mid + 1
        else:
            hi = mid
    return cover(lo)


def line_mask(zg: ZoneGraph, k: int, width: int) -> np.ndarray:
    """The swept cells of line ``k`` (its zones' runs) as a mask of its first ``width`` columns; none off
    the graph."""
    out = np.zeros(width, dtype=bool)
    if 0 <= k < len(zg.lines):
        for z in zg.lines[k]:
            out[z.start: z.end + 1] = True
    return out


def passage_columns(zg: ZoneGraph, v) -> list[int] | None:
    """:func:`passage_spread` for node ``v`` held by its need, the neighbouring lines from the graph
    (their columns up to the zone's end, all the cover looks at)."""
    d = zg.graph.nodes[v]
    k = d["line"]
    return passage_spread(Zone(d["start"], d["end"], d["need"]), d["need"], zg.radius,
                          [line_mask(zg, j, d["end"] + 1) for j in (k - 1, k + 1)])


def wave_stops(zg: ZoneGraph, waves: Waves, holds: dict, robots: int, component: np.ndarray,
               spares: str = "hold", lanes: str = "even") -> Stops:
    """The stops of every wave for ``holds[(wave, zone)]`` robots per guard (see the module docstring).

    ``component`` is the swept area (frame-shaped mask): robots that find no cleared cell to wait on
    (at the very start, when the first line is narrower than the team) stand on its nearest cells.
    With ``spares="free"`` a guard gets only its need of cells, and the robots the assignment holds
    beyond it are idle (they stay where they are, or :func:`look_ahead` sends them on).  With
    ``lanes="steady"`` a guard's robots keep the columns they came along where the cover allows
    (:func:`steady`), else they are spread evenly; ``lanes="aligned"`` is steady lanes, then the same
    from the last stage back (:func:`_lanes_back`), so that robots start in the lanes they keep.
    ``lanes="passages"``: a guard held by its need takes the cover nearest the gaps of the lines beside
    it (:func:`passage_spread`), one with spares the columns its robots come from (:func:`_coming`),
    the others steady lanes; to be used with the assignment that shares robots out by the same covers
    (:func:`.assign.assign_robots` with ``lanes="passages"``).
    """
    shape = component.shape
    h, w = shape
    cleared = np.zeros((h, w), dtype=bool)
    first = np.full(h * w, len(waves), dtype=np.int32)  # the wave that clears each cell
    out_cells: list[tuple] = []
    behind = 0
    prev: list[tuple[int, int]] = []
    required: list[int] = []
    lanes_of: list[list[tuple[int, Zone, int, int]]] = []  # per wave: (line, zone, first index, robots)
    for p, wave in enumerate(waves):
        for v in wave.cleared:
            d = zg.graph.nodes[v]
            cleared[d["line"], d["start"]: d["end"] + 1] = True
            at = d["line"] * w
            np.minimum(first[at + d["start"]: at + d["end"] + 1], p, out=first[at + d["start"]: at + d["end"] + 1])
        cells: list[tuple[int, int]] = []
        taken: set[tuple[int, int]] = set()
        over: list[tuple] = []
        lanes_of.append([])
        coming: dict = {}
        if lanes == "passages":
            coming = _coming(zg, wave.guards, prev)
        for v in wave.guards:
            z = _zone(zg, v)
            k = zg.graph.nodes[v]["line"]
            n = holds.get((p, v), z.need) if spares == "hold" else z.need
            m = min(n, z.width)
            cols = None
            if lanes == "passages":
                # a guard held by its need takes the cover nearest the passages beside it; one with
                # spares, the columns of the robots that come to it from the line before (as near as
                # the cover allows)
                cols = passage_columns(zg, v) if m == z.need else None
                if cols is None and len(coming.get(v, ())) == m:
                    cols = steady(z, m, zg.radius, coming[v])
            if cols is None:
                cols = (steady(z, m, zg.radius, _beside(prev, k, z)) if lanes in ("steady", "aligned", "passages")
                        else spread(z, m))
            lanes_of[-1].append((k, z, len(cells), m))
            for c in cols:
                cells.append((k, int(c)))
                taken.add((k, int(c)))
            if n > m:
                over.append((v, n - m))
        for v, extra in over:
            d = zg.graph.nodes[v]
            for cell in _behind(cleared, component, d["line"], (d["start"] + d["end"]) / 2, extra, taken):
                cells.append(cell)
                taken.add(cell)
                behind += 1
        required.append(min(len(cells), robots))
        if len(cells) < robots:  # robots this wave does not need stay where they are
            cells += [c for c in prev if c not in taken][: robots - len(cells)]
        out_cells.append(tuple(cells[:robots]))
        prev = cells
    if lanes == "aligned":
        out_cells = _lanes_back(out_cells, lanes_of, zg.radius)
    return Stops(tuple(out_cells), ClearedMasks(first, len(waves)), behind, tuple(required))


def _behind(cleared: np.ndarray, component: np.ndarray, line: int, mid: float, extra: int, taken: set) -> list:
    """The ``extra`` cells nearest the zone (row ``line``, centre ``mid``) for robots beyond its run:
    cleared cells by ``2 |row - line| + |col - mid|`` (the first in row-major order on a tie), not in
    ``taken``; then, if too few, the swept area's other cells the same way.

    The cells within ``2 s`` lie in the window of rows ``line +- s`` and columns ``mid +- 2 s``; a
    window whose cells within ``2 s`` are enough gives the same cells as the whole map (orz900d:
    the whole-map search per wave was 19 s of a try).
    """
    h, w = cleared.shape
    s = 8
    while s < max(h, w):
        r0, c0 = max(0, line - s), max(0, int(np.floor(mid - 2 * s)))
        rr, cc = np.nonzero(cleared[r0: line + s + 1, c0: int(np.ceil(mid + 2 * s)) + 1])
        rr, cc = rr + r0, cc + c0
        dist = np.abs(rr - line) * 2 + np.abs(cc - mid)
        near = dist <= 2 * s
        out = _nearest_free(rr[near], cc[near], dist[near], extra, taken)
        if len(out) == extra:
            return out
        s *= 2
    rr, cc = np.nonzero(cleared)
    r2, c2 = np.nonzero(component & ~cleared)
    dist = np.concatenate([np.abs(rr - line) * 2 + np.abs(cc - mid), np.abs(r2 - line) * 2 + np.abs(c2 - mid) + 1e6])
    return _nearest_free(np.concatenate([rr, r2]), np.concatenate([cc, c2]), dist, extra, taken)


def _nearest_free(rr: np.ndarray, cc: np.ndarray, dist: np.ndarray, extra: int, taken: set) -> list:
    """The first ``extra`` cells ``(rr, cc)`` by ``dist`` (stable: the given order on a tie) not in
    ``taken``; fewer if there are not so many."""
    out = []
    for i in np.argsort(dist, kind="stable"):
        cell = (int(rr[i]), int(cc[i]))
        if cell not in taken:
            out.append(cell)
            if len(out) == extra:
                break
    return out


def _coming(zg: ZoneGraph, guards, prev) -> dict:
    """Per guard (node), the columns of the cells of ``prev`` on a line next to its own that are
    nearer to its run than to any other guard's run on that line, clamped into its run, sorted: where
    the robots of the stage before come to it from."""
    by_line: dict = {}
    for v in guards:
        by_line.setdefault(zg.graph.nodes[v]["line"], []).append(zg.graph.nodes[v] | {"node": v})
    out: dict = {}
    for r, c in prev:
        for d in (min(by_line[k], key=lambda d: max(d["start"] - c, 0, c - d["end"]))
                  for k in (r - 1, r + 1) if k in by_line):
            out.setdefault(d["node"], []).append(min(max(c, d["start"]), d["end"]))
    return {v: sorted(cs) for v, cs in out.items()}


def _beside(cells: Sequence[tuple[int, int]], line: int, zone: Zone) -> list[int]:
    """The columns of ``cells`` on a line next to ``line`` and within ``zone``'s run: the lanes robots
    come along (or go on in)."""
    return [c for r, c in cells if abs(r - line) == 1 and zone.start <= c <= zone.end]


def _lanes_back(stages: list[tuple], lanes_of: list[list[tuple[int, Zone, int, int]]],
                radius: int) -> list[tuple]:
    """Steady lanes the other way: from the last stage back to the first, a guard's robots move as
    near as the cover allows to the columns the next stage has on the line next to theirs, so that a
    robot starts in the lane it will keep (on warehouse-10-20-10-2-1 at R = 2 the even spread of the
    first line put half the team one row off the aisles it walks).  A guard keeps its cells where the
    move would put two robots on one cell."""
    out = list(stages)
    for p in range(len(out) - 2, -1, -1):
        cells = list(out[p])
        nxt = out[p + 1]
        for k, z, i, m in lanes_of[p]:
            old = [c for _, c in cells[i: i + m]]
            cols = steady(z, m, radius, _beside(nxt, k, z), old)
            new = [(k, int(c)) for c in cols]
            if new != cells[i: i + m] and not set(new) & (set(cells[:i]) | set(cells[i + m:])):
                cells[i: i + m] = new
        out[p] = tuple(cells)
    return out


def look_ahead(starts: Sequence[tuple[int, int]], phases: Sequence[Sequence[tuple[int, int]]],
               required: Sequence[int]) -> tuple[list[list[tuple[int, int]]], list[frozenset]]:
    """Idle robots sent on ahead: per phase, its cells with each idle robot's cell replaced by the
    stop where it is next needed, and the set of those *optional* cells.

    ``phases[p][:required[p]]`` are the cells phase ``p`` needs taken; the others are where idle
    robots wait.  Chained by least distance (:func:`.timing.roles`), a robot idle at phase ``p`` is
    the one that takes a given stop of a later phase ``q``; it may as well walk there now, while the
    line is held by others, instead of during phase ``q`` while the whole team waits for it.  The
    executor does not wait for optional cells to be taken (:func:`.executor.execute`).
    """
    from .timing import roles

    route = roles(starts, phases)
    n = len(route)
    need_cells = [set(ph[:k]) for ph, k in zip(phases, required)]
    # per role, the next phase at which it is needed (scanning backwards)
    nxt: list[tuple[int, int] | None] = [None] * n
    ahead: list[list[tuple[int, int] | None]] = [[None] * n for _ in phases]
    for p in range(len(phases) - 1, -1, -1):
        for r in range(n):
            ahead[p][r] = nxt[r]
            if route[r][p + 1] in need_cells[p]:
                nxt[r] = route[r][p + 1]
    out: list[list[tuple[int, int]]] = []
    optional: list[frozenset] = []
    for p, ph in enumerate(phases):
        taken = set(need_cells[p])
        idle = [r for r in range(n) if route[r][p + 1] not in need_cells[p]]
        chosen: dict[int, tuple[int, int]] = {}
        for r in idle:
            c = ahead[p][r]
            if c is not None and c not in taken:
                chosen[r] = c
                taken.add(c)
        spare = [route[r][p + 1] for r in idle if route[r][p + 1] not in taken]
        for r in idle:
            if r not in chosen:
                chosen[r] = spare.pop()
        out.append(list(ph[: required[p]]) + [chosen[r] for r in idle])
        optional.append(frozenset(chosen.values()))
    return out, optional
