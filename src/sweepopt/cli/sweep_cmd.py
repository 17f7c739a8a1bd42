"""``sweepopt sweep INSTANCE``: plan a security sweep with a method, check it, write plan and figures."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import RoutingError
from ..instance import DIRECTIONS
from ..registry import SWEEP_DEFAULT as DEFAULT_METHOD, SWEEP_METHODS as METHODS
from .common import (footer, add_instance_args, check_outputs, emit, format_report, instance_from_args, progress_bar,
                     unused_note, write_outputs)

__all__ = ["add_parser", "run", "report_lines"]

DEFAULT_TIME_LIMIT = 300.0


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="plan a security sweep (line of robots) and check it",
                       description="A multi-robot line sweep, judged by the exact contamination checker.  Methods: "
                                   "milp (default: zone graph, robot-to-zone assignment MILP, a line kept by "
                                   "construction), heuristic (the paper's sync lines, cooperative A* and repair "
                                   "loop), best (both; the checker's best is kept).  Exit code 0 when the sweep is "
                                   "secure, 1 when the plan is not, 2 on bad input.")
    add_instance_args(p, robots_help="team size (default: the method's bound: milp the assignment bound, "
                                     "heuristic the row scan)")
    p.add_argument("--method", "-m", default=DEFAULT_METHOD,
                   help=f"{', '.join(METHODS.keys())} (default: {DEFAULT_METHOD})")
    p.add_argument("--direction", "-d", choices=DIRECTIONS + ("best",),
                   help="sweep direction, or best: the one that needs the fewest robots, then the shortest "
                        "mission (default: the instance's)")
    p.add_argument("--max-rounds", type=int, help="heuristic: repair rounds at most (default: the instance's)")
    p.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT,
                   help=f"seconds for the whole plan, any method; the best plan found by then comes back, "
                        f"labelled (default: {DEFAULT_TIME_LIMIT:g}; the heuristic finishes the repair round "
                        f"under way)")
    p.add_argument("--animate", type=Path, help="write a GIF of the contaminated area step by step")
    p.add_argument("--plot-zones", type=Path, help="write a figure of the zone graph over the map (PNG)")
    p.set_defaults(run=run)


def _plot(plan, path, grid) -> None:
    from ..plotting.sweep import plot_sweep, save_sweep_figure

    save_sweep_figure(plot_sweep(plan, grid), path)


#: why compaction stopped (``sweep.compact``), as the report says it
COMPACTION_STOPS = {"converged": "converged", "slow": "stopped: its last passes gained little",
                    "time": "stopped by the time limit", "passes": "stopped at its pass limit"}


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def _gap(g) -> str:
    return "-" if g is None else f"{max(float(g), 0.0):.2%}"


def _set_by(where: dict) -> str:
    if not where:
        return ""
    axis = next((k for k in ("row", "column") if k in where), None)
    what = "the line" if where.get("kind") == "line" else "a pocket it opens"
    return f" at {axis} {where[axis]} ({what}, stage {where.get('stage')})" if axis else ""


def swept_direction(plan) -> str | None:
    """The way the plan's line went (:func:`sweepopt.frame.swept_direction`), ``None`` without a direction."""
    from ..frame import DIRECTIONS, swept_direction as swept

    direction = plan.meta.get("direction")
    return swept(plan.paths, plan.map_shape, direction) if direction in DIRECTIONS else direction


