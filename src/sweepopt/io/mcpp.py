"""Loaders for the published multi-robot coverage benchmarks (``../shared/benchmarks/mcpp``).

Two formats, both registered in :data:`sweepopt.registry.INSTANCE_LOADERS` by :mod:`sweepopt._assemble`:

* ``.istc.json`` (MIP-MCPP, Tang & Ma 2023): the **coarse** STC graph, one vertex per 2x2 block of
  robot-size cells, ``pos`` = [x, y] with y pointing up.  The fine grid has two cells per coarse
  cell each way, row 0 on top (y flipped), blocks tiled from (0, 0), so that at sensor range 0 the
  coverage decomposition's mega-cells are exactly the coarse blocks.  ``weights`` per fine cell are
  the block's ``terrain_weight`` (``None`` when every weight is 1); a fine move then costs the mean
  of its two blocks' weights, which is the weight model of the MIP-MCPP paper.  One start per root:
  the block's top-left fine cell.
* ``.mcpp`` (LS-MCPP, Tang, Mao & Ma 2025): a fine MovingAI map, ``root`` as [x, y] = [column, row],
  weights from ``../json/<name>.mcpp.json`` when present.  Those weights are per fine **edge**; the
  grid gets per-cell weights (the mean of the cell's edge weights, an approximation the checker
  uses), and the exact edge weights stay in ``extra["fine_edges"]`` for :func:`mcpp_costs`.

Both give sensor range 0, ``robots`` = number of roots and ``extra["all_starts"]``, so ``--robots k``
takes the first k roots.  :func:`mcpp_makespan` converts a checked plan into the published unit.

>>> from sweepopt.io.mcpp import parse_mcpp_text
>>> parse_mcpp_text("map: a\\nroot: [[1, 2],\\n   [3, 4]]\\nweighted: False\\n")
{'map': 'a', 'root': [[1, 2], [3, 4]], 'weighted': False}
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InstanceError
from ..grid import GridMap
from ..instance import Instance
from ..sensor import Sensor
from ..types import Cell
from .maps import load_map

__all__ = [
    "load_istc",
    "load_mcpp",
    "parse_istc",
    "parse_mcpp_text",
    "mcpp_costs",
    "mcpp_makespan",
    "mcpp_summary",
    "closed_routes",
    "UNITS",
]

UNITS = {
    "mip-mcpp": "cost of the longest robot's closed route (back to its start), one fine move = mean terrain "
                "weight of its two blocks / 4 (unweighted: fine moves / 4 = coarse vertices of a closed tour)",
    "ls-mcpp": "cost of the longest robot's closed route (back to its start), one fine move = the weight of "
               "its fine edge (unweighted: fine moves)",
}


# -- .istc.json --------------------------------------------------------------------------------------
def _need(doc: dict, key: str, where: str) -> Any:
    if key not in doc:
        raise InstanceError(f"{where}: missing key {key!r} (an .istc.json file has nodes, edges, roots)")
    return doc[key]


def parse_istc(doc: Any, where: str = "<istc>", name: str | None = None) -> Instance:
    """Build an :class:`Instance` from a parsed ``.istc.json`` document."""
    if not isinstance(doc, dict):
        raise InstanceError(f"{where}: the top level must be a JSON object with nodes, edges, roots")
    nodes = _need(doc, "nodes", where)
    edges = _need(doc, "edges", where)
    roots = _need(doc, "roots", where)
    if not isinstance(nodes, list) or not nodes:
        raise InstanceError(f"{where}: 'nodes' must be a non-empty list of {{id, pos, terrain_weight}}")
    try:
        ids = [int(n["id"]) for n in nodes]
        xy = np.array([[int(n["pos"][0]), int(n["pos"][1])] for n in nodes], dtype=np.int64)
        tw = np.array([float(n.get("terrain_weight", 1.0)) for n in nodes])
    except (KeyError, TypeError, ValueError, IndexError):
        raise InstanceError(f"{where}: every node needs an integer 'id' and 'pos' [x, y]") from None
    if len(set(ids)) != len(ids):
        raise InstanceError(f"{where}: node ids repeat")
    if not np.all(np.isfinite(tw)) or np.any(tw <= 0):
        raise InstanceError(f"{where}: terrain_weight must be finite and > 0")
    x0, y0 = xy.min(axis=0)
    x1, y1 = xy.max(axis=0)
    if "bbox" in doc:
        try:
            bx0, by0, bx1, by1 = (int(v) for v in doc["bbox"])
        except (TypeError, ValueError):
            raise InstanceError(f"{where}: 'bbox' must be [xmin, ymin, xmax, ymax]") from None
        if bx0 > x0 or by0 > y0 or bx1 < x1 or by1 < y1:
            raise InstanceError(f"{where}: a node lies outside 'bbox' {doc['bbox']}")
        x0, y0, x1, y1 = bx0, by0, bx1, by1
    H, W = int(y1 - y0 + 1), int(x1 - x0 + 1)
    I = (y1 - xy[:, 1]).astype(np.int64)  # coarse row, row 0 on top
    J = (xy[:, 0] - x0).astype(np.int64)
    if len(set(zip(I.tolist(), J.tolist()))) != len(ids):
        raise InstanceError(f"{where}: two nodes share a position")
    block_of = {v: (int(i), int(j)) for v, i, j in zip(ids, I, J)}
    obstacles = np.ones((2 * H, 2 * W), dtype=bool)
    weights = np.ones((2 * H, 2 * W))
    for di in (0, 1):
        for dj in (0, 1):
            obstacles[2 * I + di, 2 * J + dj] = False
            weights[2 * I + di, 2 * J + dj] = tw
    weighted = bool(np.any(tw != 1.0))
    edge_list = []
    for e in edges:
        try:
            u, v = int(e[0]), int(e[1])
            w = float(e[2]) if len(e) > 2 else 1.0
        except (TypeError, ValueError, IndexError):
            raise InstanceError(f"{where}: every edge must be [u, v, weight], got {e!r}") from None
        if u not in block_of or v not in block_of:
            raise InstanceError(f"{where}: edge {[u, v]} names a vertex that is not in 'nodes'")
        (a, b), (c, d) = block_of[u], block_of[v]
        if abs(a - c) + abs(b - d) != 1:
            raise InstanceError(f"{where}: edge {[u, v]} joins blocks that are not 4-adjacent")
        edge_list.append((u, v, w))
    if not isinstance(roots, list) or not roots:
        raise InstanceError(f"{where}: 'roots' must be a non-empty list of vertex ids (one per robot)")
    for r in roots:
        if r not in block_of:
            raise InstanceError(f"{where}: root {r!r} is not a vertex id of 'nodes'")
    # adjacent blocks that the coarse graph does not join (a wall the fine grid cannot show)
    have = {frozenset((u, v)) for u, v, _ in edge_list}
    pos_to_id = {b: v for v, b in block_of.items()}
    missing = []
    for v, (i, j) in block_of.items():
        for nb in ((i + 1, j), (i, j + 1)):
            u = pos_to_id.get(nb)
            if u is not None and frozenset((u, v)) not in have:
                missing.append((v, u))
    notes = []
    uniq: list[int] = []
    for r in roots:
        if r in uniq:
            notes.append(f"root {r} repeated in the file: kept once")
        else:
            uniq.append(int(r))
    if missing:
        notes.append(f"{len(missing)} pairs of adjacent blocks are not joined in the coarse graph; "
                     "the fine grid lets robots cross between them (see extra['coarse']['unjoined'])")
    starts = tuple((2 * block_of[r][0], 2 * block_of[r][1]) for r in uniq)
    label = name or str(doc.get("source", Path(where).name)).removesuffix(".istc").removesuffix(".json")
    grid = GridMap(obstacles, source=where, name=label, weights=weights if weighted else None)
    extra = {
        "format": "istc.json",
        "unit": "mip-mcpp",
        "coarse": {
            "blocks": block_of,
            "edges": edge_list,
            "roots": uniq,
            "terrain_weight": {v: float(w) for v, w in zip(ids, tw)},
            "shape": (H, W),
            "unjoined": missing,
        },
        "all_starts": starts,
        "notes": notes,
    }
    return Instance(grid=grid, sensor=Sensor(range=0), robots=len(starts), starts=starts, name=label,
                    source=where, extra=extra)


def load_istc(path: str | Path) -> Instance:
    """Load a MIP-MCPP ``.istc.json`` coarse-graph instance (see the module docstring)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise InstanceError(f"{p}: not valid JSON ({e.msg} at line {e.lineno})") from None
    return parse_istc(doc, str(p), p.name.removesuffix(".istc.json"))


