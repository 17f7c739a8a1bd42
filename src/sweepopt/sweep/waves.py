"""The clearing order of a sweep over its zone graph, and the guards it needs at every stage.

The line moves down the zone graph (:mod:`.zonegraph`) line by line: a *wave* clears the active zones
of one line.  After each line, the pockets it opened are cleared from their opening, outwards: wave
after wave of the zones next to those already clear (a breadth-first flood through the inactive
zones), before the line moves on.

After every wave the cleared zones that touch a zone not yet cleared are the *guards*: robots must
stand on their runs, at least ``need`` of them each, so that no intruder gets from the zones not yet
cleared into those that are.  Zones partition the free cells, and two cells of different zones touch
only across consecutive lines, where their zones are joined by an edge: the guards' runs, fully
seen, separate the cleared cells from the rest.  A guard is released once all its neighbours are
clear, and its robots go where the next waves need them.

The largest sum of the guards' needs over the waves is the least team this order can use
(:attr:`Waves.bound`); it is at least the row-scan count of what the line reaches.
"""

from __future__ import annotations

from dataclasses import dataclass

from .zonegraph import ZoneGraph

__all__ = ["Wave", "Waves", "clearing_waves", "least_team", "row_waves"]


@dataclass(frozen=True)
class Wave:
    """One stage of the sweep: the zones it clears and the guards standing when it is done.

    ``kind`` is ``line`` (the active zones of line ``line``) or ``pocket`` (zones at ``depth`` waves
    from the opening of the pockets that line ``line`` opened).
    """

    kind: str
    line: int
    depth: int
    cleared: tuple
    guards: tuple

    def need(self, zg: ZoneGraph) -> int:
        return int(sum(zg.graph.nodes[v]["need"] for v in self.guards))


@dataclass(frozen=True)
class Waves:
    waves: tuple[Wave, ...]
    bound: int
    bound_wave: int
    order: str = "pockets"
    """``row scan`` (:func:`row_waves`) or ``pockets`` (the line, and pockets cleared from their opening)."""

    def __len__(self) -> int:
        return len(self.waves)

    def __iter__(self):
        return iter(self.waves)

    def __getitem__(self, i: int) -> Wave:
        return self.waves[i]


class _Search:
    """Cleared zones and, per zone, how many of its neighbours are not cleared (guards: count > 0)."""

    def __init__(self, zg: ZoneGraph) -> None:
        self.zg = zg
        und = zg.graph.to_undirected(as_view=True)
        self.nbrs = {v: tuple(und.neighbors(v)) for v in zg.graph.nodes}  # plain lists: searched often
        self.active = {v: bool(d["active"]) for v, d in zg.graph.nodes(data=True)}
        self.need = {v: d["need"] for v, d in zg.graph.nodes(data=True)}
        self.cleared: set = set()
        self.open = {v: len(self.nbrs[v]) for v in zg.graph.nodes}  # uncleared neighbours
        self.guard_need = 0
        self.guards: set = set()
        # pockets found so far (connected sets of open inactive zones), by zone: a pocket only loses
        # zones (to clearing), so it stays right until one of its zones is cleared
        self._pocket: dict = {}

    def cost(self, new) -> int:
        """The guards' need once ``new`` is cleared (new zones count as guards for their wave)."""
        new = set(new)
        total = self.guard_need
        released = set()
        for v in new:
            for u in self.nbrs[v]:
                if u in self.guards and u not in released:
                    left = self.open[u] - sum(1 for x in self.nbrs[u] if x in new)
                    if left == 0:
                        released.add(u)
                        total -= self.need[u]
        return total + sum(self.need[v] for v in new)

    def clear(self, new) -> tuple:
        new = set(new)
        self.cleared |= new
        for v in new:
            gone = self._pocket.get(v)
            if gone is not None:
                for x in gone:
                    self._pocket.pop(x, None)
        for v in new:
            for u in self.nbrs[v]:
                self.open[u] -= 1
        for v in new:
            self.guards.add(v)
        for v in list(self.guards):
            if self.open[v] == 0 and v not in new:
                self.guards.discard(v)
        self.guard_need = sum(self.need[v] for v in self.guards)
        out = tuple(sorted(self.guards))
        # zones cleared with no neighbour left open are guards for this wave only
        for v in new:
            if self.open[v] == 0:
                self.guards.discard(v)
        self.guard_need = sum(self.need[v] for v in self.guards)
        return out

    def pocket_fronts(self) -> list[set]:
        """Per pocket (connected set of open inactive zones next to the cleared area): its next zones."""
        front = {u for v in self.guards for u in self.nbrs[v]
                 if u not in self.cleared and not self.active[u]}
        groups: list[set] = []
        seen: set = set()
        for u in sorted(front):
            if u in seen:
                continue
            comp = self._pocket.get(u)
            if comp is None:
                # the pocket of u: open inactive zones reachable from u (orz900d: searched anew for
                # every front of every wave, this was 120 s of the four directions' bounds)
                comp, stack = {u}, [u]
                while stack:
                    x = stack.pop()
                    for y in self.nbrs[x]:
                        if y not in comp and y not in self.cleared and not self.active[y]:
                            comp.add(y)
                            stack.append(y)
                comp = frozenset(comp)
                for x in comp:
                    self._pocket[x] = comp
            part = front & comp
            seen |= part
            groups.append(part)
        return groups


