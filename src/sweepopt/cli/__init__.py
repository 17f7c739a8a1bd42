"""The ``sweepopt`` command line: thin wrappers over the Python API.

Every subcommand lives in its own module with ``add_parser(subparsers)`` and ``run(args) -> int``.
Errors the user can fix become one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .._version import __version__
from ..errors import SweepoptError
from . import bench_cmd, check_cmd, common, cover_cmd, minrobots_cmd, sweep_cmd

__all__ = ["main", "build_parser"]

# the subcommands, one module each, in the order of --help
SUBCOMMANDS = [cover_cmd, sweep_cmd, minrobots_cmd, check_cmd, bench_cmd]


def build_parser() -> argparse.ArgumentParser:
    parser = common.OneLineParser(
        prog="sweepopt",
        description="Plan surveillance coverage and security sweeps for robot teams, and check any plan.",
    )
    parser.add_argument("--version", action="version", version=f"sweepopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=common.OneLineParser)
    for mod in SUBCOMMANDS:
        mod.add_parser(sub)
    return parser


#: the library's name of a value -> the option that gave it on the command line
_FLAGS = {"time_limit": "--time-limit", "sensor.range": "--range", "gap": "--gap", "seed": "--seed",
          "max_rounds": "--max-rounds"}


def _as_flag(message: str, args) -> str:
    """``message`` with the library's name of the value it starts with (``time_limit must be > 0 ...``) put as
    the option the user typed (``--time-limit``), when that option was given; a value from an instance file keeps
    its file name."""
    for name, flag in _FLAGS.items():
        attr = flag.lstrip("-").replace("-", "_")
        if message.startswith(name + " ") and getattr(args, attr, None) is not None:
            return flag + message[len(name):]
    return message


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # name the subcommand whose options they are not, as its own usage errors do
        sub = f"sweepopt {args.command}" if getattr(args, "command", None) else "sweepopt"
        parser.exit(2, f"{sub}: error: unrecognized arguments: {' '.join(extra)} (see {sub} --help)\n")
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.run(args) or 0)
    except SweepoptError as e:
        print(f"sweepopt {args.command}: error: {_as_flag(str(e), args)}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a command that stopped reading (e.g. head)
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print(f"sweepopt {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