# -- .mcpp -------------------------------------------------------------------------------------------
def _scalar(text: str) -> Any:
    t = text.strip()
    if t in ("True", "true"):
        return True
    if t in ("False", "false"):
        return False
    try:
        return json.loads(t)
    except json.JSONDecodeError:
        return t.strip("'\"")


def parse_mcpp_text(text: str, where: str = "<mcpp>") -> dict:
    """Parse the small YAML subset of ``.mcpp`` files: ``key: value`` lines, values continued on
    indented lines, JSON-like lists, ``True``/``False``, numbers and bare strings."""
    doc: dict[str, Any] = {}
    key = None
    parts: dict[str, list[str]] = {}
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        if line[0].isspace():
            if key is None:
                raise InstanceError(f"{where}:{n}: indented line before any key")
            parts[key].append(line.strip())
            continue
        k, sep, v = line.partition(":")
        if not sep or not k.strip():
            raise InstanceError(f"{where}:{n}: expected 'key: value', got {line.strip()!r}")
        key = k.strip()
        parts[key] = [v.strip()]
    for k, vs in parts.items():
        doc[k] = _scalar(" ".join(vs))
    return doc


def _nearest_free(free: np.ndarray, cell: tuple[int, int], taken: set[Cell]) -> Cell:
    rr, cc = np.nonzero(free)
    d = (rr - cell[0]) ** 2 + (cc - cell[1]) ** 2
    for k in np.lexsort((cc, rr, d)):
        c = (int(rr[k]), int(cc[k]))
        if c not in taken:
            return c
    raise InstanceError("no free cell left for a root")


