"""Options several commands share, and the writing of their reports."""

from __future__ import annotations

import json
import sys

from armdyn._files import write_output
from armdyn.errors import UsageError

BACKEND_CHOICES = ("c", "llvm", "numpy")


def add_chain_options(parser, base_help: str = "base link (default: the URDF's root)",
                      tip_help: str = "tip link (default: the end of the only actuated path)",
                      xacro_help: str = "argument of a .xacro input (repeatable)") -> None:
    """--base, --tip, --xacro-arg."""
    parser.add_argument("--base", metavar="LINK", help=base_help)
    parser.add_argument("--tip", metavar="LINK", help=tip_help)
    parser.add_argument("--xacro-arg", metavar="NAME:=VALUE", action="append", default=[],
                        help=xacro_help)


def add_state_options(parser, samples: int, seed: int) -> None:
    """--samples, --seed."""
    parser.add_argument("--samples", type=int, default=samples,
                        help=f"random states (default {samples}, plus 6 hand-picked)")
    parser.add_argument("--seed", type=int, default=seed,
                        help=f"seed of the states (default {seed})")


def check_numbers(args, command: str) -> None:
    """--samples >= 0, --rtol and --atol >= 0, where the command has them (one line, exit 2)."""
    if getattr(args, "samples", 0) < 0:
        raise UsageError(f"armdyn {command}: --samples must be >= 0, got {args.samples}")
    if not (getattr(args, "rtol", 0) >= 0 and getattr(args, "atol", 0) >= 0):
        raise UsageError(f"armdyn {command}: --rtol and --atol must be >= 0")


def add_backend_option(parser) -> None:
    """--backend."""
    parser.add_argument("--backend", choices=BACKEND_CHOICES, default=None,
                        help="compiled backend (default: c when a compiler is found)")


def add_report_options(parser, what: str = "the report") -> None:
    """--rtol, --atol, --backend, --json, --junit: shared by validate and check."""
    from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL

    parser.add_argument("--rtol", type=float, default=DEFAULT_RTOL,
                        help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    parser.add_argument("--atol", type=float, default=DEFAULT_ATOL,
                        help=f"absolute floor (default {DEFAULT_ATOL:g})")
    add_backend_option(parser)
    parser.add_argument("--json", metavar="PATH", help=f"write {what} as JSON ('-': stdout)")
    parser.add_argument("--junit", metavar="PATH",
                        help="write JUnit XML, a testcase per quantity")


def xacro_args(args) -> dict:
    """``--xacro-arg name:=value`` options as a dict."""
    out = {}
    for item in getattr(args, "xacro_arg", None) or []:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise UsageError(f"--xacro-arg {item!r}: write NAME:=VALUE")
        out[name] = value
    return out


def load_arm(args):
    """The arm a command line names (URDF path, chain options, xacro arguments)."""
    from armdyn.arm import load_urdf

    return load_urdf(args.urdf, base=args.base, tip=args.tip, xacro_args=xacro_args(args))


def resolve_input(args, command: str):
    """(path, tip) of a command taking ``URDF`` or ``--robot NAME`` (exactly one)."""
    if (args.urdf is None) == (args.robot is None):
        raise UsageError(f"armdyn {command}: give a URDF path or --robot NAME (one of them)")
    if args.robot is None:
        return args.urdf, args.tip
    from armdyn.urdf.example_robots import DEFAULT_TIPS, robot_urdf

    return robot_urdf(args.robot), args.tip or DEFAULT_TIPS.get(args.robot)


def write_reports(result, args) -> None:
    """Write ``result.to_json()`` and ``result.to_junit()`` where --json/--junit say
    (``--json -``: standard output, and the table goes to standard error)."""
    if args.json:
        text = json.dumps(result.to_json(), indent=2) + "\n"
        if args.json == "-":
            sys.stdout.write(text)
        else:
            write_output(args.json, text, "--json")
    if args.junit:
        write_output(args.junit, result.to_junit(), "--junit")
