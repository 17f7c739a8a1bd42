"""``sweepopt sweep INSTANCE``: plan a security sweep, check it, repair it, write plan and figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..instance import DIRECTIONS
from ..sweep import sweep
from .common import footer, add_instance_args, emit, format_report, instance_from_args, progress_bar, write_outputs


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="plan a security sweep (line of robots), check and repair it",
                       description="The paper's multi-robot line sweep: lanes, sync lines, cooperative A*, the "
                                   "exact contamination checker and the repair loop.  Exit code 0 when the sweep "
                                   "is secure, 1 when the plan is not, 2 on bad input.")
    add_instance_args(p, robots_help="team size (default: the row-scan minimum)")
    p.add_argument("--direction", "-d", choices=DIRECTIONS, help="sweep direction (default: the instance's)")
    p.add_argument("--max-rounds", type=int, help="repair rounds at most (default: the instance's)")
    p.add_argument("--time-limit", type=float, default=300.0,
                   help="seconds for the repair loop: no new round starts after it (default: 300)")
    p.add_argument("--animate", type=Path, help="write a GIF of the contaminated area step by step")
    p.set_defaults(run=run)


def _plot(plan, path, grid) -> None:
    from ..plotting.sweep import plot_sweep, save_sweep_figure

    save_sweep_figure(plot_sweep(plan, grid), path)


def run(args: argparse.Namespace) -> int:
    inst = instance_from_args(args, direction=args.direction, max_rounds=args.max_rounds)
    bar = progress_bar(args)
    try:
        plan = sweep(inst, robots=args.robots, time_limit=args.time_limit, progress=bar)
    finally:
        bar.close()
    written = write_outputs(args, plan, plot=lambda pl, path: _plot(pl, path, inst.grid))
    if args.animate:
        from ..plotting.sweep import animate_sweep

        animate_sweep(plan, inst.grid, args.animate)
        written.append(str(args.animate))
    rep = dict(plan.report)
    meta = plan.meta
    rounds = meta.get("rounds", [])
    payload = {"instance": inst.name, "method": plan.method, "robots": plan.n_robots,
               "min_robots": meta.get("min_robots"), "range": inst.sensor.range,
               "direction": meta.get("direction"), "rounds": rounds, "sync": list(plan.sync),
               "report": rep, "timings": meta.get("timings", {}), "written": written}
    secure = bool(rep.get("secure"))
    verdict = "SECURE" if secure and rep.get("valid") else "NOT SECURE"
    lines = [
        f"{inst.name}: {verdict} sweep {meta.get('direction')}, R = {inst.sensor.range}",
        f"  robots: {plan.n_robots} (row-scan bound {meta.get('min_robots')})",
        f"  repair rounds: {len(rounds)}, sync lines: {meta.get('sync_lines')}"
        + (f", stopped: {meta['stopped']}" if meta.get("stopped") and not secure else ""),
        f"  mission time: {rep.get('mission_time')}, distance: {rep.get('total_distance')}, "
        f"waiting: {rep.get('total_waiting')}",
    ]
    if meta.get("unreachable_cells"):
        lines.append(f"  unreachable free cells (not in the robots' area): {meta['unreachable_cells']}")
    text = "\n".join(lines) + "\n" + format_report(rep)
    text += footer(meta.get("timings", {}), written)
    emit(args, payload, text)
    return 0 if rep.get("valid") else 1
