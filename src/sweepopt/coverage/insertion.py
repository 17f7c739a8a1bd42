"""Viewpoints into routes: cheapest insertion on the makespan, then relocate moves off the longest route.

A route is a sequence of elements: the cells of a robot's path (or of a shared patrol cycle), with the
viewpoints put between them.  Between two consecutive elements the robot walks a shortest path, so a
route's length is the sum of the distances between its consecutive elements, and inserting viewpoint
``v`` between ``a`` and ``b`` costs ``d(a, v) + d(v, b) - d(a, b)``; after the last element of an open
route it costs ``d(last, v)`` (the robot stops there).  Distances come from one BFS per viewpoint, kept
at the cells routes hold; the detours themselves are A* paths.

* A patrol cycle that several robots share without travel (the heuristic's and ``split-milp``'s tour
  with no start cells) is one closed route: viewpoints go into the cycle where they lengthen it least and
  the longer cycle is cut again into near-equal parts (:func:`~sweepopt.coverage.split.equal_cuts`), so
  the detours are shared out among its robots.  Its makespan estimate is ``length / robots``.
* Every other robot is an open route of its own (its travel, its tour); its estimate is its length.

Each step inserts the viewpoint whose best insertion leaves the smallest makespan estimate (ties: the
smallest detour).  Then, while time is left, a viewpoint of a route at the makespan is moved to where it
costs least if that lowers the makespan (or the number of routes at it, or the total).  The patrol cycles
in ``meta["patrol"]`` get the same detours, so the checker's revisit figures stay those of the plan.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.sparse.csgraph import shortest_path

from ..grid import GridMap
from ..paths.astar import astar, grid_graph
from .split import equal_cuts, parts_of

__all__ = ["insert_viewpoints", "distance_fields"]

FAR = 32000
"""Distances are stored as int16; this value (and above) means unreachable."""
BIG = 1 << 40
END = -1


def distance_fields(grid: GridMap, cells: np.ndarray, keep: np.ndarray) -> "_Dist":
    """BFS move counts from each flat cell index in ``cells`` to the flat cells ``keep`` (int16,
    :data:`FAR` where unreachable).  Only the cells a route can hold are kept, so memory is
    ``len(cells) x len(keep)``, not the whole map per viewpoint."""
    keep = np.unique(np.asarray(keep, dtype=np.int64))
    col = np.full(grid.height * grid.width, -1, dtype=np.int64)
    col[keep] = np.arange(len(keep))
    g = grid_graph(grid)
    chunk = int(max(1, min(64, 2e8 // (8 * grid.height * grid.width))))  # float rows of at most ~200 MB
    out = np.empty((len(cells), len(keep)), dtype=np.int16)
    for s in range(0, len(cells), chunk):
        d = shortest_path(g, unweighted=True, directed=False, indices=np.asarray(cells[s:s + chunk]))[:, keep]
        out[s:s + chunk] = np.minimum(np.where(np.isfinite(d), d, FAR), FAR).astype(np.int16)
    return _Dist(out, col)


class _Dist:
    """Distances from each viewpoint (row) to the kept cells, looked up by flat cell index."""

    def __init__(self, rows: np.ndarray, col: np.ndarray) -> None:
        self.rows, self.col = rows, col

    def one(self, v: int, cell: int) -> int:
        return int(self.rows[v, self.col[cell]])

    def many(self, vs, cells) -> np.ndarray:
        """``(len(vs), len(cells))`` int64 for an array of cells, ``(len(vs),)`` for one cell."""
        vs = np.asarray(vs)
        if np.ndim(cells):
            return self.rows[vs[:, None], self.col[np.asarray(cells)][None, :]].astype(np.int64)
        return self.rows[vs, self.col[cells]].astype(np.int64)


def _travel_length(path: np.ndarray, cycle: np.ndarray, off: int) -> int:
    """Index ``t`` from which ``path[t:]`` follows ``cycle`` from ``off`` on (-1 if it never does)."""
    L = len(cycle)
    for t in np.flatnonzero((path == cycle[off]).all(axis=1)):
        idx = (off + np.arange(len(path) - t)) % L
        if np.array_equal(path[t:], cycle[idx]):
            return int(t)
    return -1


class _Routes:
    """Routes as element sequences, with the distances between consecutive elements."""

    def __init__(self, grid: GridMap, D: "_Dist") -> None:
        self.grid, self.D, self.w = grid, D, grid.width
        self._walks: dict[tuple[int, int], list[int]] = {}
        self.cell: list[int] = []
        self.vp: list[int] = []
        self.orig: list[int] = []
        self.seg: list[int] = []
        self.order: list[list[int]] = []
        self.closed: list[bool] = []
        self.k: list[int] = []
        self.total: list[int] = []

    def new(self, cell: int, vp: int = -1, orig: int = -1) -> int:
        self.cell.append(cell)
        self.vp.append(vp)
        self.orig.append(orig)
        self.seg.append(0)
        return len(self.cell) - 1

    def dist(self, a: int, b: int) -> int:
        if self.cell[b] == END:
            return 0
        if self.vp[a] >= 0:
            return self.D.one(self.vp[a], self.cell[b])
        if self.vp[b] >= 0:
            return self.D.one(self.vp[b], self.cell[a])
        (r1, c1), (r2, c2) = divmod(self.cell[a], self.w), divmod(self.cell[b], self.w)
        return abs(r1 - r2) + abs(c1 - c2)  # consecutive cells of the original route

    def add_route(self, cells: np.ndarray, closed: bool, k: int) -> int:
        """A route through ``cells`` (flat), closed (a cycle shared by ``k`` robots) or open (ends in END)."""
        o = [self.new(int(c), orig=i) for i, c in enumerate(cells)]
        if not closed:
            o.append(self.new(END))
        n = len(o) if closed else len(o) - 1  # edges; END has none out of it
        for i in range(n):
            self.seg[o[i]] = self.dist(o[i], o[(i + 1) % len(o)])
        self.order.append(o)
        self.closed.append(closed)
        self.k.append(k)
        self.total.append(sum(self.seg[o[i]] for i in range(n)))
        return len(self.order) - 1

    def _next(self, r: int, i: int) -> int:
        o = self.order[r]
        return o[(i + 1) % len(o)]

    def est(self, r: int, total: float | None = None) -> float:
        t = self.total[r] if total is None else total
        return t / self.k[r] if self.closed[r] else float(t)

    def best(self, vps: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
        """Best insertion (detour, tail element) of each viewpoint of ``vps`` into route ``r``."""
        o = np.asarray(self.order[r])
        cells = np.asarray(self.cell)[o]
        end = cells == END
        arr = self.D.many(vps, np.where(end, cells[~end][0], cells))
        arr[:, end] = 0
        seg = np.asarray(self.seg)[o]
        nxt = np.roll(arr, -1, axis=1)
        delta = np.where((arr >= FAR) | (nxt >= FAR), BIG, arr + nxt - seg[None, :])
        if not self.closed[r]:
            delta = delta[:, :-1]  # no edge out of END
        j = np.argmin(delta, axis=1)
        return delta[np.arange(len(vps)), j], o[j]

    def insert(self, r: int, tail: int, v: int, cell: int) -> int:
        o = self.order[r]
        i = o.index(tail)
        e = self.new(cell, vp=v)
        b = o[(i + 1) % len(o)]
        o.insert(i + 1, e)
        old = self.seg[tail]
        self.seg[tail] = self.dist(tail, e)
        self.seg[e] = self.dist(e, b)
        self.total[r] += self.seg[tail] + self.seg[e] - old
        return e

    def remove(self, r: int, e: int) -> tuple[int, int]:
        """Take element ``e`` out of route ``r``; returns ``(tail before it, its old segment)``."""
        o = self.order[r]
        i = o.index(e)
        a, b = o[i - 1], o[(i + 1) % len(o)]
        o.pop(i)
        saved = self.seg[a]
        self.seg[a] = self.dist(a, b)
        self.total[r] += self.seg[a] - saved - self.seg[e]
        return a, saved

    def cells_of(self, r: int) -> tuple[list[int], dict[int, int]]:
        """The route's cells (closed: once round) and the index in them of each viewpoint element."""
        o = self.order[r]
        out = [self.cell[o[0]]]
        at: dict[int, int] = {}
        n = len(o)
        for i in range(n if self.closed[r] else n - 1):
            a, b = o[i], o[(i + 1) % n]
            step = self._expand(a, b)
            if self.closed[r] and i == n - 1:
                step = step[:-1]
            out.extend(step)
            if self.vp[b] >= 0 and not (self.closed[r] and i == n - 1):
                at[b] = len(out) - 1
        return out, at

    def _expand(self, a: int, b: int) -> list[int]:
        """Cells after ``a`` up to ``b`` (included) on a shortest path; nothing into END."""
        if self.cell[b] == END:
            return []
        if self.vp[a] < 0 and self.vp[b] < 0:
            return [self.cell[b]]
        return self.walk(self.cell[a], self.cell[b])

    def walk(self, a: int, b: int) -> list[int]:
        """Flat cells after ``a`` up to ``b`` on a shortest path (A*, remembered: the same walk each time)."""
        key = (a, b)
        if key not in self._walks:
            path = astar(self.grid, divmod(a, self.w), divmod(b, self.w))
            self._walks[key] = [r * self.w + c for r, c in path[1:]]
        return self._walks[key]


