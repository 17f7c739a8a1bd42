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

__all__ = ["Wave", "Waves", "clearing_waves"]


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

    def __len__(self) -> int:
        return len(self.waves)

    def __iter__(self):
        return iter(self.waves)

    def __getitem__(self, i: int) -> Wave:
        return self.waves[i]


def clearing_waves(zg: ZoneGraph) -> Waves:
    """The waves of the line sweep of ``zg`` with its pockets (see the module docstring).

    >>> import numpy as np
    >>> from sweepopt.sweep.zonegraph import zone_graph
    >>> comp = np.array([[1, 1, 1, 1, 1, 1, 1],
    ...                  [1, 1, 0, 1, 0, 1, 1],     # column 3 is a pocket below row 0's obstacle?
    ...                  [1, 1, 0, 1, 0, 1, 1],
    ...                  [1, 1, 1, 1, 1, 1, 1]], bool)
    >>> comp[0, 3] = False                          # ... now it is: (1, 3) is reached only from below
    >>> w = clearing_waves(zone_graph(comp, 1))
    >>> [(x.kind, x.line, len(x.cleared)) for x in w]
    [('line', 0, 2), ('line', 1, 2), ('line', 2, 2), ('line', 3, 1), ('pocket', 3, 1), ('pocket', 3, 1)]
    >>> w.bound
    3
    """
    g = zg.graph
    und = g.to_undirected(as_view=True)
    cleared: set = set()
    waves: list[Wave] = []

    def guards(new) -> tuple:
        """Cleared zones next to one not cleared, and the zones this wave clears (seen once at least)."""
        return tuple(sorted(set(new) | {v for v in cleared if any(u not in cleared for u in und.neighbors(v))}))

    for k in range(zg.first, zg.last + 1):
        new = [v for v in zg.active_on(k) if v not in cleared]
        if not new:
            continue
        cleared.update(new)
        waves.append(Wave("line", k, 0, tuple(new), guards(new)))
        front = {u for v in new for u in und.neighbors(v) if u not in cleared and not g.nodes[u]["active"]}
        depth = 0
        while front:
            depth += 1
            cleared.update(front)
            waves.append(Wave("pocket", k, depth, tuple(sorted(front)), guards(front)))
            front = {u for v in front for u in und.neighbors(v) if u not in cleared and not g.nodes[u]["active"]}
    needs = [w.need(zg) for w in waves]
    b = max(needs, default=0)
    return Waves(tuple(waves), b, needs.index(b) if needs else 0)
