"""Cooperative A*: prioritised space-time planning through waypoints and sync points.

Robots are planned one after another against a reservation table.  A robot at cell ``u`` at step
``t`` may wait or move to a free 4-neighbour ``v``; the state ``(v, t + 1)`` must not be reserved by a
robot planned before (vertex conflict) and no robot may be moving ``v -> u`` at the same step (swap).

Routes and phases
    ``routes[i]`` is robot ``i``'s ordered list of stops ``(cell, sync)``; the last stop is its goal
    (``sync`` None).  A stop with ``sync = k`` is a synchronisation point: the robot waits there until
    every robot with a stop of id ``k`` has reached its own, then all of them leave at the same step
    (the *release* of line ``k``).  Stops with ``sync`` None before the goal are plain waypoints.
    Planning runs phase by phase, sync ids in increasing order, then the goals; within a phase the
    robots whose next sync point (or goal) belongs to it are planned in ``order``.

Holding cells
    A robot that reached its goal holds it forever: it may only stop there at a step after which no
    robot planned before passes.  A robot waiting on a sync point holds its cell while its phase is
    planned (the release step is not known before the last robot of the line arrives).  A robot that
    is *parked* (on a released sync point until its next turn, or at its start when it does not move
    in the first phase) holds its cell too, so that others go round it; robots of the first phase only
    reserve their start at step 0 and step aside as needed.  When a parked robot stands on a leg's target or stopped its search, it
    is first *moved on*: its next chunk (up to its next sync point or goal) is planned at once, ahead
    of its phase, where it then waits; if that fails its hold is released and it will step aside when
    its turn comes.  Both are safe, because the parked robot's next moves were not planned yet.

Failures
    A phase in which a robot's leg fails is undone and replanned with that robot first (once per
    robot).  If it still fails, the whole plan is restarted up to ``restarts`` times with the failing
    robot moved to the front of the global order.  Then :class:`~sweepopt.errors.NoPathError` names
    the robot, the leg (from -> to) and why.  A returned plan never has a conflict.

Search
    Space-time A* whose priority is ``max(t + h(v), earliest)``: ``h`` is the exact BFS distance to the
    leg's target, and ``earliest`` the first step at which the target may be held (after the last
    robot planned before has left it), so waiting for a busy goal costs no search.  After a budget of
    ``2000 + 50 h`` expansions the leg is searched again with ``3 h`` (bounded-suboptimal, much faster
    in congestion); a lone robot always gets a shortest path.

The BFS distances are grown outward from the target only as far as the search asks (cached per
target).  Once the search passes the last reserved step, time no longer matters, so states are merged
by cell: a search that cannot succeed ends after at most ``cells x (last reserved step - start step + 2)``
expansions.
"""

from __future__ import annotations

import heapq
import weakref
from collections import deque
from collections.abc import Callable, Sequence
from typing import TypeAlias

import numpy as np

from ..errors import InstanceError, NoPathError, RoutingError
from ..grid import GridMap
from ..progress import Progress, no_progress
from ..registry import Registry
from ..types import NEIGHBOURS, Cell
from .astar import bfs_distances

__all__ = ["Stop", "cooperative_astar", "plan_mapf", "ORDERS", "sum_of_costs", "TimeUp"]


class TimeUp(Exception):
    """The deadline passed while planning: ``paths`` are the robots' paths up to the last step all of
    them were planned to (conflict-free so far; each robot stays on its last cell)."""

    def __init__(self, paths: list) -> None:
        super().__init__("the time limit ran out while planning paths")
        self.paths = paths

Stop: TypeAlias = tuple[Cell, "int | None"]
"""A cell to pass, and a sync id (None = plain waypoint, or the goal when last)."""

_INF = 1 << 40


