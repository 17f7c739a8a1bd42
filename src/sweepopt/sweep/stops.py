"""Stops: the cells robots take at the end of every wave, from the assignment's robots per zone.

A zone held by ``h`` robots gets ``min(h, width)`` cells on its run, spread evenly
(:func:`.repair.spread`): neighbouring footprints meet or reach the zone's ends (an obstacle or the
border), so the run is seen whole.  Robots beyond the run's cells wait behind it, on the nearest
cleared cells.  A wave's stops are one cell per robot; robots are identical, so the executor matches
them to the cells as it goes.  The guard of a wave is the set of cells cleared before it: the cells
the executor must keep clear while the robots take the wave's stops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .repair import spread
from .waves import Waves
from .zonegraph import ZoneGraph
from .zones import Zone

__all__ = ["Stops", "wave_stops"]


@dataclass(frozen=True, eq=False)
class Stops:
    """Per wave, one cell per robot (frame cells), and the cells cleared once the wave is done.

    ``cleared[p]`` is a flat (H*W) mask of the zones cleared by waves ``0..p``.
    """

    cells: tuple[tuple[tuple[int, int], ...], ...]
    cleared: tuple[np.ndarray, ...]
    behind: int

    def __len__(self) -> int:
        return len(self.cells)


def _zone(zg: ZoneGraph, v) -> Zone:
    d = zg.graph.nodes[v]
    return Zone(d["start"], d["end"], d["need"])


def wave_stops(zg: ZoneGraph, waves: Waves, holds: dict, robots: int, component: np.ndarray) -> Stops:
    """The stops of every wave for ``holds[(wave, zone)]`` robots per guard (see the module docstring).

    ``component`` is the swept area (frame-shaped mask): robots that find no cleared cell to wait on
    (at the very start, when the first line is narrower than the team) stand on its nearest cells.
    """
    shape = component.shape
    h, w = shape
    cleared = np.zeros((h, w), dtype=bool)
    out_cells: list[tuple] = []
    out_cleared: list[np.ndarray] = []
    behind = 0
    prev: list[tuple[int, int]] = []
    for p, wave in enumerate(waves):
        for v in wave.cleared:
            d = zg.graph.nodes[v]
            cleared[d["line"], d["start"]: d["end"] + 1] = True
        cells: list[tuple[int, int]] = []
        taken: set[tuple[int, int]] = set()
        over: list[tuple] = []
        for v in wave.guards:
            z = _zone(zg, v)
            k = zg.graph.nodes[v]["line"]
            n = holds.get((p, v), z.need)
            m = min(n, z.width)
            for c in spread(z, m):
                cells.append((k, int(c)))
                taken.add((k, int(c)))
            if n > m:
                over.append((v, n - m))
        if over:
            rr, cc = np.nonzero(cleared)
            r2, c2 = np.nonzero(component & ~cleared)
            for v, extra in over:
                d = zg.graph.nodes[v]
                dist = np.abs(rr - d["line"]) * 2 + np.abs(cc - (d["start"] + d["end"]) / 2)
                dist2 = np.abs(r2 - d["line"]) * 2 + np.abs(c2 - (d["start"] + d["end"]) / 2) + 1e6
                order = np.argsort(np.concatenate([dist, dist2]), kind="stable")
                allr, allc = np.concatenate([rr, r2]), np.concatenate([cc, c2])
                for i in order:
                    rr_i, cc_i = allr[i], allc[i]
                    cell = (int(rr_i), int(cc_i))
                    if cell not in taken:
                        cells.append(cell)
                        taken.add(cell)
                        behind += 1
                        extra -= 1
                        if extra == 0:
                            break
        if len(cells) < robots:  # the last wave guards nothing: robots stay where they are
            cells += [c for c in prev if c not in taken][: robots - len(cells)]
        out_cells.append(tuple(cells[:robots]))
        out_cleared.append(cleared.ravel().copy())
        prev = cells
    return Stops(tuple(out_cells), tuple(out_cleared), behind)