def report_lines(plan, inst, travel: str | None = None) -> list[str]:
    """The sweep-specific lines of the text report (the checker's lines follow them)."""
    from ..sweep.executor import STALLS

    rep, meta = plan.report, plan.meta
    bounds = meta.get("bounds") or {}
    secure = bool(rep.get("valid"))
    travel = swept_direction(plan) if travel is None else travel
    lines = [
        f"{inst.name}: {'SECURE' if secure else 'NOT SECURE'} sweep {meta.get('direction')}"
        + (f" (the line went {travel}: the clearing starts from the given starts; its lines are "
           f"those of the {meta.get('direction')} frame)" if travel != meta.get("direction") else "")
        + f", R = {inst.sensor.range}, method {plan.method}",
        f"  robots: {plan.n_robots}"
        + (f" of the {meta['robots_asked']} asked, all the plan could use" if meta.get("robots_asked") else "")
        + f" (row-scan bound {bounds.get('row_scan', meta.get('min_robots'))}, assignment "
        f"bound {_fmt(bounds.get('assignment'))}{_set_by(bounds.get('assignment_set_by') or {})})",
        f"  mission time: {rep.get('mission_time')}, distance: {rep.get('total_distance')}, "
        f"waiting: {rep.get('total_waiting')}",
    ]
    ranked = meta.get("directions_ranked")
    if ranked and len(ranked) < 4:
        lines.append(f"  direction best: {len(ranked)} of the 4 directions ranked within the time limit "
                     f"({', '.join(ranked)}); give more time to rank all four")
    tried = meta.get("directions_tried")
    if tried:
        shown = [f"{t['direction']} (error: {t['error']})" if t.get("error") else
                 f"{t['direction']} ({'secure' if t['secure'] else 'not secure'}, {t['robots']} robots, "
                 f"mission time {t['mission_time']})" for t in tried]
        lines.append(f"  direction best: the least row-scan count ({tried[0]['row_scan']}) in {len(tried)} "
                     f"direction{'s' if len(tried) != 1 else ''}, each planned: {'; '.join(shown)}; kept "
                     f"{meta.get('direction')}")
    a = meta.get("assignment")
    if a:
        lines.append(f"  assignment MILP{' (' + a['kind'] + ')' if a.get('kind') else ''}: "
                     f"{a.get('columns')} columns ({a.get('integer_columns')} integer), "
                     f"{a.get('rows')} rows, {a.get('stages')} stages; status {a.get('status')}, "
                     f"{_fmt(a.get('time'))} s, gap {_gap(a.get('gap'))}, transfers {a.get('transfers')}")
    tm = meta.get("timing")
    if tm:
        lines.append(f"  timing LP: {tm.get('columns')} columns, {tm.get('rows')} rows; status {tm.get('status')}, "
                     f"{_fmt(tm.get('time'))} s, mission time of every stop {_fmt(tm.get('mission_time_bound'))}")
    if meta.get("clearing_order"):
        lines.append(f"  clearing order: {meta['clearing_order']}, {meta.get('stages')} stages")
        here = meta.get("direction")
        kind = (meta.get("assignment") or {}).get("kind")
        comp = meta.get("compaction") or {}
        # the tries are listed as the executor left them (before compaction)
        chosen = (here, meta["clearing_order"], kind, plan.n_robots,
                  comp["mission_before"] if comp.get("kept") else plan.report["mission_time"])
        others = [t for t in meta.get("teams") or [] if t.get("order")
                  and (t.get("direction", here), t["order"], t.get("assignment"), t["robots"],
                       t["mission_time"]) != chosen]
        if others:
            lines.append("  also tried: " + "; ".join(
                f"{t.get('direction', here)}, {t['order']}"
                + (f", {t['assignment']} assignment" if t.get("assignment") else "") + f", {t['robots']} robots: "
                f"{'secure' if t['secure'] else 'not secure'}, mission time {t['mission_time']}{_waiting(t)}"
                for t in others))
    if meta.get("pacing"):
        tried = meta.get("paced") or []

        def paced(t) -> str:
            return (t["pacing"] + (f", {t['lanes']} lanes" if t.get("lanes") else "")
                    + {"walk": ", chained by the walk", "timed": ", chained by arrival"}.get(t.get("chain"), "")
                    + (", spares unlinked" if t.get("links") == "cover" else ""))
        chosen = paced(meta)
        others = [t for t in tried if paced(t) != chosen]
        lines.append(f"  pacing: {chosen}"
                     + (" (also tried " + "; ".join(
                         f"{paced(t)}: {'secure' if t['secure'] else 'not secure'}, mission time {t['mission_time']}"
                         f"{_waiting(t)}" + (f", stalled: {t['stall']}" if t.get("stall") else "") for t in others)
                        + ")" if others else "")
                     + (f"; the relay was skipped: {meta['relay_skipped']}" if meta.get("relay_skipped") else ""))
    ex = meta.get("executor")
    if ex:
        lines.append(f"  executor: {ex.get('steps')} steps, holds {ex.get('holds')}, forced {ex.get('forced')}"
                     + (f" (first at steps {ex['forced_steps'][:5]})" if ex.get("forced_steps") else "")
                     + (f", detours {ex['detours']}" if ex.get("detours") else "")
                     + (f", reliefs {ex['reliefs']}" if ex.get("reliefs") else "")
                     + ((", stalled (after the area was clear: the checker finds it secure)" if secure else
                         ", stalled" + (f": {STALLS[ex['stall']]}" if ex.get("stall") in STALLS else ""))
                        if ex.get("stalled") else "") + (", hurried (time)" if ex.get("hurried") else ""))
    comp = meta.get("compaction")
    if comp:
        lines.append("  compaction: " + (
            f"{comp['passes']} passes, {comp['pulled']} moves pulled earlier: mission time "
            f"{comp['mission_before']} -> {comp['mission_after']}, waiting {comp['waiting_before']} -> "
            f"{comp['waiting_after']} ({COMPACTION_STOPS.get(comp['stopped'], comp['stopped'])}, "
            f"{_fmt(comp.get('seconds'))} s)" if comp.get("kept")
            else "nothing pulled earlier" + (f" ({COMPACTION_STOPS.get(comp['stopped'], comp['stopped'])})"
                                            if comp.get("stopped") not in (None, "converged") else "")))
    if "rounds" in meta:
        lines.append(f"  repair rounds: {len(meta['rounds'])}, sync lines: {meta.get('sync_lines')}")
    lines.append(f"  stopped: {meta.get('stopped')}")
    if meta.get("unreachable_cells"):
        lines.append(f"  unreachable free cells (not in the robots' area): {meta['unreachable_cells']}")
    look = meta.get("lookouts")
    if look and look.get("cells"):
        lines.append(f"  lookouts: {look['cells']} (cells that see the {look['pockets']} pockets off the swept area)")
    sealed = plan.report.get("sealed_cells") if plan.report is not None else None
    if sealed:
        lines.append(f"  sealed cells: {sealed} (no robot can reach or see them, so no plan can clear them; "
                     f"left out of 'secure')")
    cands = meta.get("candidates")
    if cands:
        lines.append(f"  candidates (chosen: {meta.get('chosen')}):")
        head = ["method", "secure", "robots", "direction", "T", "distance", "waiting", "stopped", "seconds"]
        keys = ["method", "secure", "robots", "direction", "mission_time", "total_distance", "total_waiting",
                "stopped", "seconds"]
        table = [head] + [[("yes" if r["secure"] else "NO") if k == "secure" else _fmt(r.get(k)) for k in keys]
                          for r in cands]
        widths = [max(len(row[j]) for row in table) for j in range(len(head))]
        for row in table:
            lines.append("    " + "  ".join(c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(row, widths))))
        for r in cands:
            if r.get("error"):
                lines.append(f"    {r['method']}: {r['error']}")
    return lines


