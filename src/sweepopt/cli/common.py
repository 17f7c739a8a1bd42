"""What the subcommands share: the one-line error parser, instance options, output and progress."""

from __future__ import annotations

import argparse
import math
import os
import json
import sys
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from ..check import Report
from ..errors import SweepoptError
from ..instance import DIRECTIONS, PREFERENCES, VARIANTS, Instance, load_instance
from ..plan import Plan, write_plan

__all__ = [
    "OneLineParser",
    "add_instance_args",
    "instance_from_args",
    "emit",
    "progress_bar",
    "write_outputs",
    "format_report",
    "footer",
]


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line (exit code 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_instance_args(p: argparse.ArgumentParser, *, robots_help: str = "team size") -> None:
    p.add_argument("instance", help="instance file (.toml), map file (.map, .txt, .png) or published benchmark instance")
    p.add_argument("--robots", "-n", type=int, help=robots_help)
    p.add_argument("--range", "-r", type=int, help="sensor range R in cells")
    p.add_argument("--shape", choices=["square", "disc"], help="sensor footprint shape")
    p.add_argument("--occlusion", dest="occlusion", action="store_true", default=None, help="obstacles block the view (default)")
    p.add_argument("--no-occlusion", dest="occlusion", action="store_false", help="sense through obstacles")
    p.add_argument("--seed", type=int, help="random seed for tie-breaks (cover: also the alternate spanning trees)")
    p.add_argument("--out", "-o", type=Path, help="write the plan as sweepopt.plan/1 JSON")
    p.add_argument("--plot", type=Path, help="write a figure of the plan (its format by the name's ending: .png, .pdf, "
                                             ".svg, ...)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object on stdout")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar")


def instance_from_args(args: argparse.Namespace, **more: Any) -> Instance:
    """The instance with the command line's options; a ``--robots`` that the instance's starts or goals
    do not fit drops them, and a note on stderr says so."""
    over = dict(range=args.range, shape=args.shape, occlusion=args.occlusion, seed=args.seed)
    over.update(more)
    inst = load_instance(args.instance, **over)
    if args.robots is None:
        return inst
    out = inst.replace(robots=args.robots)
    for what in ("starts", "goals"):
        given = getattr(inst, what)
        if given is not None and getattr(out, what) is None:
            print(f"note: the instance gives {len(given)} {what} and --robots is {args.robots}: planned without "
                  f"{what} (give {args.robots} in the file to keep them)", file=sys.stderr)
    return out


class _Bar:
    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bars: dict[str, Any] = {}

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        from tqdm import tqdm

        bar = self.bars.get(stage)
        if bar is None:
            bar = self.bars[stage] = tqdm(total=total, desc=stage, file=sys.stderr, leave=False)
        bar.total = total
        bar.n = done
        bar.refresh()
        if done >= total:
            bar.close()
            del self.bars[stage]

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()
        self.bars.clear()


def progress_bar(args: argparse.Namespace) -> _Bar:
    """A tqdm-backed progress callback, on only when stderr is a terminal and output is for people."""
    return _Bar(enabled=sys.stderr.isatty() and not args.quiet and not args.json)


def _jsonable(o: Any) -> Any:
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def emit(args: argparse.Namespace, payload: dict, text: str) -> None:
    """Print the result: one JSON object with ``--json``, text for people otherwise."""
    if getattr(args, "json", False):
        print(json.dumps(payload, default=_jsonable))
    else:
        print(text)


def check_outputs(args: argparse.Namespace, *, figures: tuple[str, ...] = ("plot",),
                  animations: tuple[str, ...] = (), map_file: str | Path | None = None) -> None:
    """Before any planning: each output's folder exists, no output is an input (the instance, or the
    map file it names: ``map_file``) or another output, the plan is written as JSON, and each figure
    (animation) has an extension that matplotlib (Pillow, for frames) can write, so that a long run is
    not lost to a typo and no file is overwritten by mistake."""
    given = [("the instance", getattr(args, "instance", None)), ("the map the instance names", map_file)]
    inputs: dict[Path, str] = {}
    for what, p in given:
        if p and Path(p).exists():
            inputs.setdefault(Path(p).resolve(), what)  # a bare map is the instance itself

    def reads(real: Path) -> str | None:
        if real in inputs:
            return inputs[real]
        if real.exists():  # a hard link, or the same file by another name
            return next((what for p, what in inputs.items() if os.path.samefile(p, real)), None)
        return None

    claimed: dict[Path, str] = {}
    for flag in ("out",) + figures + animations:
        path = getattr(args, flag, None)
        if path is None:
            continue
        path = Path(path)
        name = "--" + flag.replace("_", "-")
        real = path.resolve()
        what = reads(real)
        if what is not None:
            raise SweepoptError(f"{name} {path} is {what} this command reads; give another file name")
        if real in claimed:
            raise SweepoptError(f"{name} and {claimed[real]} are the same file {path}; give each its own name")
        claimed[real] = name
        if path.is_dir():
            raise SweepoptError(f"cannot write {path}: it is a folder; give a file name")
        if not path.parent.is_dir():
            raise SweepoptError(f"cannot write {path}: No such file or directory")
        if flag == "out" and path.suffix.lower() != ".json":
            raise SweepoptError(f"--out {path}: a plan is written as sweepopt.plan/1 JSON; give a .json file name")
        ext = path.suffix.lower().lstrip(".")
        if flag in figures:
            from matplotlib.backend_bases import FigureCanvasBase

            known = sorted(FigureCanvasBase.get_supported_filetypes())
            if ext not in known:
                raise SweepoptError(f"--{flag.replace('_', '-')} {path}: a figure is written as one of "
                                    f"{', '.join('.' + k for k in known)}; give one of these extensions")
        elif flag in animations:
            from PIL import Image

            formats = Image.registered_extensions()
            known = sorted(e.lstrip(".") for e, f in formats.items() if f in Image.SAVE_ALL)
            if ext not in known:
                raise SweepoptError(f"--{flag.replace('_', '-')} {path}: an animation is written as one of "
                                    f"{', '.join('.' + k for k in known)} (.gif plays everywhere)")


def write_outputs(args: argparse.Namespace, plan: Plan, plot: Any = None) -> list[str]:
    """Write ``--out`` and ``--plot`` (via the callable ``plot(plan, path)``); return what was written."""
    written = []
    try:
        if getattr(args, "out", None):
            write_plan(plan, args.out)
            written.append(str(args.out))
        if getattr(args, "plot", None) and plot is not None:
            plot(plan, args.plot)
            written.append(str(args.plot))
    except OSError as e:  # a missing folder, no permission: the user's to fix, not a traceback
        raise SweepoptError(f"cannot write {e.filename or 'the output'}: {e.strerror or e}") from None
    return written


def footer(timings: dict, written: list[str]) -> str:
    """The closing lines of a text report: seconds per stage and the files written."""
    text = ""
    if timings:
        text += "\n  timings: " + ", ".join(f"{k} {v:.3f} s" for k, v in timings.items())
    if written:
        text += "\n  wrote: " + ", ".join(written)
    return text


_SKIP = {"uncovered", "violations", "steps", "moves", "turns", "weighted_lengths", "contaminated_cells"}


#: what a printed figure holds for, where its name alone could mislead
_FOR = {"stc_bound": "for plans that visit every sub-cell centre; others may be shorter",
        "lower_bound": "for any plan that senses every free cell"}


def format_report(report: dict | Report, title: str = "") -> str:
    """A few readable lines from a report dict: verdict first, then the scalar figures."""
    d = report.to_dict() if isinstance(report, Report) else report
    lines = [title] if title else []
    verdict = "PASSED" if d.get("valid") else "FAILED"
    cov = d.get("coverage")
    if d.get("kind") == "coverage" and d.get("valid") and isinstance(cov, float) and cov < 1.0:
        # PASSED says the moves are legal; a reader must not take it for "covered"
        def pct(x: float) -> str:  # rounded down: a share below 1 never reads 100.0 %
            return f"{math.floor(1000 * x) / 10:.1f} %"

        verdict += f" (every move legal; senses {pct(cov)} of the free cells"
        vis = d.get("coverage_visible")
        if isinstance(vis, (int, float)):
            verdict += f", {pct(vis)} of those a robot can see" if vis < 1.0 else ", all that a robot can see"
        verdict += ")"
    lines.append(f"checker: {verdict}")
    for k, v in d.items():
        if k in ("valid", "kind") or k in _SKIP or isinstance(v, (list, dict)):
            if isinstance(v, list) and k in ("steps", "moves", "turns") and v:
                lines.append(f"  {k}: min {min(v)}, max {max(v)}, total {sum(v)}")
            continue
        if v is None or (k.endswith("_truncated") and not v):
            continue  # nothing to say: no event of that kind, nothing cut short
        if isinstance(v, float):
            v = f"{v:.4g}"
        lines.append(f"  {k}: {v}" + (f" ({_FOR[k]})" if k in _FOR else ""))
    flicker = d.get("first_flicker")
    if isinstance(flicker, dict):
        n = flicker.get("n_cells", 0)
        lines.append(f"  first flicker at step {flicker.get('step')}: {n} cell{'s' if n != 1 else ''} seen at the step "
                     f"before lost at the line's edge (flickers are not violations)")
    first = d.get("first_recontamination")
    if d.get("secure") and isinstance(first, dict):
        n = d.get("breaches") or 0
        lines.append(f"  {n} breach{'es' if n != 1 else ''} swept clear again (first at step {first.get('step')}): "
                     f"the sweep ends secure, so they are not violations")
    viol = d.get("violations") or []
    counted: list = []
    if d.get("kind") == "coverage":  # DESIGN.md: a coverage plan's conflicts are counted, not violations
        counted = [v for v in viol if v.get("kind") in COUNTED_KINDS]
        viol = [v for v in viol if v.get("kind") not in COUNTED_KINDS]
    for items, head in ((viol, "violations"),
                        (counted, "conflicts, counted and not violations of a coverage plan")):
        if not items:
            continue
        lines.append(f"  {head} ({len(items)} listed):")
        for v in items[:10]:
            lines.append(f"    - {v['kind']} at step {v.get('time')}: {v.get('message', '')}")
        if len(items) > 10:
            lines.append(f"    ... and {len(items) - 10} more (see --json)")
    return "\n".join(lines)


COUNTED_KINDS = ("conflict", "swap")
"""Violation kinds a coverage report counts without failing the plan (DESIGN.md, "Exact semantics")."""


DIRECTION_CHOICES = DIRECTIONS
VARIANT_CHOICES = VARIANTS
PREFER_CHOICES = PREFERENCES


def unused_note(args: argparse.Namespace, flags: tuple[str, ...], plural: str, singular: str, why: str) -> str | None:
    """A note naming the ``flags`` (``--time-limit``, ...) given although they change nothing here:
    ``note: --a and --b {plural} {why}`` (``singular`` for one), or ``None`` when none was given."""
    given = [f for f in flags if getattr(args, f.lstrip("-").replace("-", "_"), None) is not None]
    if not given:
        return None
    return f"note: {' and '.join(given)} {plural if len(given) > 1 else singular} {why}"