def load_mcpp(path: str | Path) -> Instance:
    """Load an LS-MCPP ``.mcpp`` fine-grid instance (see the module docstring)."""
    p = Path(path)
    doc = parse_mcpp_text(p.read_text(), str(p))
    where = str(p)
    if "map" not in doc:
        raise InstanceError(f"{where}: missing 'map' (the map's name, looked up in ../maps/<name>.map)")
    if "root" not in doc:
        raise InstanceError(f"{where}: missing 'root' (a list of [x, y] = [column, row] start cells)")
    name = str(doc["map"])
    cands = [p.parent / name, p.parent / f"{name}.map", p.parent.parent / "maps" / f"{name}.map",
             p.parent / "maps" / f"{name}.map"]
    map_path = next((c for c in cands if c.is_file()), None)
    if map_path is None:
        raise InstanceError(f"{where}: map {name!r} not found (looked for ../maps/{name}.map beside the instance)")
    base = load_map(map_path)
    roots = doc["root"]
    if (not isinstance(roots, list) or not roots
            or not all(isinstance(r, list) and len(r) == 2 and all(isinstance(v, int) for v in r) for r in roots)):
        raise InstanceError(f"{where}: 'root' must be a non-empty list of [x, y] integer pairs")
    free = base.free
    notes: list[str] = []
    moved = []
    starts: list[Cell] = []
    seen_given: set[tuple[int, int]] = set()
    for i, (x, y) in enumerate(roots):
        given = (int(y), int(x))
        if given in seen_given:
            notes.append(f"root {i} = [x={x}, y={y}] repeats an earlier root: dropped")
            continue
        seen_given.add(given)
        cell = given
        if not base.in_bounds(cell) or not base.is_free(cell) or cell in starts:
            cell = _nearest_free(free, given, set(starts))
            why = "outside the map" if not base.in_bounds(given) else (
                "on an obstacle" if not base.is_free(given) else "on a taken cell")
            moved.append({"root": i, "given": [given[0], given[1]], "moved_to": [cell[0], cell[1]], "why": why})
        starts.append(cell)
    if moved:
        notes.append(f"{len(moved)} roots were not on free cells and moved to the nearest free cell "
                     "(extra['moved_roots'])")
    weights = None
    fine_edges = None
    json_path = p.parent.parent / "json" / f"{p.name}.json"
    weighted_flag = bool(doc.get("weighted", False))
    if json_path.is_file():
        jd = json.loads(json_path.read_text())
        height = int(jd.get("height", base.height))
        e = np.array([[u, v, w] for u, v, w in jd.get("edges", [])], dtype=float).reshape(-1, 3)
        if e.size:
            u, v = e[:, 0].astype(np.int64), e[:, 1].astype(np.int64)
            ru, cu = u % height, u // height  # vertex id = x * height + y
            rv, cv = v % height, v // height
            fine_edges = {"cells": np.stack([ru, cu, rv, cv], axis=1), "weight": e[:, 2]}
            if np.any(e[:, 2] != 1.0):
                acc = np.zeros(base.shape)
                cnt = np.zeros(base.shape)
                for r, c in ((ru, cu), (rv, cv)):
                    ok = (r < base.height) & (c < base.width)
                    np.add.at(acc, (r[ok], c[ok]), e[ok, 2])
                    np.add.at(cnt, (r[ok], c[ok]), 1)
                weights = np.where(cnt > 0, acc / np.maximum(cnt, 1), 1.0)
                notes.append("fine-edge weights approximated per cell (mean of a cell's edges) for the checker; "
                             "mcpp_costs uses the exact edge weights")
    elif weighted_flag:
        notes.append(f"weighted instance but {json_path} is missing: loaded unweighted")
    grid = GridMap(base.obstacles, source=str(map_path), name=name, weights=weights)
    starts_t = tuple(starts)
    extra = {
        "format": "mcpp",
        "unit": "ls-mcpp",
        "weighted": weighted_flag,
        "incomplete": bool(doc.get("incomplete", False)),
        "all_starts": starts_t,
        "moved_roots": moved,
        "fine_edges": fine_edges,
        "notes": notes,
        "header": {k: v for k, v in doc.items() if k != "root"},
    }
    return Instance(grid=grid, sensor=Sensor(range=0), robots=len(starts_t), starts=starts_t, name=p.stem,
                    source=where, extra=extra)


