"""``sweepopt min-robots MAP --range R``: the row-scan minimum team of a sweep, with the line that sets it."""

from __future__ import annotations

import argparse

from ..instance import DIRECTIONS, load_instance
from ..sweep import min_robots
from .common import emit


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("min-robots", help="row-scan minimum team for a security sweep",
                       description="Scan the map line by line across the sweep direction: a zone (run of free "
                                   "cells) of width w needs ceil(w / (2R + 1)) robots; the team needs the largest "
                                   "sum over one line.  A lower bound: whether it suffices is for the checker.")
    p.add_argument("instance", help="map file (.map, .txt, .png) or instance file (.toml)")
    p.add_argument("--range", "-r", type=int, help="sensor range R in cells (default: the instance's)")
    p.add_argument("--direction", "-d", choices=DIRECTIONS, help="sweep direction (default: the instance's)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    inst = load_instance(args.instance, range=args.range)
    direction = args.direction or inst.direction
    m = min_robots(inst.grid, inst.sensor, direction)
    payload = {"map": inst.grid.source, **m.to_dict()}
    zones = ", ".join(f"{z.start}-{z.end} (width {z.width}, needs {z.need})" for z in m.zones)
    along = "cols" if m.axis == "row" else "rows"
    text = (f"{inst.grid.name}: {m.count} robots at R = {m.radius} for a {direction} sweep\n"
            f"  set by {m.axis} {m.line}: {len(m.zones)} zone{'s' if len(m.zones) != 1 else ''} "
            f"({along}) {zones}")
    emit(args, payload, text)
    return 0
