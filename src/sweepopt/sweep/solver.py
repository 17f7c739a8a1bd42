"""The sweep's solver method (``method="milp"``): a line kept by construction.

1. The zone graph of the swept area in the sweep frame (:mod:`.zonegraph`).
2. The clearing order (:mod:`.waves`), of two: the row scan (every zone of a line at once, the whole
   team moving on with the line) or the pocket order (line after line, each line's pockets cleared
   from their opening before the line moves on); the guards each stage needs.  The smaller largest
   need is the *assignment bound*, reported beside the row-scan count.  The row scan goes first
   where the team affords it; the other order follows when it is not secure, or while time is ample
   (and, with ``direction="best"``, the other directions the same team affords).
3. The robot-to-zone assignment, a MILP solved by HiGHS (:mod:`.assign`): robots per guard and stage,
   transfers between zones behind the line at least travel; the *ordered* assignment also shares
   robots out where zones split and merge as their order along the line has them (each clearing
   order is tried with the flow model first, then with it while time is ample).
4. Stops: cells per stage that see every guard's run (:mod:`.stops`).
5. Lookouts (:mod:`.lookout`): cells that see the free cells off the swept area, visited after the
   last wave; free cells no robot can reach or see are sealed (the checker leaves them out).
6. The executor (:mod:`.executor`, :mod:`.timing`), paced by the relay, the stages or the stages
   with idle robots sent ahead (:data:`PACINGS`): robots walk from stage to stage, any robot taking any stop;
   a move that would let contamination into what is already clear, by the checker's own rule, is held
   back.  At a stall a solo detour of sure steps or a relief by a free robot (:mod:`.detour`) comes
   before any forced move.  A plan is secure by construction unless a move had to be forced
   (recorded, and the checker then says where the line gave way).
7. The checker judges the whole plan; the best secure plan's moves are then pulled as early as the
   line allows (:mod:`.compact`, the checker's rule again) and the checker judges it once more.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from ..check import check
from ..errors import InfeasibleError, InstanceError, TooFewRobotsError, UnknownOptionError
from ..frame import DIRECTIONS, Frame, check_direction
from ..instance import Instance
from ..plan import Plan
from ..progress import Progress, no_progress
from ..types import Cell
from .assign import assign_robots
from ..check.contamination import sealed_cells
from .executor import execute
from .lookout import lookout_phases, lookouts
from .setup import require_range, swept_component
from .stops import look_ahead, wave_stops
from .traffic import WalkLengths
from .waves import STEPS, Waves, clearing_waves, least_team, row_waves
from .zonegraph import ZoneGraph, zone_graph
from .zones import min_robots

__all__ = ["sweep_milp", "plan_bounds", "best_direction", "ranked_directions", "SweepBounds"]


class SweepBounds:
    """The two team bounds of one direction: the row scan and the assignment (waves) bound."""

    def __init__(self, direction: str, row_scan, zg: ZoneGraph, waves: Waves, frame: Frame) -> None:
        self.direction = direction
        self.row_scan = row_scan
        self.zone_graph = zg
        self.waves = waves
        self.frame = frame

    least: int | None = None
    options: tuple = ()
    """The clearing orders that fit the team, the one tried first first (:func:`plan_bounds`)."""

    def with_waves(self, waves: Waves) -> "SweepBounds":
        """The same bounds with another clearing order."""
        out = SweepBounds(self.direction, self.row_scan, self.zone_graph, waves, self.frame)
        out.least, out.options = self.least, self.options
        return out

    @property
    def assignment(self) -> int:
        """The least team of the clearing order (the waves actually used may use more robots)."""
        return self.least if self.least is not None else self.waves.bound

    def bound_line(self) -> dict:
        """Where the assignment bound is set: the stage, its line (in map terms) and its guards."""
        w = self.waves[self.waves.bound_wave] if len(self.waves) else None
        if w is None:
            return {}
        return {"stage": self.waves.bound_wave, "kind": w.kind, self.frame.axis: self.frame.map_line(w.line),
                "guards": len(w.guards)}

    def to_dict(self) -> dict:
        return {"direction": self.direction, "row_scan": self.row_scan.count, "assignment": self.assignment,
                "stages": len(self.waves), "zones": self.zone_graph.graph.number_of_nodes(),
                "events": self.zone_graph.events(), "assignment_set_by": self.bound_line()}


def plan_bounds(instance: Instance, direction: str, starts: Sequence | None = None,
                robots: int | None = None) -> SweepBounds:
    """Zone graph, waves and both bounds of ``instance`` swept in ``direction``.

    Two clearing orders compete (:attr:`SweepBounds.options`): the plain row scan
    (:func:`.waves.row_waves`, every robot moves on with the line) and the least team's order
    (:func:`.waves.least_team`, pockets cleared from their opening), or with ``robots`` above its
    bound the order that uses the team as well as it allows (pockets cleared as soon as they fit).
    The row scan comes first where the team affords it; the assignment bound is the smaller of the
    two orders' needs.
    """
    grid, sensor = instance.grid, instance.sensor
    frame = Frame(direction, grid.shape)
    fgrid = frame.grid(grid)
    seeds = None if starts is None else [frame.to_frame_cell(c) for c in starts]
    comp = swept_component(fgrid.free, seeds)
    zg = zone_graph(comp, sensor.range)
    least = least_team(zg)
    row = row_waves(zg)
    team = robots if robots is not None else min(least.bound, row.bound)
    other = least
    if team > least.bound:
        fits = [w for w in (clearing_waves(zg, budget=team, step=s) for s in STEPS) if w.bound <= team]
        if fits:
            other = min(fits, key=len)
    options = [w for w in (row, other) if w.bound <= team] or [min((row, least), key=lambda w: (w.bound, len(w)))]
    out = SweepBounds(direction, min_robots(grid, sensor, direction), zg, options[0], frame)
    out.least = min(least.bound, row.bound)
    out.options = tuple(options)
    return out


RANK_SHARE = 0.25
"""With ``direction="best"`` and a time limit, the share of it in which the directions are ranked:
after the first (the instance's own direction), another direction's bounds are computed only if one
more, as slow as the slowest so far, ends within it. On orz900d at R = 4 a direction takes 16 s, and
with ``--time-limit 60`` the four took the whole minute before any plan was made (97.7 s in all)."""


def ranked_directions(instance: Instance, stop: float | None = None) -> list[SweepBounds]:
    """The directions' bounds, fewest robots first (ties: row scan, then fewer stages): all four, or
    with ``stop`` (a ``time.perf_counter()`` time) the instance's direction and the others whose
    bounds can be had before it (see :data:`RANK_SHARE`)."""
    cands: list[SweepBounds] = []
    slowest = 0.0
    for d in sorted(DIRECTIONS, key=lambda d: d != instance.direction):
        t = time.perf_counter()
        if cands and stop is not None and t + slowest > stop:
            break
        cands.append(plan_bounds(instance, d, instance.starts))
        slowest = max(slowest, time.perf_counter() - t)
    # ties: the row scan, then fewer stages of the pocket order (the row scan has one per line anyway)
    return sorted(cands, key=lambda b: (b.assignment, b.row_scan.count, len((b.options or (b.waves,))[-1]),
                                        DIRECTIONS.index(b.direction)))


def best_direction(instance: Instance) -> SweepBounds:
    """The direction (of four) whose sweep needs the fewest robots (ties: row scan, then fewer stages)."""
    return ranked_directions(instance)[0]


def _team(robots: int | None, bounds: SweepBounds, instance: Instance) -> int:
    """The team: as given, else one per given start, else the assignment bound."""
    if robots is None:
        return len(instance.starts) if instance.starts is not None else bounds.assignment
    return int(robots)


PACINGS = ("auto", "relay", "stages", "ahead")
"""How the executor paces the robots: ``relay`` (each waits only for the chain around it, timed by
the LP of :mod:`.timing`), ``stages`` (every robot waits for the whole team at every stage),
``ahead`` (stages, with the robots a stage does not need sent on to where they are next needed,
:func:`.stops.look_ahead`), or ``auto`` (relay; then stages if the relay's plan is not secure; then
ahead if time is left, for a secure plan or a shorter one; the checker's better plan is kept:
secure first, then the shorter mission)."""


def sweep_milp(instance: Instance, *, robots: int | None = None, direction: str | None = None,
               time_limit: float | None = None, progress: Progress | None = None, pacing: str = "auto",
               compact: bool = True, **_ignored) -> Plan:
    """Plan a security sweep with the solver layer (see the module docstring).

    Parameters
    ----------
    instance : Instance
        Map, sensor (range ``R >= 1``), optional ``starts`` / ``goals`` (map cells), ``direction``.
    robots : int, optional
        Team size; default: one per given start, else the assignment bound.
    direction : str, optional
        One of the four directions, or ``best``: the one that needs the fewest robots; while time is
        ample the others that need no more are tried too and the best plan kept (:func:`_rank`).
    time_limit : float, optional
        Seconds for the whole plan; when it runs out, the plan so far comes back checked
        (``meta["stopped"] = "time"``).  Without ``robots``, a team that is not secure is followed,
        while time is left, by larger ones up to 1.25 times the row-scan count, and with
        ``direction="best"`` by the other directions (``meta["teams"]`` lists every try).
    compact : bool
        Pull the secure plan's moves as early as the line allows (:mod:`.compact`), within the time
        limit (without one, within a quarter of the time the plan took, at least 5 s): the mission
        time and the waiting never grow, the distance stays; ``meta["compaction"]`` says what it did
        (``mission_before``, ``waiting_before``: the executor's plan, as the tries in ``meta["paced"]``
        and ``meta["teams"]`` give them).

    Raises
    ------
    InfeasibleError
        At ``R = 0``.
    TooFewRobotsError
        When the team is smaller than the assignment bound (the message names the line).
    """
    t0 = time.perf_counter()
    _check_request(instance, robots, time_limit, pacing)
    if not isinstance(compact, (bool, np.bool_)):
        raise InstanceError(f"compact must be True or False, got {compact!r}")
    ranked = (ranked_directions(instance, None if time_limit is None else t0 + RANK_SHARE * time_limit)
              if direction == "best" else None)
    if ranked is not None:
        first = ranked[0]
    else:
        d = instance.direction if direction is None else direction
        first = best_direction(instance) if d == "best" else plan_bounds(instance, check_direction(d),
                                                                        instance.starts, robots)
    grow = robots is None and instance.starts is None
    tried: list[dict] = []
    last = 0.0  # seconds of the last try

    def time_for(extra: float) -> bool:
        return time_limit is None or time.perf_counter() - t0 + extra <= 0.9 * time_limit

    def orders(b: SweepBounds) -> Plan:
        """The best plan of ``b``'s clearing orders, each with the flow model, then each with the
        ordered assignment: the first within :data:`SHARE_OPTION` of the time left when another
        order follows, the others when no plan is secure yet or while time is ample."""
        nonlocal last
        waves = b.options or (b.waves,)
        # each order with the flow model, then (while time is ample, or no plan is secure) with the
        # ordered assignment: on the large maps the first tries need all the time they get (Paris_1_256
        # at R = 2 is secure with the flow model's relay in 42 s, not within half of 120 s)
        options = [(w, ordered, "even") for ordered in (False, True) for w in waves]
        if pacing in ("auto", "relay") and has_passages(b.zone_graph):
            # then the relay alone on stops near the gaps ahead, the assignment sharing robots out by them
            options += [(w, True, "passages") for w in waves]
        out = None
        for j, (w, ordered, lanes) in enumerate(options):
            if out is not None and (out.report["secure"] and not time_for(3 * last)
                                    or not time_for(0.1 * (time_limit or 0.0))):
                break  # the first order is secure and another try might not finish, or no time is left
            if lanes == "passages" and not (out is not None and out.report["secure"]):
                # they shorten a plan that holds the line (relay only); where none does, the time is
                # the larger teams' and the other directions'
                break
            t1 = time.perf_counter()
            left = None if time_limit is None else time_limit - (t1 - t0)
            cap = None if left is None else (SHARE_OPTION * left if j == 0 and len(waves) > 1 else left)
            p = _sweep_once(instance, robots=robots, direction=b.direction, progress=progress,
                            pacing="relay" if lanes == "passages" else pacing, bounds=b.with_waves(w),
                            time_limit=cap, ordered=ordered, lanes=lanes)
            last = time.perf_counter() - t1
            tried.append({**_team_row(p), "direction": b.direction})
            out = p if out is None else better_plan(out, p)
        return out

    best = orders(first)
    # with direction "best", the other directions the same team affords, while time is ample: the
    # mission time and the waiting differ much between directions (room-64-64-16 at R = 4: 357 steps
    # top to bottom, 322 left to right)
    for b in (ranked or ())[1:]:
        if not best.report["secure"] or b.assignment > best.n_robots or not time_for(OTHER_DIRECTION_AFTER * last):
            break
        best = better_plan(best, orders(b))
    def done(plan: Plan) -> Plan:
        """``plan``, compacted when secure, with every try of this call, the directions ranked and the
        whole time in its meta."""
        if compact and plan.report["secure"]:
            now = time.perf_counter()
            if time_limit is None:
                until = now + max(COMPACT_SECONDS, COMPACT_SHARE * (now - t0))
            else:  # the compacted plan must still be checked within the limit
                check_s = plan.horizon * _check_per_step(instance.grid.height * instance.grid.width)
                until = t0 + COMPACT_BY * time_limit - 2 * check_s
            plan = _compacted(plan, instance, until)
        if ranked is not None:
            plan.meta["directions_ranked"] = [b.direction for b in ranked]
        plan.meta["teams"] = tried
        plan.meta["timings"]["total"] = round(time.perf_counter() - t0, 4)
        return plan

    if not grow or best.report["secure"]:
        return done(best)
    # the least team did not make it: a little slack (up to a quarter over the row scan) often does, and
    # with direction "best" the other directions, least bound first
    n0, scan, chosen = best.n_robots, best.meta["bounds"]["row_scan"], best.meta["direction"]
    cap = max(n0, int(np.floor(1.25 * scan)))
    retries = [(n, chosen, None) for n in sorted({min(cap, n0 + max(1, int(np.ceil(0.12 * n0)))), cap}) if n > n0]
    retries += [(None, b.direction, b) for b in (ranked or ()) if b.direction != chosen]
    for n, d, b in retries:
        if not time_for(0.15 * (time_limit or 0.0)):
            break  # too little time left for another team (a try stops at its deadline, checked)
        t1 = time.perf_counter()
        p = _sweep_once(instance, robots=n, direction=d, progress=progress, pacing=pacing, bounds=b,
                        time_limit=None if time_limit is None else time_limit - (t1 - t0))
        tried.append({**_team_row(p), "direction": d})
        if p.report["secure"] or p.report["contaminated_end"] < best.report["contaminated_end"]:
            best = p
        if p.report["secure"]:
            break
    return done(best)


COMPACT_BY = 0.95
"""With a time limit, compaction (:mod:`.compact`) stops at this share of it, less twice the checker's
estimated time for the plan (it is checked again)."""

COMPACT_SHARE = 0.25
COMPACT_SECONDS = 5.0
"""Without a time limit, compaction may take this share of the time the plan took, and at least
these seconds (den312d at R = 2: 7 passes, 4.3 s, until the passes gained little; maze-32-32-4 at
R = 2: 14 passes, 1.0 s, until none pulled a move)."""


def _compacted(plan: Plan, instance: Instance, until: float) -> Plan:
    """The secure ``plan`` with its moves pulled as early as the line allows (:func:`.compact.compact`),
    checked again; the plan as it was when compaction found nothing, ran out of time at once, or (it
    cannot happen, but the checker is the judge) the checker ranks the compacted plan lower."""
    from dataclasses import replace

    from .compact import compact

    if time.perf_counter() >= until:
        return replace(plan, meta={**plan.meta, "compaction": {"stopped": "no time", "passes": 0, "pulled": 0}})
    t = time.perf_counter()
    out = compact(instance.grid, plan.sensor, plan.paths, deadline=until)
    summary = out.summary()
    meta = {**plan.meta, "compaction": summary}
    if not out.pulled:
        return replace(plan, meta=meta)
    new = replace(plan, paths=out.paths, meta=meta, report=None)
    report = check(new, instance.grid)
    summary["checked"] = round(time.perf_counter() - t - out.seconds, 3)
    meta["timings"] = {**plan.meta.get("timings", {}), "compact": round(time.perf_counter() - t, 4)}
    if not report.valid or _rank(report) > _rank(plan.report):
        summary["kept"] = False
        return replace(plan, meta=meta)
    summary["kept"] = True
    return replace(new, report=report)


def _rank(report) -> tuple:
    """How plans compare: secure first; then the fewer cells left contaminated; the smaller team; the
    shorter mission; the less waiting."""
    return (not report["secure"], report["contaminated_end"], report["robots"], report["mission_time"],
            report["total_waiting"])


def better_plan(a: Plan, b: Plan) -> Plan:
    """The better of two checked plans by :func:`_rank` (the first on a tie)."""
    return a if _rank(a.report) <= _rank(b.report) else b


def _check_request(instance: Instance, robots, time_limit, pacing: str) -> None:
    """The arguments of :func:`sweep_milp`, checked before any work (each error names what is wrong)."""
    if pacing not in PACINGS:
        raise UnknownOptionError(f"unknown pacing {pacing!r}; valid: {', '.join(PACINGS)}")
    if not isinstance(instance, Instance):
        raise InstanceError(f"sweep needs an Instance (see sweepopt.load_instance), got {type(instance).__name__}")
    require_range(instance.sensor.range)
    if time_limit is not None and not time_limit > 0:
        raise InstanceError(f"time_limit must be > 0 seconds, got {time_limit!r}")
    if robots is not None and (isinstance(robots, bool) or not isinstance(robots, (int, np.integer)) or robots < 1):
        raise InstanceError(f"robots must be a whole number >= 1, got {robots!r}")


OTHER_DIRECTION_AFTER = 1.5
"""With ``direction="best"``, after a secure plan the next direction is tried while the time left (of
0.9 times the limit) is at least this many times the last try's seconds; the try is cut at the limit,
and the better plan kept.  With 3, ost003d at R = 4 (120 s) tried the second direction or not by a few
seconds of machine speed: 1760 steps (bottom to top) in one benchmark run, 4665 (top to bottom, its
last try 24.7 s at 45 s) in the next."""

SHARE_OPTION = 0.5
"""Share of the time limit the first clearing order may use when another one fits the team (the row
scan loses lines on the city maps that the least team's order keeps, as on Boston_0_256 at R = 4)."""

CHECK_SECONDS_PER_CELL_STEP = 3e-9
"""What the checker's replay is allowed per step and map cell when the executor budgets its time: the
plan it stops with must still be judged within the limit (orz900d, 656 x 1491, at R = 4: 71316 steps
took the checker about 240 s, 2.5 ms a step, where a 600 s limit had stopped the executor at 510 s)."""

CHECK_SECONDS_PER_STEP_MAX = 1e-3
"""... and at most this per step whatever the map's size: the checker's replay grew faster since the
figure above (orz900d at R = 4: 33 362 steps of the stage pacing checked in 4.35 s, 0.13 ms a step,
where 2.9 ms a step were kept back and the executor stopped at 76 s of a 170 s budget)."""

def _check_per_step(cells: int) -> float:
    """Seconds the checker is allowed per step of a plan on a map of ``cells`` cells."""
    return min(CHECK_SECONDS_PER_CELL_STEP * cells, CHECK_SECONDS_PER_STEP_MAX)


RELAY_SHARE = 0.4
"""Share of a plan's time the relay pacing may use under ``auto``: the stage pacing, slower but surer
on large maps, keeps the rest (Berlin_1_256 at R = 2: the relay lost the line after 22 s, the stages
then needed 61 s)."""


ORDER_COST = 1.0
"""The assignment's cost of a robot past its share where zones split or merge, in footprints of
sideways walk (:func:`.assign.balance_targets`)."""

RELAY_STRETCH = 4.0
"""The relay stops (stalled) after this many times the timing LP's mission time, plus twice the map's
height and width, in steps: the secure relays of the shared maps took at most 3.1 times it
(maze-32-32-2 at R = 2, left to right, 749 steps against 239); the lost ones walked on for 10 000
steps and more (random-64-64-10 at R = 2: 12 852 against 597) before the stage pacing could start."""

WALK_STRETCH = 2.0
""":data:`RELAY_STRETCH` for roles chained by the walk, whose timing LP knows what the legs walk: the
secure relays of 14 shared maps took 0.93-1.11 times it; the lost ones walked on to 100 times it
(random-64-64-10 at R = 2, aligned lanes: 33 156 steps against 329)."""

CHAINS = ("manhattan", "walk", "timed")
"""How the relay chains the stages' stops into roles and times their legs (:func:`.timing.roles`):
by Manhattan distance, or by the walk (moves on a shortest path, :class:`.traffic.WalkLengths`).  The
walk is what a robot does, and in mazes and rooms it gives shorter plans (maze-32-32-4 at R = 4: 255
-> 181 steps), but on other maps the relay of such roles does worse (ost003d at R = 4), so both are
tried.  ``timed`` chains by arrival (:func:`.timing.timed_roles`, legs walked): a role that arrives
late takes a short leg and an early one the long transfer (lt_gallowstemplar_n at R = 4: 1022 -> 845
steps)."""

WALKED = ("walk", "timed")
"""The chains whose legs are walks (:class:`.traffic.WalkLengths`), not Manhattan distances."""

RELAY_TRIES = (("steady", "manhattan"), ("aligned", "manhattan"), ("steady", "walk"), ("aligned", "walk"),
               ("steady", "timed"), ("aligned", "timed"))
"""The relay's tries in order, ``(lanes, chain)``: each after the first while the relay's share of
the time has room for three times the last one's seconds; the walk's only after a secure Manhattan
relay, or one that stopped within :data:`WALK_AFTER` seconds.  Run whenever there was time, the
walk's tries took the time that other directions and the look-ahead pacing needed where no relay
holds the line (Paris_1_256 at R = 4: 8 294 -> 8 336 steps, den520d at R = 4: 4 743 -> 4 749, the walk's
tries 9 and 28 s after Manhattan ones of 3-6 s); but where the Manhattan relays lose the line at once
the walk's may hold it (ht_chantry at R = 2: 1 635 -> 1 178, maze-32-32-4 at R = 2: 224 -> 163, after
Manhattan relays stalled within 0.4 s).  The two chained by arrival come last, under the walk's
rule and only after a secure relay (:data:`CHAINS`): they shorten relays that hold the line, and
where none did (ost003d at R = 4, top to bottom: every relay blocked at once) their 7 s kept the
other direction, which the relay holds, out of the time (1721 -> 4667 steps)."""

PASSAGE_TRIES = (("passages", "manhattan"), ("passages", "walk"), ("passages", "timed"))
"""The relay's tries on stops near the gaps of the lines beside them (:func:`.stops.passage_spread`),
with the ordered assignment sharing robots out by the same stops, under the rules of
:data:`RELAY_TRIES`; run after every clearing order's flow and ordered tries, once one of them is
secure and while time is ample.
Where a line is cut into gaps the robots between them walk to the nearest gap and back at every such
line, and the even spread can put them a column or two further than a cover must: on
warehouse-10-20-10-2-2 at R = 4 every shelf row took 14 steps, 12 on these stops (280 -> 243 steps,
waiting 2400 -> 1699)."""


def has_passages(zg) -> bool:
    """Whether some zone has a cover nearer the gaps beside it than the even spread's
    (:func:`.stops.passage_columns`): without one the ``passages`` tries are the ordered ones again."""
    from .stops import passage_columns

    return any(passage_columns(zg, v) is not None for v in zg.graph.nodes)


WALK_AFTER = 1.0
"""Seconds within which a Manhattan relay that was not secure must have stopped for the walk's
tries to follow it (:data:`RELAY_TRIES`)."""

AHEAD_AFTER = 1.5
"""After a secure stage pacing, the look-ahead is tried when the time left is at least this many
times the stage pacing's seconds (see :data:`PACINGS`)."""

LP_SECONDS_PER_ROW = 6e-6
"""Seconds to build and solve the timing LP, per row (orz900d at R = 4, 60 s: 3.7 million rows took
20 s and found no solution; at R = 2 the relay's setup and LP took 67 s of the minute). Under
``pacing="auto"`` with a time limit, a relay whose LP would not fit in its share is skipped and the
stage pacing gets the time."""

LP_RELEASE = False
"""Whether a relay robot also waits for the timing LP's departure time before it leaves a stop (it
always waits for the roles linked to it).  The LP, which minimises the waiting once the mission time
is least, puts off the departures of robots off the critical chain; the executor's robots then leave
late wherever the plan falls behind the LP (holds, traffic), and the off-chain robots become the
chain.  Measured on 22 relay runs of the shared maps (``_sweep_once(..., pacing="relay")``, no time
limit): without the departures none was longer and 8 shorter (lt_gallowstemplar_n at R = 4 1035 ->
1022, den312d at R = 4 370 -> 365, room-64-64-16 at R = 2 276 -> 273, ht_chantry at R = 2 secure in
1110 steps where every relay had lost the line).  The LP stays the relay's bound, its step limit and
the order of its covers."""

COVER_LINKS = True
"""After the relay's tries, each secure one again with the spare robots unlinked
(:func:`.timing.cover_links`), best first, while the relay's share has room: where a zone holds more
robots than it needs, a role waits only for the first that see its run whole (den312d at R = 4:
461 -> 370 steps). Extra tries, not a replacement: on random-32-32-20 at R = 2 their relay lost the
line where the full links held it."""

WALK_DETOUR = 1.05
"""... and the least :func:`detour` of the first relay's roles for them to follow it: on random maps
the walks are 3 % longer than their Manhattan distance (random-64-64-10 and random-32-32-10, R = 2
and 4), the walk's matching is about the same and its tries only took time; where it shortened plans
they were 11-79 % longer (lt_gallowstemplar_n at R = 4 1.11, ht_chantry at R = 2 1.19, room-64-64-8
at R = 2 1.57, maze-32-32-4 at R = 4 1.79)."""


def detour(route: list[list[Cell]], walks: WalkLengths) -> float:
    """How much longer the roles' legs walk than their Manhattan length (total over total; 1 when
    no leg is longer)."""
    man = sum(walks.manhattan(a, b) for rt in route for a, b in zip(rt, rt[1:]))
    return sum(walks(a, b) for rt in route for a, b in zip(rt, rt[1:])) / man if man else 1.0


def _assignment_label(plan: Plan) -> str | None:
    """The assignment's kind (``flow``, ``ordered``), with ``passages`` for the tries on stops near the gaps."""
    kind = plan.meta.get("assignment", {}).get("kind")
    if plan.meta.get("stops") == "passages" and kind and "passages" not in kind:
        kind += ", passages"
    return kind


def _team_row(plan: Plan) -> dict:
    return {"robots": plan.n_robots, "order": plan.meta.get("clearing_order"),
            "assignment": _assignment_label(plan), "secure": bool(plan.report["secure"]),
            "mission_time": plan.report["mission_time"], "waiting": plan.report["total_waiting"], "forced": plan.meta["executor"]["forced"],
            "seconds": plan.meta["timings"].get("total")}


def _sweep_once(instance: Instance, *, robots: int | None, direction: str | None, time_limit: float | None,
                progress: Progress | None, pacing: str, bounds: SweepBounds | None = None,
                ordered: bool = True, lanes: str = "even") -> Plan:
    """One plan for one team and direction (arguments checked by :func:`sweep_milp`); ``bounds``, when
    the caller has them, are those of the direction (with the least team's waves); ``ordered``: the
    assignment shares robots out where zones split and merge as their order along the line has them
    (:func:`.assign.balance_targets`), else it is the flow model alone; ``lanes="passages"``: the
    relay's stops are near the gaps of the lines beside them and the ordered assignment shares robots
    out by them (:data:`PASSAGE_TRIES`)."""
    t0 = time.perf_counter()
    progress = progress or no_progress
    if bounds is None:
        direction = instance.direction if direction is None else direction
        if direction == "best":
            bounds = best_direction(instance)
        else:
            bounds = plan_bounds(instance, check_direction(direction), instance.starts, robots)
    direction = bounds.direction
    n = _team(robots, bounds, instance)
    for what in ("starts", "goals"):
        cells = getattr(instance, what)
        if cells is not None and len(cells) != n:
            raise InstanceError(f"{what}: the instance gives {len(cells)} cells for {n} robots; give one per robot "
                                f"or none")
    zg, waves, frame = bounds.zone_graph, bounds.waves, bounds.frame
    if len(waves) == 0:
        raise InstanceError("the map has no free cell to sweep")
    grid, sensor = instance.grid, instance.sensor
    if n < waves.bound:
        w = waves[waves.bound_wave]
        raise TooFewRobotsError(
            f"{n} robots are too few for a {direction} sweep at R = {sensor.range}: at {frame.axis} "
            f"{frame.map_line(w.line)} ({'the line' if w.kind == 'line' else 'a pocket it opens'}) "
            f"{len(w.guards)} zone{'s' if len(w.guards) != 1 else ''} must be held at once, needing {w.need(zg)} robots; use {waves.bound} or more")
    timings = {"bounds": time.perf_counter() - t0}
    progress("sweep assignment", 0, 1)
    t1 = time.perf_counter()
    layers = [w.guards for w in waves]
    keep = [p for p, lay in enumerate(layers) if lay]
    remaining = None if time_limit is None else max(1.0, time_limit - (t1 - t0))
    assignment = assign_robots(zg, n, [layers[p] for p in keep],
                               time_limit=None if remaining is None else 0.3 * remaining,
                               balance_cost=ORDER_COST if ordered else 0.0, lanes=lanes)
    holds = {(keep[s], v): k for (s, v), k in assignment.holds.items()}
    fgrid = frame.grid(grid)
    comp = zone_cells(zg, fgrid.shape)
    stops = wave_stops(zg, waves, holds, n, comp)
    timings["assignment"] = time.perf_counter() - t1
    progress("sweep assignment", 1, 1)

    t2 = time.perf_counter()
    # without given starts the robots start on the first stage's stops
    first = 0 if instance.starts is not None else 1
    starts = ([frame.to_frame_cell(c) for c in instance.starts] if instance.starts is not None
              else list(stops.cells[0]))
    goal_cells = None if instance.goals is None else [frame.to_frame_cell(c) for c in instance.goals]
    # free cells off the swept area: those seen from it are looked at once the waves are done (each is
    # cleared for good when seen whole); the sealed ones no plan can clear
    look = lookouts(fgrid, sensor, comp)

    def walk(st) -> list:
        """The executor's phases for the stops ``st``: the stages (not the starts), the lookouts, the goals."""
        cells = list(st.cells[first:])
        cells += lookout_phases(look.cells, cells[-1] if cells else starts)
        return cells + ([goal_cells] if goal_cells is not None else [])

    phases = walk(stops)
    wave_phases = len(stops) - first
    # phase p keeps clear what the stage before it cleared (nothing before the first stage); the
    # lookouts and the goals what the last stage cleared
    nothing = np.zeros(fgrid.height * fgrid.width, dtype=bool)

    def guard_of(p: int) -> np.ndarray:
        """What phase ``p`` keeps clear (each mask made when asked for: see :class:`.stops.ClearedMasks`)."""
        q = p - 1 + first  # the stage before phase p
        return nothing if q < 0 else stops.cleared[min(q, len(stops) - 1)]
    sealed = sealed_cells(fgrid, sensor, starts).ravel()
    stop_at = None if time_limit is None else t0 + 0.85 * time_limit
    per_step = _check_per_step(fgrid.height * fgrid.width)

    def deadline_at(stop: float | None):
        """A deadline, called once a step: time is up when the checker could not judge the plan so far
        before ``stop``."""
        steps = [0]

        def up() -> bool:
            steps[0] += 1
            return stop is not None and time.perf_counter() + per_step * steps[0] > stop
        return up

    def guards(p: int):
        progress("sweep stages", p, len(phases))
        return guard_of(p) if p < len(phases) else None

    sync = tuple({"kind": "sync", "line": int(waves[p].line), "stage": p, "wave": waves[p].kind,
                  "cells": [list(frame.to_map_cell(c)) for c in stops.cells[p]]} for p in range(len(stops)))

    t_paced = time.perf_counter()
    # the relay's share of the time, for both its lanes (the stage pacing is left the rest)
    relay_stop = None if stop_at is None else t_paced + (RELAY_SHARE if pacing == "auto" else 1.0) * (stop_at - t_paced)

    def run(mode: str, cap: float | None = None, lanes: str = "steady", chain: str = "manhattan",
            base: dict | None = None):
        """One pacing's plan, checked; ``cap``: seconds it may take at most (besides the deadline);
        ``lanes``: the relay's stops (:func:`.stops.wave_stops`); ``chain``: the relay's roles chained
        and timed by Manhattan distance or by the walk (:data:`CHAINS`); ``base``: an earlier relay try
        whose roles are walked again with the links of the robots their zones need
        (:func:`.timing.cover_links`); ``None`` when they are its links."""
        t_run = time.perf_counter()
        until = stop_at if cap is None else (t_run + cap if stop_at is None else min(stop_at, t_run + cap))
        timing = None
        relay = None
        if mode == "relay":
            from .timing import cover_links, execute_roles, links, roles, timing_lp, zone_index

            lp_limit = None if remaining is None else 0.2 * remaining
            if base is None:
                # the relay walks lanes (robots keep their columns where the cover allows); the stage
                # pacings an even spread (steady lanes stalled them, as on random-64-64-10 at R = 4)
                lane_stops = wave_stops(zg, waves, holds, n, comp, lanes=lanes)
                # without given starts the robots start in the lanes they will keep
                # the walks' searches stop with the relay's share of the time (then Manhattan stands in)
                walks = WalkLengths(fgrid, stop=relay_stop) if chain in WALKED else None
                ids, nodes = zone_index(zg, fgrid.shape)
                stage_guards = [w.guards for w in waves]
                if instance.starts is not None:
                    stage_guards = [()] + stage_guards

                def linked(p: int, cells: list) -> list:
                    """The links among ``cells`` standing as stops of route index ``p``."""
                    return links(zg, [[c] for c in cells], stage_guards[p:p + 1], ids, nodes)[0][0]

                route = roles(starts if first == 0 else list(lane_stops.cells[0]), walk(lane_stops), walks,
                              linked if chain == "timed" else None)
                link, zone_at = links(zg, route, stage_guards, ids, nodes)
                if pacing == "auto" and relay_stop is not None and time.perf_counter() + LP_SECONDS_PER_ROW * (
                        sum(len(x) for st in link for x in st) + 3 * n * len(route[0])) > relay_stop:
                    return None  # its timing LP alone would take the relay's time: the stage pacing gets it
                timing = timing_lp(route, link, time_limit=lp_limit, length=walks)
                links_of = "all"
            else:
                lanes, chain = base["lanes"], base["chain"]
                route, ids, nodes, zone_at, walks = (base["relay"][x] for x in ("route", "ids", "nodes", "zone_at", "walks"))
                link = cover_links(zg, route, base["relay"]["link"], zone_at, nodes, base["timing"].arrive)
                if link == base["relay"]["link"]:
                    return None  # every zone needs all its robots: the same try again
                timing = timing_lp(route, link, time_limit=lp_limit, length=walks)
                links_of = "cover"
            relay = {"route": route, "ids": ids, "nodes": nodes, "zone_at": zone_at, "walks": walks, "link": link}
            if not timing.solver.has_solution and relay_stop is not None and pacing == "auto":
                # an LP too large for the time (orz900d at R = 4 with 60 s: 3.7 million rows, 20 s, no
                # solution) leaves the relay no schedule and no time: the stage pacing gets it
                return None
            release = timing.depart if timing.solver.has_solution and LP_RELEASE else None
            # a relay far behind its timed schedule has lost its way (it walks in circles round a stall):
            # the stage pacing is left the time
            stretch = RELAY_STRETCH if walks is None else WALK_STRETCH
            steps = (int(np.ceil(stretch * timing.mission_time)) + 2 * (fgrid.height + fgrid.width)
                     if timing.solver.has_solution else None)
            ex = execute_roles(fgrid, sensor, route, link, ids, zone_at, release=release, max_steps=steps,
                               deadline=deadline_at(relay_stop),
                               until_clear=instance.goals is None, sealed=sealed)
        else:
            from .timing import MAX_FORCED

            targets, optional = phases, None
            if mode == "ahead":
                idle = wave_stops(zg, waves, holds, n, comp, spares="free")
                ahead, optional = look_ahead(starts, list(idle.cells[first:]), list(idle.required[first:]))
                targets = ahead + phases[wave_phases:]
            ex = execute(fgrid, sensor, starts, targets, guards=guards, deadline=deadline_at(until),
                         until_clear=instance.goals is None, max_forced=MAX_FORCED, sealed=sealed, optional=optional)
        t3 = time.perf_counter()
        paths = tuple(frame.to_map_cells(np.asarray(p, dtype=np.int64)) for p in ex.paths)
        plan = Plan(kind="sweep", paths=paths, sensor=sensor, map_shape=grid.shape, map_source=grid.source,
                    method="milp", sync=sync, meta={"direction": direction})
        report = check(plan, grid)
        timings["check"] = timings.get("check", 0.0) + time.perf_counter() - t3
        return {"mode": mode, "lanes": lanes if mode == "relay" else None, "chain": chain if mode == "relay" else None,
                # a secure relay's roles and links are kept for its try with the spares unlinked
                "links": links_of if mode == "relay" else None, "relay": relay if report["secure"] else None,
                "route": route if mode == "relay" else None, "ex": ex, "timing": timing, "plan": plan,
                "report": report, "seconds": time.perf_counter() - t_run}

    tried = []
    relay_skipped = None
    for mode in (("relay", "stages", "ahead") if pacing == "auto" else (pacing,)):
        if tried:
            left = None if stop_at is None else stop_at - time.perf_counter()
            if any(x["report"]["secure"] for x in tried):
                # secure: the look-ahead may still shorten the stage pacing's mission, if time is left for
                # about as long a try (it took 0.9-2.1 times the stages' seconds on the shared maps; with
                # three times, maze-128-128-2 at R = 2 kept the stages' 55 684 steps for the look-ahead's
                # 14 252)
                if mode != "ahead" or tried[-1]["mode"] != "stages" or (
                        left is not None and left < AHEAD_AFTER * tried[-1]["seconds"]):
                    break
            elif left is not None and (left < 0.25 * (stop_at - t0) or (
                    mode == "ahead" and left < 1.5 * tried[-1]["seconds"])):
                break  # no time for another try (leave it to a larger team): keep the best so far
        # after stages that were not secure the look-ahead may take what they took: the rest is left
        # to a larger team
        cap = tried[-1]["seconds"] if mode == "ahead" and tried and not tried[-1]["report"]["secure"] else None
        relay_tries = RELAY_TRIES if lanes == "even" else PASSAGE_TRIES
        done = run(mode, cap, *(relay_tries[0] if mode == "relay" else ()))
        if done is None:
            relay_skipped = "its timing LP did not fit in the time limit"
            continue
        tried.append(done)
        # the relay's other tries while its share has room (each does better on some maps): the
        # first try's lanes only forward, the next's aligned from the last stage back too; then both
        # with the roles chained by the walk
        walk_ok = None  # whether the walk's tries may come (decided once, before the first of them)
        for lane_try, chain in (relay_tries[1:] if mode == "relay" else ()):
            if relay_stop is not None and time.perf_counter() + 3 * tried[-1]["seconds"] >= relay_stop:
                break
            if chain in WALKED and walk_ok is None:
                # the walk shortens a relay that holds the line, round walls; else the time is the other pacings'
                walk_ok = (any(x["report"]["secure"] or x["seconds"] < WALK_AFTER for x in tried)
                           and detour(tried[0]["route"], WalkLengths(fgrid, stop=relay_stop)) >= WALK_DETOUR)
            if chain in WALKED and not walk_ok:
                break
            if chain == "timed" and not any(x["report"]["secure"] for x in tried):
                break  # it shortens a relay that holds the line; it did not rescue a lost one
            done = run(mode, cap, lanes=lane_try, chain=chain)
            if done is None:
                break  # no time for its timing LP: none for another
            tried.append(done)
        if mode == "relay" and COVER_LINKS:
            # then each secure try again, best first, with links to the robots the zones need
            for base in sorted((x for x in tried if x["relay"] is not None and x["timing"].solver.has_solution),
                               key=lambda x: _rank(x["report"])):
                if relay_stop is not None and time.perf_counter() + 3 * base["seconds"] >= relay_stop:
                    break
                again = run(mode, cap, base=base)
                if again is not None:
                    tried.append(again)
    chosen = min(tried, key=lambda x: _rank(x["report"]))  # the first of equals
    ex, timing, plan, report = chosen["ex"], chosen["timing"], chosen["plan"], chosen["report"]
    progress("sweep stages", len(phases), len(phases))
    timings["execute"] = time.perf_counter() - t2 - timings.get("check", 0.0)
    timings["total"] = time.perf_counter() - t0
    stopped = ("secure" if report["secure"] else "time" if ex.hurried else "stalled" if ex.stalled
               else "forced")
    meta = {
        "direction": direction,
        "robots": n,
        "min_robots": bounds.row_scan.count,
        "bounds": {"row_scan": bounds.row_scan.count, "assignment": bounds.assignment,
                   "assignment_set_by": bounds.bound_line()},
        "zone_graph": {"zones": zg.graph.number_of_nodes(), "edges": zg.graph.number_of_edges(),
                       "events": zg.events()},
        "stages": len(waves),
        "clearing_order": waves.order,
        "assignment": assignment.summary(),
        "timing": None if timing is None else timing.summary(),
        "pacing": chosen["mode"],
        "stops": lanes,
        "lanes": chosen["lanes"],
        "chain": chosen["chain"],
        "links": chosen["links"],
        "relay_skipped": relay_skipped,
        "paced": [{"pacing": x["mode"], "lanes": x["lanes"], "chain": x["chain"], "links": x["links"], "secure": bool(x["report"]["secure"]),
                   "mission_time": x["report"]["mission_time"], "waiting": x["report"]["total_waiting"], "forced": len(x["ex"].forced), "stall": x["ex"].stall,
                   "seconds": round(x["seconds"], 2)} for x in tried],
        "executor": {"holds": ex.holds, "blocked": ex.blocked, "swaps": ex.swaps, "forced": len(ex.forced), "released": ex.released, "detours": ex.detours, "reliefs": ex.reliefs,
                     "forced_steps": [int(t) for t, _, _ in ex.forced[:20]],
                     "forced_cells": [list(map(list, frame.to_map_cells(np.asarray(b)).tolist())) if b else []
                                      for b in ex.breaches[:5]], "stalled": ex.stalled, "stall": ex.stall,
                     "hurried": ex.hurried, "steps": ex.steps, "cleared_at": ex.cleared_at},
        "stopped": stopped,
        "unreachable_cells": int(grid.free.sum() - zg_cells(zg)),
        "lookouts": {"cells": len(look.cells), "pockets": look.pockets, "sealed": int(sealed.sum())},
        "timings": {k: round(v, 4) for k, v in timings.items()},
    }
    return Plan(kind="sweep", paths=plan.paths, sensor=sensor, map_shape=grid.shape, map_source=grid.source,
                method="milp", sync=sync, meta=meta, report=report, solver=assignment.solver)


def zone_cells(zg: ZoneGraph, shape: tuple[int, int]) -> np.ndarray:
    """Frame-shaped mask of the cells of the zone graph's zones (the swept area)."""
    out = np.zeros(shape, dtype=bool)
    for _, d in zg.graph.nodes(data=True):
        out[d["line"], d["start"]: d["end"] + 1] = True
    return out


def zg_cells(zg: ZoneGraph) -> int:
    """Free cells in the zone graph's zones."""
    return int(sum(d["width"] for _, d in zg.graph.nodes(data=True)))
