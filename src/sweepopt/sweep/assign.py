"""Robot-to-zone assignment: integer robot flows over the zone graph (a MILP solved with HiGHS).

The model (``models/sweep-assignment.md``) decides, for every active zone ``v`` of the zone graph
(:mod:`.zonegraph`), how many robots ``h_v`` hold it when the line stands on its line, and how the
robots of one line go on to the next:

* ``h_v >= need_v`` (the zone is covered) and ``h_v <= width_v + o_v``, where ``o_v >= 0`` robots wait
  behind the line in the zone (a door narrower than the robots that pass it);
* ``x_uv >= 0`` integer robots go from zone ``u`` of line ``k`` to zone ``v`` of line ``k + 1``:
  along an edge of the zone graph (the zone continues, splits or merges) or, as a *transfer*, to a zone
  they do not touch: robots freed where a zone ends, or spare where it narrows, travel behind the line
  to where a zone will need them;
* flow conservation: ``sum_v x_uv = h_u`` for every zone below which the sweep goes on,
  ``sum_u x_uv = h_v`` for every zone of a line after the first; the first line holds the team,
  ``sum h = N``.

Minimise total travel: a transfer costs its distance in the zone graph (``1 + |centre shift|`` per
edge, a proxy of the steps behind the line), a continuation its centre shift, a robot waiting behind
a narrow zone ``overflow_cost`` per line.  The constraint matrix is a network matrix with node
capacities, so the LP optimum is integral; the model is solved as a MILP all the same, and the
result carries HiGHS's status, bound and gap.

With ``balance_cost > 0`` (the default) the model is solved twice: the flow model, then the same
with a price on robots past their fair share where a zone splits or zones merge (robots keep their
order along the line: :func:`balance_targets`), a separable convex cost that keeps it a flow problem;
``size["kind"]`` says which solution came back (``"ordered"`` or ``"flow"``).

The least team for which the model is feasible is the largest sum of needs over the lines' active
zones: :func:`assignment_bound`.  It is at least the row-scan count restricted to what the line
reaches, and it is what a line sweep of the zone graph needs; pockets (inactive zones) are cleared by
robots the line can spare (:mod:`.solver`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..errors import TooFewRobotsError
from ..solve import solve
from ..solve.model import LinearModel
from ..solve.result import SolveResult
from .zonegraph import ZoneGraph

__all__ = ["Assignment", "assign_robots", "assignment_bound", "balance_targets", "greedy_holds", "shares", "zone_distances", "MAX_PAIRS"]

MAX_PAIRS = 400
"""Lines with more zone pairs than this get transfers to the nearest ``NEAREST`` zones only."""

NEAREST = 8


@dataclass(frozen=True, eq=False)
class Assignment:
    """Robots per active zone, flows between lines, and the solver's account.

    ``holds[v]`` is ``h_v`` for every active node ``v``; ``flows[(u, v)]`` the robots going from ``u``
    to ``v`` (continuations and transfers, non-zero only); ``transfers`` those between zones that do
    not touch, with their distance; ``behind[v]`` robots waiting behind zone ``v`` (``o_v``).
    """

    robots: int
    holds: dict
    flows: dict
    transfers: list[tuple[tuple[int, int], tuple[int, int], int, float]]
    behind: dict
    solver: SolveResult
    size: dict

    @property
    def travel(self) -> float:
        """The objective's transfer part: robots times distance in the zone graph."""
        return float(sum(n * d for _, _, n, d in self.transfers))

    def summary(self) -> dict:
        return {
            "robots": self.robots,
            "status": self.solver.status,
            "objective": self.solver.objective,
            "bound": self.solver.bound,
            "gap": self.solver.gap,
            "time": round(self.solver.time, 4),
            "transfers": int(sum(n for *_, n, _ in self.transfers)),
            "transfer_travel": round(self.travel, 2),
            "waiting_behind": int(sum(self.behind.values())),
            **self.size,
        }


def greedy_holds(zg: ZoneGraph, layers: list, robots: int) -> dict:
    """Robots per ``(stage, zone)`` without the solver: a zone held on consecutive stages keeps its
    robots; new zones get their need, then the spare robots by width per robot; over the team, spare
    robots are taken from the zones with the most.  Used when the MILP stops without a solution."""
    g = zg.graph
    out: dict = {}
    prev: dict = {}
    for s, lay in enumerate(layers):
        h = {v: max(g.nodes[v]["need"], prev.get(v, 0)) for v in lay}
        total = sum(h.values())
        while total > robots:
            v = max(h, key=lambda v: h[v] - g.nodes[v]["need"])
            if h[v] <= g.nodes[v]["need"]:
                break
            h[v] -= 1
            total -= 1
        new = [v for v in lay if v not in prev] or list(lay)
        while total < robots and new:
            v = max(new, key=lambda v: g.nodes[v]["width"] / (h[v] + 1))
            h[v] += 1
            total += 1
        for v, k in h.items():
            out[(s, v)] = k
        prev = h
    return out