# -- published unit ----------------------------------------------------------------------------------
def _paths_of(plan_or_report: Any) -> list[np.ndarray] | None:
    paths = getattr(plan_or_report, "paths", None)
    return None if paths is None else [np.asarray(p) for p in paths]


def _report_of(plan_or_report: Any) -> dict | None:
    rep = getattr(plan_or_report, "report", plan_or_report) if hasattr(plan_or_report, "paths") else plan_or_report
    if rep is None:
        return None
    if hasattr(rep, "to_dict"):
        rep = rep.to_dict()
    if isinstance(rep, dict) and "metrics" in rep and "makespan" not in rep:
        rep = {**rep, **rep["metrics"]}
    return rep


def mcpp_costs(instance: Instance, plan_or_report: Any) -> list[float]:
    """Per robot, the cost of its path in the instance's published unit (``extra["unit"]``).

    ``mip-mcpp``: weighted length / 4 (unweighted: moves / 4).  ``ls-mcpp``: the sum of the fine-edge
    weights (needs the plan's paths when the map is weighted; unweighted: moves).
    A plan's paths are used when given; otherwise the report's ``steps`` / ``weighted_lengths``.
    """
    unit = instance.extra.get("unit")
    if unit not in UNITS:
        raise InstanceError(f"instance {instance.name!r} is not a published mcpp instance (no extra['unit'])")
    paths = _paths_of(plan_or_report)
    grid = instance.grid
    if paths is not None:
        if unit == "ls-mcpp" and instance.extra.get("fine_edges") is not None and grid.weighted:
            fe = instance.extra["fine_edges"]
            cells = fe["cells"]
            key = {}
            for (a, b, c, d), w in zip(cells.tolist(), fe["weight"].tolist()):
                key[(a, b, c, d)] = w
                key[(c, d, a, b)] = w
            out = []
            for p in paths:
                total = 0.0
                for (a, b), (c, d) in zip(p[:-1].tolist(), p[1:].tolist()):
                    if (a, b) != (c, d):
                        total += key.get((a, b, c, d), grid.move_cost((a, b), (c, d)))
                out.append(total)
            return out
        if grid.weighted:
            w = grid.weights
            lengths = [float(0.5 * (w[p[:-1, 0], p[:-1, 1]] + w[p[1:, 0], p[1:, 1]]).sum()) if len(p) > 1 else 0.0
                       for p in paths]
        else:
            lengths = [float(len(p) - 1) for p in paths]
    else:
        rep = _report_of(plan_or_report)
        if not rep or "steps" not in rep:
            raise InstanceError("mcpp_costs needs a plan (with paths) or a checker report with 'steps'")
        lengths = [float(v) for v in (rep.get("weighted_lengths") if grid.weighted else rep["steps"])]
    return [v / 4 for v in lengths] if unit == "mip-mcpp" else lengths