# -- input checking ----------------------------------------------------------------------------------
def _cell(grid: GridMap, cell: Sequence[int], what: str) -> Cell:
    try:
        c = (int(cell[0]), int(cell[1]))
    except (TypeError, ValueError, IndexError):
        raise InstanceError(f"{what} must be a (row, col) pair, got {cell!r}") from None
    if not grid.in_bounds(c):
        raise InstanceError(f"{what} {list(c)} is outside the {grid.height}x{grid.width} map")
    if not grid.is_free(c):
        raise InstanceError(f"{what} {list(c)} is on an obstacle: choose a free cell")
    return c


def _validate(grid: GridMap, starts: Sequence[Cell], routes: Sequence[Sequence[Stop]],
              order: Sequence[int] | None) -> tuple[list[Cell], list[list[tuple[Cell, int | None]]], list[int]]:
    n = len(starts)
    if n == 0:
        raise InstanceError("starts: no robot given (need at least one start cell)")
    if len(routes) != n:
        raise InstanceError(f"routes: {len(routes)} routes for {n} starts; give one route per robot")
    s = [_cell(grid, c, f"start of robot {i}") for i, c in enumerate(starts)]
    seen: dict[Cell, int] = {}
    for i, c in enumerate(s):
        if c in seen:
            raise InstanceError(f"starts: robots {seen[c]} and {i} both start on {list(c)}; starts must differ")
        seen[c] = i
    rs: list[list[tuple[Cell, int | None]]] = []
    goals: dict[Cell, int] = {}
    for i, route in enumerate(routes):
        if len(route) == 0:
            raise InstanceError(f"routes[{i}] is empty: it needs at least the goal")
        stops = []
        last_sync = None
        for k, stop in enumerate(route):
            try:
                cell, sync = stop
            except (TypeError, ValueError):
                raise InstanceError(f"routes[{i}][{k}] must be a (cell, sync) pair, got {stop!r}") from None
            c = _cell(grid, cell, f"routes[{i}][{k}] (robot {i})")
            if sync is not None:
                if isinstance(sync, bool) or not isinstance(sync, (int, np.integer)):
                    raise InstanceError(f"routes[{i}][{k}]: sync id must be an integer or None, got {sync!r}")
                sync = int(sync)
                if last_sync is not None and sync <= last_sync:
                    raise InstanceError(f"routes[{i}][{k}]: sync ids must increase along a route "
                                        f"({sync} after {last_sync})")
                last_sync = sync
            stops.append((c, sync))
        if stops[-1][1] is not None:
            raise InstanceError(f"routes[{i}]: the last stop is the goal and must have sync None, "
                                f"got sync {stops[-1][1]}")
        g = stops[-1][0]
        if g in goals:
            raise InstanceError(f"routes: robots {goals[g]} and {i} share the goal {list(g)}; goals must differ")
        goals[g] = i
        rs.append(stops)
    by_sync: dict[int, dict[Cell, int]] = {}
    for i, stops in enumerate(rs):
        for c, k in stops:
            if k is None:
                continue
            cells = by_sync.setdefault(k, {})
            if c in cells:
                raise InstanceError(f"routes: robots {cells[c]} and {i} wait on the same cell {list(c)} "
                                    f"for sync {k}; sync points of one line must differ")
            cells[c] = i
    if order is None:
        o = list(range(n))
    else:
        o = [int(x) for x in order]
        if sorted(o) != list(range(n)):
            raise InstanceError(f"order must be a permutation of 0..{n - 1}, got {list(order)}")
    return s, rs, o