def assignment_bound(zg: ZoneGraph) -> tuple[int, int]:
    """``(robots, line)``: the least team the assignment model admits, and the line that sets it."""
    best, line = 0, zg.first
    for k in range(zg.first, zg.last + 1):
        need = zg.need(k)
        if need > best:
            best, line = need, k
    return best, line


def _centre(d: dict) -> float:
    return (d["start"] + d["end"]) / 2.0


def shares(whole: dict, parts: list[dict], at: list[int] | None = None) -> list[float]:
    """Where the robots of ``whole`` (spread evenly over its run) would go if each went to the part
    nearest it: per part but the last, the share of ``whole``'s run left of the boundary between it
    and the next (the midpoint of their centres), as a fraction of the run.  ``parts`` are the zones
    of the next (or the last) line that ``whole`` touches, left to right.  With ``at`` (the columns
    the robots stand on, :func:`.stops.passage_columns`): the fraction of them nearer to the parts up to
    it than to the others (distance to a part's run).

    >>> shares({"start": 0, "end": 11}, [{"start": 0, "end": 1}, {"start": 6, "end": 7}, {"start": 10, "end": 11}])
    [0.3333333333333333, 0.75]
    >>> shares({"start": 0, "end": 11}, [{"start": 0, "end": 1}, {"start": 6, "end": 7}, {"start": 10, "end": 11}], at=[4, 9])
    [0.0, 0.5]
    """
    if at is not None:
        nearest = [min(range(len(parts)), key=lambda j: (max(parts[j]["start"] - c, 0, c - parts[j]["end"]), j))
                   for c in at]
        return [sum(j <= i for j in nearest) / len(at) for i in range(len(parts) - 1)]
    lo, hi = whole["start"], whole["end"] + 1
    out = []
    for a, b in zip(parts, parts[1:]):
        cut = (_centre(a) + _centre(b)) / 2.0 + 0.5
        out.append(min(max(cut, lo), hi) - lo)
    return [c / (hi - lo) for c in out]


def zone_distances(zg: ZoneGraph, sources: list) -> tuple[np.ndarray, dict]:
    """Zone-graph distances from ``sources`` to every node: ``(matrix, index of node)``.

    An edge between overlapping zones of consecutive lines costs ``1 + |centre shift|``.
    """
    nodes = list(zg.graph.nodes)
    index = {v: i for i, v in enumerate(nodes)}
    rows, cols, vals = [], [], []
    for u, v in zg.graph.edges:
        a, b = zg.graph.nodes[u], zg.graph.nodes[v]
        rows.append(index[u])
        cols.append(index[v])
        vals.append(1.0 + abs(_centre(a) - _centre(b)))
    m = sp.csr_matrix((vals, (rows, cols)), shape=(len(nodes), len(nodes)))
    d = dijkstra(m, directed=False, indices=[index[s] for s in sources])
    return np.atleast_2d(d), index


def _groups(g, touches: set) -> dict:
    """Where a zone splits into zones of the next line that it touches, or zones merge into one:
    ``{(stage, "split" | "merge", zone): [arc (stage, u, v), ...]}``, the arcs left to right (every
    touching pair is an arc of the model)."""
    out: dict = {}
    for s, u, v in touches:
        if u[0] != v[0]:  # zones of neighbouring lines (not a zone held on)
            out.setdefault((s, "split", u), []).append((s, u, v))
            out.setdefault((s, "merge", v), []).append((s, u, v))
    return {k: sorted(arcs_, key=lambda e: g.nodes[e[2] if k[1] == "split" else e[1]]["start"])
            for k, arcs_ in out.items() if len(arcs_) >= 2}


def balance_targets(g, groups: dict, flow: dict, columns=None) -> dict:
    """Robots keep their order inside a zone, so where a zone splits the robots going to its ``j``
    leftmost parts are its leftmost ones: each part's fair number is the difference of the rounded
    cumulative shares (:func:`shares`) of the robots the flow ``flow`` (arc -> robots) sends on; the
    same for zones that merge.  ``{arc: [fair numbers]}`` (an arc in a split and a merge has two).
    ``columns(node)``: the columns a zone's robots stand on, or ``None`` for the even spread."""
    out: dict = {}
    for (s, kind, w), arcs in groups.items():
        total = sum(flow.get(e, 0) for e in arcs)
        parts = [g.nodes[e[2] if kind == "split" else e[1]] for e in arcs]
        at = None if columns is None else columns(w)
        cum = [0] + [int(np.floor(f * total + 0.5)) for f in shares(g.nodes[w], parts, at)] + [total]
        for j, e in enumerate(arcs):
            out.setdefault(e, []).append(max(0, cum[j + 1] - cum[j]))
    return out