def _patrol_robots(patrol: dict | None, n: int, idle) -> dict[int, tuple[int, int]]:
    """Robot -> (cycle, offset) from ``meta["patrol"]`` (whose entries skip the idle robots)."""
    if not patrol or not patrol.get("cycles"):
        return {}
    entries = [tuple(int(v) for v in e) for e in patrol.get("robots", [])]
    robots = list(range(n)) if len(entries) == n else [r for r in range(n) if r not in set(idle)]
    if len(robots) != len(entries):
        return {}
    return dict(zip(robots, entries))


def insert_viewpoints(grid: GridMap, paths, patrol: dict | None, viewpoints: np.ndarray, *, starts=None,
                      idle=(), time_limit: float = 10.0, sensor=None) -> dict:
    """Put every viewpoint (flat cell index) into a route; see the module docstring.

    Returns ``{"paths", "patrol", "robot_of", "info"}``: the new paths (one per robot), the patrol with
    the detours (``None`` when the plan had none), the robot that visits each viewpoint (in the order
    of ``viewpoints``; -1 for a viewpoint dropped because the detours to the others sense all it would)
    and figures (estimate before and after the local moves, moves made).

    With ``sensor``, a viewpoint whose detour can go without any cell losing its last sensing (the walks to the other viewpoints see
    what it would) is taken out again, largest saving first.
    """
    t0 = time.perf_counter()
    w = grid.width
    paths = [np.asarray(p, dtype=np.int64).reshape(-1, 2) for p in paths]
    n = len(paths)
    vps = np.asarray(viewpoints, dtype=np.int64)
    info = {"viewpoints": int(len(vps)), "shared_cycles": 0, "relocations": 0}
    if len(vps) == 0:
        return {"paths": paths, "patrol": patrol, "robot_of": [], "info": info}
    cycles = [np.asarray(c, dtype=np.int64).reshape(-1, 2) for c in (patrol or {}).get("cycles", [])]
    on = _patrol_robots(patrol, n, idle)
    tl = {r: _travel_length(paths[r], cycles[ci], off) for r, (ci, off) in on.items()}
    keep = np.concatenate([vps] + [p[:, 0] * w + p[:, 1] for p in paths] + [c[:, 0] * w + c[:, 1] for c in cycles])
    D = distance_fields(grid, vps, keep)
    R = _Routes(grid, D)
    owner: list[list[int] | int] = []  # route -> robot (open) or robots in cycle order (closed)
    shared: dict[int, int] = {}  # cycle -> closed route
    if starts is None:
        for ci, cyc in enumerate(cycles):
            mine = sorted((r for r, (c, _) in on.items() if c == ci), key=lambda r: on[r][1])
            if len(mine) >= 2 and all(tl[r] == 0 for r in mine) and sum(len(paths[r]) for r in mine) == len(cyc):
                shared[ci] = R.add_route(cyc[:, 0] * w + cyc[:, 1], True, len(mine))
                owner.append(mine)
    in_shared = {r for rs in owner for r in rs}
    for r in range(n):
        if r not in in_shared:
            R.add_route(paths[r][:, 0] * w + paths[r][:, 1], False, 1)
            owner.append(r)
    info["shared_cycles"] = len(shared)
    nR = len(R.order)
    best_d = np.full((len(vps), nR), BIG, dtype=np.int64)
    best_t = np.zeros((len(vps), nR), dtype=np.int64)
    allv = np.arange(len(vps))
    for r in range(nR):
        for s in range(0, len(vps), 256):
            best_d[s:s + 256, r], best_t[s:s + 256, r] = R.best(allv[s:s + 256], r)
    elem_of = np.full(len(vps), -1)
    route_of = np.full(len(vps), -1)
    left = np.ones(len(vps), bool)
    k = np.asarray(R.k, dtype=float)
    closed = np.asarray(R.closed)
    for _ in range(len(vps)):
        rem = np.flatnonzero(left)
        tot = np.asarray(R.total, dtype=float)
        M = max(R.est(r) for r in range(nR))
        bd = best_d[rem]
        new = np.where(closed, (tot + bd) / k, tot + bd)
        key1 = np.maximum(M, new)
        flat = np.lexsort((new.ravel(), bd.ravel(), key1.ravel()))[0]
        i, r = divmod(int(flat), nR)
        v = int(rem[i])
        if best_d[v, r] >= BIG:  # pragma: no cover - viewpoints are chosen among reachable cells
            raise RuntimeError("a viewpoint that no route reaches")
        tail = int(best_t[v, r])
        b = R._next(r, R.order[r].index(tail))
        e = R.insert(r, tail, v, int(vps[v]))
        elem_of[v], route_of[v] = e, r
        left[v] = False
        rem = np.flatnonzero(left)
        if not len(rem):
            break
        # the edge tail -> b is gone; tail -> e and e -> b are new
        was = best_t[rem, r] == tail
        redo, other = rem[was], rem[~was]
        if len(redo):
            best_d[redo, r], best_t[redo, r] = R.best(redo, r)
        if len(other):
            da = D.many(other, R.cell[tail])
            de = D.many(other, R.cell[e])
            db = np.zeros(len(other), np.int64) if R.cell[b] == END else D.many(other, R.cell[b])
            far = (da >= FAR) | (de >= FAR) | (db >= FAR)  # another region: never through this route
            for cand, t in ((da + de - R.seg[tail], tail), (de + db - R.seg[e], e)):
                better = (cand < best_d[other, r]) & ~far
                best_d[other[better], r] = cand[better]
                best_t[other[better], r] = t
    info["estimate_inserted"] = max(R.est(r) for r in range(nR))
    info["relocations"] = _relocate(R, elem_of, route_of, max(t0 + time_limit, time.perf_counter() + 0.05))
    if sensor is not None:  # last: a relocated detour may no longer pass what a dropped one relied on
        info["dropped"] = _drop_redundant(grid, sensor, R, elem_of, route_of)
    info["estimate_final"] = max(R.est(r) for r in range(nR))
    return _finish(grid, R, owner, paths, cycles, on, tl, patrol, elem_of, route_of, info)


