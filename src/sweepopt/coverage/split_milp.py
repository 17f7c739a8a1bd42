"""Balanced path splitting as a MILP (coverage method ``"split-milp"``).

The paper cuts the spanning-tree tour into N equal parts.  With given start cells that wastes time:
a robot far from its part travels while the others wait.  This method keeps the heuristic's tour and
chooses the N cut points *and* which robot takes which part to minimise the makespan

    max over robots r of  travel(start_r -> first cell of r's part) + cost(r's part),

as a MILP built with :class:`~sweepopt.solve.LinearModel` and solved by HiGHS; the model is written
out in ``models/split.md``.  Cut points are drawn from a candidate set (every cell of a short tour; a
stride plus the equal cuts and the cells nearest each start on a long one), then refined around the
chosen cuts at full resolution.  The equal split is always a feasible point of the model (its cuts are
candidates and it is the warm start), so the result is never worse than the equal split.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import shortest_path

from ..errors import InstanceError
from ..grid import GridMap
from ..instance import Instance
from ..paths.astar import bfs_distances, grid_graph
from ..plan import Plan
from ..progress import Progress, no_progress
from ..solve import LinearModel, SolveResult, solve
from ..types import Cell
from .split import build_paths, equal_cuts, part_costs, parts_of, split_makespan, step_costs
from .bounds import all_whole, whole_bound
from .keep import keep_better as _keep_better, reserve_after, rival_plan
from .stc import check_regions, stc_tours, tree_options

__all__ = ["FORMULATIONS", "SplitModel", "build_split_model", "greedy_split", "improve_order", "split_cycle", "split_milp_cover", "OBJECTIVES", "travel_costs"]

OBJECTIVES = ("steps", "cost")
FORMULATIONS = ("assign", "interval")


def travel_costs(grid: GridMap, starts: list[Cell], objective: str) -> np.ndarray:
    """``(N, H, W)`` shortest travel from each start: moves (``steps``) or weighted cost (``cost``)."""
    if objective == "steps" or grid.weights is None:
        return bfs_distances(grid, list(starts))
    g = sp.coo_matrix(grid_graph(grid))
    w = grid.weights.ravel()
    data = 0.5 * (w[g.row] + w[g.col])
    wg = sp.csr_matrix((data, (g.row, g.col)), shape=g.shape)
    idx = [int(r) * grid.width + int(c) for r, c in starts]
    d = shortest_path(wg, directed=False, indices=idx)
    return np.asarray(d).reshape(len(starts), grid.height, grid.width)


@dataclass(frozen=True, eq=False)
class SplitModel:
    """The built model with its index map (for warm starts and decoding).

    ``kind`` is ``"ordered"`` (no starts: parts numbered around the cycle, robots interchangeable) or
    ``"interval"`` (starts given: each robot owns an interval of the cycle).  ``cols`` maps the
    variable families of ``models/split.md`` to their column arrays.
    """

    model: LinearModel
    kind: str
    cand: np.ndarray        # (P,) candidate cut positions on the cycle, ascending
    cols: dict
    T: int                  # column of the makespan
    cm: np.ndarray          # (P,) cum[p]: cost of the moves before candidate p
    cp: np.ndarray          # (P,) cum[p - 1] (cyclic: -m[K-1] at p = 0)
    total: float
    travel: np.ndarray | None  # (N, P) travel cost of robot r to candidate p
    move: np.ndarray        # (K,) cost of each move of the closed walk


def _cum(move: np.ndarray) -> tuple[np.ndarray, float]:
    """``cum[k]`` = cost of moves 0..k-1 of the closed walk; and the total."""
    return np.concatenate([[0.0], np.cumsum(move)]), float(move.sum())


def _cumulative(m: LinearModel, x: np.ndarray, name: str, cand: np.ndarray, keys: list) -> np.ndarray:
    """Columns ``X[i, k] = sum_{q <= k} x[i, q]`` (continuous, one recurrence row each)."""
    n, P = x.shape
    X = m.add_vars(name, keys, ub=1).reshape(n, P)
    k = n * P
    rows = np.arange(k)
    prev = np.where(np.tile(np.arange(P), n) > 0, X.ravel() - 1, -1)
    has = prev >= 0
    m.add_rows_coo(np.concatenate([rows, rows, rows[has]]), np.concatenate([X.ravel(), x.ravel(), prev[has]]),
                   np.concatenate([np.ones(k), -np.ones(k), -np.ones(int(has.sum()))]), lb=np.zeros(k),
                   ub=np.zeros(k), prefix=f"def_{name}", index=keys)
    return X


def build_split_model(move: np.ndarray, cand: np.ndarray, n: int, travel: np.ndarray | None,
                      formulation: str = "assign") -> SplitModel:
    """Build the split MILP for a closed walk with move costs ``move`` (K,), cut candidates ``cand``
    (ascending positions), ``n`` parts and, per robot, ``travel[r, p]`` to candidate ``p`` (or ``None``:
    no travel, robots interchangeable).  See ``models/split.md``."""
    K = len(move)
    P = len(cand)
    cum, total = _cum(move)
    cm = cum[cand]
    cp = np.where(cand > 0, cum[np.maximum(cand - 1, 0)], -move[K - 1])
    last_move = np.where(cand > 0, move[np.maximum(cand - 1, 0)], move[K - 1])  # move entering p
    keys = [(i, int(p)) for i in range(n) for p in cand]
    m = LinearModel("split")
    if travel is None:
        return _build_ordered(m, move, cand, n, cm, cp, total, last_move, keys)
    if formulation == "assign":
        sm = _build_ordered(m, move, cand, n, cm, cp, total, last_move, keys, travel)
        return sm
    x = m.add_vars("x", keys, ub=1, integer=True).reshape(n, P)   # robot r's part starts at p
    e = m.add_vars("e", keys, ub=1, integer=True).reshape(n, P)   # robot r's part ends before p
    wrap = m.add_vars("wrap", n, ub=1, integer=True)               # robot r's part wraps past position 0
    T = m.add_var("T", cost=1.0)
    ones = np.ones(P)
    for r in range(n):
        m.add_row((x[r], ones), lb=1, ub=1, name=f"one_start_{r}")
        m.add_row((e[r], ones), lb=1, ub=1, name=f"one_end_{r}")
    m.add_row((wrap, np.ones(n)), lb=1, ub=1, name="one_wrap")
    X = _cumulative(m, x, "X", cand, keys)
    E = _cumulative(m, e, "E", cand, keys)
    # C[r, k] = X[r, k] - E[r, k] + wrap[r]: 1 where robot r covers candidate k
    k = n * P
    rows = np.arange(k)
    wr = np.repeat(wrap, P)
    base_r = np.concatenate([rows, rows, rows])
    base_c = np.concatenate([X.ravel(), E.ravel(), wr])
    base_v = np.concatenate([np.ones(k), -np.ones(k), np.ones(k)])
    m.add_rows_coo(base_r, base_c, base_v, lb=np.zeros(k), ub=np.ones(k), prefix="inside", index=keys)
    # a robot covers its own first cell (no empty parts): C[r, k] - x[r, k] >= 0
    m.add_rows_coo(np.concatenate([base_r, rows]), np.concatenate([base_c, x.ravel()]),
                   np.concatenate([base_v, -np.ones(k)]), lb=np.zeros(k), ub=np.full(k, np.inf),
                   prefix="own", index=keys)
    # the parts tile the cycle: sum_r C[r, k] = 1 at every candidate
    kk = np.tile(np.arange(P), n)
    m.add_rows_coo(np.concatenate([kk, kk, kk]), base_c, base_v, lb=np.ones(P), ub=np.ones(P), prefix="tile",
                   index=[int(p) for p in cand])
    # T >= travel_r + cost_r,  cost_r = sum cp[q] e[r, q] - sum cm[p] x[r, p] + total wrap[r]
    for r in range(n):
        cols = np.concatenate([[T], e[r], x[r], [wrap[r]]])
        vals = np.concatenate([[1.0], -cp, cm - travel[r], [-total]])
        m.add_row((cols, vals), lb=0.0, name=f"makespan_{r}")
    # aggregate (valid, tightens the LP): n T >= total - sum moves entering a cut + sum travel
    m.add_row((np.concatenate([[T], x.ravel()]), np.concatenate([[float(n)], (last_move[None, :] - travel).ravel()])),
              lb=total, name="average")
    return SplitModel(m, "interval", cand, {"x": x, "e": e, "wrap": wrap, "X": X, "E": E}, T, cm, cp, total, travel,
                      move)


def _build_ordered(m: LinearModel, move: np.ndarray, cand: np.ndarray, n: int, cm: np.ndarray, cp: np.ndarray,
                   total: float, last_move: np.ndarray, keys: list, travel: np.ndarray | None = None) -> SplitModel:
    """Part j starts at u[j, .], parts numbered in cyclic order from the smallest start; with
    ``travel``, robots are assigned to parts by a[r, j] and the makespan rows use a big-M."""
    P = len(cand)
    u = m.add_vars("u", keys, ub=1, integer=True).reshape(n, P)
    T = m.add_var("T", cost=1.0)
    ones = np.ones(P)
    for j in range(n):
        m.add_row((u[j], ones), lb=1, ub=1, name=f"one_start_{j}")
    U = _cumulative(m, u, "U", cand, keys)
    if n > 1:  # part j+1 starts after part j: U[j+1, p] <= U[j, p-1]
        k = (n - 1) * P
        rows = np.arange(k)
        nxt = U[1:].ravel()
        cur = np.where(np.tile(np.arange(P), n - 1) > 0, U[:-1].ravel() - 1, -1)
        has = cur >= 0
        m.add_rows_coo(np.concatenate([rows, rows[has]]), np.concatenate([nxt, cur[has]]),
                       np.concatenate([np.ones(k), -np.ones(int(has.sum()))]), lb=np.full(k, -np.inf),
                       ub=np.zeros(k), prefix="order", index=keys[: (n - 1) * P])
    def cost_terms(j: int) -> tuple[np.ndarray, np.ndarray, float]:
        """cost_j = cp[start of j+1] - cm[start of j] (+ total for the last part): (cols, coefs, const)."""
        if n == 1:
            return u[0], cp - cm, total
        return np.concatenate([u[(j + 1) % n], u[j]]), np.concatenate([cp, -cm]), total if j == n - 1 else 0.0

    if travel is None:
        for j in range(n):  # T >= cost_j
            cols, vals, const = cost_terms(j)
            m.add_row((np.concatenate([[T], cols]), np.concatenate([[1.0], -vals])), lb=const, name=f"makespan_{j}")
        m.add_row((np.concatenate([[T], u.ravel()]), np.concatenate([[float(n)], np.tile(last_move, n)])),
                  lb=total, name="average")
        return SplitModel(m, "ordered", cand, {"u": u, "U": U}, T, cm, cp, total, None, move)
    a = m.add_vars("a", [(r, j) for r in range(n) for j in range(n)], ub=1, integer=True).reshape(n, n)
    ones_n = np.ones(n)
    for r in range(n):
        m.add_row((a[r], ones_n), lb=1, ub=1, name=f"robot_{r}")
    for j in range(n):
        m.add_row((a[:, j], ones_n), lb=1, ub=1, name=f"part_{j}")
    for r in range(n):
        M = float(travel[r].max() + total)
        for j in range(n):  # T >= travel_r(start of j) + cost_j - M (1 - a[r, j])
            cols, vals, const = cost_terms(j)
            vals = vals.copy()
            vals[-P:] += travel[r]  # the u[j] block is last (n > 1) or the only one (n = 1)
            m.add_row((np.concatenate([[T], cols, [a[r, j]]]), np.concatenate([[1.0], -vals, [-M]])),
                      lb=const - M, name=f"makespan_{r}_{j}")
    dmin = travel.min(axis=0)
    m.add_row((np.concatenate([[T], u.ravel()]), np.concatenate([[float(n)], np.tile(last_move - dmin, n)])),
              lb=total, name="average")
    return SplitModel(m, "assign", cand, {"u": u, "U": U, "a": a}, T, cm, cp, total, travel, move)


def _makespan_of(sm: SplitModel, cuts_idx: np.ndarray, assign: np.ndarray | None) -> float:
    """Model makespan of sorted candidate indices ``cuts_idx`` (one per part) and ``assign[r] = j``."""
    costs = part_costs(sm.move, sm.cand[cuts_idx])
    return split_makespan(costs, None if sm.travel is None else sm.travel[:, cuts_idx], assign)


def _initial(sm: SplitModel, cuts_idx: np.ndarray, assign: np.ndarray | None) -> np.ndarray:
    """The column vector of a split (a feasible warm start)."""
    x0 = np.zeros(sm.model.num_cols)
    n = len(cuts_idx)
    if sm.kind in ("ordered", "assign"):
        u, U = sm.cols["u"], sm.cols["U"]
        for j, p in enumerate(cuts_idx):
            x0[u[j, p]] = 1
            x0[U[j, p:]] = 1
        if sm.kind == "assign":
            for r, j in enumerate(assign):
                x0[sm.cols["a"][r, j]] = 1
    else:
        x, e, wrap, X, E = (sm.cols[k] for k in ("x", "e", "wrap", "X", "E"))
        for r, j in enumerate(assign):
            p, q = cuts_idx[j], cuts_idx[(j + 1) % n]
            x0[x[r, p]] = 1
            x0[X[r, p:]] = 1
            x0[e[r, q]] = 1
            x0[E[r, q:]] = 1
            if q <= p:
                x0[wrap[r]] = 1
    x0[sm.T] = _makespan_of(sm, cuts_idx, assign)
    return x0


def _decode(sm: SplitModel, values: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Sorted candidate indices of the cuts and, with starts, robot -> part index."""
    if sm.kind == "ordered":
        return np.round(values[sm.cols["u"]]).argmax(axis=1), None
    if sm.kind == "assign":
        return np.round(values[sm.cols["u"]]).argmax(axis=1), np.round(values[sm.cols["a"]]).argmax(axis=1)
    first = np.round(values[sm.cols["x"]]).argmax(axis=1)  # per robot
    order = np.argsort(first, kind="stable")
    cuts_idx = first[order]
    assign = np.empty(len(first), dtype=np.int64)
    assign[order] = np.arange(len(first))
    return cuts_idx, assign


