"""``sweepopt check PLAN``: re-check a plan file from scratch with the one checker."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..check import check
from ..errors import PlanFormatError
from ..instance import load_instance
from ..io.maps import load_grid
from ..plan import read_plan
from .common import emit, format_report


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check", help="re-check a plan file from scratch and print its report",
                       description="Replay a sweepopt.plan/1 file on its map and print the checker's report. "
                                   "Exit code 0 if the plan is valid, 1 if not, 2 on bad input.")
    p.add_argument("plan", help="plan file (JSON)")
    p.add_argument("--map", help="map or instance to check against (default: the plan's map.source)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object on stdout")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    plan = read_plan(args.plan)
    if not args.map and not (plan.map_source and Path(plan.map_source).exists()):
        where = f"its map {plan.map_source} is not found" if plan.map_source else "it names no map"
        raise PlanFormatError(f"{args.plan}: {where}: give the map to check against with --map MAP")
    # the map loaded once: the checker judges on it, and its digest is compared with the plan's
    grid = load_instance(args.map).grid if args.map else load_grid(Path(plan.map_source))
    report = check(plan, grid)
    d = report.to_dict()
    stored = plan.report
    agrees = None
    if stored is not None:
        figures = ("makespan", "coverage") if plan.kind == "coverage" else ("secure", "mission_time")
        # a stored report of the other kind (or of none of its figures) cannot agree with this check
        agrees = all(k in stored and stored[k] == d.get(k) for k in ("valid",) + figures)
        d["matches_stored_report"] = agrees
    made_on = plan.meta.get("map_digest") if isinstance(plan.meta, dict) else None
    checked_on = grid.digest
    if made_on is not None:
        d["map_matches"] = made_on == checked_on
    text = format_report(d, title=f"{args.plan}: {plan.kind} plan, {plan.n_robots} robots, method {plan.method}")
    if agrees is False:
        text += "\n  note: the report stored in the file differs from this check"
    if made_on is not None and made_on != checked_on:
        text += (f"\n  note: the map checked on (digest {checked_on}) is not the one the plan was made on "
                 f"({made_on}): it was edited, or another map was given")
    # the report's fields stay at the top level (as before), and sit under "report" too, where cover and
    # sweep --json put them, so that one script reads all three
    emit(args, {**d, "report": report.to_dict()}, text)
    return 0 if report.valid else 1