def _drop_redundant(grid: GridMap, sensor, R: _Routes, elem_of: np.ndarray, route_of: np.ndarray) -> int:
    """Take out the viewpoints whose detours no cell needs (see :func:`insert_viewpoints`)."""
    from ..sensor import footprints

    fp = footprints(grid, sensor)
    w = grid.width
    hw = grid.height * w

    def sensed(cells: list[int]) -> np.ndarray:
        if not cells:
            return np.zeros(0, np.int64)
        arr = np.asarray(cells, dtype=np.int64)
        return fp.pairs(np.column_stack(np.divmod(arr, w)))[1]

    allc = [c for r in range(len(R.order)) for c in R.cells_of(r)[0]]
    counts = np.bincount(sensed(allc), minlength=hw)
    saving = []
    for v in np.flatnonzero(route_of >= 0):
        r, e = int(route_of[v]), int(elem_of[v])
        o = R.order[r]
        i = o.index(e)
        a, b = o[i - 1], o[(i + 1) % len(o)]
        saving.append((R.seg[a] + R.seg[e] - R.dist(a, b), int(v)))
    dropped = 0
    for gain, v in sorted(saving, reverse=True):
        if gain <= 0:
            break
        r, e = int(route_of[v]), int(elem_of[v])
        o = R.order[r]
        i = o.index(e)
        a, b = o[i - 1], o[(i + 1) % len(o)]
        old = R._expand(a, e) + R._expand(e, b)
        new = R._expand(a, b)
        lost, got = sensed(old), sensed(new)
        after = counts.copy()
        np.subtract.at(after, lost, 1)
        np.add.at(after, got, 1)
        touched = np.unique(lost)
        if np.any(after[touched] <= 0):
            continue
        counts = after
        R.remove(r, e)
        route_of[v], elem_of[v] = -1, -1
        dropped += 1
    return dropped