# -- the reservation table ---------------------------------------------------------------------------
class _Table:
    """Vertex and edge reservations, holds, and the last reserved step per cell (flat cell indices)."""

    def __init__(self, hw: int) -> None:
        self.hw = hw
        self.vertex: set[int] = set()  # t * hw + v
        self.edge: set[int] = set()  # (t * hw + a) * hw + b: a move a -> b between t and t + 1
        self.hold: dict[int, tuple[int, int, bool, bool]] = {}  # v -> (from step, robot, parked?, goal?)
        self.last: dict[int, tuple[int, int]] = {}  # v -> (last reserved step, robot)
        self.t_max = 0

    def reserve(self, robot: int, path: list[int], t0: int) -> None:
        """Reserve ``path[k]`` at step ``t0 + k`` (``path[0]`` is already reserved) and its moves."""
        hw = self.hw
        for k in range(1, len(path)):
            t = t0 + k
            v = path[k]
            self.vertex.add(t * hw + v)
            if path[k - 1] != v:
                self.edge.add(((t - 1) * hw + path[k - 1]) * hw + v)
            if self.last.get(v, (-1, -1))[0] < t:
                self.last[v] = (t, robot)
        self.t_max = max(self.t_max, t0 + len(path) - 1)

    def snapshot(self) -> tuple:
        return set(self.vertex), set(self.edge), dict(self.hold), dict(self.last), self.t_max

    def restore(self, saved: tuple) -> None:
        vertex, edge, hold, last, self.t_max = saved
        self.vertex.clear()
        self.vertex.update(vertex)
        self.edge.clear()
        self.edge.update(edge)
        self.hold.clear()
        self.hold.update(hold)
        self.last.clear()
        self.last.update(last)

    def reserve_start(self, robot: int, v: int) -> None:
        self.vertex.add(v)
        self.last[v] = (0, robot)


class _Distances:
    """Exact BFS distances to one target, grown outward on demand (a reverse resumable search).

    A cell's distance is final when BFS first discovers it, so ``get(v)`` expands the frontier only until
    ``v`` is found; unreachable cells cost one full sweep of the target's component, then ``_INF``.
    """

    __slots__ = ("d", "queue", "nbrs")

    def __init__(self, target: int, nbrs: list[list[int]]) -> None:
        self.d: dict[int, int] = {target: 0}
        self.queue: deque[int] = deque([target])
        self.nbrs = nbrs

    def get(self, v: int) -> int:
        d = self.d
        x = d.get(v)
        if x is not None:
            return x
        queue, nbrs = self.queue, self.nbrs
        while queue:
            u = queue.popleft()
            du = d[u] + 1
            for w in nbrs[u]:
                if w not in d:
                    d[w] = du
                    queue.append(w)
            if v in d:
                return d[v]
        return _INF


# -- one leg -------------------------------------------------------------------------------------------
_BUDGET = object()  # returned by _leg when the expansion budget ran out


def _leg(table: _Table, nbrs: list[list[int]], h: _Distances, robot: int, v0: int, t0: int, goal: int,
         stay: bool, t_limit: int, weight: float = 1.0, budget: int | None = None,
         hits: set[int] | None = None) -> list[int] | None | object:
    """Space-time A* from ``(v0, t0)`` to ``goal``; ``stay``: the robot must be able to hold the goal.

    The priority is ``max(t + weight * h(v), earliest)``, ``earliest`` being the first step at which the
    goal may be held (after the last robot planned before has passed it): with ``weight = 1`` an
    admissible, consistent heuristic, so the leg arrives as early as the reservations allow.

    Returns the flat cells at steps ``t0 .. t_end``, None when no path exists within ``t_limit``, or
    ``_BUDGET`` after ``budget`` expansions.  Parked robots' cells that stopped the search go to ``hits``.
    """
    hw = table.hw
    vertex, edge, hold, last = table.vertex, table.edge, table.hold, table.last
    t_static = max(table.t_max, max((hd[0] for hd in hold.values()), default=0)) + 1
    if stay:
        lt, lr = last.get(goal, (-1, -1))
        earliest = t0 if lr == robot else lt + 1
    else:
        earliest = t0
    h0 = h.get(v0)
    if h0 >= _INF:
        return None
    start = t0 * hw + v0
    parent: dict[int, int] = {start: -1}
    heap = [(max(t0 + weight * h0, earliest), -t0, start)]
    expanded = 0
    closed: set[int] = set()
    push, pop = heapq.heappush, heapq.heappop
    hd_get, h_get = h.d.get, h.get
    while heap:
        _, negt, key = pop(heap)
        t = -negt
        v = key - t * hw
        ck = key if t <= t_static else t_static * hw + v + _INF * hw  # merge states once time is static
        if ck in closed:
            continue
        closed.add(ck)
        expanded += 1
        if budget is not None and expanded > budget:
            return _BUDGET
        if v == goal and t >= earliest:
            out = []
            while key != -1:
                out.append(key % hw)
                key = parent[key]
            return out[::-1]
        nt = t + 1
        if nt > t_limit:
            continue
        base = nt * hw
        back = t * hw
        for w in nbrs[v]:
            hw_ = hd_get(w)
            if hw_ is None:
                hw_ = h_get(w)
            if hw_ >= _INF:
                continue
            nk = base + w
            if nk in vertex or nk in parent:
                continue
            hd = hold.get(w)
            if hd is not None and nt >= hd[0] and hd[1] != robot:
                if hd[2] and hits is not None:
                    hits.add(w)
                continue
            if w != v and ((back + w) * hw + v) in edge:
                continue
            parent[nk] = key
            f = nt + weight * hw_
            push(heap, (f if f > earliest else earliest, -nt, nk))
    return None


