"""Plans: one timed grid path per robot, and the ``sweepopt.plan/1`` JSON file format.

``paths[i][t]`` is the ``(row, col)`` of robot ``i`` at step ``t``; waits are repeated cells, so
``paths`` alone replays the plan.  A plan is plain data and survives a write-then-read unchanged.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from .errors import PlanFormatError
from .results import Report, SolveResult, json_default
from .sensor import Sensor
from .types import Cell, PathArray

__all__ = ["Plan", "PLAN_FORMAT", "KINDS", "read_plan", "write_plan"]

PLAN_FORMAT = "sweepopt.plan/1"
KINDS = ("coverage", "sweep")


def _as_path(p: Any, i: int) -> PathArray:
    try:
        raw = np.asarray(p)
    except ValueError:  # ragged nesting
        raise PlanFormatError(f"plan: path of robot {i} must be a list of [row, col] pairs") from None
    # cells are whole numbers: refuse 0.5 or true rather than truncating them into some other cell
    # ([true, 2] reads as an integer array, so booleans are looked for in the lists themselves)
    mixed = isinstance(p, (list, tuple)) and any(
        isinstance(v, bool) for cell in p for v in (cell if isinstance(cell, (list, tuple)) else (cell,)))
    if raw.size and (mixed or raw.dtype == bool or not np.issubdtype(raw.dtype, np.number)
                     or not np.all(np.isfinite(raw)) or not np.all(raw == np.round(raw))):
        raise PlanFormatError(f"plan: path of robot {i} must hold whole-number [row, col] cells")
    a = np.asarray(p, dtype=np.int64)
    if a.size == 0:
        raise PlanFormatError(f"plan: path of robot {i} is empty (it needs at least its start cell)")
    if a.ndim != 2 or a.shape[1] != 2:
        raise PlanFormatError(f"plan: path of robot {i} must be a list of [row, col] pairs")
    a = a.copy()
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Plan:
    """A timed path per robot, with the map, sensor and method that made it.

    ``map_shape`` is ``(height, width)``.  ``sync`` holds sweep plans' waypoints and sync lines;
    ``meta`` any method-specific data worth keeping (trees, timings); ``report`` the checker's
    :class:`~sweepopt.results.Report` once the plan has been checked (a dict in its JSON form is
    accepted and stored as a ``Report``); ``solver`` the :class:`~sweepopt.results.SolveResult` of the
    method's model, ``None`` for heuristics.
    """

    kind: str
    paths: tuple[PathArray, ...]
    sensor: Sensor
    map_shape: tuple[int, int]
    map_source: str | None = None
    method: str = "heuristic"
    sync: tuple[dict, ...] = ()
    meta: dict = field(default_factory=dict)
    report: Report | None = None
    solver: SolveResult | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise PlanFormatError(f"plan: kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if len(self.paths) == 0:
            raise PlanFormatError("plan: no robot paths")
        object.__setattr__(self, "paths", tuple(_as_path(p, i) for i, p in enumerate(self.paths)))
        object.__setattr__(self, "map_shape", (int(self.map_shape[0]), int(self.map_shape[1])))
        object.__setattr__(self, "sync", tuple(self.sync))
        if self.report is not None and not isinstance(self.report, Report):
            object.__setattr__(self, "report", Report.from_dict(self.report, kind=self.kind))
        if self.solver is not None and not isinstance(self.solver, SolveResult):
            object.__setattr__(self, "solver", SolveResult.from_dict(self.solver))

    def __repr__(self) -> str:
        """One line: what the plan is and what the checker and the solver said (the paths by their size)."""
        h, w = self.map_shape
        text = (f"Plan({self.kind!r}, method={self.method!r}, robots={self.n_robots}, horizon={self.horizon}, "
                f"map={h}x{w}" + (f" {self.map_source!r}" if self.map_source else ""))
        r = self.report
        if r is None:
            text += ", unchecked"
        else:
            text += f", checked: {'valid' if r.valid else 'INVALID'}"
            figures = ("coverage", "makespan") if self.kind == "coverage" else ("secure", "mission_time")
            text += "".join(f", {k}={r.metrics[k]:.4g}" if isinstance(r.metrics.get(k), float)
                            else f", {k}={r.metrics[k]}" for k in figures if k in r.metrics)
        if self.solver is not None:
            text += f", solver={self.solver.status}"
            if self.solver.gap is not None:
                text += f" gap {100 * self.solver.gap:.2f} %"
        source = self.meta.get("source") if isinstance(self.meta, dict) else None
        if source is not None:
            text += f", paths from {source}"
        return text + ")"

    @property
    def n_robots(self) -> int:
        return len(self.paths)

    @property
    def horizon(self) -> int:
        """Last step index ``T`` of the longest path (robots stay put after their last step)."""
        return max(len(p) for p in self.paths) - 1

    def positions(self, horizon: int | None = None) -> np.ndarray:
        """All positions as a ``(T + 1, N, 2)`` array, each path held at its last cell."""
        t_end = self.horizon if horizon is None else horizon
        out = np.empty((t_end + 1, self.n_robots, 2), dtype=np.int64)
        for i, p in enumerate(self.paths):
            k = min(len(p), t_end + 1)
            out[:k, i] = p[:k]
            out[k:, i] = p[-1]
        return out

    def cells(self, robot: int) -> list[Cell]:
        return [(int(r), int(c)) for r, c in self.paths[robot]]

    def with_report(self, report: Report | dict) -> "Plan":
        return replace(self, report=report)

    # -- serialisation ---------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "format": PLAN_FORMAT,
            "kind": self.kind,
            "map": {"source": self.map_source, "height": self.map_shape[0], "width": self.map_shape[1]},
            "sensor": self.sensor.to_dict(),
            "method": self.method,
            "paths": [p.tolist() for p in self.paths],
            "sync": list(self.sync),
            "meta": self.meta,
            "solver": None if self.solver is None else self.solver.to_dict(),
            "report": None if self.report is None else self.report.to_dict(),
        }

    @classmethod
    def from_dict(cls, d: dict) -> "Plan":
        if not isinstance(d, dict) or d.get("format") != PLAN_FORMAT:
            got = d.get("format") if isinstance(d, dict) else type(d).__name__
            raise PlanFormatError(f"plan: 'format' must be {PLAN_FORMAT!r}, got {got!r}")
        try:
            m = d["map"]
            meta, solver = _legacy_solver(d.get("meta") or {}, d.get("solver"))
            return cls(
                kind=d["kind"],
                paths=tuple(d["paths"]),
                sensor=Sensor(**d["sensor"]),
                map_shape=(m["height"], m["width"]),
                map_source=m.get("source"),
                method=d.get("method", "heuristic"),
                sync=tuple(d.get("sync") or ()),
                meta=meta,
                report=d.get("report"),
                solver=solver,
            )
        except KeyError as e:
            raise PlanFormatError(f"plan: missing field {e.args[0]!r}") from None
        except (TypeError, ValueError) as e:
            if isinstance(e, PlanFormatError):
                raise
            raise PlanFormatError(f"plan: {e}") from None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Plan):
            return NotImplemented
        return json.dumps(self.to_dict(), sort_keys=True, default=json_default) == json.dumps(
            other.to_dict(), sort_keys=True, default=json_default
        )

    __hash__ = None  # type: ignore[assignment]


def _legacy_solver(meta: dict, solver: Any) -> tuple[dict, Any]:
    """Plan files written before ``solver`` had its own field kept it in ``meta["solver"]``, with the
    bounds in ``meta["bounds"]`` (milp) or ``meta["split"]["global_bound"]`` (split-milp): read them
    into one :class:`SolveResult`."""
    if solver is not None or not isinstance(meta.get("solver"), dict):
        return meta, solver
    meta = dict(meta)
    old = dict(meta.pop("solver"))
    bounds = {k: v for k, v in (meta.pop("bounds", None) or {}).items() if k in ("lp", "trivial") and v is not None}
    if old.get("bound") is not None:
        bounds["solver"] = old["bound"]
    old["bounds"] = bounds
    return meta, old


def write_plan(plan: Plan, path: str | FsPath) -> None:
    """Write ``plan`` as ``sweepopt.plan/1`` JSON.

    Besides ``map.source`` (as given), the file records ``map.from_plan``: the map's path relative to the
    plan file's folder, so that the plan can be checked from any working directory.
    """
    d = plan.to_dict()
    src = plan.map_source
    if src and FsPath(src).exists():
        try:
            d["map"]["from_plan"] = os.path.relpath(FsPath(src).resolve(), FsPath(path).resolve().parent)
        except ValueError:  # another drive (Windows)
            pass
    text = json.dumps(d, default=json_default, separators=(",", ":"))
    FsPath(path).write_text(text + "\n")


def read_plan(path: str | FsPath) -> Plan:
    """Read a ``sweepopt.plan/1`` JSON file.

    When ``map.source`` does not exist from the working directory, the map is looked for through
    ``map.from_plan`` (relative to the plan file), as written by :func:`write_plan`.
    """
    p = FsPath(path)
    if not p.exists():
        raise PlanFormatError(f"{p}: plan file not found")
    try:
        d = json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise PlanFormatError(f"{p}: not JSON ({e})") from None
    except OSError as e:  # a folder, no permission
        raise PlanFormatError(f"{p}: cannot read the plan file ({e.strerror or e})") from None
    try:
        plan = Plan.from_dict(d)
    except PlanFormatError as e:
        raise PlanFormatError(f"{p}: {e}") from None
    rel = d["map"].get("from_plan") if isinstance(d.get("map"), dict) else None
    if plan.map_source and not FsPath(plan.map_source).exists() and rel:
        cand = p.resolve().parent / rel
        if cand.exists():
            plan = replace(plan, map_source=os.path.relpath(cand))
    return plan


def is_plan_file(path: "str | FsPath") -> bool:
    """Whether a file opens like a plan :func:`write_plan` wrote (its format tag in the first bytes)."""
    try:
        with FsPath(path).open("rb") as f:
            head = f.read(4096)
    except OSError:
        return False
    return head.lstrip(b"\xef\xbb\xbf \t\r\n").startswith(b"{") and PLAN_FORMAT.split("/")[0].encode() + b"/" in head