def _score(R: _Routes) -> tuple[float, int, float]:
    ests = [R.est(r) for r in range(len(R.order))]
    M = max(ests)
    return M, sum(1 for e in ests if e >= M - 1e-9), float(sum(R.total))


def _relocate(R: _Routes, elem_of: np.ndarray, route_of: np.ndarray, deadline: float) -> int:
    """Move viewpoints off the routes at the makespan while that improves :func:`_score`."""
    moves = 0
    nR = len(R.order)
    while time.perf_counter() < deadline:
        score = _score(R)
        crit = [r for r in range(nR) if R.est(r) >= score[0] - 1e-9]
        improved = False
        for r in crit:
            for v in np.flatnonzero(route_of == r):
                e = int(elem_of[v])
                tail, saved = R.remove(r, e)
                best = None
                for q in range(nR):
                    d, t = R.best(np.array([v]), q)
                    if d[0] >= BIG:
                        continue
                    total = R.total[q] + int(d[0])
                    cand = (max([R.est(q, total)] + [R.est(x) for x in range(nR) if x != q]), int(d[0]))
                    if best is None or cand < best[0]:
                        best = (cand, q, int(t[0]))
                _, q, t = best
                e2 = R.insert(q, t, int(v), R.cell[e])
                if _score(R) < score:
                    elem_of[v], route_of[v] = e2, q
                    moves += 1
                    improved = True
                    break
                R.remove(q, e2)  # undo: back where it was
                o = R.order[r]
                o.insert(o.index(tail) + 1, e)
                R.total[r] += saved + R.seg[e] - R.seg[tail]
                R.seg[tail] = saved
                if time.perf_counter() >= deadline:
                    return moves
            if improved:
                break
        if not improved:
            break
    return moves