def _bottleneck_assign(travel_at_cuts: np.ndarray, costs: np.ndarray) -> np.ndarray:
    """Robot -> part minimising the largest ``travel + cost`` (thresholded assignment, then sum as tie-break)."""
    total = travel_at_cuts + costs[None, :]
    values = np.unique(total)

    def attempt(thr: float) -> np.ndarray | None:
        feas = np.where(total <= thr, total, 1e12)
        _, c = linear_sum_assignment(feas)
        return c if feas[np.arange(len(c)), c].max() < 1e12 else None

    lo, hi = 0, len(values) - 1  # the largest value always admits an assignment
    best = attempt(values[hi])
    while lo < hi:  # bisection on the threshold
        mid = (lo + hi) // 2
        c = attempt(values[mid])
        if c is None:
            lo = mid + 1
        else:
            hi, best = mid, c
    return np.asarray(best)


def split_cycle(grid: GridMap, cycle: np.ndarray, n: int, starts: list[Cell] | None, *,
                objective: str = "steps", time_limit: float | None = 60.0, gap: float | None = None,
                candidates: int = 240, refine: int = 2, formulation: str = "assign",
                progress: Progress = no_progress) -> dict[str, Any]:
    """Choose ``n`` cut points on the closed walk ``cycle`` and a robot for each part.

    Returns a dict with ``cuts`` (sorted cycle positions, one per part), ``assign`` (robot -> part
    index), ``makespan`` (model value), ``equal`` (the equal split's cuts, assignment and makespan),
    ``local_search_makespan``, ``result`` (one :class:`SolveResult` for the whole split, see
    :func:`_summary`), ``last_run`` (the last HiGHS run), ``rounds`` (per-round figures) and
    ``global_bound`` (a lower bound valid for every choice of cuts, not only the candidates).
    """
    K = len(cycle)
    if n > K:
        raise InstanceError(f"robots: {n} robots for a tour of {K} cells; use at most {K} robots")
    if objective not in OBJECTIVES:
        raise InstanceError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if not isinstance(candidates, int) or candidates < 2:
        raise InstanceError(f"candidates must be a whole number >= 2, got {candidates!r}")
    if formulation not in FORMULATIONS:
        raise InstanceError(f"formulation must be one of {', '.join(FORMULATIONS)}, got {formulation!r}")
    if not isinstance(refine, int) or refine < 0:
        raise InstanceError(f"refine must be a whole number >= 0, got {refine!r}")
    t_end = None if time_limit is None else time.perf_counter() + time_limit  # covers setup and search
    move = step_costs(grid, cycle) if objective == "cost" else np.ones(K)
    d_all = None
    if starts is not None:
        d = travel_costs(grid, starts, objective)
        d_all = d[:, cycle[:, 0], cycle[:, 1]]  # (N, K)
        if not np.all(np.isfinite(d_all)):
            bad = int(np.flatnonzero(~np.isfinite(d_all).all(axis=1))[0])
            raise InstanceError(f"starts[{bad}] = {list(starts[bad])} cannot reach the tour (another region)")
    # the equal split, as the paper does it, with the best bottleneck assignment of robots
    eq_cuts = equal_cuts(grid, cycle, n) if objective == "cost" else equal_cuts(GridMap(grid.obstacles), cycle, n)
    stride = max(1, math.ceil(K / candidates))
    base = set(range(0, K, stride)) | set(int(c) for c in eq_cuts)
    if d_all is not None:
        base |= {int(np.argmin(d_all[r])) for r in range(n)}
    cum, total = _cum(move)
    best_cuts = np.asarray(eq_cuts, dtype=np.int64)
    best_assign = None
    if d_all is not None:
        best_assign = _bottleneck_assign(d_all[:, best_cuts], part_costs(move, best_cuts))
    eq_makespan = _evaluate(move, d_all, best_cuts, best_assign)
    eq_assign = best_assign
    if d_all is None:
        greedy = greedy_split(move, None, n)
    else:
        budget = 10.0 if t_end is None else min(10.0, 0.25 * max(t_end - time.perf_counter(), 0.0))
        orders = [np.argsort(d_all.argmin(axis=1), kind="stable"), np.argsort(eq_assign, kind="stable")]
        greedy = improve_order(move, d_all, orders, budget)
    if greedy is not None and greedy[2] < eq_makespan - 1e-9:
        best_cuts, best_assign = greedy[0], greedy[1]
        base |= set(int(c) for c in best_cuts)
    greedy_makespan = None if greedy is None else greedy[2]
    cand = np.array(sorted(base))
    # a bound valid for every choice of cuts: the largest part has at least the average cost of a
    # part (minus the moves between parts), and every robot must first reach the tour
    if objective == "steps":
        lb0 = float(math.ceil(K / n) - 1)
    else:
        lb0 = float((total - n * move.max()) / n)
    if d_all is not None:
        lb0 = max(lb0, float(d_all.min(axis=1).max()))
    lb0 = max(lb0, 0.0)
    best_val = _evaluate(move, d_all, best_cuts, best_assign)
    rounds = []
    result: SolveResult | None = None
    for rnd in range(refine + 1):
        if best_val <= lb0 + 1e-9:
            break  # the incumbent meets the bound: nothing to solve
        travel = None if d_all is None else d_all[:, cand]
        sm = build_split_model(move, cand, n, travel, formulation)
        pos = {int(p): i for i, p in enumerate(cand)}
        cidx = np.array([pos[int(c)] for c in best_cuts])
        start_val = _makespan_of(sm, cidx, best_assign)
        remaining = None if t_end is None else max(t_end - time.perf_counter(), 0.05)
        x0 = _initial(sm, cidx, best_assign)
        result = solve(sm.model, time_limit=remaining, gap=gap, initial=x0)
        rounds.append({"candidates": int(len(cand)), "status": result.status, "objective": result.objective,
                       "bound": result.bound, "time": result.time, "columns": sm.model.num_cols,
                       "rows": sm.model.num_rows})
        progress("split", rnd + 1, refine + 1)
        if result.has_solution and result.objective is not None and result.objective <= start_val + 1e-9:
            ci, asg = _decode(sm, result.values)
            best_cuts = cand[ci]
            best_assign = asg
            best_val = _evaluate(move, d_all, np.sort(best_cuts), None if asg is None else asg)
        if stride == 1 or (t_end is not None and time.perf_counter() >= t_end):
            break
        # refine: every cell within one stride of a chosen cut, plus the coarse grid
        near = {int(c + o) % K for c in best_cuts for o in range(-stride, stride + 1)}
        new = np.array(sorted(base | near | set(int(c) for c in best_cuts)))
        if len(new) == len(cand) and np.array_equal(new, cand):
            break
        cand = new
    sm_cuts = np.asarray(best_cuts, dtype=np.int64)
    order = np.argsort(sm_cuts, kind="stable")
    sm_cuts = sm_cuts[order]
    assign = None if best_assign is None else np.argsort(order)[np.asarray(best_assign)]
    # makespan of the final choice, recomputed on all positions
    final = _evaluate(move, d_all, sm_cuts, assign)
    full = stride == 1
    lb = lb0
    if full and result is not None and result.bound is not None and result.status in ("optimal", "feasible"):
        whole = all_whole(move) if d_all is None else all_whole(move, d_all)  # whole steps: whole makespans
        lb = max(lb, whole_bound(result.bound) if whole else float(result.bound))
    summary = _summary(result, rounds, final, lb, full, improved=final < eq_makespan - 1e-9)
    summary = replace(summary, bounds={"trivial": lb0, **({"solver": result.bound} if result is not None
                                                           and result.bound is not None else {})},
                      columns=None if result is None else result.columns, rows=None if result is None else result.rows)
    return {
        "cuts": sm_cuts, "assign": assign, "makespan": final,
        "equal": {"cuts": np.asarray(eq_cuts), "makespan": float(eq_makespan), "assign": eq_assign},
        "local_search_makespan": greedy_makespan, "result": summary, "last_run": result, "rounds": rounds,
        "global_bound": lb, "trivial_bound": lb0, "full_candidates": full, "stride": stride,
    }