def _blocked_by_holds(grid: GridMap, table: _Table, v0: int, goal: int, robot: int) -> list[int]:
    """Held cells (of other robots) that cut ``v0`` from ``goal`` on the static grid, or []."""
    held = {v: hd[1] for v, hd in table.hold.items() if hd[1] != robot}
    if not held:
        return []
    w = grid.width
    free = grid.free
    seen = {v0}
    stack = [v0]
    touched = set()
    while stack:
        v = stack.pop()
        if v == goal:
            return []
        r, c = divmod(v, w)
        for dr, dc in NEIGHBOURS:
            nr, nc = r + dr, c + dc
            if 0 <= nr < grid.height and 0 <= nc < w and free[nr, nc]:
                u = nr * w + nc
                if u in seen:
                    continue
                if u in held and u != goal:
                    touched.add(u)
                    continue
                seen.add(u)
                stack.append(u)
    return sorted(touched)


# -- the planner -----------------------------------------------------------------------------------------
class _TimeUp(Exception):
    pass


class _Failure(Exception):
    def __init__(self, robot: int, message: str, *, blocked: bool = True) -> None:
        super().__init__(message)
        self.robot = robot
        self.blocked = blocked  # other robots were in the way (False: no way at all, whoever moves)


_NBRS: "weakref.WeakKeyDictionary[GridMap, list[list[int]]]" = weakref.WeakKeyDictionary()


def _neighbour_lists(grid: GridMap) -> list[list[int]]:
    """Per flat cell: itself (a wait) then its free 4-neighbours; cached per map (read-only use)."""
    out = _NBRS.get(grid)
    if out is None:
        out = _NBRS[grid] = _build_neighbours(grid)
    return out


def _build_neighbours(grid: GridMap) -> list[list[int]]:
    h, w = grid.shape
    free = grid.free
    out: list[list[int]] = [[] for _ in range(h * w)]
    for r, c in zip(*np.nonzero(free)):
        v = int(r) * w + int(c)
        lst = [v]  # waiting first
        for dr, dc in NEIGHBOURS:
            nr, nc = int(r) + dr, int(c) + dc
            if 0 <= nr < h and 0 <= nc < w and free[nr, nc]:
                lst.append(nr * w + nc)
        out[v] = lst
    return out