def _finish(grid, R: _Routes, owner, paths, cycles, on, tl, patrol, elem_of, route_of, info) -> dict:
    w = grid.width
    n = len(paths)
    new_paths: list[np.ndarray | None] = [None] * n
    new_cycles = [c.copy() for c in cycles]
    offsets = {r: off for r, (_, off) in on.items()}
    robot_of = [-1] * len(elem_of)
    blocks: dict[int, dict[int, list]] = {}  # cycle -> position -> [end block, between block]
    for route, who in enumerate(owner):
        cells, at = R.cells_of(route)
        arr = np.column_stack(np.divmod(np.asarray(cells, dtype=np.int64), w))
        if R.closed[route]:
            ci = next(c for c, rr in _shared_of(owner, on).items() if rr == route)
            cuts = equal_cuts(grid, arr, len(who))
            for r, part in zip(who, parts_of(arr, cuts)):
                new_paths[r] = part
            for r, c in zip(who, cuts):
                offsets[r] = int(c)
            new_cycles[ci] = arr
            for v in np.flatnonzero(route_of == route):
                j = int(np.searchsorted(cuts, at[int(elem_of[v])], side="right")) - 1
                robot_of[int(v)] = int(who[j % len(who)])
            continue
        r = who
        new_paths[r] = arr
        for v in np.flatnonzero(route_of == route):
            robot_of[int(v)] = int(r)
        if r not in on or tl[r] < 0:
            continue
        ci, off = on[r]
        L = len(cycles[ci])
        o = R.order[route]
        i = 0
        while i < len(o):
            t = R.orig[o[i]]
            j = i + 1
            while j < len(o) and R.vp[o[j]] >= 0:
                j += 1
            if j > i + 1 and t >= tl[r]:
                q = (off + t - tl[r]) % L
                seq = []
                for x in range(i, j - 1):
                    seq.extend(R._expand(o[x], o[x + 1]))
                if R.cell[o[j]] == END:  # out to the viewpoints and back to the tour
                    seq.extend(R.walk(R.cell[o[j - 1]], R.cell[o[i]]))
                    blocks.setdefault(ci, {}).setdefault(q, [[], []])[0].extend(seq)
                else:
                    seq.extend(R._expand(o[j - 1], o[j])[:-1])
                    blocks.setdefault(ci, {}).setdefault(q, [[], []])[1].extend(seq)
            i = j
    for ci, at_q in blocks.items():
        cyc = cycles[ci]
        out, pos, copy = [], {}, {}
        for q in range(len(cyc)):
            pos[q] = len(out)
            out.append(int(cyc[q, 0]) * w + int(cyc[q, 1]))
            end, between = at_q.get(q, ([], []))
            out.extend(end)
            if end:
                copy[q] = len(out) - 1
            out.extend(between)
        new_cycles[ci] = np.column_stack(np.divmod(np.asarray(out, dtype=np.int64), w))
        for r, (c, _) in on.items():
            if c == ci:
                offsets[r] = copy.get(offsets[r], pos[offsets[r]])
    new_patrol = None
    if patrol is not None:
        order = list(on)
        new_patrol = {**patrol, "cycles": [c.tolist() for c in new_cycles],
                      "robots": [[on[r][0], int(offsets[r])] for r in order]}
    return {"paths": new_paths, "patrol": new_patrol, "robot_of": robot_of, "info": info}


def _shared_of(owner, on) -> dict[int, int]:
    """Cycle -> closed route, from the route owners (a closed route's robots share one cycle)."""
    out = {}
    for route, who in enumerate(owner):
        if isinstance(who, list):
            out[on[who[0]][0]] = route
    return out
