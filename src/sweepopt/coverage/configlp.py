"""The configuration LP of rooted min-max tree cover at a fixed makespan ``T``: a certificate that no cover
of makespan ``T`` exists, or a cover found among its columns.

Robot ``i`` (root ``r_i``, offset ``o_i``) picks a connected set ``X`` that holds ``r_i`` and weighs at most
its *room* ``floor(T - o_i)`` (whole vertex weights); the master LP picks a convex mix of such sets per robot
and minimises the weight left uncovered, plus the shortfall on the *entry cuts* below::

    min  sum_v s_v + sum_c t_c
    cover_v:  s_v + sum_{i, X ni v} lam_iX >= 1        (dual pi_v in [0, 1])
    conv_i:   sum_X lam_iX <= 1                         (dual mu_i <= 0)
    cut_c:    t_c + sum_{i in I_c} sum_{X ni a_c} lam_iX >= m_c      (dual d_c in [0, 1])

Every cover of makespan ``T`` is a master solution of value 0.  For any ``pi`` in ``[0, 1]^V`` and ``d`` in
``[0, 1]^cuts``, weak duality gives ``LB = sum pi + sum_c m_c d_c - sum_i P_i(pi + sum_{c: i in I_c} d_c e_{a_c})``
below the master's optimum, where ``P_i`` is robot ``i``'s best set under those prizes, so **``LB > 0`` proves
that no cover of makespan ``T`` exists**, whatever state the column generation is in, provided ``P_i`` is exact:
:class:`~sweepopt.coverage.tdprice.TreeDecompositionPricer` prices exactly by dynamic programming over a
tree decomposition, which is why the method is used only where the graph's treewidth is small.

*Entry cuts* (the bottleneck argument of :func:`~sweepopt.coverage.bounds.bottleneck_bound`, extended to the
sides that hold roots): for a cut vertex ``a`` and a component ``C`` of ``G - a`` with roots ``R_C``, the
robots rooted in ``C`` hold at most their rooms of it, and a robot rooted outside holds a path to ``a``
outside ``C``, so at most ``room_i - D_i(a)`` of ``C`` (``D_i(a)``: the lightest root-``a`` path, both ends).
So for every set ``J`` of outside robots, the outside robots not in ``J`` that hold ``a`` are at least the
fewest of them whose rooms at ``a`` cover ``w(C) - sum_{R_C} room - rooms(J)``.

See ``models/treecover.md`` ("Configuration LP") for the measured figures and the validation.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import networkx as nx
import numpy as np

from ..errors import InstanceError
from ..solve.highs import highspy_module, new_highs
from .tdprice import TreeDecompositionPricer

__all__ = ["MAX_WIDTH", "ConfigLP", "LevelResult", "applicable"]

#: widest tree decomposition the exact pricing is used on (its tables grow with the Bell numbers of the bags)
MAX_WIDTH = 4
#: most vertices the exact pricing is used on (the cut-vertex sides are found in quadratic time: 1.5 s at 1000)
MAX_VERTICES = 2000
#: the Lagrangian bound must exceed this to prove a level infeasible
LB_TOL = 1e-6
#: smoothing of the prizes toward the best Lagrangian ones (Wentges)
SMOOTHING = 0.9
#: cut rows added per separation round
CUTS_PER_ROUND = 50
#: most robots outside a side for which every subset ``J`` is enumerated (above: ``|J| <= 2``)
FULL_SUBSETS = 10
#: seconds for the integer master over the columns once a level's LP covers everything
COVER_SECONDS = 5.0


def applicable(graph: nx.Graph, roots: Sequence, offsets=None) -> tuple[bool, str]:
    """Whether the configuration LP can certify levels here, and why not: rooted trees, whole vertex weights of
    at least 1, no edge terms, at most ``MAX_VERTICES`` vertices and a tree decomposition of width at most
    ``MAX_WIDTH``."""
    if roots is None or len(roots) == 0 or any(r is None for r in roots):
        return False, "unrooted"
    if any(r not in graph for r in roots):
        return False, "a root not in the graph"
    if graph.number_of_nodes() > MAX_VERTICES:
        return False, f"more than {MAX_VERTICES} vertices"
    w = np.array([graph.nodes[v].get("weight", 1.0) for v in graph.nodes], dtype=float)
    if np.any(np.abs(w - np.round(w)) > 1e-9) or np.any(w < 1 - 1e-9):
        return False, "vertex weights not whole"
    if any(abs(float(d.get("extra", 0.0))) > 1e-12 for _u, _v, d in graph.edges(data=True)):
        return False, "edge terms"
    if offsets is not None and not np.all(np.isfinite(np.asarray(offsets, dtype=float))):
        return False, "offsets not finite"
    from .tdprice import decomposition_width

    width = decomposition_width(graph)
    if width > MAX_WIDTH:
        return False, f"treewidth {width} above {MAX_WIDTH}"
    return True, f"treewidth {width}"


@dataclass
class LevelResult:
    """What one level ``T`` came to: ``status`` is ``"infeasible"`` (``lb > 0``: no cover of makespan ``T``),
    ``"cover"`` (``sets``: a cover of makespan at most ``T``, as node sets per robot), ``"lp-feasible"`` (the LP
    covers everything: the method cannot exclude ``T``), ``"stalled"``, ``"time"`` or ``"error"`` (HiGHS did not
    solve the master: nothing is claimed, ``reason`` says why).  ``reason`` says what proved
    an infeasible level: ``"lagrangian"`` (``lb > 0``), ``"side"`` (a side no choice of robots can fill),
    ``"root"`` (a root heavier than its robot's room) or ``"branch"`` (a forced vertex out of reach, or a root
    forbidden)."""

    level: float
    status: str
    lb: float = -math.inf
    lp: float = math.inf
    iterations: int = 0
    columns: int = 0
    cuts: int = 0
    seconds: float = 0.0
    sets: list | None = None
    reason: str = ""
    mix: np.ndarray | None = field(default=None, repr=False)  # robot x vertex share of the last master (by index)

    def to_dict(self) -> dict:
        return {"level": self.level, "status": self.status, "reason": self.reason,
                "lb": round(self.lb, 6) if math.isfinite(self.lb) else None,
                "iterations": self.iterations, "columns": self.columns, "cuts": self.cuts,
                "seconds": round(self.seconds, 3)}


@dataclass
class _Cut:
    a: int
    members: np.ndarray  # 0/1 per robot
    m: float


class ConfigLP:
    """The configuration LP of one rooted instance, kept across levels: its pricer, distances, cut-vertex sides
    and the columns generated so far (a set that fits at ``T`` fits at every larger level).

    >>> g = nx.path_graph(6)
    >>> c = ConfigLP(g, [0, 5])
    >>> [c.level(T).status for T in (2, 3)]
    ['infeasible', 'cover']
    """

    def __init__(self, graph: nx.Graph, roots: Sequence, offsets=None):
        self.graph = graph
        missing = [r for r in roots if r not in graph]
        if missing:
            raise InstanceError(f"roots {missing!r} are not vertices of the graph")
        self.pricer = P = TreeDecompositionPricer(graph)
        self.roots = list(roots)
        self.rid = [P.idx[r] for r in roots]
        self.k = len(roots)
        self.offsets = np.zeros(self.k) if offsets is None else np.asarray(offsets, dtype=float).reshape(-1)
        if len(self.offsets) != self.k or not np.all(np.isfinite(self.offsets)):
            raise InstanceError(f"offsets must be {self.k} finite numbers, one per robot, got {list(offsets)!r}")
        n, w = P.n, P.w
        h = nx.relabel_nodes(graph, P.idx)
        self.dist = np.full((self.k, n), np.inf)
        for i, r in enumerate(self.rid):
            for j, d in nx.single_source_dijkstra_path_length(h, r, weight=lambda u, v, e: float(w[v])).items():
                self.dist[i, j] = w[r] + d
        # cut-vertex sides: (a, weight of C, robots rooted in C)
        self.sides: list[tuple[int, float, list[int]]] = []
        for a in nx.articulation_points(h):
            rest = h.subgraph([v for v in h if v != a])
            for comp in nx.connected_components(rest):
                inside = [i for i in range(self.k) if self.rid[i] in comp]
                self.sides.append((a, float(w[list(comp)].sum()), inside))
        self._h = h
        self.columns: list[tuple[int, frozenset]] = []
        self._seen: set = set()
        self._center: np.ndarray | None = None

    # ------------------------------------------------------------------ pieces
    def rooms(self, T: float) -> np.ndarray:
        """Each robot's room at level ``T``: the most its set may weigh."""
        return np.floor(T - self.offsets + 1e-9)

    def costs(self, sets) -> np.ndarray:
        """Each robot's offset plus the weight of its set in ``sets`` (node sets per robot): the cover's
        makespan is the largest."""
        P = self.pricer
        return np.array([self.offsets[i] + float(sum(P.w[P.idx[v]] for v in s)) for i, s in enumerate(sets)])

    def _add_column(self, i: int, X) -> bool:
        key = (i, frozenset(X))
        if key in self._seen:
            return False
        self._seen.add(key)
        self.columns.append(key)
        return True

    def _prefix_set(self, i: int, room: float, order) -> set:
        """The longest prefix of ``order`` (a search order from the root: each vertex after a neighbour) that
        fits in ``room``."""
        w, out, total = self.pricer.w, set(), 0
        for v in order:
            if total + w[v] > room:
                break
            out.add(v)
            total += w[v]
        return out

    def _start_columns(self, rooms: np.ndarray) -> None:
        """A breadth-first set per robot, and each robot's prefix of a split of the vertices by nearest root."""
        P = self.pricer
        for i, r in enumerate(self.rid):
            order = [r] + [v for _u, v in nx.bfs_edges(self._h, r, sort_neighbors=sorted)]
            if rooms[i] >= P.w[r]:
                self._add_column(i, self._prefix_set(i, rooms[i], order))
        owner = {}
        cells: dict = {}
        queue = []
        for i, r in enumerate(self.rid):
            if r not in owner:
                owner[r] = i
                cells[i] = [r]
                queue.append(r)
        for x in queue:
            for y in sorted(P.adj[x]):
                if y not in owner:
                    owner[y] = owner[x]
                    cells[owner[x]].append(y)
                    queue.append(y)
        for i, cell in cells.items():
            if rooms[i] >= P.w[self.rid[i]]:
                self._add_column(i, self._prefix_set(i, rooms[i], cell))

    def entry_cuts(self, T: float) -> list[_Cut] | None:
        """The entry cuts at level ``T`` (see the module), or ``None`` when a side's shortfall cannot be met by
        any choice of robots: then no cover of makespan ``T`` exists."""
        rooms = self.rooms(T)
        cuts: dict = {}
        for a, wc, inside in self.sides:
            deficit = wc - float(sum(max(rooms[i], 0.0) for i in inside))
            out = [i for i in range(self.k) if i not in inside]
            if deficit <= 1e-9:
                continue
            if not out:
                return None
            at_a = {i: max(0.0, rooms[i] - self.dist[i, a]) for i in out}
            sizes = range(len(out) + 1) if len(out) <= FULL_SUBSETS else range(3)
            for size in sizes:
                for J in itertools.combinations(out, size):
                    left = deficit - sum(at_a[i] for i in J)
                    if left <= 1e-9:
                        continue
                    rest = [i for i in out if i not in J]
                    cum = np.cumsum(sorted((at_a[i] for i in rest), reverse=True)) if rest else np.array([])
                    if not len(cum) or cum[-1] < left - 1e-9:
                        return None
                    m = int(np.searchsorted(cum, left - 1e-9)) + 1
                    if not inside and m == 1 and size == 0:
                        continue  # covering C already asks for one tree through a
                    mask = sum(1 << i for i in rest)
                    if cuts.get((a, mask), 0) < m:
                        cuts[(a, mask)] = m
        return [_Cut(a, np.array([(mask >> i) & 1 for i in range(self.k)], dtype=float), float(m))
                for (a, mask), m in cuts.items()]

    # ------------------------------------------------------------------ one level
    def level(self, T: float, seconds: float = math.inf, *, cover_seconds: float = COVER_SECONDS,
              forbid: dict | None = None, force: dict | None = None, stop=None) -> LevelResult:
        """Column generation at level ``T`` until the Lagrangian bound proves it infeasible, the LP covers
        everything (then the integer master over the columns looks for a cover for ``cover_seconds``), or
        ``seconds`` have passed.

        ``forbid`` and ``force`` (robot -> vertex indices) restrict the covers looked at to those where robot
        ``i``'s set holds none of ``forbid[i]`` and all of ``force[i]``: a branch of a branch-and-price
        (``models/treecover.md``, "Configuration LP", Branches).  Then ``"infeasible"`` means no cover of
        makespan ``T`` *in that branch*.  ``mix`` holds the last master's share of each robot in each vertex.
        ``stop``, if given, is asked after each round of pricing: when it says so the column generation ends as
        ``"time"`` (a branch-and-price that has more urgent work, :func:`~sweepopt.coverage.branch.branch_and_price`)."""
        if not math.isfinite(T):
            raise InstanceError(f"a level must be a finite number, got {T!r}")
        t0 = time.perf_counter()
        deadline = t0 + seconds
        P, k, n = self.pricer, self.k, self.pricer.n
        rooms = self.rooms(T)
        res = LevelResult(level=float(T), status="time")
        if np.any(rooms < P.w[self.rid]):
            res.status, res.reason, res.seconds = "infeasible", "root", time.perf_counter() - t0
            return res
        pool = self.entry_cuts(T)
        if pool is None:
            res.status, res.reason, res.seconds = "infeasible", "side", time.perf_counter() - t0
            return res
        self._start_columns(rooms)
        reach = self.dist <= rooms[:, None] + 1e-9  # a set of weight <= room holds only vertices this near its root
        forced = [np.zeros(0, dtype=int)] * k
        for i, vs in (forbid or {}).items():
            reach[i, np.asarray(list(vs), dtype=int)] = False
        for i, vs in (force or {}).items():
            forced[i] = np.asarray(sorted(vs), dtype=int)
        for i in range(k):
            if not reach[i, self.rid[i]] or not reach[i, forced[i]].all():
                res.status, res.reason, res.seconds = "infeasible", "branch", time.perf_counter() - t0
                return res
        def fits(i: int, X) -> bool:
            idx = list(X)
            return bool(reach[i, idx].all()) and set(forced[i].tolist()) <= X
        hs = highspy_module()
        inf = hs.kHighsInf
        h = new_highs(threads=1)  # one thread: the probe runs beside the main search
        E32, EF = np.array([], dtype=np.int32), np.array([], dtype=float)
        for _v in range(n):
            h.addRow(1.0, inf, 0, E32, EF)
        for _i in range(k):
            h.addRow(-inf, 1.0, 0, E32, EF)
        for v in range(n):
            h.addCol(1.0, 0.0, inf, 1, np.array([v], dtype=np.int32), np.array([1.0]))
        lam: list[int] = []  # HiGHS column of each master column
        mcols: list[tuple[int, frozenset]] = []
        active: list[int] = []  # pool index of each cut row (row n + k + j)
        pool_a = np.array([c.a for c in pool], dtype=int)
        pool_I = np.array([c.members for c in pool], dtype=float).reshape(len(pool), k)
        pool_m = np.array([c.m for c in pool], dtype=float)
        w = P.w

        def add_master(i: int, X: frozenset) -> None:
            rows = sorted(X) + [n + i] + [n + k + j for j, c in enumerate(active) if pool_I[c, i] and pool_a[c] in X]
            idx = np.array(rows, dtype=np.int32)
            h.addCol(0.0, 0.0, inf, len(idx), idx, np.ones(len(idx)))
            lam.append(h.getNumCol() - 1)
            mcols.append((i, X))

        for i, X in self.columns:
            if float(w[list(X)].sum()) <= rooms[i] + 1e-9 and fits(i, X):
                add_master(i, X)

        def add_cut(c: int) -> None:
            a, I = pool_a[c], pool_I[c]
            members = [lam[j] for j, (i, X) in enumerate(mcols) if I[i] and a in X]
            h.addRow(pool_m[c], inf, len(members), np.array(members, dtype=np.int32), np.ones(len(members)))
            active.append(c)
            h.addCol(1.0, 0.0, inf, 1, np.array([n + k + len(active) - 1], dtype=np.int32), np.array([1.0]))

        center = None if self._center is None else self._center.copy()  # the last level's best prizes
        best_lb = -math.inf
        while True:
            res.iterations += 1
            h.run()
            if h.getModelStatus() != hs.HighsModelStatus.kOptimal:  # claim nothing from a master not solved
                res.status, res.reason = "error", f"master LP: HiGHS {h.getModelStatus().name}"
                break
            sol = h.getSolution()
            res.lp = lp = float(h.getInfo().objective_function_value)
            rd = np.asarray(sol.row_dual)
            pi_rmp = np.clip(rd[:n], 0.0, 1.0)
            mu = rd[n:n + k]
            d_rmp = np.clip(rd[n + k:], 0.0, 1.0)
            if len(pool):  # separate the cuts the master's mix violates
                x = np.asarray(sol.col_value)
                y = np.zeros((k, n))
                for j, (i, X) in enumerate(mcols):
                    if x[lam[j]] > 1e-12:
                        y[i, list(X)] += x[lam[j]]
                viol = pool_m - (pool_I * y[:, pool_a].T).sum(axis=1)
                taken = set(active)
                new = [int(c) for c in np.argsort(-viol) if viol[c] > 1e-6 and int(c) not in taken][:CUTS_PER_ROUND]
                for c in new:
                    add_cut(c)
                if new:
                    if time.perf_counter() > deadline or (stop is not None and stop()):
                        break
                    continue
            if lp < 1e-9:
                res.status = "lp-feasible"
                break
            dual_rmp = np.concatenate([pi_rmp, d_rmp])
            if center is not None and len(center) < len(dual_rmp):  # cuts added since: their prizes start at 0
                center = np.concatenate([center, np.zeros(len(dual_rmp) - len(center))])
            added = False
            for attempt in range(2):  # smoothed prizes first; the master's own when they price nothing new
                if center is None or attempt == 1:
                    dual = dual_rmp
                else:
                    dual = SMOOTHING * center + (1 - SMOOTHING) * dual_rmp
                pi, d = dual[:n], dual[n:]
                values, sets = [], []
                for i in range(k):
                    prize = pi.copy()
                    for j, c in enumerate(active):
                        if pool_I[c, i] and d[j] > 0:
                            prize[pool_a[c]] += d[j]
                    value, X = self.price_in_branch(i, prize, rooms[i], reach[i], forced[i])
                    values.append(value)
                    sets.append(X)
                lb = float(pi.sum() + sum(pool_m[c] * d[j] for j, c in enumerate(active)) - sum(values))
                if lb > best_lb:
                    best_lb = lb
                    center = dual.copy()
                new_cols = 0
                for i, X in enumerate(sets):
                    if X is None:
                        continue
                    red = float(pi_rmp[list(X)].sum()) + mu[i] + sum(
                        d_rmp[j] for j, c in enumerate(active) if pool_I[c, i] and pool_a[c] in X)
                    if red > 1e-7 and self._add_column(i, X):
                        add_master(i, frozenset(X))
                        new_cols += 1
                if new_cols or best_lb > LB_TOL:
                    added = True
                    break
            res.lb = best_lb
            if best_lb > LB_TOL:
                res.status, res.reason = "infeasible", "lagrangian"
                break
            if not added:  # converged: the master's optimum is the bound, and it is not above 0
                res.status = "lp-feasible" if lp < 1e-6 else "stalled"
                break
            if time.perf_counter() > deadline or (stop is not None and stop()):
                break
        res.lb = best_lb
        if center is not None:
            self._center = center[:n].copy()
        res.columns, res.cuts = len(mcols), len(active)
        if res.status != "error" and res.iterations:
            x = np.asarray(h.getSolution().col_value)
            res.mix = np.zeros((k, n))
            for j, (i, X) in enumerate(mcols):
                if x[lam[j]] > 1e-12:
                    res.mix[i, list(X)] += x[lam[j]]
        if res.status == "lp-feasible":
            sets = self.cover_from_mix(res.mix, rooms) if res.mix is not None else None
            if sets is None:
                sets = self._integer_cover(mcols, rooms, min(cover_seconds, max(0.0, deadline - time.perf_counter())))
            if sets is not None:
                res.status, res.sets = "cover", sets
        res.seconds = time.perf_counter() - t0
        return res

    def price_in_branch(self, i: int, prize: np.ndarray, room: float, allowed: np.ndarray,
                        forced: np.ndarray) -> tuple[float, set | None]:
        """Robot ``i``'s term in the Lagrangian bound: at least the best prize of a set of the branch (holding
        the ``allowed`` vertices only and every ``forced`` one), and not below 0 (the robot may take no column);
        with such a set, or ``None``.  Each forced vertex gets ``1 + sum(prize)`` more, so a best set holds them
        all when the branch has any set; the extra is taken off the value whatever set comes back, which keeps
        it an upper bound even when none does (entry-cut duals stack on a vertex, so no fixed extra would)."""
        if not len(forced):
            value, X = self.pricer.price(self.rid[i], prize, room, allowed=allowed)
            return max(value, 0.0), X
        if int(np.count_nonzero(allowed)) == len(forced) and allowed[forced].all():
            # a kept set (branch.branch_and_price(kept=...)): the forced set is the only one the branch has
            X = set(forced.tolist())
            if (self.rid[i] not in X or float(self.pricer.w[forced].sum()) > room + 1e-9
                    or not nx.is_connected(self._h.subgraph(X))):
                return 0.0, None
            return max(float(prize[forced].sum()), 0.0), X
        big = 1.0 + float(np.sum(prize))
        boosted = prize.copy()
        boosted[forced] += big
        value, X = self.pricer.price(self.rid[i], boosted, room, allowed=allowed)
        value -= big * len(forced)
        if X is None or not set(forced.tolist()) <= X:  # no set of this branch
            X = None
        return max(value, 0.0), X

    def cover_from_mix(self, mix: np.ndarray, rooms: np.ndarray) -> list | None:
        """The cover a master's mix is when every share is whole (each robot one set, or none: then its root),
        as node sets per robot; ``None`` when a share is fractional or the sets are not a cover within the
        rooms."""
        if mix is None or np.any(np.minimum(mix, 1.0 - mix) > 1e-6):
            return None
        P = self.pricer
        sets = [set(np.flatnonzero(mix[i] > 0.5).tolist()) | {self.rid[i]} for i in range(self.k)]
        if set().union(*sets) != set(range(P.n)) or any(
                float(P.w[list(s)].sum()) > rooms[i] + 1e-9 or not nx.is_connected(self._h.subgraph(s))
                for i, s in enumerate(sets)):
            return None
        return [{P.nodes[v] for v in s} for s in sets]

    def _integer_cover(self, cols, rooms, seconds: float) -> list | None:
        """A cover from the master's columns (one per robot at most, each within its room), found by the integer
        master in ``seconds``; ``None`` when none is found.  A robot without a column keeps only its root."""
        if seconds <= 0 or not cols:
            return None
        hs = highspy_module()
        P, k, n = self.pricer, self.k, self.pricer.n
        h = new_highs(threads=1)
        h.setOptionValue("time_limit", float(seconds))
        h.setOptionValue("mip_max_improving_sols", 1)
        E32, EF = np.array([], dtype=np.int32), np.array([], dtype=float)
        roots = set(self.rid)
        for v in range(n):  # a root is covered by its own robot whatever it picks
            h.addRow(0.0 if v in roots else 1.0, hs.kHighsInf, 0, E32, EF)
        for _i in range(k):
            h.addRow(-hs.kHighsInf, 1.0, 0, E32, EF)
        for i, X in cols:
            idx = np.array(sorted(X) + [n + i], dtype=np.int32)
            h.addCol(0.0, 0.0, 1.0, len(idx), idx, np.ones(len(idx)))
        m = h.getNumCol()
        h.changeColsIntegrality(m, np.arange(m, dtype=np.int32), np.array([hs.HighsVarType.kInteger] * m))
        h.run()
        if h.getInfo().primal_solution_status != 2:  # no feasible point
            return None
        x = np.asarray(h.getSolution().col_value)
        chosen: dict[int, frozenset] = {}
        for j, (i, X) in enumerate(cols):
            if x[j] > 0.5:
                chosen[i] = X
        sets = [set(chosen.get(i, {self.rid[i]})) for i in range(k)]
        if set().union(*sets) != set(range(n)) or any(float(P.w[list(s)].sum()) > rooms[i] + 1e-9
                                                       for i, s in enumerate(sets)):
            return None
        return [{P.nodes[v] for v in s} for s in sets]

