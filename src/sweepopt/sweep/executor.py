"""The line keeper: robots advanced step by step under the checker's contamination rule.

The plan to execute is a list of *roles*: per role, the stops it must take in order (a stop is a cell,
and optionally the earliest step at which the role may leave it, from the timing LP).  Robots are
identical, so a role is not bound to a robot: at every step each robot moves one cell along a shortest
path towards its role's next stop, and where two robots get in each other's way (one stands on the
other's next cell) they exchange roles, as in goal swapping for unlabelled multi-robot path finding
(TSWAP).  The one that was in the way then carries on with the other's stops, so nobody has to pass
anybody in a corridor one cell wide.

Of the moves wanted at a step, the executor makes a subset that

* is conflict-free: no two robots on one cell, no two swapping cells (a robot may follow another into
  the cell it leaves), and
* keeps the line: contamination, spread by the checker's own rule
  (:func:`sweepopt.check.contamination.spread`), reaches no cell that is clear and unseen at the step
  (:func:`sweepopt.check.contamination.cleared_unseen`), i.e. nothing behind the line.  Cells seen at
  the step and lost at the next (flickers at the line's edge) may be contaminated again.

A rejected move is *held back*: the robot waits.  Waiting is always safe (nothing spreads when no
footprint changes), so holding never makes a plan less secure; the risk is stalling, when no wanted
move keeps the line.  Then the least harmful single move is *forced* and recorded in
:attr:`Execution.forced`, so that the plan completes and the checker can say where the line gave way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..check.contamination import Breached, cleared_unseen, spread, spread_lost
from ..grid import GridMap
from ..sensor import Sensor, footprints
from .detour import Detours, Relief
from .traffic import Legs, conflict_free, manhattan, match, swap_goals
from ..types import Cell

__all__ = ["Execution", "LineKeeper", "execute", "TRANSIT"]

TRANSIT: int | None = None
"""A robot farther than this (Manhattan) from its target is *in transit*: no guard may rely on it.
Off (measured: on random maps it stalls more lines than it saves).  The ``auto`` pacing once tried it
(2) after a try without it was not secure, for lines that a passer-by sealed for a moment (Berlin_1_256
at R = 4); the stage pacing with look-ahead took that place (``execute(transit=...)`` still takes it)."""


@dataclass
class Execution:
    """What :func:`execute` did.

    ``paths[i]`` is robot ``i``'s cell per step (waits included); ``holds`` counts moves held back to
    keep the line, ``blocked`` moves held for a conflict, ``swaps`` role exchanges; ``forced`` lists
    ``(step, robot, cells)`` for every move made although it let contamination behind the line (``cells``
    of it), empty for a plan secure by construction; ``stalled`` is True when the executor gave up
    (``max_steps`` reached or every robot blocked), ``hurried`` when the time limit stopped it.
    """

    paths: list[list[Cell]]
    holds: int = 0
    blocked: int = 0
    swaps: int = 0
    forced: list[tuple[int, int, int]] = field(default_factory=list)
    phase_ends: list[int] = field(default_factory=list)
    breaches: list[list[Cell]] = field(default_factory=list)
    cleared_at: int | None = None
    released: int = 0
    detours: int = 0
    reliefs: int = 0
    stalled: bool = False
    stall: str | None = None
    """Why the executor stalled (see :data:`STALLS`), or None."""
    hurried: bool = False
    steps: int = 0

    def stall_for(self, why: str) -> None:
        """Stop as stalled, for the reason ``why`` (a key of :data:`STALLS`)."""
        self.stalled, self.stall = True, why


STALLS = {
    "steps": "the step limit was reached before the last stop",
    "blocked": "no robot could move: each wanted move ran into a robot that could not make way",
    "forced": "too many moves let contamination behind the line (the line is lost)",
    "idle": "nobody moved for long and no departure time was ahead",
    "waiting": "every role waited on another's arrival",
    "pace": "at its pace so far the relay would have walked far past its step limit",
}
"""Why an executor stalls: ``Execution.stall``, and ``meta["executor"]["stall"]`` of a plan."""


class LineKeeper:
    """Sensed counts and contamination of a team on one (frame) grid, updated move by move."""

    def __init__(self, grid: GridMap, sensor: Sensor, cells: Sequence[Cell]) -> None:
        self.grid = grid
        self.shape = grid.shape
        self.free = grid.free.ravel().copy()
        self.fp = footprints(grid, sensor)
        self.counts = np.zeros(self.free.size, dtype=np.int32)
        self.pos = [(int(r), int(c)) for r, c in cells]
        for cell in self.pos:
            self.counts[self.fp.footprint(cell)] += 1
        self.seen = self.counts > 0
        self.contaminated = self.free & ~self.seen

    def trial(self, moves: dict[int, Cell], stop: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(counts, seen, contaminated)`` after ``moves`` (robot -> cell), without applying them.

        With ``stop`` (a flat mask), raises :class:`~sweepopt.check.contamination.Breached` as soon as
        contamination would reach one of its cells (the trial is then cut short).
        """
        counts = self.counts.copy()
        old = []
        for i, cell in moves.items():
            fp = self.fp.footprint(self.pos[i])
            counts[fp] -= 1
            counts[self.fp.footprint(cell)] += 1
            old.append(fp)
        seen = counts > 0
        if not old:
            return counts, seen, self.contaminated.copy()
        lost = np.concatenate(old)
        return counts, seen, spread_lost(self.free, self.shape, self.contaminated, self.seen, seen, lost, stop)

    guard: np.ndarray | None = None
    """Optional flat mask of cells that must not be contaminated again (the area behind the line)."""

    sealed: np.ndarray | None = None
    """Optional flat mask of sealed cells (:func:`sweepopt.check.contamination.sealed_cells`)."""

    def all_clear(self) -> bool:
        """Nothing contaminated but sealed cells: the sweep is secure whatever follows."""
        c = self.contaminated if self.sealed is None else self.contaminated & ~self.sealed
        return not c.any()

    def behind(self) -> np.ndarray:
        """The cells that must stay clear now: the clear cells of :attr:`guard`, else those clear and
        unseen."""
        if self.guard is not None:
            return self.guard & ~self.contaminated
        return cleared_unseen(self.free, self.contaminated, self.seen)

    def breach(self, contaminated_next: np.ndarray) -> np.ndarray:
        """Cells behind the line that ``contaminated_next`` would contaminate again.

        Behind the line: the clear cells of :attr:`guard` when it is set (the zones cleared so far:
        cells ahead of the line may be lost and seen again as robots walk there), else every cell
        clear and not seen now (:meth:`behind`).
        """
        return contaminated_next & self.behind()

    def safe(self, moves: dict[int, Cell], transit: "_Transit | None" = None):
        """The trial state of ``moves`` if they keep the line, else None.

        With ``transit``, the moves must also keep the line as well without the robots in transit
        (far from their targets) as with them: a guard may not leave its post to a passer-by.
        """
        try:  # the trial stops at the first cell behind the line it would contaminate
            st = self.trial(moves, stop=self.behind())
        except Breached:
            return None
        if transit is not None and not transit.ok(self, moves):
            return None
        return st


    def apply(self, moves: dict[int, Cell], state: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        self.counts, self.seen, self.contaminated = state
        for i, cell in moves.items():
            self.pos[i] = cell


class _Transit:
    """The line as it stands without the robots in transit, to judge who may leave a post."""

    def __init__(self, keeper: "LineKeeper", robots: set[int]) -> None:
        self.robots = robots
        base = keeper.counts.copy()
        for i in robots:
            base[keeper.fp.footprint(keeper.pos[i])] -= 1
        self.base = base
        self.seen = base > 0
        c = spread(keeper.free, keeper.shape, keeper.contaminated, self.seen, self.seen)
        self.lost = keeper.breach(c)

    def ok(self, keeper: "LineKeeper", moves: dict[int, Cell]) -> bool:
        after = self.base.copy()
        moved = False
        for i, cell in moves.items():
            if i in self.robots:
                continue
            after[keeper.fp.footprint(keeper.pos[i])] -= 1
            after[keeper.fp.footprint(cell)] += 1
            moved = True
        if not moved:
            return True
        c = spread(keeper.free, keeper.shape, keeper.contaminated, self.seen, after > 0)
        return not (keeper.breach(c) & ~self.lost).any()


def execute(grid: GridMap, sensor: Sensor, starts: Sequence[Cell], phases: Sequence[Sequence[Cell]], *,
            guards: Callable[[int], np.ndarray | None] | None = None, max_steps: int | None = None,
            deadline: Callable[[], bool] | None = None, transit: int | None = TRANSIT,
            until_clear: bool = False, max_forced: int | None = None,
            sealed: np.ndarray | None = None, optional: Sequence[frozenset] | None = None) -> Execution:
    """Bring the robots through ``phases`` of target cells, holding back moves that would break the line.

    Parameters
    ----------
    grid, sensor
        The (frame) grid and the sensor.
    starts
        Robot ``i`` starts on ``starts[i]``.
    phases
        Per phase, one target cell per robot (distinct); robots are identical, so a phase is a set: at
        its start robots are matched to its cells (least total distance), and where two get in each
        other's way they exchange targets.  A phase ends when every target is taken.
    guards
        ``guards(p)``: a flat mask of the cells that phase ``p`` must keep clear besides those clear and
        unseen (for a line sweep: the lines already passed), or None.
    max_steps
        Give up (``stalled``) after this many steps; default ``50 * phases + 20 * (height + width)``.
    deadline
        Called once a step; once it returns True the executor stops (``hurried``): the plan so far
        comes back, and the checker says whether it is secure (it is not, unless it is complete).
    transit
        A robot farther than this from its target does not count as a guard when another robot
        leaves its post (None: every robot counts); see :data:`TRANSIT`.
    until_clear
        Stop as soon as nothing is contaminated (the sweep is then secure whatever follows), instead
        of walking the remaining stops.
    sealed
        Flat mask of the sealed cells, which ``until_clear`` leaves out.
    max_forced
        Give up (``stalled``) once more moves than this were forced: the line is lost, and the time
        is better spent on another plan (a larger team).  None: never give up for that.
    optional
        Per phase, target cells it need not wait for (idle robots sent on ahead,
        :func:`.stops.look_ahead`): the phase ends once its other targets are taken, and robots
        bound for optional cells walk on, their moves held back like any other, but never forced.

    Examples
    --------
    Two robots at range 1 sweep a 6-wide room, line by line: the line holds by construction.

    >>> import numpy as np
    >>> g = GridMap(np.zeros((4, 6), bool))
    >>> ex = execute(g, Sensor(1), [(0, 1), (0, 4)], [[(r, 1), (r, 4)] for r in range(1, 4)])
    >>> len(ex.paths[0]), ex.forced, ex.phase_ends
    (4, [], [1, 2, 3])
    """
    n = len(starts)
    keeper = LineKeeper(grid, sensor, starts)
    keeper.sealed = sealed
    legs = Legs(grid)
    paths: list[list[Cell]] = [[keeper.pos[i]] for i in range(n)]
    out = Execution(paths=paths)
    limit = max_steps if max_steps is not None else 50 * len(phases) + 20 * (grid.height + grid.width)
    detours = Detours()
    relief = Relief()
    t = 0
    for p, targets in enumerate(phases):
        keeper.guard = guards(p) if guards is not None else None
        legs.set_cleared(keeper.guard)
        opt = optional[p] if optional is not None and p < len(optional) else frozenset()
        goal = match(keeper.pos, targets, opt)
        relief.forget()
        streak = 0
        while any(keeper.pos[i] != goal[i] and goal[i] not in opt for i in range(n)):
            if until_clear and keeper.all_clear():
                out.cleared_at = t
                break
            if t >= limit:
                out.stall_for("steps")
                break
            if deadline is not None and deadline():
                out.hurried = True  # out of time: the plan so far comes back, and the checker judges it
                break
            for _ in range(n):  # until no robot waits on one that stands on its target
                k = swap_goals(keeper.pos, goal, legs)
                out.swaps += k
                if not k:
                    break
            wanted = _wanted(keeper, goal, legs, detours)
            moves, state = safe_moves(keeper, goal, wanted, transit, out)
            if opt:  # a stall is one of the robots the phase waits for; the others are never forced
                wanted = {i: c for i, c in wanted.items() if goal[i] not in opt}
            if not any(i in wanted for i in moves):
                streak += 1
                if streak > 1:
                    unstuck = detours.find(keeper, goal, wanted)
                    if unstuck is None and not relief.waiting() and relief.call(keeper, goal, wanted, t):
                        streak = 0  # a helper is on its way: wait for it
                    else:
                        if unstuck is None:
                            unstuck = _unstall(keeper, goal, legs)
                            out.swaps += unstuck is not None
                        moves, state = unstuck if unstuck is not None else _least_harm(keeper, wanted)
                        if not moves:
                            out.stall_for("blocked")
                            break
                        record_forced(keeper, moves, state, t, out)
                        if max_forced is not None and len(out.forced) > max_forced:
                            out.stall_for("forced")
                            break
            if moves:
                if any(i in wanted for i in moves):
                    streak = 0
                keeper.apply(moves, state)
            for i in range(n):
                paths[i].append(keeper.pos[i])
            t += 1
            relief.update(keeper, goal, t)
        out.phase_ends.append(t)
        if out.stalled or out.hurried or out.cleared_at is not None:
            break
    out.steps = t
    out.detours = detours.found
    out.reliefs = relief.called
    return out


def _wanted(keeper: LineKeeper, goal: Sequence[Cell], legs: Legs, detours: Detours) -> dict[int, Cell]:
    """Each robot off its goal: the next cell of its detour if it follows one, else of its cheapest leg."""
    out = {}
    for i, here in enumerate(keeper.pos):
        if here != goal[i]:
            out[i] = detours.next_cell(i, here, goal[i]) or legs.next_cell(here, goal[i])
    return out


def _unstall(keeper: "LineKeeper", goal: list[Cell], legs: "Legs", tags: list | None = None,
             reach: int | None = None):
    """A goal exchange between two nearby robots after which one of them can move without a breach.

    Where every wanted move would let contamination in, the robot that seals a gap is often the one in
    the way of the robot that would close it: exchanging their targets lets the sealing robot walk on
    towards the gap while the other takes its way.  Tries pairs in order of distance; on success the
    exchange is made (``goal`` and ``tags`` change) and ``(moves, state)`` returned, else None.
    """
    n = len(goal)
    pos = keeper.pos
    reach = reach if reach is not None else 2 * keeper.fp.sensor.range + 2
    pairs = []
    for i in range(n):
        for j in range(i + 1, n):
            d = manhattan(pos[i], pos[j])
            # an exchange that lengthens the pair's way would be undone by the next goal swap
            if (d <= reach and goal[i] != goal[j] and (pos[i] != goal[i] or pos[j] != goal[j])
                    and manhattan(pos[i], goal[j]) + manhattan(pos[j], goal[i])
                    <= manhattan(pos[i], goal[i]) + manhattan(pos[j], goal[j])):
                pairs.append((d, i, j))
    pairs.sort()
    for _, i, j in pairs[:4 * n]:
        gi, gj = goal[j], goal[i]
        for a, g in ((i, gi), (j, gj)):
            if pos[a] == g:
                continue
            c = legs.next_cell(pos[a], g)
            cand = {a: c}
            if conflict_free(pos, cand) != cand:
                continue
            st = keeper.safe(cand)
            if st is not None:
                goal[i], goal[j] = gi, gj
                if tags is not None:
                    tags[i], tags[j] = tags[j], tags[i]
                return cand, st
    return None


def safe_moves(keeper: LineKeeper, goal: Sequence[Cell], wanted: dict[int, Cell], transit: int | None,
               out: Execution) -> tuple[dict[int, Cell], tuple | None]:
    """The moves of ``wanted`` that are conflict-free and keep the line, with their trial state.

    All of them if they keep the line together; else robots furthest behind first, each kept if the
    line still holds (and, with ``transit``, holds without the robots far from their targets), then
    the robots held for a conflict with a move that was held back (two robots bound for one cell: the
    second may go where the first may not).  Counts what it held back in ``out``.
    """
    free_of_conflict = moves = conflict_free(keeper.pos, wanted)
    out.blocked += len(wanted) - len(moves)
    if not moves:
        return moves, None
    n = len(goal)
    far = set() if transit is None else {
        i for i in range(n) if abs(keeper.pos[i][0] - goal[i][0]) + abs(keeper.pos[i][1] - goal[i][1]) > transit}
    watch = _Transit(keeper, far) if far else None
    state = keeper.safe(moves, watch)
    if state is None:
        before = len(moves)
        moves, state = _greedy_safe(keeper, moves, watch)
        out.holds += before - len(moves)
        if len(moves) < len(wanted):
            # a robot held for a conflict with a move that is now held back may make its own move (two
            # robots head for one cell: the first alone was tried, and it would break the line)
            more, state = _greedy_safe(keeper, wanted, watch, moves, state)
            added = more.keys() - moves.keys()  # each was counted once, as blocked or as held
            out.blocked -= sum(i not in free_of_conflict for i in added)
            out.holds -= sum(i in free_of_conflict for i in added)
            moves = more
    return moves, state


def record_forced(keeper: LineKeeper, moves: dict[int, Cell], state, t: int, out: Execution) -> None:
    """Book a move made at a stall: forced (with the cells it lets contamination into) or released."""
    bad = np.flatnonzero(keeper.breach(state[2]))
    if len(bad):
        w = keeper.grid.width
        out.forced.append((t + 1, next(iter(moves)), int(len(bad))))
        out.breaches.append([(int(b // w), int(b % w)) for b in bad[:10]])
    else:
        out.released += 1


def _greedy_safe(keeper: LineKeeper, moves: dict[int, Cell], transit: _Transit | None = None,
                 kept: dict[int, Cell] | None = None, state=None):
    """A safe, conflict-free subset of ``moves``: robots furthest behind first, each kept if still safe;
    ``kept`` (with its trial ``state``) are moves already chosen, which the subset extends."""
    order = sorted(moves, key=lambda i: (keeper.pos[i][0], i))
    kept = {} if kept is None else dict(kept)
    for i in order:
        if i in kept:
            continue
        cand = dict(kept)
        cand[i] = moves[i]
        if conflict_free(keeper.pos, cand) != cand:
            continue
        st = keeper.safe(cand, transit)
        if st is not None:
            kept, state = cand, st
    return kept, state


def _least_harm(keeper: LineKeeper, wanted: dict[int, Cell]):
    """The single conflict-free move that lets the fewest cells behind the line be contaminated."""
    best = None
    for i, c in sorted(wanted.items()):
        if conflict_free(keeper.pos, {i: c}) != {i: c}:
            continue
        st = keeper.trial({i: c})
        k = int(keeper.breach(st[2]).sum())
        if best is None or k < best[0]:
            best = (k, {i: c}, st)
    if best is None:
        return {}, None
    return best[1], best[2]
