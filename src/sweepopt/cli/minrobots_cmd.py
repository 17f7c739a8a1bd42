"""``sweepopt min-robots MAP --range R``: both team bounds of a sweep, and with ``--certify`` the least
team whose plan the checker accepts."""

from __future__ import annotations

import argparse

from ..instance import DIRECTIONS, load_instance
from .common import emit, unused_note

__all__ = ["add_parser", "run"]


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("min-robots", help="team bounds for a security sweep (row scan, assignment), and a "
                                          "certified least team",
                       description="The row scan: a zone (run of free cells) of width w needs ceil(w / (2R + 1)) "
                                   "robots, the team the largest sum over one line (the paper's estimate, not a "
                                   "proof).  The assignment bound: the most robots the clearing order of the zone "
                                   "graph must hold at once (the least team the milp method accepts).  With "
                                   "--certify, milp plans for N = the assignment bound, N + 1, ... are checked "
                                   "until one is secure.")
    p.add_argument("instance", help="map file (.map, .txt, .png) or instance file (.toml)")
    p.add_argument("--range", "-r", type=int, help="sensor range R in cells (default: the instance's)")
    p.add_argument("--direction", "-d", choices=DIRECTIONS + ("best",),
                   help="sweep direction, or best: the one with the smallest assignment bound (default: the "
                        "instance's)")
    p.add_argument("--certify", action="store_true",
                   help="search the least team whose milp plan the checker accepts")
    p.add_argument("--max-robots", type=int, help="--certify: the largest team tried (default: 1.5 x the larger "
                                                  "bound)")
    p.add_argument("--time-limit", type=float,
                   help="--certify: seconds for the whole search (default: 300)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    p.set_defaults(run=run)


def _where(set_by: dict) -> str:
    axis = next((k for k in ("row", "column") if k in set_by), None)
    if axis is None:
        return ""
    what = "the line" if set_by.get("kind") == "line" else "a pocket it opens"
    return (f"  set by {axis} {set_by[axis]} ({what}, stage {set_by['stage']}): {set_by['guards']} "
            f"zone{'s' if set_by['guards'] != 1 else ''} held at once")


CERTIFY_SECONDS = 300.0
"""The whole --certify search's default time limit."""


def run(args: argparse.Namespace) -> int:
    from ..sweep import best_direction, certify_team, plan_bounds  # loaded on use, as in `sweep`
    from ..sweep.setup import require_range

    inst = load_instance(args.instance, range=args.range)
    if args.certify:
        require_range(inst.sensor.range)
    direction = args.direction or inst.direction
    b = best_direction(inst) if direction == "best" else plan_bounds(inst, direction, inst.starts)
    m = b.row_scan
    payload = {"map": inst.grid.source, **m.to_dict(), "row_scan": m.count, "assignment": b.assignment,
               "assignment_set_by": b.bound_line(), "stages": len(b.waves)}
    zones = ", ".join(f"{z.start}{'' if z.end == z.start else f'-{z.end}'} (width {z.width}, needs {z.need})"
                      for z in m.zones)
    along = "cols" if m.axis == "row" else "rows"
    lines = [f"{inst.name}: {m.count} robots at R = {m.radius} for a {b.direction} sweep (row scan)"
             + (" (direction best: the smallest assignment bound)" if direction == "best" else ""),
             f"  set by {m.axis} {m.line}: {len(m.zones)} zone{'s' if len(m.zones) != 1 else ''} ({along}) {zones}",
             f"assignment bound: {b.assignment} robots over {len(b.waves)} clearing stages"]
    if b.bound_line():
        lines.append(_where(b.bound_line()))
    if b.assignment < m.count:
        lines.append("  (below the row scan: the row scan counts pockets the line passes, and is not a true lower "
                     "bound)")
    code = 0
    note = unused_note(args, ("--max-robots", "--time-limit"), "apply", "applies", "only with --certify")
    if note and not args.certify:
        lines.append(note)
    if args.certify:
        if args.time_limit is None:
            args.time_limit = CERTIFY_SECONDS
        cert = certify_team(inst, b.direction, max_robots=args.max_robots, time_limit=args.time_limit)
        payload["certify"] = cert.to_dict()
        tried = ", ".join(f"{t['robots']} {'secure' if t['secure'] else 'not secure'}"
                          + (f" ({t['stopped']})" if not t["secure"] and t.get("stopped") else "") for t in cert.tries)
        if cert.robots is not None:
            p = cert.plan
            lines.append(f"certified: {cert.robots} robots, a secure milp plan (mission time "
                         f"{p.report['mission_time']}, distance {p.report['total_distance']}, waiting "
                         f"{p.report['total_waiting']}) in {cert.seconds:.1f} s")
        else:
            why = {"cap": f"up to the cap of {cert.cap} robots", "time": f"within {args.time_limit:g} s"}[cert.stopped]
            if cert.stopped == "cap" and cert.cap < b.assignment:
                why += (f", which is below the assignment bound of {b.assignment} (the fewest robots the milp "
                        f"method's clearing orders hold at once in this direction; another direction may need fewer): "
                        f"give --max-robots {b.assignment} or more")
            lines.append(f"not certified: no secure milp plan {why}")
            code = 1
        lines.append(f"  tried: {tried or 'none'}")
        if cert.starts_dropped:
            lines.append("  (the instance's starts and goals were dropped: they fix the team)")
    emit(args, payload, "\n".join(lines))
    return code