class _Planner:
    """The state of one planning attempt: reservations, each robot's path so far and its next chunk."""

    MAX_DEPTH = 2  # how far a blocked leg may push parked robots ahead (a robot ahead of one ahead)

    def __init__(self, grid: GridMap, starts: list[Cell], routes: list[list[tuple[Cell, int | None]]],
                 horizon: int, dist: Callable[[int], _Distances], nbrs: list[list[int]]) -> None:
        self.grid, self.horizon, self.dist, self.nbrs = grid, horizon, dist, nbrs
        self.w = w = grid.width
        self.table = _Table(grid.height * w)
        # chunks: stops up to and including each sync point, then up to the goal
        self.chunks: list[list[tuple[list[tuple[Cell, int | None]], int | None]]] = []
        for stops in routes:
            cs, cur = [], []
            for c, k in stops:
                cur.append((c, k))
                if k is not None:
                    cs.append((cur, k))
                    cur = []
            cs.append((cur, None))
            self.chunks.append(cs)
        self.nxt = [0] * len(starts)
        self.ahead: dict[int, int] = {}  # robot -> arrival of its next chunk, planned ahead of its phase
        self.busy: set[int] = set()
        self.paths: list[list[int]] = [[s[0] * w + s[1]] for s in starts]
        first = min((k for cs in self.chunks for _, k in cs if k is not None), default=None)
        for i, p in enumerate(self.paths):
            self.table.reserve_start(i, p[0])
            if self.chunks[i][0][1] != first:  # robots that move in the first phase step aside as needed
                self.table.hold[p[0]] = (0, i, True, False)  # parked until its first phase

    # -- undo ------------------------------------------------------------------------------------------
    def snapshot(self) -> tuple:
        return self.table.snapshot(), list(self.nxt), dict(self.ahead), [len(p) for p in self.paths]

    def restore(self, saved: tuple) -> None:
        table, nxt, ahead, lengths = saved
        self.table.restore(table)
        self.nxt[:] = nxt
        self.ahead = dict(ahead)
        for p, n in zip(self.paths, lengths):
            del p[n:]

    # -- planning ----------------------------------------------------------------------------------------
    def chunk(self, i: int, depth: int = 0) -> int:
        """Plan robot ``i``'s next chunk (waypoints, then its sync point or goal); return its arrival."""
        stops, k = self.chunks[i][self.nxt[i]]
        table, paths, w = self.table, self.paths, self.w
        hd = table.hold.get(paths[i][-1])
        if hd is not None and hd[1] == i:  # no longer parked: its path is planned now
            del table.hold[paths[i][-1]]
        self.busy.add(i)
        try:
            for j, (cell, _) in enumerate(stops):
                last_stop = j == len(stops) - 1
                v0, t0 = paths[i][-1], len(paths[i]) - 1
                goal = cell[0] * w + cell[1]
                what = "goal" if (last_stop and k is None) else (f"sync point {k}" if last_stop else "waypoint")
                leg = f"robot {i}, leg {list(divmod(v0, w))} -> {list(cell)} ({what})"
                seg = self.leg(i, v0, t0, goal, last_stop, leg, depth)
                table.reserve(i, seg, t0)
                paths[i].extend(seg[1:])
        finally:
            self.busy.discard(i)
        table.hold[paths[i][-1]] = (len(paths[i]) - 1, i, False, k is None)
        self.nxt[i] += 1
        return len(paths[i]) - 1

    def push_ahead(self, j: int, depth: int) -> bool:
        """Plan parked robot ``j``'s next chunk now, out of its way; undo and return False if it fails."""
        if depth >= self.MAX_DEPTH or j in self.busy or j in self.ahead or self.nxt[j] >= len(self.chunks[j]):
            return False
        saved = self.snapshot()
        here = self.paths[j][-1]
        try:
            self.ahead[j] = self.chunk(j, depth + 1)
        except _Failure:
            self.restore(saved)
            return False
        if self.paths[j][-1] == here:  # its next stop is where it stands: moving on frees nothing
            self.restore(saved)
            return False
        return True

    deadline: Callable[[], bool] | None = None

    def leg(self, robot: int, v0: int, t0: int, goal: int, stay: bool, leg: str, depth: int) -> list[int]:
        """One leg, with the fall-backs for parked robots in the way and for congestion.

        A parked robot on the target or in the search's way is first moved on along its own route
        (:meth:`push_ahead`); failing that its hold is released, which is always safe (its next moves
        are not planned yet: it will step aside when they are).
        """
        if self.deadline is not None and self.deadline():
            raise _TimeUp()
        table, hold, w = self.table, self.table.hold, self.w
        if stay:
            hd = hold.get(goal)
            if hd is not None and hd[1] != robot:
                if not hd[2]:
                    kind = "goal" if hd[3] else "waiting point"
                    raise _Failure(robot, f"cooperative A*: {leg}: the target is held by robot {hd[1]} "
                                          f"(its {kind}) from step {hd[0]}")
                if not self.push_ahead(hd[1], depth) and hold.get(goal) is hd:
                    del hold[goal]  # it will have to move when its turn comes
        h = self.dist(goal)
        h0 = h.get(v0)
        if h0 >= _INF:
            raise _Failure(robot, f"cooperative A*: {leg}: the target is not connected to {list(divmod(v0, w))}",
                           blocked=False)
        budget = 2000 + 50 * h0
        while True:
            hits: set[int] = set()
            seg = _leg(table, self.nbrs, h, robot, v0, t0, goal, stay, self.horizon, 1.0, budget, hits)
            if seg is _BUDGET:  # congested: settle for a bounded-suboptimal path
                seg = _leg(table, self.nbrs, h, robot, v0, t0, goal, stay, self.horizon, 3.0, None, hits)
            if seg is not None:
                return seg  # type: ignore[return-value]
            parked = [v for v in hits if v in hold and hold[v][2]]
            if not parked:
                break
            for v in parked:  # move the parked robots that stopped the search on, or release them
                hd = hold.get(v)
                if hd is not None and hd[2] and not self.push_ahead(hd[1], depth) and hold.get(v) is hd:
                    del hold[v]
        cut = _blocked_by_holds(self.grid, table, v0, goal, robot)
        if cut:
            who = sorted({hold[u][1] for u in cut})
            why = (f"the way is cut by cells held by robot{'s' if len(who) > 1 else ''} "
                   f"{', '.join(map(str, who))} (goals or waiting points) at "
                   f"{[list(divmod(u, w)) for u in cut[:6]]}")
        else:
            why = (f"no conflict-free path within the horizon (step {self.horizon}): other robots' "
                   f"reservations block it; try another order or a larger horizon")
        raise _Failure(robot, f"cooperative A*: {leg}: {why}")

    def phase(self, members: list[int]) -> dict[int, int]:
        """Plan each member's next chunk in turn (unless already planned ahead); return the arrivals."""
        arrivals = {}
        for i in members:
            arrivals[i] = self.ahead.pop(i) if i in self.ahead else self.chunk(i)
        return arrivals