def _summary(last: SolveResult | None, rounds: list[dict], makespan: float, lb: float, full: bool,
             improved: bool) -> SolveResult:
    """One honest result for the whole split: ``optimal`` only when the last model held every cut
    point and HiGHS proved it; otherwise ``feasible`` with a bound valid for all cut points."""
    t = float(sum(r["time"] for r in rounds))
    if makespan <= lb + 1e-9:
        how = f"after {len(rounds)} MILP round(s)" if rounds else "without a MILP round"
        return SolveResult("optimal", objective=makespan, bound=min(lb, makespan), time=t,
                           nodes=None if last is None else last.nodes, backend="highs", model="split",
                           message=f"the split meets a lower bound valid for every cut ({how})")
    if last is None:  # pragma: no cover - a round runs unless the bound is met
        return SolveResult("error", message="no MILP round ran", backend="highs", model="split")
    notes = [f"{len(rounds)} round(s), last: {last.status}", last.message]
    if full and last.status == "optimal" and last.objective is not None and abs(last.objective - makespan) < 1e-6:
        return SolveResult("optimal", objective=makespan, bound=last.bound, time=t, nodes=last.nodes,
                           backend="highs", model="split", message="; ".join(notes))
    if last.status == "error" and not improved:
        notes.append("the equal split is kept")
        return SolveResult("error", objective=makespan, time=t, backend="highs", model="split",
                           message="; ".join(notes))
    if not full:
        notes.append("cut points thinned to candidates: the bound is the all-cut-points bound")
    if not last.has_solution:
        notes.append("no MILP incumbent: the equal split (warm start) is kept")
    bound = last.bound if (full and last.bound is not None) else lb
    bound = max(bound, lb)
    return SolveResult("feasible", objective=makespan, bound=min(bound, makespan), time=t, nodes=last.nodes,
                       backend="highs", model="split", limit=last.limit, message="; ".join(notes))