def _bounded(zg: ZoneGraph, waves: list[Wave], order: str = "pockets") -> Waves:
    """``waves`` with their bound: the largest need of a wave's guards, and the first wave to need it."""
    needs = [w.need(zg) for w in waves]
    b = max(needs, default=0)
    return Waves(tuple(waves), b, needs.index(b) if needs else 0, order)


def clearing_waves(zg: ZoneGraph, budget: int | None = None, step: str = "front") -> Waves:
    """The waves of the line sweep of ``zg`` with its pockets (see the module docstring).

    With ``budget`` (a team size), a pocket is cleared as soon as its next wave fits the team beside
    the guards already standing, else it waits (its opening stays guarded) while the line moves on;
    without, every pocket is cleared as soon as the line opens it.  ``step`` is how much of a pocket
    one wave clears: its whole front (``front``, fewer waves) or the one zone of all fronts whose
    clearing needs the fewest guards (``zone``, fewer robots where pockets are wide).

    >>> import numpy as np
    >>> from sweepopt.sweep.zonegraph import zone_graph
    >>> comp = np.array([[1, 1, 1, 1, 1, 1, 1],
    ...                  [1, 1, 0, 1, 0, 1, 1],
    ...                  [1, 1, 0, 1, 0, 1, 1],
    ...                  [1, 1, 1, 1, 1, 1, 1]], bool)
    >>> comp[0, 3] = False                          # (1, 3) and (2, 3) are reached only from below
    >>> w = clearing_waves(zone_graph(comp, 1))
    >>> [(x.kind, x.line, len(x.cleared)) for x in w]
    [('line', 0, 2), ('line', 1, 2), ('line', 2, 2), ('line', 3, 1), ('pocket', 3, 1), ('pocket', 3, 1)]
    >>> w.bound
    3
    """
    st = _Search(zg)
    waves: list[Wave] = []
    depth: dict = {}

    def pockets(k: int, limit: int | None) -> None:
        while True:
            fronts = st.pocket_fronts()
            if not fronts:
                return
            if step == "zone":
                fronts = [{u} for f in fronts for u in sorted(f)]
            costs = [st.cost(f) for f in fronts]
            j = min(range(len(fronts)), key=lambda i: costs[i])
            if limit is not None and costs[j] > limit:
                return
            f = fronts[j]
            key = min(f)
            d = depth.get(key, 0) + 1
            guards = st.clear(f)
            for u in f:
                for y in st.nbrs[u]:
                    depth.setdefault(y, d)
            waves.append(Wave("pocket", k, d, tuple(sorted(f)), guards))

    for k in range(zg.first, zg.last + 1):
        new = [v for v in zg.active_on(k) if v not in st.cleared]
        if not new:
            continue
        if budget is not None and st.cost(new) > budget:
            pockets(k - 1, budget)  # make room first where a pocket's wave would release guards
        guards = st.clear(new)
        waves.append(Wave("line", k, 0, tuple(new), guards))
        pockets(k, budget)
    pockets(zg.last, None)
    return _bounded(zg, waves)