def _plan_once(grid: GridMap, starts: list[Cell], routes: list[list[tuple[Cell, int | None]]], order: list[int],
               horizon: int, dist: Callable[[int], _Distances], nbrs: list[list[int]], progress: Progress,
               deadline: Callable[[], bool] | None = None) -> list[list[int]]:
    pl = _Planner(grid, starts, routes, horizon, dist, nbrs)
    pl.deadline = deadline
    try:
        return _phases(pl, order, progress)
    except _TimeUp:
        last = min(len(p) for p in pl.paths)
        raise TimeUp([p[:last] for p in pl.paths]) from None


def _phases(pl: "_Planner", order: list[int], progress: Progress) -> list[list[int]]:
    chunks, paths, table = pl.chunks, pl.paths, pl.table
    phases: list[int | None] = sorted({k for cs in chunks for _, k in cs if k is not None}) + [None]
    total = sum(len(cs) for cs in chunks)
    done = 0
    progress("cooperative A*", 0, total)
    for phase in phases:
        # members: robots whose next chunk ends on this line (those planned ahead included)
        members = [i for i in order
                   if (i in pl.ahead and chunks[i][pl.nxt[i] - 1][1] == phase)
                   or (i not in pl.ahead and pl.nxt[i] < len(chunks[i]) and chunks[i][pl.nxt[i]][1] == phase)]
        saved = pl.snapshot()
        for attempt in range(len(members)):
            try:
                arrivals = pl.phase(members)
                break
            except _Failure as f:  # undo the phase, plan the failing robot first (once each)
                if attempt == len(members) - 1 or f.robot == members[0] or f.robot not in members:
                    raise
                pl.restore(saved)
                members = [f.robot] + [i for i in members if i != f.robot]
        done += len(members)
        progress("cooperative A*", done, total)
        if phase is not None and members:
            release = max(arrivals.values())
            for i in members:  # wait on the sync point until the line is released
                extra = release - arrivals[i]
                v = paths[i][-1]
                if extra:
                    seg = [v] * (extra + 1)
                    table.reserve(i, seg, arrivals[i])
                    paths[i].extend(seg[1:])
                table.hold[v] = (arrivals[i], i, True, False)  # released: parked until its next phase
    return paths