def run(args: argparse.Namespace) -> int:
    from ..sweep import plan_bounds, sweep  # the planners load on use: `sweepopt check` and --help stay quick

    inst = instance_from_args(args, max_rounds=args.max_rounds)  # the heuristic reads max_rounds from it
    METHODS.check(args.method)
    check_outputs(args, figures=("plot", "plot_zones"), animations=("animate",), map_file=inst.grid.source)
    bar = progress_bar(args)
    try:
        plan = sweep(inst, args.method, robots=args.robots, direction=args.direction, time_limit=args.time_limit,
                     progress=bar)
    except RoutingError as e:  # the input is fine, the planner found no way: no sweep, so exit 1 (not secure)
        hint = "" if args.method == "milp" else " or --method milp"
        print(f"sweepopt sweep: no plan: {e}; try another team size (--robots), another --direction{hint}",
              file=sys.stderr)
        if args.json:
            print(json.dumps({"instance": inst.name, "method": args.method, "secure": False, "plan": None,
                              "error": str(e)}))
        return 1
    finally:
        bar.close()
    written = write_outputs(args, plan, plot=lambda pl, path: _plot(pl, path, inst.grid))
    if args.plot_zones:
        from ..plotting.sweep import save_sweep_figure
        from ..plotting.zonegraph import plot_zone_graph

        save_sweep_figure(plot_zone_graph(plan_bounds(inst, plan.meta["direction"], inst.starts), inst.grid),
                          args.plot_zones)
        written.append(str(args.plot_zones))
    if args.animate:
        from ..plotting.sweep import animate_sweep

        animate_sweep(plan, inst.grid, args.animate)
        written.append(str(args.animate))
    rep = plan.report.to_dict() if hasattr(plan.report, "to_dict") else dict(plan.report)
    meta = plan.meta
    travel = swept_direction(plan)  # once, for the text and the JSON
    # everything the text report shows (the tries of "also tried" are "teams"), as data
    keep = ("bounds", "assignment", "timing", "clearing_order", "teams", "pacing", "stops", "lanes", "chain", "links",
            "compaction", "relay_skipped", "directions_ranked", "paced", "executor",
            "zone_graph", "stages", "stopped", "rounds", "sync_lines", "candidates", "chosen", "unreachable_cells",
            "lookouts", "direction_chosen_by", "directions_tried")
    payload = {"instance": inst.name, "method": plan.method, "secure": bool(rep.get("valid")),
               "swept": travel,
               "robots": plan.n_robots, "min_robots": meta.get("min_robots"), "range": inst.sensor.range,
               "direction": meta.get("direction"), "mission_time": rep.get("mission_time"),
               "total_distance": rep.get("total_distance"), "total_waiting": rep.get("total_waiting"),
               **{k: meta[k] for k in keep if k in meta}, "sync": list(plan.sync), "report": rep,
               "timings": meta.get("timings", {}), "written": written}
    lines = report_lines(plan, inst, travel)
    if args.robots is None and inst.robots is not None and inst.starts is None and plan.n_robots != inst.robots:
        # one instance file serves both jobs: its team is the coverage's, the sweep sizes its own line
        lines.append(f"  note: the instance's robots = {inst.robots} is its coverage team; the sweep took the team it "
                     f"needs ({plan.n_robots}); give --robots {inst.robots} to sweep with that many")
    note = unused_note(args, ("--seed",), "do", "does", "not apply to the sweep (its planners draw no random numbers)")
    if note:
        lines.append(f"  {note}")
    text = "\n".join(lines) + "\n" + format_report(rep)
    text += footer(meta.get("timings", {}), written)
    emit(args, payload, text)
    return 0 if rep.get("valid") else 1


def _waiting(t: dict) -> str:
    """", waiting N" of a try that gives its waiting (plans written before it was recorded do not)."""
    return f", waiting {t['waiting']}" if t.get("waiting") is not None else ""
