"""The zone graph of a sweep: the zones of every line and how they continue between lines.

In the top-to-bottom sweep frame (:mod:`.frame`) a *zone* is a maximal run of swept free cells on a
line (a frame row); it needs ``ceil(width / (2R + 1))`` robots (:func:`.zones.zone_need`).  Zone ``u``
on line ``k`` and zone ``v`` on line ``k + 1`` are joined by an edge when their runs overlap, i.e.
some cell of ``u`` lies right above a cell of ``v``: the two are 4-connected across the lines.

Seen from a zone, what happens between its line and the next is one of

``continue``  one successor, one predecessor;
``split``     several successors (an obstacle begins inside the zone);
``merge``     several predecessors (an obstacle ends);
``born``      no predecessor: the zone lies below an obstacle, reached by the line only from the side
              or from below (the top of a *pocket*);
``dead end``  no successor before the last line: the zone ends on an obstacle, and the robots holding
              it are free to go where another zone needs them.

A zone is *active* when a path of edges leads to it from the first line: the line coming down reaches
it from above.  Zones that are not active form the pockets, which the line passes below and which have
to be cleared from their opening (:func:`pockets`).
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx
import numpy as np
from scipy import ndimage

from .zones import Zone, row_zones

__all__ = ["ZoneGraph", "zone_graph", "pockets", "EVENTS"]

EVENTS = ("start", "continue", "split", "merge", "born", "dead end", "end")


@dataclass(frozen=True, eq=False)
class ZoneGraph:
    """Zones per line and the networkx graph between them (see the module docstring).

    ``lines[k]`` lists the zones of frame row ``k`` left to right (empty where the row has no swept
    cell); ``graph`` is a directed graph on nodes ``(k, j)`` (zone ``j`` of line ``k``) with node
    attributes ``line``, ``start``, ``end``, ``width``, ``need``, ``active`` and ``event``, and edges
    from line ``k`` to line ``k + 1``.  ``first`` and ``last`` are the first and last lines with a
    swept cell.
    """

    lines: tuple[tuple[Zone, ...], ...]
    graph: nx.DiGraph
    first: int
    last: int
    radius: int

    def nodes_on(self, k: int) -> list[tuple[int, int]]:
        """Nodes of line ``k``, left to right."""
        return [(k, j) for j in range(len(self.lines[k]))]

    def active_on(self, k: int) -> list[tuple[int, int]]:
        return [v for v in self.nodes_on(k) if self.graph.nodes[v]["active"]]

    def need(self, k: int, active_only: bool = True) -> int:
        """Robots line ``k`` needs (its active zones' needs, or all zones')."""
        nodes = self.active_on(k) if active_only else self.nodes_on(k)
        return int(sum(self.graph.nodes[v]["need"] for v in nodes))

    def events(self) -> dict[str, int]:
        """How many zones of each event kind."""
        out = {e: 0 for e in EVENTS}
        for _, d in self.graph.nodes(data=True):
            out[d["event"]] += 1
        return out

    def inactive_mask(self) -> np.ndarray:
        """Frame-shaped mask of the cells of zones that are not active (the pockets)."""
        h = len(self.lines)
        w = max((z.end + 1 for zs in self.lines for z in zs), default=0)
        out = np.zeros((h, max(w, 1)), dtype=bool)
        for (k, j), d in self.graph.nodes(data=True):
            if not d["active"]:
                out[k, d["start"]: d["end"] + 1] = True
        return out


def zone_graph(component: np.ndarray, radius: int) -> ZoneGraph:
    """The zone graph of the swept ``component`` (a frame-shaped bool mask) at range ``radius``.

    >>> comp = np.array([[1, 1, 1, 1, 1],
    ...                  [1, 1, 0, 1, 1],
    ...                  [1, 1, 0, 1, 1],
    ...                  [1, 1, 1, 1, 1]], bool)
    >>> zg = zone_graph(comp, 1)
    >>> [zg.graph.nodes[v]["event"] for v in sorted(zg.graph)]
    ['split', 'continue', 'continue', 'continue', 'continue', 'end']
    >>> zg.need(0), zg.need(1), zg.need(3)
    (2, 2, 2)
    """
    comp = np.asarray(component, dtype=bool)
    h = comp.shape[0]
    lines = tuple(tuple(row_zones(comp[k], radius)) for k in range(h))
    rows = [k for k in range(h) if lines[k]]
    first, last = (rows[0], rows[-1]) if rows else (0, -1)
    g = nx.DiGraph()
    for k in rows:
        for j, z in enumerate(lines[k]):
            g.add_node((k, j), line=k, start=z.start, end=z.end, width=z.width, need=z.need)
    for k in rows:
        if k + 1 > last or not lines[k + 1]:
            continue
        below = lines[k + 1]
        # runs are sorted and disjoint on each line: a two-pointer sweep finds every overlap
        j2 = 0
        for j, z in enumerate(lines[k]):
            while j2 < len(below) and below[j2].end < z.start:
                j2 += 1
            q = j2
            while q < len(below) and below[q].start <= z.end:
                g.add_edge((k, j), (k + 1, q))
                q += 1
    active = set()
    if rows:
        stack = [(first, j) for j in range(len(lines[first]))]
        active.update(stack)
        while stack:
            u = stack.pop()
            for v in g.successors(u):
                if v not in active:
                    active.add(v)
                    stack.append(v)
    for v, d in g.nodes(data=True):
        d["active"] = v in active
        n_in, n_out = g.in_degree(v), g.out_degree(v)
        k = d["line"]
        if k == first:
            d["event"] = "start" if n_out <= 1 else "split"
        elif n_in == 0:
            d["event"] = "born"
        elif n_out == 0:
            d["event"] = "end" if k == last else "dead end"
        elif n_out > 1:
            d["event"] = "split"
        elif n_in > 1:
            d["event"] = "merge"
        else:
            d["event"] = "continue"
    return ZoneGraph(lines=lines, graph=g, first=first, last=last, radius=int(radius))


def pockets(zg: ZoneGraph, k: int) -> list[np.ndarray]:
    """Pockets that line ``k`` closes: cells of inactive zones above line ``k``, one mask each.

    A pocket is a 4-connected set of cells of inactive zones on lines ``< k`` that lies right above a
    cell of an active zone of line ``k``: the line, standing on ``k``, seals it from below, and it must
    be cleared (from its opening, against the sweep direction) before the line moves on.
    """
    mask = zg.inactive_mask()
    h, w = mask.shape
    above = mask.copy()
    above[k:] = False
    lab, n = ndimage.label(above, structure=ndimage.generate_binary_structure(2, 1))
    if n == 0 or k == 0:
        return []
    seeds = set()
    for v in zg.active_on(k):
        d = zg.graph.nodes[v]
        row = lab[k - 1, d["start"]: d["end"] + 1]
        seeds.update(int(x) for x in row[row > 0])
    return [lab == s for s in sorted(seeds)]