def _default_horizon(grid: GridMap, starts: list[Cell], routes: list[list[tuple[Cell, int | None]]],
                     dist: Callable[[int], _Distances]) -> int:
    w = grid.width
    legs: dict[int | None, int] = {}
    for s, stops in zip(starts, routes):
        v = s[0] * w + s[1]
        length = 0
        for c, k in stops:
            g = c[0] * w + c[1]
            d = dist(g).get(v)
            length += d if d < _INF else 0
            v = g
            if k is not None:
                legs[k] = max(legs.get(k, 0), length)
                length = 0
        legs[None] = max(legs.get(None, 0), length)
    return 4 * (grid.height + grid.width) + sum(legs.values())


def cooperative_astar(grid: GridMap, starts: Sequence[Cell], routes: Sequence[Sequence[Stop]], *,
                      horizon: int | None = None, order: Sequence[int] | None = None,
                      progress: Progress | None = None, restarts: int = 1,
                      deadline: Callable[[], bool] | None = None) -> list[np.ndarray]:
    """Plan conflict-free timed paths through each robot's stops (see the module docstring).

    Parameters
    ----------
    grid : GridMap
        The map.
    starts : sequence of Cell
        One distinct free start cell per robot.
    routes : sequence of sequence of Stop
        ``routes[i]``: robot ``i``'s ordered stops ``((row, col), sync)``, its goal last with sync None;
        sync ids increase along a route.
    horizon : int, optional
        Last step any path may reach.  Default: ``4 (H + W)`` plus, over the phases, the longest BFS
        length of a robot's legs in that phase.
    order : sequence of int, optional
        Planning priority (a permutation of the robot indices); default ``0, 1, ...``.
    progress : callable, optional
        ``progress(stage, done, total)``, called after each robot's phase.
    restarts : int
        How many times to restart with the failing robot first before raising.
    deadline : callable, optional
        Called before every leg; once it returns True planning stops with :class:`TimeUp`, which
        carries the paths so far (as arrays, up to the last step every robot was planned to).

    Returns
    -------
    list of ndarray
        Per robot an ``(T_i + 1, 2)`` int array of ``(row, col)``: step 0 is the start, the last row the
        goal (the robot stays there afterwards).

    Raises
    ------
    InstanceError
        Bad input (cell off the map or on an obstacle, shared starts or goals, sync ids out of order).
    NoPathError
        A leg cannot be planned; the message names the robot, the leg and why.  When the robots were in
        each other's way (the cells are connected) it is a :class:`~sweepopt.errors.RoutingError`.

    Examples
    --------
    Two robots swap the ends of a 2 x 3 room; robot 1, planned second, steps aside:

    >>> g = GridMap(np.zeros((2, 3), bool))
    >>> p = cooperative_astar(g, [(0, 0), (0, 2)], [[((0, 2), None)], [((0, 0), None)]])
    >>> [q.tolist() for q in p]
    [[[0, 0], [0, 1], [0, 2]], [[0, 2], [1, 2], [1, 1], [0, 1], [0, 0]]]
    """
    s, rs, o = _validate(grid, starts, routes, order)
    if isinstance(restarts, bool) or not isinstance(restarts, (int, np.integer)) or restarts < 0:
        raise InstanceError(f"restarts must be a non-negative integer, got {restarts!r}")
    progress = progress or no_progress
    w = grid.width
    cache: dict[int, _Distances] = {}

    nbrs = _neighbour_lists(grid)

    def dist(goal: int) -> _Distances:
        d = cache.get(goal)
        if d is None:
            d = cache[goal] = _Distances(goal, nbrs)
        return d

    if horizon is None:
        horizon = _default_horizon(grid, s, rs, dist)
    elif isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 0:
        raise InstanceError(f"horizon must be a non-negative integer number of steps, got {horizon!r}")
    attempt_order = list(o)
    first: _Failure | None = None
    for attempt in range(restarts + 1):
        try:
            paths = _plan_once(grid, s, rs, attempt_order, int(horizon), dist, nbrs, progress, deadline)
            break
        except TimeUp as e:
            raise TimeUp([np.array([divmod(v, w) for v in p], dtype=np.int64).reshape(-1, 2) for p in e.paths]) from None
        except _Failure as f:
            first = first or f  # the failure in the order asked for is the one worth reading
            if attempt == restarts:
                note = (f" (and {restarts} restart{'s' if restarts != 1 else ''} with the failing robot "
                        f"first did not help)" if restarts else "")
                raise (RoutingError if first.blocked else NoPathError)(str(first) + note) from None
            attempt_order = [f.robot] + [r for r in attempt_order if r != f.robot]
    return [np.array([divmod(v, w) for v in p], dtype=np.int64).reshape(-1, 2) for p in paths]