def _balance(m: LinearModel, col_of: dict, targets: dict, cost: float) -> None:
    """``x_e - p + q = t`` for every fair number ``t`` of an arc ``e``, ``p, q >= 0`` at ``cost`` per
    robot: a robot past its fair share walks about one footprint further sideways, and the stage waits
    for it (the warehouses: spare robots all in the middle aisles made every shelf row two steps
    longer).  A separable convex cost with whole breakpoints, so the model keeps integral LP optima and
    solves as fast as the flow model."""
    for e, ts in targets.items():
        for t in ts:
            p, q = m.add_vars("dev", [(e, t, 0), (e, t, 1)], lb=0, cost=cost)
            m.add_row({col_of[e]: 1.0, int(p): -1.0, int(q): 1.0}, lb=float(t), ub=float(t))


def assign_robots(zg: ZoneGraph, robots: int, layers: list | None = None, *, time_limit: float | None = None,
                  overflow_cost: float = 2.0, balance_cost: float = 1.0, lanes: str = "even") -> Assignment:
    """Solve the robot-to-zone assignment for a team of ``robots`` (see the module docstring).

    ``layers`` lists, stage after stage, the zones that must be held (default: the active zones of
    each line); consecutive stages are joined by continuations (the same zone, or zones that touch)
    and transfers.  The keys of :attr:`Assignment.holds` are ``(stage, zone)``.  ``lanes="passages"``:
    the order balance's fair numbers count the robots of a zone held by its need as standing on the
    cover nearest the gaps beside it (:func:`.stops.passage_columns`), as the relay's stops of that
    name place them, not as spread evenly.

    Raises :class:`TooFewRobotsError` naming the stage whose zones need more robots than the team has.

    >>> import numpy as np
    >>> from sweepopt.sweep.zonegraph import zone_graph
    >>> comp = np.ones((4, 9), bool); comp[2:, 3] = False      # a wall starts at column 3
    >>> a = assign_robots(zone_graph(comp, 1), 3)
    >>> a.solver.status, [a.holds[s, v] for s, v in sorted(a.holds)]
    ('optimal', [3, 3, 1, 2, 1, 2])
    """
    g = zg.graph
    if layers is None:
        layers = [zg.active_on(k) for k in range(zg.first, zg.last + 1)]
        layers = [lay for lay in layers if lay]
    needs = [sum(g.nodes[v]["need"] for v in lay) for lay in layers]
    worst = int(np.argmax(needs)) if needs else 0
    if needs and robots < needs[worst]:
        zones = [g.nodes[v] for v in layers[worst]]
        lines = sorted({d["line"] for d in zones})
        where = f"line {lines[0]}" if len(lines) == 1 else f"stage {worst} (lines {lines[0]}-{lines[-1]})"
        raise TooFewRobotsError(
            f"{robots} robots cannot hold {where}: its {len(zones)} zone{'s' if len(zones) != 1 else ''} "
            f"need {' + '.join(str(d['need']) for d in zones)} = {needs[worst]} robots")
    m = LinearModel("sweep-assignment")
    keys = [(s, v) for s, lay in enumerate(layers) for v in lay]
    need = np.array([g.nodes[v]["need"] for _, v in keys], float)
    h = m.add_vars("h", [(s, v[0], v[1]) for s, v in keys], lb=need, ub=robots, integer=True)
    o = m.add_vars("o", [(s, v[0], v[1]) for s, v in keys], lb=0, ub=robots, cost=overflow_cost)
    col_h = dict(zip(keys, h))
    col_o = dict(zip(keys, o))
    nodes = sorted({v for _, v in keys})
    dist, index = zone_distances(zg, nodes)
    row_of = {v: i for i, v in enumerate(nodes)}
    edges: list[tuple] = []
    costs: list[float] = []
    touches: set = set()
    for s in range(len(layers) - 1):
        here, nxt = layers[s], layers[s + 1]
        nxt_set = set(nxt)
        touch = {(u, v) for u in here for v in ([u] if u in nxt_set else []) + list(g.successors(u))
                 + list(g.predecessors(u)) if v in nxt_set}
        touches.update((s, u, v) for u, v in touch)
        pairs = set(touch)
        # transfers: robots of any zone to a zone the stage starts to hold, and robots of a zone it
        # releases to any zone (a zone held on both stages keeps its robots through ``touch``)
        here_set = set(here)
        new = [v for v in nxt if v not in here_set]
        released = [u for u in here if u not in nxt_set]
        for group, targets, reverse in ((here, new, False), (released, nxt, False)):
            for u in group:
                cand = sorted(targets, key=lambda v: dist[row_of[u], index[v]])
                pairs.update((u, v) for v in (cand if len(cand) <= NEAREST else cand[:NEAREST]))
        for v in new:
            cand = sorted(here, key=lambda u: dist[row_of[u], index[v]])
            pairs.update((u, v) for u in cand[:NEAREST])
        for u, v in sorted(pairs):
            a, b = g.nodes[u], g.nodes[v]
            if (u, v) in touch:
                c = 0.01 * abs(_centre(a) - _centre(b))
            else:
                d = dist[row_of[u], index[v]]
                c = float(d) if np.isfinite(d) else 4.0 * (abs(_centre(a) - _centre(b)) + abs(u[0] - v[0]) + 1)
            edges.append((s, u, v))
            costs.append(c)
    x = m.add_vars("x", [(s, u[0], u[1], v[0], v[1]) for s, u, v in edges], lb=0, ub=robots, integer=True,
                   cost=costs)
    out_of: dict = {}
    into: dict = {}
    for col, (s, u, v) in zip(x, edges):
        out_of.setdefault((s, u), []).append(col)
        into.setdefault((s + 1, v), []).append(col)
    last = len(layers) - 1
    for key in keys:
        s, v = key
        tag = f"{s}_{v[0]}_{v[1]}"
        # capacity: robots beyond the zone's cells wait behind it
        m.add_row({int(col_h[key]): 1.0, int(col_o[key]): -1.0}, ub=float(g.nodes[v]["width"]), name=f"cap_{tag}")
        if s < last:
            m.add_row({int(col_h[key]): 1.0, **{int(c): -1.0 for c in out_of.get(key, [])}}, lb=0, ub=0,
                      name=f"out_{tag}")
        if s > 0:
            m.add_row({int(col_h[key]): 1.0, **{int(c): -1.0 for c in into.get(key, [])}}, lb=0, ub=0,
                      name=f"in_{tag}")
    if layers:
        m.add_row({int(col_h[(0, v)]): 1.0 for v in layers[0]}, lb=robots, ub=robots, name="team")
    t_flow = time.perf_counter()
    res = solve(m, time_limit=time_limit)
    kind = "flow"
    groups = _groups(g, touches) if balance_cost > 0 else {}
    if res.has_solution and groups:
        # the same model with the order balance, its fair numbers from the flow's solution
        col_of = {e: int(c) for e, c in zip(edges, x)}
        vals = np.round(np.asarray(res.values)).astype(int)
        flow = {e: int(vals[c]) for e, c in col_of.items()}
        columns = None
        if lanes == "passages":
            from functools import partial

            from .stops import passage_columns

            columns = partial(passage_columns, zg)
        _balance(m, col_of, balance_targets(g, groups, flow, columns), balance_cost * (2 * zg.radius + 1))
        left = None if time_limit is None else time_limit - (time.perf_counter() - t_flow)
        balanced = solve(m, time_limit=left) if left is None or left > 0 else None
        if balanced is not None and balanced.has_solution:
            res, kind = balanced, "ordered" if lanes == "even" else f"ordered, {lanes}"
    size = {"columns": m.num_cols, "rows": m.num_rows, "integer_columns": int(len(h) + len(x)),
            "stages": len(layers), "kind": kind}
    if not res.has_solution:
        if res.status == "infeasible":
            raise TooFewRobotsError(f"the robot-to-zone assignment for {robots} robots is infeasible: "
                                    f"{res.message or 'no flow of robots holds every stage'}")
        # stopped before an incumbent (time limit): hold the stages greedily, and say so
        holds = greedy_holds(zg, layers, robots)
        return Assignment(robots=robots, holds=holds, flows={}, transfers=[], behind={}, solver=res,
                          size={**size, "fallback": "greedy"})
    vals = np.round(np.asarray(res.values)).astype(int)
    holds = {key: int(vals[col_h[key]]) for key in keys}
    behind = {key: holds[key] - g.nodes[key[1]]["width"] for key in keys if holds[key] > g.nodes[key[1]]["width"]}
    flows = {}
    transfers = []
    for col, (s, u, v), c in zip(x, edges, costs):
        if vals[col] > 0:
            flows[(s, u, v)] = int(vals[col])
            if u != v and not g.has_edge(u, v) and not g.has_edge(v, u):
                transfers.append((u, v, int(vals[col]), float(c)))
    return Assignment(robots=robots, holds=holds, flows=flows, transfers=transfers, behind=behind,
                      solver=res, size=size)
