"""Sync-point timing: robots wait only where a chain needs it (an LP, and the executor that follows it).

The stages of a sweep (:mod:`.waves`, :mod:`.stops`) give sets of stops.  Chaining them by least
walk (:func:`roles`) turns them into *roles*: per role a stop on every stage.  On a stage, role
``r`` is *linked* to the roles whose stops lie on its zone or on a zone next to it (zone-graph
neighbours): the footprints that form the chain of the line around it.

**The timing LP** (``models/sweep-timing.md``): arrival ``a[r, p]`` and departure ``d[r, p]`` of role
``r`` at stage ``p``::

    d[r, p] >= a[r, p]                       a role leaves a stop after reaching it
    a[r, p+1] == d[r, p] + len[r, p]         legs take their length (Manhattan, or the walk): waits are at stops
    d[r, p] >= a[s, p]   for s linked to r   leave only once the chain around you stands
    M >= a[r, P]                             mission time

minimise ``M`` (weighted by the number of roles, so that it comes first), then the total waiting
``sum(d - a)`` (legs are walked without pausing, so every wait is at a stop).  It is a longest-path problem written as an LP and solved with HiGHS; its optimum is
a lower bound on the mission time of these stops (robots never meet, nothing is held back).

**The relay executor** (:func:`execute_roles`) walks the roles with the robots.  A role leaves its
stop of stage ``p`` only when every role linked to it has reached its own stop of stage ``p`` (and,
given ``release``, not before the LP's departure time; the solver no longer gives it,
``solver.LP_RELEASE``); the zone it leaves is *protected* from then on: at that moment its
run is seen whole, so it is clear, and no later move may contaminate it again (the checker's rule,
as in :mod:`.executor`).  Robots exchange roles where they would wait on each other.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..solve import solve
from ..solve.model import LinearModel
from ..solve.result import SolveResult
from ..types import Cell
from .detour import Detours
from .executor import TRANSIT, Execution, LineKeeper, _least_harm, _wanted, record_forced, safe_moves
from .traffic import Legs, WalkLengths, manhattan, swap_goals
from .zonegraph import ZoneGraph

__all__ = ["roles", "timed_roles", "links", "cover_links", "timing_lp", "execute_roles", "Timing", "IDLE_LIMIT", "MAX_FORCED",
           "PACE"]

MAX_FORCED = 5
"""Forced moves after which an executor gives up: the line is lost, and a plan whose line gave way
more than a few times is never swept clear again (measured on the shared maps: secure plans had at
most 3).  The relay gives up for the stage pacing, the stage pacing for a larger team."""

PACE = 2.0
"""A relay with a step limit gives up (stall ``pace``) once a quarter of it is walked if, at the pace
of its roles so far (the stops they passed per step), its last stops are more than this many times
the limit away: maze-128-128-2 at R = 2 walked its whole limit, 27 420 steps and 94 s, and left 70 %
of the map contaminated."""

IDLE_LIMIT = 200
"""Steps without a move (and no departure time ahead) after which the relay gives up as stalled."""


ROLE_ROUNDS = 20
"""Rounds of the exact matching per stage in :func:`roles` before its matching is taken as it is."""


def roles(starts: Sequence[Cell], stages: Sequence[Sequence[Cell]],
          length: "WalkLengths | None" = None,
          linked: "Callable[[int, list[Cell]], list[list[int]]] | None" = None) -> list[list[Cell]]:
    """Chain the stages' stops into roles: role ``i`` starts on ``starts[i]``; stage after stage, the
    roles are matched to the next stage's stops at least total walk.

    ``length`` gives the walks (:class:`.traffic.WalkLengths`, at least the Manhattan distance);
    without it the Manhattan distance stands in, which in a maze chains a role through stops a wall
    apart (maze-32-32-4 at R = 2: one role walked 223 steps, the timing LP thought 69).  The matching
    is solved on a lower bound of the walks (Manhattan distances, the walks known without a search);
    the rows of the matched pairs not known are searched (one Dijkstra for all of them, within a
    limit, then without) and it is solved again, until every matched pair costs its walk: then it is
    a least-walk matching, as every other costs at least its lower bound (at most
    :data:`ROLE_ROUNDS` rounds; then the matched pairs' walks are searched one by one).  Once
    ``length`` has expired the rest is matched on the lower bounds, without searches.

    With ``linked`` the chaining is *timed* (:func:`timed_roles`)."""
    if linked is not None:
        return timed_roles(starts, stages, length, linked)
    from scipy.optimize import linear_sum_assignment

    cur = [tuple(map(int, c)) for c in starts]
    out = [[c] for c in cur]
    for cells in stages:
        targets = [(int(a), int(b)) for a, b in cells]
        cost = _manhattan_matrix(cur, targets)
        r, c = linear_sum_assignment(cost)
        if length is not None:
            exact = cost <= 1
            searched = np.zeros(len(cur), dtype=np.int8)  # 0: not yet, 1: within a limit, 2: whole map
            for _ in range(ROLE_ROUNDS):
                for i, j in zip(r, c):
                    if not exact[i, j]:
                        d = length.known(cur[i], targets[j])
                        if d is not None:
                            cost[i, j], exact[i, j] = d, True
                todo = [i for i, j in zip(r, c) if not exact[i, j]]
                if not todo or length.expired:
                    break
                for level in (0, 1):
                    rows = [i for i in todo if searched[i] == level]
                    if not rows:
                        continue
                    limit = None if level else 2.0 * float(max(cost[i, j] for i, j in zip(r, c) if i in rows)) + 64.0
                    d = length.rows([cur[i] for i in rows], targets, limit)
                    cost[rows] = np.minimum(np.maximum(cost[rows], d), 1e9)
                    exact[rows] = d <= (np.inf if limit is None else limit)
                    searched[rows] = level + 1
                r, c = linear_sum_assignment(cost)
        nxt = list(cur)
        for i, j in zip(r, c):
            nxt[i] = targets[j]
        for i in range(len(cur)):
            out[i].append(nxt[i])
        cur = nxt
    return out


def timed_roles(starts: Sequence[Cell], stages: Sequence[Sequence[Cell]], length: "WalkLengths | None",
                linked: Callable[[int, list[Cell]], list[list[int]]]) -> list[list[Cell]]:
    """Chain the stages' stops into roles by when they arrive, not by least walk: stage after stage,
    each role leaves its stop once the roles linked to it there (``linked(p, stops)``: per stop of
    route index ``p``, the indices of the stops linked to it) have arrived, and the roles are matched
    to the next stage's stops at least sum of *squared* arrival times.  A role that arrives late so
    takes a short leg and an early one the long transfer, where least walk may give the long leg to
    the late role and make it the critical chain (maze-32-32-4 at R = 2: 161 -> 157 steps).  Legs are
    walks (``length``, one multi-source search a stage; Manhattan once it has expired), arrivals the
    timing LP's without its waiting."""
    from scipy.optimize import linear_sum_assignment

    cur = [tuple(map(int, c)) for c in starts]
    out = [[c] for c in cur]
    arrive = np.zeros(len(cur))
    for p, cells in enumerate(stages):
        near = linked(p, cur)
        depart = np.array([max([arrive[r]] + [arrive[s] for s in near[r]]) for r in range(len(cur))])
        targets = [(int(a), int(b)) for a, b in cells]
        if length is not None and not length.expired:
            cost = np.asarray(length.rows(cur, targets, None), dtype=float)
        else:
            cost = _manhattan_matrix(cur, targets)
        at = depart[:, None] + np.minimum(cost, 1e9)
        r, c = linear_sum_assignment(at ** 2)
        nxt = list(cur)
        for i, j in zip(r, c):
            nxt[i], arrive[i] = targets[j], at[i, j]
        for i in range(len(cur)):
            out[i].append(nxt[i])
        cur = nxt
    return out


def _manhattan_matrix(sources: Sequence[Cell], targets: Sequence[Cell]) -> np.ndarray:
    """``(len(sources), len(targets))`` Manhattan distances, as floats."""
    a, b = np.asarray(sources, dtype=np.int64), np.asarray(targets, dtype=np.int64)
    return np.abs(a[:, None, :] - b[None, :, :]).sum(axis=2).astype(float)


def zone_index(zg: ZoneGraph, shape: tuple[int, int]) -> tuple[np.ndarray, list]:
    """``(ids, nodes)``: per frame cell the index of its zone in ``nodes`` (-1 outside any zone)."""
    ids = np.full(shape, -1, dtype=np.int64)
    nodes = list(zg.graph.nodes)
    for i, v in enumerate(nodes):
        d = zg.graph.nodes[v]
        ids[d["line"], d["start"]: d["end"] + 1] = i
    return ids, nodes


def links(zg: ZoneGraph, route: list[list[Cell]], guards: Sequence[Sequence], ids: np.ndarray, nodes: list
          ) -> tuple[list[list[list[int]]], np.ndarray]:
    """``(links, zone_at)``: ``links[p][r]`` the roles linked to role ``r`` at stage ``p`` (route index
    ``p``; ``guards[p]`` the zones held then), ``zone_at[r, p]`` the held zone role ``r`` stands on (-1:
    none, it waits behind)."""
    und = zg.graph.to_undirected(as_view=True)
    index = {v: i for i, v in enumerate(nodes)}
    n = len(route)
    out = []
    zone_at = np.full((n, len(route[0])), -1, dtype=np.int64)
    for p in range(len(route[0])):
        gset = None if p >= len(guards) else {index[v] for v in guards[p]}
        zone_of = [int(ids[route[r][p]]) for r in range(n)]
        by_zone: dict[int, list[int]] = {}
        for r, z in enumerate(zone_of):
            if z >= 0 and (gset is None or z in gset):
                by_zone.setdefault(z, []).append(r)
        stage = []
        for r, z in enumerate(zone_of):
            if z < 0 or z not in by_zone:
                stage.append([])
                continue
            zone_at[r, p] = z
            near = set(by_zone[z])
            for u in und.neighbors(nodes[z]):
                near.update(by_zone.get(index[u], ()))
            near.discard(r)
            stage.append(sorted(near))
        out.append(stage)
    return out, zone_at


def cover_links(zg: ZoneGraph, route: list[list[Cell]], link: list[list[list[int]]], zone_at: np.ndarray,
                nodes: list, arrive: np.ndarray) -> list[list[list[int]]]:
    """The links of :func:`links` with the robots a zone does not need left out: on a zone held by
    more roles than it needs, the chain is a *cover*, roles that see its run whole (footprints of
    ``zg.radius`` each way along it) taken in the order of the timing LP's arrivals ``arrive[r, p]``
    until they do, then thinned latest first (:func:`_cover`); the others link to that cover and
    nobody waits on them.

    The flow assignment leaves every robot on some zone, so the zones at the end of a sweep hold
    the robots no later line needs: on den312d at R = 4 seven roles stood on a last room that one
    robot sees whole, and all of them waited some 20 steps for the two that came from the far room.
    A role of the cover leaves only once the whole cover stands (they link to each other), so the run
    is seen whole when any role leaves it, as before."""
    rad = zg.radius
    und = zg.graph.to_undirected(as_view=True)
    index = {v: i for i, v in enumerate(nodes)}
    out = []
    for p, stage in enumerate(link):
        on: dict[int, list[int]] = {}
        for r in range(len(stage)):
            z = int(zone_at[r, p])
            if z >= 0:
                on.setdefault(z, []).append(r)
        cover: dict[int, list[int]] = {}
        for z, rs in on.items():
            d = zg.graph.nodes[nodes[z]]
            cover[z] = rs if len(rs) <= d["need"] else _cover(rs, [route[r][p][1] for r in rs], arrive[rs, p],
                                                              d["start"], d["end"], rad)
        new = []
        for r, near in enumerate(stage):
            z = int(zone_at[r, p])
            if z < 0 or not near:
                new.append(near)
                continue
            keep = set(cover[z])
            for u in und.neighbors(nodes[z]):
                keep.update(cover.get(index[u], ()))
            keep.discard(r)
            new.append(sorted(s for s in near if s in keep))
        out.append(new)
    return out


def _cover(rs: list[int], cols: list[int], arrive: np.ndarray, start: int, end: int, rad: int) -> list[int]:
    """The roles ``rs`` (standing on ``cols``) whose spans ``col +- rad`` cover ``start..end``, taken by
    arrival (the first ones that cover), then thinned: the latest first, while the rest still cover.
    All of ``rs`` if even they do not."""
    def covers(sel: list[int]) -> bool:
        reach = start
        for c in sorted(cols[i] for i in sel):
            if c - rad > reach:
                return False
            reach = max(reach, c + rad + 1)
        return reach > end

    order = sorted(range(len(rs)), key=lambda i: (arrive[i], i))
    sel: list[int] = []
    for i in order:
        sel.append(i)
        if covers(sel):
            break
    else:
        return rs
    for i in sorted(sel, key=lambda i: (-arrive[i], -i)):
        rest = [j for j in sel if j != i]
        if rest and covers(rest):
            sel = rest
    return sorted(rs[i] for i in sel)


class Timing:
    """The timing LP's answer: departures per role and stage, mission time (a bound) and waiting."""

    def __init__(self, solver: SolveResult, depart: np.ndarray, arrive: np.ndarray, size: dict) -> None:
        self.solver = solver
        self.depart = depart
        self.arrive = arrive
        self.size = size

    @property
    def mission_time(self) -> float:
        return float(self.arrive[:, -1].max()) if self.arrive.size else 0.0

    @property
    def waiting(self) -> float:
        return float((self.depart - self.arrive).sum())

    def summary(self) -> dict:
        return {"status": self.solver.status, "mission_time_bound": round(self.mission_time, 2),
                "waiting": round(self.waiting, 2), "time": round(self.solver.time, 4), **self.size}


def timing_lp(route: list[list[Cell]], link: list[list[list[int]]], *, time_limit: float | None = None,
              length: WalkLengths | None = None) -> Timing:
    """Solve the timing LP (see the module docstring) for the roles' ``route`` and ``link`` sets;
    ``length(a, b)``: a leg's walk (:class:`.traffic.WalkLengths`), default its Manhattan distance."""
    n = len(route)
    stages = len(route[0])
    m = LinearModel("sweep-timing")
    a = m.add_vars("a", [(r, p) for r in range(n) for p in range(stages)], lb=0)
    d = m.add_vars("d", [(r, p) for r in range(n) for p in range(stages)], lb=0, cost=1.0)
    A = a.reshape(n, stages)
    D = d.reshape(n, stages)
    mt = m.add_var("mission_time", lb=0, cost=float(n * stages + 1))
    # waiting = d - a; a touch of cost on arrivals makes robots leave early and wait at the sync point
    m.set_cost(a, -1.0 + 1e-3 / max(1, stages))
    rows, cols, vals, lbs, ubs = [], [], [], [], []
    k = 0

    def row(entries, lb, ub=np.inf):
        nonlocal k
        for c, v in entries:
            rows.append(k)
            cols.append(int(c))
            vals.append(v)
        lbs.append(lb)
        ubs.append(ub)
        k += 1

    for r in range(n):
        row([(A[r, 0], 1.0)], 0.0, 0.0)  # every robot stands on its start at step 0
        for p in range(stages):
            row([(D[r, p], 1.0), (A[r, p], -1.0)], 0.0)
            if p + 1 < stages:
                # stops share the swept area, so a walk is never infinite
                leg = float((manhattan if length is None else length)(route[r][p], route[r][p + 1]))
                row([(A[r, p + 1], 1.0), (D[r, p], -1.0)], leg, leg)  # a robot walks its leg: waits are at stops
            for s in link[p][r]:
                row([(D[r, p], 1.0), (A[s, p], -1.0)], 0.0)
        row([(mt, 1.0), (A[r, stages - 1], -1.0)], 0.0)
    m.add_rows_coo(rows, cols, vals, lb=np.asarray(lbs), ub=np.asarray(ubs), prefix="t")
    res = solve(m, time_limit=time_limit)
    size = {"columns": m.num_cols, "rows": m.num_rows}
    if not res.has_solution:
        z = np.zeros((n, stages))
        return Timing(res, z, z, size)
    x = np.asarray(res.values)
    return Timing(res, x[D], x[A], size)


def execute_roles(grid, sensor, route: list[list[Cell]], link: list[list[list[int]]], ids: np.ndarray,
                  zone_at: np.ndarray,
                  *, release: np.ndarray | None = None, deadline: Callable[[], bool] | None = None,
                  max_steps: int | None = None, until_clear: bool = False,
                  sealed: np.ndarray | None = None) -> Execution:
    """Walk the roles' routes with the robots (see the module docstring); ``route[r][0]`` are the starts."""
    n = len(route)
    stages = len(route[0])
    keeper = LineKeeper(grid, sensor, [route[r][0] for r in range(n)])
    keeper.guard = np.zeros(grid.height * grid.width, dtype=bool)
    keeper.sealed = sealed
    ids_flat = ids.ravel()
    protected_zone = np.zeros(int(ids.max()) + 2, dtype=bool)
    legs = Legs(grid)
    detours = Detours()
    role = list(range(n))  # role of robot i (robot i starts on role i's first stop)
    k = [0] * n  # per role: index of the stop it heads for (or stands on)
    arrived = [[-1] * stages for _ in range(n)]
    for r in range(n):
        arrived[r][0] = 0
    paths: list[list[Cell]] = [[keeper.pos[i]] for i in range(n)]
    out = Execution(paths=paths)
    total = sum(manhattan(a, b) for rt in route for a, b in zip(rt, rt[1:]))
    limit = max_steps if max_steps is not None else 6 * total + 20 * stages + 20 * (grid.height + grid.width)
    t = 0
    streak = 0
    idle = 0

    def protect(r: int, p: int) -> None:
        z = int(zone_at[r, p])
        if z >= 0 and not protected_zone[z]:
            protected_zone[z] = True
            keeper.guard |= ids_flat == z
            fresh[0] = True

    fresh = [False]

    def advance() -> None:
        """Let every role that stands on its stop and may leave move its target on."""
        changed = True
        while changed:
            changed = False
            for i in range(n):
                r = role[i]
                p = k[r]
                if p >= stages - 1 or keeper.pos[i] != route[r][p]:
                    continue
                if arrived[r][p] < 0:
                    arrived[r][p] = t
                if any(arrived[s][p] < 0 for s in link[p][r]):
                    continue
                if release is not None and t < release[r, p] - 1e-9:
                    continue
                protect(r, p)
                k[r] = p + 1
                if route[r][p + 1] == keeper.pos[i]:
                    arrived[r][p + 1] = t
                changed = True

    def goal_list() -> list[Cell]:
        return [route[role[i]][k[role[i]]] for i in range(n)]

    advance()
    while any(k[r] < stages - 1 or keeper.pos[i] != route[r][k[r]] for i, r in enumerate(role)):
        if until_clear and keeper.all_clear():
            out.cleared_at = t  # nothing left to clear: the sweep is secure whatever follows
            break
        if t >= limit:
            out.stall_for("steps")
            break
        if (max_steps is not None and t >= limit // 4 and t % 16 == 0
                and PACE * limit * sum(k) < t * n * (stages - 1)):
            out.stall_for("pace")  # at this pace the last stops are over PACE times the step limit away
            break
        if deadline is not None and deadline():
            out.hurried = True  # out of time: the plan so far comes back
            break
        if fresh[0]:
            legs.set_cleared(keeper.guard)
            fresh[0] = False
        goal = goal_list()
        rank = [k[role[i]] for i in range(n)]
        for _ in range(n):  # a goal exchange is a role exchange
            c = swap_goals(keeper.pos, goal, legs, tags=role, rank=rank)
            if not c:
                break
            out.swaps += c
        for i in range(n):  # a role has reached its stop only while a robot stands on it
            r = role[i]
            if keeper.pos[i] != route[r][k[r]]:
                arrived[r][k[r]] = -1
        advance()  # a robot may now stand on its (new) role's stop
        goal = goal_list()
        wanted = _wanted(keeper, goal, legs, detours)
        moves, state = safe_moves(keeper, goal, wanted, TRANSIT, out)
        if not moves and wanted:
            streak += 1
            if streak > 2:
                moves, state = detours.find(keeper, goal, wanted) or _least_harm(keeper, wanted)
                if not moves:
                    out.stall_for("blocked")
                    break
                record_forced(keeper, moves, state, t, out)
                if len(out.forced) > MAX_FORCED:
                    out.stall_for("forced")  # the relay has lost the line: leave the time to the other pacing
                    break
        elif not wanted and release is None:
            out.stall_for("waiting")  # every role waits on another's arrival: cannot happen, but never loop
            break
        if moves:
            streak = 0
            idle = 0
            keeper.apply(moves, state)
        else:
            idle += 1
            pending = release is not None and bool((release > t).any())
            if idle > IDLE_LIMIT and not pending:
                out.stall_for("idle")  # nobody has moved for long and no departure time is ahead
                break
        for i in range(n):
            paths[i].append(keeper.pos[i])
        t += 1
        for i in range(n):
            r = role[i]
            if keeper.pos[i] == route[r][k[r]] and arrived[r][k[r]] < 0:
                arrived[r][k[r]] = t
        advance()
    out.steps = t
    out.detours = detours.found
    return out
