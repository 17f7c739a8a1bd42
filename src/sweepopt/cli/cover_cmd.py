"""``sweepopt cover``: plan surveillance coverage, check it, write the plan and a figure."""

from __future__ import annotations

import argparse

from ..registry import COVER_METHODS as METHODS, methods
from ..instance import PREFERENCES, VARIANTS
from ..io.mcpp import mcpp_summary
from .common import (footer, add_instance_args, check_outputs, emit, format_report, instance_from_args, progress_bar,
                     unused_note, write_outputs)


def region_policy(text: str) -> str | int:
    """``--regions``: all, largest or a whole number M >= 1 (the M largest regions), as
    :func:`~sweepopt.coverage.stc.check_regions` takes it."""
    from ..coverage.stc import check_regions
    from ..errors import InstanceError

    try:
        return check_regions(text if not text.lstrip("-").isdigit() else int(text))
    except InstanceError:
        raise argparse.ArgumentTypeError(f"invalid regions policy {text!r}: give all, largest or a whole number >= 1"
                                         ) from None


def add_parser(sub: argparse._SubParsersAction) -> None:
    listing = "\n".join(f"  {name:<12} {about}" for name, about in methods("cover").items())
    p = sub.add_parser("cover", help="plan surveillance coverage paths and check them",
                       description="Spanning-tree coverage for a robot team (the paper's part 1) or a solver "
                                   "method; every plan is checked before it is reported.",
                       epilog=f"coverage methods:\n{listing}", formatter_class=argparse.RawDescriptionHelpFormatter)
    add_instance_args(p)
    p.add_argument("--method", "-m", help="coverage method, one of those listed below (default: the instance's)")
    p.add_argument("--variant", choices=VARIANTS, help="basic: obstacle-free mega-cells only; improved: every mega-cell with free space; "
                        "complete: improved, plus viewpoints so that every visible free cell is sensed")
    p.add_argument("--prefer", choices=PREFERENCES, help="edge preference of the spanning tree (fewer turns)")
    p.add_argument("--regions", type=region_policy, metavar="all|largest|M",
                   help="maps whose free space falls into separate regions: cover every region (all, the default), "
                        "as many of the largest as there are robots (largest), or the M largest with the whole team "
                        "shared among them (1: every robot in the largest region)")
    p.add_argument("--time-limit", type=float,
                   help="solver methods: time limit in seconds (best: for all its candidates together); "
                        "--variant complete then adds viewpoints within at most min(25 s, this) more")  # COMPLETE_TIME
    p.add_argument("--gap", type=float, help="solver methods: relative MIP gap to stop at")
    p.set_defaults(run=run)


def _settled(level: float, seconds: float, how: str | None = None) -> str:
    """One level the probe proved infeasible, and by which method (``config-lp``, ``branch-price`` or ``milp``)."""
    return f"T <= {level:g} infeasible at {seconds:.1f} s" + (f" ({how})" if how else "")


def _probe_line(probe: dict) -> str:
    """What the tree cover's bound probe settled, on the second core (see sweepopt.coverage.probe)."""
    lo, hi = probe.get("levels", [None, None])
    done = probe.get("infeasible") or []
    text = f"bound probe (second core): levels {lo:g} to {hi:g}; "
    if done:
        text += "; ".join(_settled(*entry) for entry in done)
    else:
        text += "none settled"
    lns = probe.get("lns")
    if lns:
        text += (f"; branch-and-price on neighbourhoods of the incumbent: {lns['start']:g} -> {lns['makespan']:g} "
                 f"({lns['tried']} tried, stopped: {lns['stopped']}, {lns['seconds']:.1f} s)")
    if probe.get("cover_level") is not None:
        text += f"; a cover of at most {probe['cover_level']:g} found"
    return text + f" ({probe.get('stopped', '')}, {probe.get('seconds', 0.0):.1f} s)"


def _bound_lines(bounds: dict) -> list[str]:
    """A line per bound the solver layer reports (six significant digits: PDLP's last ones are noise);
    a bound of 0 says nothing and is left to --json."""
    return [f"bound ({k}): {v:.6g}" if isinstance(v, float) else f"bound ({k}): {v}"
            for k, v in bounds.items() if k != "solver" and v != 0]