def zone_waves(zg: ZoneGraph, budget: int) -> Waves:
    """Zone by zone: the first zone in sweep order (line, then column) next to the cleared area whose
    clearing keeps the guards within ``budget``; if none does, the one that needs the fewest.

    The line is then no longer one row: it runs ahead where the team can spare robots and waits where
    a pocket or a wide zone needs them.  Each wave clears one zone.
    """
    g = zg.graph
    st = _Search(zg)
    waves: list[Wave] = []
    first = zg.active_on(zg.first)
    if not first:
        return Waves((), 0, 0)
    frontier = set(first)
    while frontier:
        order = sorted(frontier, key=lambda v: (v[0], g.nodes[v]["start"]))
        pick = None
        costs = {}
        for v in order:
            c = st.cost([v])
            costs[v] = c
            if c <= budget:
                pick = v
                break
        if pick is None:
            pick = min(order, key=lambda v: (costs[v], v[0], g.nodes[v]["start"]))
        guards = st.clear([pick])
        frontier.discard(pick)
        frontier.update(u for u in st.nbrs[pick] if u not in st.cleared)
        kind = "line" if g.nodes[pick]["active"] else "pocket"
        waves.append(Wave(kind, pick[0], 0, (pick,), guards))
    return _bounded(zg, waves)


def row_waves(zg: ZoneGraph) -> Waves:
    """The plain row scan: wave ``k`` clears every zone of line ``k``, pockets included, so the
    line passes each pocket with the rest (a pocket's zones are held as the line crosses them, and
    what the line has passed is clear).  As many waves as lines, and every robot moves on with the
    line: the shortest missions where the team affords the whole line.

    >>> import numpy as np
    >>> from sweepopt.sweep.zonegraph import zone_graph
    >>> comp = np.array([[1, 1, 1, 1, 1, 1, 1],
    ...                  [1, 1, 0, 1, 0, 1, 1],
    ...                  [1, 1, 0, 1, 0, 1, 1],
    ...                  [1, 1, 1, 1, 1, 1, 1]], bool)
    >>> comp[0, 3] = False
    >>> w = row_waves(zone_graph(comp, 1))
    >>> [(x.kind, x.line, len(x.cleared)) for x in w], w.bound
    ([('line', 0, 2), ('line', 1, 3), ('line', 2, 3), ('line', 3, 1)], 3)
    """
    st = _Search(zg)
    waves: list[Wave] = []
    for k in range(zg.first, zg.last + 1):
        new = [v for v in zg.nodes_on(k) if v not in st.cleared]
        if not new:
            continue
        waves.append(Wave("line", k, 0, tuple(sorted(new)), st.clear(new)))
    return _bounded(zg, waves, "row scan")


STEPS = ("front", "zone")


def least_team(zg: ZoneGraph, low: int | None = None, zone_by_zone: bool = True) -> Waves:
    """The waves of the smallest budget for which :func:`clearing_waves` keeps within it.

    Searches budgets from ``low`` (default: the largest need of a line's active zones) up to the
    bound of the eager order, by bisection, for both pocket steps; the smaller team wins (then the
    fewer waves).  With ``zone_by_zone``, :func:`zone_waves` is tried too, below the best found.
    """
    floor = max(low or 0, max((zg.need(k) for k in range(zg.first, zg.last + 1)), default=0))
    found = []
    for step in STEPS:
        eager = clearing_waves(zg, step=step)
        lo, hi, best = floor, eager.bound, eager
        while lo < hi:
            mid = (lo + hi) // 2
            w = clearing_waves(zg, budget=mid, step=step)
            if w.bound <= mid:
                best, hi = w, w.bound
            else:
                lo = mid + 1
        found.append(best)
    best = min(found, key=lambda w: (w.bound, len(w)))
    if zone_by_zone and best.bound > floor:
        lo, hi = floor, best.bound - 1
        while lo <= hi:
            mid = (lo + hi) // 2
            w = zone_waves(zg, mid)
            if w.bound <= mid:
                found.append(w)
                hi = w.bound - 1
            else:
                lo = mid + 1
    return min(found, key=lambda w: (w.bound, len(w)))