# -- plain MAPF --------------------------------------------------------------------------------------------
ORDERS: Registry = Registry("MAPF order")


@ORDERS.register("given")
def _order_given(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> list[int]:
    return list(range(len(starts)))


def _bfs_lengths(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> list[float]:
    d = bfs_distances(grid, list(goals))
    return [float(d[i][s]) for i, s in enumerate(starts)]


@ORDERS.register("longest-first")
def _order_longest(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> list[int]:
    lengths = _bfs_lengths(grid, starts, goals)
    return sorted(range(len(starts)), key=lambda i: (-lengths[i], i))


@ORDERS.register("shortest-first")
def _order_shortest(grid: GridMap, starts: list[Cell], goals: list[Cell]) -> list[int]:
    lengths = _bfs_lengths(grid, starts, goals)
    return sorted(range(len(starts)), key=lambda i: (lengths[i], i))


def plan_mapf(grid: GridMap, starts: Sequence[Cell], goals: Sequence[Cell], *, order: Sequence[int] | str = "given",
              horizon: int | None = None, progress: Progress | None = None, restarts: int = 1) -> list[np.ndarray]:
    """Prioritised MAPF: each robot from its start to its goal, conflict-free (cooperative A*).

    ``order`` is a permutation or a key of :data:`ORDERS` (``given``, ``longest-first``,
    ``shortest-first``).  Each returned path ends when its robot reaches its goal for the last time.

    >>> g = GridMap(np.zeros((3, 3), bool))
    >>> [len(p) - 1 for p in plan_mapf(g, [(0, 0), (2, 2)], [(2, 2), (0, 0)])]
    [4, 4]
    """
    if len(goals) != len(starts):
        raise InstanceError(f"goals: {len(goals)} goals for {len(starts)} starts; give one goal per robot")
    if isinstance(order, str):
        s = [_cell(grid, c, f"start of robot {i}") for i, c in enumerate(starts)]
        g = [_cell(grid, c, f"goal of robot {i}") for i, c in enumerate(goals)]
        order = ORDERS[order](grid, s, g)
    routes = [[(tuple(g), None)] for g in goals]
    return cooperative_astar(grid, starts, routes, horizon=horizon, order=order, progress=progress,
                             restarts=restarts)


def sum_of_costs(paths: Sequence[np.ndarray]) -> int:
    """Sum over robots of the step at which each reaches its goal for the last time.

    Paths from this module end at that step; for others, trailing waits on the last cell are not counted.
    """
    total = 0
    for p in paths:
        p = np.asarray(p)
        k = len(p) - 1
        while k > 0 and (p[k] == p[-1]).all() and (p[k - 1] == p[-1]).all():
            k -= 1
        total += k
    return int(total)