def _regroup_line(rg: dict) -> str:
    """What regrouping did to the local search's cover before the MIP (see sweepopt.coverage.regroup), and the
    neighbourhood search that took over when its makespan stalled."""
    own = rg.get("main_makespan", rg["makespan"])
    line = (f"regroup (MILP on groups of trees): {rg['start']:.6g} -> {own:.6g}, {rg['tried']} sub-models "
            f"({rg['proven']} proven), {rg['accepted']} accepted, stopped: {rg['stopped']} ({rg['seconds']:.1f} s)")
    b = rg.get("beside")
    if b and "makespan" in b:
        line += (f"; beside it, another seed: {b['makespan']:.6g}, {b['tried']} sub-models, stopped: {b['stopped']}"
                 + (", its cover kept" if rg.get("kept") == "beside" else ""))
    elif b:
        line += f"; the search beside it gave nothing ({b.get('stopped', '?')})"
    lns = rg.get("lns") or {}
    if lns.get("run"):
        rounds = rg.get("lns_rounds", 1)
        line += (f"; then branch-and-price on neighbourhoods of its cover"
                 + (f" ({rounds} rounds with regrouping between them; the last:" if rounds > 1 else ":")
                 + f" {lns['start']:g} -> {lns['makespan']:g} ({lns['tried']} tried, stopped: {lns['stopped']}, "
                 f"{lns['seconds']:.1f} s)" + (")" if rounds > 1 else ""))
    elif lns:
        line += f"; no neighbourhood search ({lns.get('reason', '?')})"
    return line


def _plot(plan, path, grid):
    from ..plotting import plot_coverage, save_figure

    save_figure(plot_coverage(plan, grid), path)


def _complete_lines(c: dict | None) -> list[str]:
    """What complete coverage added: viewpoints, the set cover's verdict, makespans, unseeable cells."""
    if not c:
        return []
    sc = c.get("set_cover") or {}
    out = [f"complete: {c['missed']} cells missed by the routes, {len(c['viewpoints'])} viewpoints added "
           f"({c['objective']} cover"
           + (f", set cover {sc['status']}, objective {sc['objective']:.6g}, bound {sc['bound']:.6g}, "
              f"gap {100 * (sc.get('gap') or 0):.2f} %" if sc.get("objective") is not None and sc.get("bound") is not None
              else "")
           + f"), makespan {c['makespan_before']} -> {c['makespan_after']}"]
    from ..coverage.complete import retoured  # loaded on use, as the planners are

    for f in c.get("retour") or []:
        if retoured(f):
            line = f"complete: cycle {f['cycle']} re-toured, {f['moves_before']} -> {f['moves_after']} cells"
        elif f.get("open_parts"):
            line = f"complete: cycle {f['cycle']} ({f['walk']} cells)"
        else:
            continue
        if f.get("open_parts"):
            line += (f"; its robots walk {f['walked']} of them, leaving out stretches whose cells other "
                     "stretches sense")
        out.append(line)
    bad = c.get("unseeable") or []
    if bad:
        shown = ", ".join(str(v) for v in bad[:10]) + (f" and {len(bad) - 10} more" if len(bad) > 10 else "")
        out.append(f"complete: {len(bad)} free cells no robot can see (no reachable cell senses them): {shown}")
    return out