def improve_order(move: np.ndarray, d_all: np.ndarray, orders: list[np.ndarray],
                  budget: float) -> tuple[np.ndarray, np.ndarray | None, float] | None:
    """:func:`greedy_split` from the best of ``orders``, then swaps of cyclically adjacent robots while
    the makespan falls (first improvement), within ``budget`` seconds."""
    n = d_all.shape[0]
    t_end = time.perf_counter() + budget
    best, order = None, None
    for o in orders:
        g = greedy_split(move, d_all, n, [o])
        if g is not None and (best is None or g[2] < best[2]):
            best, order = g, np.asarray(o)
    improved = n > 2 and best is not None
    while improved and time.perf_counter() < t_end:
        improved = False
        for i in range(n):
            o = order.copy()
            o[i], o[(i + 1) % n] = o[(i + 1) % n], o[i]
            g = greedy_split(move, d_all, n, [o])
            if g is not None and g[2] < best[2] - 1e-9:
                best, order, improved = g, o, True
            if time.perf_counter() >= t_end:
                break
    return best


def greedy_split(move: np.ndarray, d_all: np.ndarray | None, n: int,
                 orders: list[np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray | None, float] | None:
    """Best split for a fixed cyclic order of the robots, over every first cut, by bisection on the
    makespan: each part is extended as far as the budget allows (vectorised over first cuts).

    Returns ``(cuts, assign, makespan)`` (cuts sorted; ``assign[r]`` = part index) or ``None``.
    Without starts, ``orders`` is ignored (robots are interchangeable).
    """
    K = len(move)
    cum2 = np.concatenate([[0.0], np.cumsum(np.concatenate([move, move]))])  # moves 0..2K-1
    total = float(move.sum())
    if orders is None:
        orders = [np.arange(n)]
    best = None
    for order in orders:
        dd = np.zeros((n, K)) if d_all is None else d_all[order]

        def sweep(T: float) -> tuple[np.ndarray, np.ndarray]:
            """For budget T and every first cut p0: the cut positions and whether the cycle is covered."""
            p = np.arange(K)
            cuts = np.empty((n, K), dtype=np.int64)
            ok = np.ones(K, dtype=bool)
            for j in range(n):
                cuts[j] = p
                budget = T - dd[j, p % K]
                ok &= budget >= 0
                # last cell e with cum2[e] - cum2[p] <= budget (cells p..e, moves p..e-1)
                e = np.searchsorted(cum2, cum2[p] + budget + 1e-9, side="right") - 1
                e = np.maximum(e, p)
                p = np.minimum(e + 1, np.arange(K) + K - (n - 1 - j))  # leave a cell for each later part
            ok &= p >= np.arange(K) + K
            return cuts, ok

        lo, hi = 0.0, total + float(dd.max())
        if not sweep(hi)[1].any():  # pragma: no cover - a single robot can always take the lot
            continue
        steps = np.all(move == 1)
        for _ in range(60):
            if hi - lo <= (0.5 if steps else 1e-6 * max(hi, 1.0)):
                break
            mid = np.floor((lo + hi) / 2) if steps else (lo + hi) / 2
            if sweep(mid)[1].any():
                hi = mid
            else:
                lo = mid
        cuts, ok = sweep(hi)
        p0 = int(np.flatnonzero(ok)[0])
        pos = cuts[:, p0] % K
        srt = np.argsort(pos, kind="stable")
        sorted_cuts = pos[srt]
        if len(np.unique(sorted_cuts)) < n:
            continue
        assign = None
        if d_all is not None:
            part_of_slot = np.empty(n, dtype=np.int64)
            part_of_slot[srt] = np.arange(n)
            assign = np.empty(n, dtype=np.int64)
            assign[order] = part_of_slot
        val = _evaluate(move, d_all, sorted_cuts, assign)
        if best is None or val < best[2]:
            best = (sorted_cuts, assign, val)
    return best


def _evaluate(move: np.ndarray, d_all: np.ndarray | None, cuts: np.ndarray, assign: np.ndarray | None) -> float:
    """Makespan (model unit) of sorted cycle positions ``cuts`` and ``assign[r] = part``."""
    return split_makespan(part_costs(move, cuts), None if d_all is None else d_all[:, cuts], assign)


def split_milp_cover(instance: Instance, *, progress: Progress = no_progress, objective: str | None = None,
                     candidates: int = 240, refine: int = 2, formulation: str = "assign",
                     keep_better: bool = True, regions: str | int = "all") -> Plan:
    """The heuristic's tour, cut by the balanced-split MILP (cut points and robot-to-part assignment).

    ``objective`` is ``"cost"`` (weighted makespan) on weighted maps and ``"steps"`` otherwise, unless
    given.  Time limit, gap, variant, preference and seed are the instance's.  Returns an unchecked
    plan with ``plan.solver`` (one result for the whole split: status, bound valid for every cut,
    trivial and solver bounds), ``meta["split"]`` (equal-split figures beside the MILP's) and
    ``meta["patrol"]`` (the shared cycle and each robot's offset on it).

    Free space in several regions: the robots are shared among the regions' tours as the heuristic
    shares them, and each tour is split on its own (the time limit shared by tour length); the status is
    then ``feasible`` at best, with the bound of that sharing.  With ``keep_better`` the heuristic's paths
    are returned when the checker finds them shorter (labelled, ``meta["model_vs_checked"]``).
    ``regions="largest"`` covers only as many of the largest regions as there are robots (the heuristic's
    policy), for maps with more regions than robots; a whole number ``m`` the ``m`` largest, with every
    robot shared among them (``regions=1``: all in the largest).
    """
    regions = check_regions(regions)
    n = instance.require_robots()
    if objective is None:
        objective = "cost" if instance.grid.weighted else "steps"
    if objective not in OBJECTIVES:
        raise InstanceError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    timings: dict[str, float] = {}
    t = t_begin = time.perf_counter()
    # the heuristic's plan first (the comparison needs it): the split then gets what its own plan leaves
    rival = rival_plan(instance, regions) if keep_better else None
    if rival is not None and instance.time_limit is not None:
        timings["heuristic"] = rival.seconds
        instance = replace(instance, time_limit=reserve_after(rival, instance.time_limit
                                                              - (time.perf_counter() - t_begin) + rival.seconds))
    t = time.perf_counter()
    tours = stc_tours(instance)
    timings["tour"] = time.perf_counter() - t
    if len(tours) == 1 and n <= tours[0].length:
        plan = _split_one(instance, tours[0], n, objective, candidates, refine, formulation, progress, timings)
    else:
        plan = _split_regions(instance, tours, objective, candidates, refine, formulation, progress, timings, regions)
    if keep_better:
        unit = "weighted steps" if objective == "cost" else "steps"
        bound_for = f"the split of the heuristic's tour ({unit}: travel + part, the checker's makespan of the split plan)"
        if "regions" in plan.meta.get("split", {}):
            bound_for = (f"the splits of the heuristic's {len(plan.meta['split']['regions'])} tours ({unit}: travel + "
                         "part, the checker's makespan of the split plan), with the robots shared among them as the "
                         "heuristic shares them")
        plan = _keep_better(instance, plan, objective=plan.solver.objective if plan.solver else None, unit=1.0,
                            unit_name=unit, bound_for=bound_for, regions=regions, rival=rival)
    return plan


def _split_one(instance: Instance, tour, n: int, objective: str, candidates: int, refine: int, formulation: str,
               progress: Progress, timings: dict) -> Plan:
    t = time.perf_counter()
    grid = tour.grid
    cycle = np.asarray(tour.cells, dtype=np.int64)
    starts = list(instance.starts) if instance.starts is not None else None
    out = split_cycle(grid, cycle, n, starts, objective=objective, time_limit=instance.time_limit, gap=instance.gap,
                      candidates=candidates, refine=refine, formulation=formulation, progress=progress)
    timings["split"] = time.perf_counter() - t
    cuts, assign = out["cuts"], out["assign"]
    K = len(cycle)
    assignment = list(range(n)) if assign is None else [int(j) for j in assign]
    paths = build_paths(grid, parts_of(cycle, cuts), starts, assignment, weighted=objective == "cost")
    offsets = [[0, int(cuts[j])] for j in assignment]
    meta = {
        "timings": timings,
        "trees": [[[list(u), list(v)] for u, v in tour.tree.edges]],
        "patrol": {"cycles": [cycle.tolist()], "robots": offsets},
        "split": {
            "objective": objective,
            "makespan": out["makespan"],
            "equal_makespan": out["equal"]["makespan"],
            "equal_cuts": out["equal"]["cuts"].tolist(),
            "local_search_makespan": out["local_search_makespan"],
            "cuts": [int(c) for c in cuts],
            "tour_cells": K,
            "stride": out["stride"],
            "bound_scope": "all cut points" if out["full_candidates"] else "candidate cut points only",
            "rounds": out["rounds"],
        },
        **tree_options(instance),
    }
    return Plan(kind="coverage", paths=tuple(paths), sensor=instance.sensor, map_shape=instance.grid.shape,
                map_source=instance.grid.source, method="split-milp", meta=meta, solver=out["result"])


def _split_regions(instance: Instance, tours: list, objective: str, candidates: int, refine: int, formulation: str,
                   progress: Progress, timings: dict, regions: str | int = "all") -> Plan:
    """Several regions (or more robots than tour cells): the heuristic's sharing of robots among tours (robots
    it leaves idle stay idle), each tour split by :func:`split_cycle`."""
    from .stc import heuristic_cover

    t = time.perf_counter()
    heur = heuristic_cover(instance, regions=regions)
    timings["heuristic"] = time.perf_counter() - t
    used = [tr for tr, reg in zip(tours, heur.meta["regions"]) if reg["robots"] > 0]
    covering = [r for r in range(len(heur.paths)) if r not in set(heur.meta.get("idle_robots", []))]
    groups: list[list[int]] = [[] for _ in used]
    for r, (ci, _cut) in zip(covering, heur.meta["patrol"]["robots"]):
        groups[ci].append(r)
    paths = list(heur.paths)
    starts = list(instance.starts) if instance.starts is not None else None
    total = float(sum(tr.length for tr in used))
    results, per_region, offsets = [], [], [None] * len(paths)
    t = time.perf_counter()
    for ci, (tr, robots) in enumerate(zip(used, groups)):
        cycle = np.asarray(tr.cells, dtype=np.int64)
        rstarts = [starts[r] for r in robots] if starts is not None else None
        share = max(0.5, instance.time_limit * tr.length / total)
        out = split_cycle(tr.grid, cycle, len(robots), rstarts, objective=objective, time_limit=share, gap=instance.gap,
                          candidates=candidates, refine=refine, formulation=formulation)
        assignment = list(range(len(robots))) if out["assign"] is None else [int(j) for j in out["assign"]]
        built = build_paths(tr.grid, parts_of(cycle, out["cuts"]), rstarts, assignment, weighted=objective == "cost")
        for r, p, j in zip(robots, built, assignment):
            paths[r] = p
            offsets[r] = [ci, int(out["cuts"][j])]
        results.append(out["result"])
        per_region.append({"moves": tr.length, "robots": len(robots), "makespan": out["makespan"],
                        "status": out["result"].status, "bound": out["result"].bound})
    timings["split"] = time.perf_counter() - t
    worst = max(range(len(results)), key=lambda i: per_region[i]["makespan"])
    bounds = [r.bound for r in results if r.bound is not None]
    obj = per_region[worst]["makespan"]
    bound = max(bounds) if bounds else None
    # the bound holds for the heuristic's sharing only, so the split is optimal only when nothing is left to
    # gain: a makespan of 0 (more robots than tour cells, every robot already where it must be)
    result = SolveResult("optimal" if obj <= 0 else "feasible", objective=obj,
                         bound=0.0 if obj <= 0 else None if bound is None else min(bound, obj),
                         time=float(sum(r.time for r in results)), backend="highs", model="split",
                         message=f"{len(used)} region(s) split one by one, robots shared among them as the heuristic "
                                 "shares them; the bound holds for that sharing",
                         bounds={"trivial": max((r.bounds.get("trivial") or 0.0) for r in results)})
    meta = {**{k: v for k, v in heur.meta.items() if k not in ("timings",)}, "timings": timings,
            "patrol": {"cycles": heur.meta["patrol"]["cycles"], "robots": [o for o in offsets if o is not None]},
            "split": {"objective": objective, "makespan": obj, "regions": per_region}}
    return Plan(kind="coverage", paths=tuple(paths), sensor=instance.sensor, map_shape=instance.grid.shape,
                map_source=instance.grid.source, method="split-milp", meta=meta, solver=result)