def mcpp_makespan(instance: Instance, plan_or_report: Any) -> float:
    """The makespan of a (checked) plan in the published unit of the instance: the largest of
    :func:`mcpp_costs`.  On unweighted MIP-MCPP maps this is fine moves / 4."""
    return max(mcpp_costs(instance, plan_or_report))


def closed_routes(instance: Instance, plan: Any) -> list[np.ndarray]:
    """Each robot's path followed by a shortest way back to its start (the published planners' closed
    routes, which a robot can repeat); paths that already end at their start are kept as they are."""
    from ..paths.astar import astar

    out = []
    for p in _paths_of(plan):
        first, last = (int(p[0, 0]), int(p[0, 1])), (int(p[-1, 0]), int(p[-1, 1]))
        if first == last:
            out.append(p)
            continue
        back = astar(instance.grid, last, first, weighted=instance.grid.weighted)
        out.append(np.vstack([p, np.asarray(back[1:], dtype=np.int64)]))
    return out


class _Paths:
    def __init__(self, paths: list[np.ndarray]) -> None:
        self.paths = paths
        self.report = None


def mcpp_summary(instance: Instance, plan_or_report: Any) -> dict | None:
    """The published-unit figures of a plan: ``{"unit", "makespan", "costs", "open_makespan",
    "definition"}``, or ``None`` for an instance that is not a published mcpp instance.

    ``makespan`` is what the published tables report: the longest **closed** route (a robot that does not
    end where it started is charged its shortest way back).  ``open_makespan`` is the longest path as
    planned (the checker's cover time, in the same unit).
    """
    unit = instance.extra.get("unit")
    if unit not in UNITS:
        return None
    open_costs = mcpp_costs(instance, plan_or_report)
    if _paths_of(plan_or_report) is not None:
        costs = mcpp_costs(instance, _Paths(closed_routes(instance, plan_or_report)))
    else:
        costs = open_costs
    return {"unit": unit, "makespan": max(costs), "costs": costs, "open_makespan": max(open_costs),
            "definition": UNITS[unit]}