def run(args: argparse.Namespace) -> int:
    from ..coverage import cover  # the planners load on use: `sweepopt check` and --help stay quick

    inst = instance_from_args(args, variant=args.variant, prefer=args.prefer, method=args.method,
                              time_limit=args.time_limit, gap=args.gap)
    METHODS.check(inst.method)
    check_outputs(args, map_file=inst.grid.source)
    bar = progress_bar(args)
    try:
        plan = cover(inst, progress=bar, regions=args.regions)
    finally:
        bar.close()
    written = write_outputs(args, plan, plot=lambda pl, path: _plot(pl, path, inst.grid))
    rep = plan.report.to_dict()
    solver = plan.solver
    payload = {"instance": inst.name, "method": plan.method, "robots": plan.n_robots,
               "range": inst.sensor.range, "report": rep, "timings": plan.meta.get("timings", {}),
               "solver": solver and solver.to_dict(), "written": written}
    lines = [f"{inst.name}: {plan.n_robots} robot{'s' if plan.n_robots != 1 else ''}, R = {inst.sensor.range}, "
             f"method {plan.method}"]
    note = unused_note(args, ("--time-limit", "--gap"), "do", "does", "not apply to the heuristic (it solves no "
                       "model); give a solver method (--method milp, split-milp, best)")
    if note and inst.method == "heuristic" and inst.variant != "complete":
        lines.append(note)
    if solver is not None:
        lines.append(f"solver ({solver.model or 'model'}): {solver.status}"
                     + (" (stopped at the gap target)" if solver.limit == "gap" else
                        f" (stopped by {solver.limit} limit)" if solver.limit else "")
                     + (f", objective {solver.objective:.6g}" if solver.objective is not None else "")
                     + (f", bound {solver.bound:.6g}" if solver.bound is not None else "")
                     + (f", gap {100 * solver.gap:.2f} %" if solver.gap is not None else "")
                     + f", {solver.time:.2f} s")
        from ..solve.highs import OVERRUN_PREFIX

        lines.extend(f"note: {part}" for part in solver.message.split("; ") if part.startswith(OVERRUN_PREFIX))
        if solver.status in ("no-solution", "error", "infeasible") and solver.message:
            lines.append(f"note: {solver.message}")
    mvc = plan.meta.get("model_vs_checked")
    if mvc:
        payload["model_vs_checked"] = mvc
        obj, estimate, mine = mvc.get("model_objective"), mvc.get("model_estimate"), mvc.get("checked")
        lines.append("model objective " + (f"{obj:.6g} ({mvc.get('model_unit', '-')}"
                                           + (f", about {estimate:.6g} fine steps" if estimate is not None else "") + ")"
                                           if obj is not None else "-")
                     + f"; checked {mvc.get('figure', 'makespan')} of the model's plan "
                     + (f"{mine:.6g}" if mine is not None else "-" + (f" ({mvc['reason']})" if mvc.get("reason") else ""))
                     + (f", of the heuristic's {mvc['heuristic']:.6g}" if mvc.get("heuristic") is not None else "")
                     + f"; plan kept: {mvc['kept']}'s"
                     + (f" ({mvc['reason']})" if mvc.get("reason") and mine is not None else ""))
        lines.append(f"the bound is for {mvc['bound_for']}")
    budget = plan.meta.get("budget")
    if budget:
        lines.append(f"candidates: time limit {budget['time_limit']:g} s shared out, {budget['seconds']:.1f} s in all")
    solved = [r for r in plan.meta.get("regions", []) if "status" in r]  # milp, region by region
    if solved and plan.meta.get("source") != "heuristic":
        lines.append(f"regions ({len(solved)}, each on its own map): " + "; ".join(
            f"{r['robots']} robot{'s' if r['robots'] != 1 else ''}, {r['status']}"
            + (f" {r['objective']:.6g}" if r.get("objective") is not None else "")
            + (f", bound {r['bound']:.6g}" if r.get("bound") is not None else "") for r in solved)
            + ("" if plan.meta.get("rooted") else " (bounds for that sharing of the robots)"))
    for c in plan.meta.get("candidates", []):
        share = f" of its {c['budget']:.1f}" if c.get("budget") is not None else ""
        if c.get("error"):
            lines.append(f"candidate {c['method']}: error: {c['error']}")
        else:
            kept = f" (paths from {c['source']})" if c.get("source") and c["source"] != c["method"] else ""
            lines.append(f"candidate {c['method']}{kept}: makespan {c['makespan']}, "
                         f"coverage {100 * (c['coverage'] or 0):.2f} %"
                         + (", complete" if c.get("complete") else "")
                         + (f", {c['viewpoints']} viewpoints added" if c.get("viewpoints") is not None else "")
                         + f", checker {'PASSED' if c.get('valid') else 'FAILED'}"
                         + (f", solver {c['status']}" if c.get("status") else "") + f", {c['seconds']:.2f} s{share}"
                         + ("  <- chosen" if c["method"] == plan.meta.get("chosen") else ""))
    lines.extend(_complete_lines(plan.meta.get("complete")))
    lines.extend(_bound_lines(solver.bounds if solver is not None else {}))
    model = plan.meta.get("model") or {}
    if solver is not None and solver.bounds.get("lp") is None and model.get("lp_solver"):
        lines.append(f"bound (lp): none ({model['lp_solver']})")  # say why the relaxation gave none
    for key, line in (("regroup", _regroup_line), ("probe", _probe_line)):
        if (model.get(key) or {}).get("run"):
            payload[key] = model[key]  # --json carries what the text says of the side searches
            lines.append(line(model[key]))
    published = mcpp_summary(inst, plan)
    if published is not None:
        payload["published_unit"] = published
        lines.append(f"makespan in the {published['unit']} unit: {published['makespan']:.6g} closed, "
                     f"{published['open_makespan']:.6g} as planned ({published['definition']})")
    text = "\n".join(lines) + "\n" + format_report(rep)
    text += footer(plan.meta.get("timings", {}), written)
    emit(args, payload, text)
    return 0 if rep.get("valid") else 1
