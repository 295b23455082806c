"""``armdyn robots``: every robot ``--robot NAME`` takes, with the chain armdyn picks for each.

The list is example-robot-data's, read at run time (:func:`~armdyn.urdf.example_robots.
robot_names`: every loader with a URDF), so that it is the list ``--robot`` accepts and the
one an unknown name's error counts. Each robot is loaded as ``--robot NAME`` would load it
(chain only, nothing compiled) and listed with its joints, base and default tip; a robot whose
actuated paths branch (two arms, a hand's fingers, legs) needs ``--tip``. A robot that
example-robot-data gives a free-flyer root joint (legged, flying) is marked: armdyn fixes
its root link, so ``--tip`` picks one leg or arm with the body held still.

``armdyn robots --validate`` runs the sweep of :mod:`armdyn.cli._sweep` instead: ``armdyn
validate --robot NAME`` with no other option on each robot, in a process of its own, one line
per run (PASS, FAIL or REFUSED, dof, build and wall seconds, worst error, reason).
"""

from __future__ import annotations

import json
import sys
import warnings

from armdyn._files import write_output
from armdyn.cli._sweep import (
    DEFAULT_SWEEP_SAMPLES,
    DEFAULT_TIMEOUT,
    HEADER,
    sweep_document,
    sweep_markdown,
    sweep_robots,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import ChainSelectionError, URDFError, UsageError
from armdyn.loading import load_urdf
from armdyn.urdf.example_robots import free_flyer, robot_names, robot_urdf

HELP = "list the robots --robot NAME takes, with their joints (the whole tree)"


def add_arguments(parser) -> None:
    """``armdyn robots [--validate [--only NAMES] [--samples N] [--timeout S] ...]``."""
    parser.description = ("List every robot of example-robot-data that --robot NAME takes "
                          "(needs armdyn[robots]), with the chain armdyn picks for each; with "
                          "--validate, run armdyn validate --robot NAME on each instead.")
    parser.add_argument("--validate", action="store_true",
                        help="validate every robot against Pinocchio (armdyn validate with no "
                             "other option, a process each with an empty model cache): one "
                             "line per robot, PASS/FAIL/REFUSED; exit 0 (a measurement)")
    parser.add_argument("--only", metavar="NAME,...",
                        help="with --validate: these robots only (comma-separated)")
    parser.add_argument("--samples", type=int, default=DEFAULT_SWEEP_SAMPLES,
                        help=f"with --validate: random states per robot (default "
                             f"{DEFAULT_SWEEP_SAMPLES}, plus 6 hand-picked)")
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, metavar="S",
                        help=f"with --validate: seconds per robot before it is killed and "
                             f"counted a FAIL (default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--json", metavar="PATH",
                        help="with --validate: write the rows as JSON ('-': stdout)")
    parser.add_argument("--markdown", metavar="PATH",
                        help="with --validate: write the table as markdown")


def run(args) -> int:
    """The list of robots, or with ``--validate`` the sweep."""
    if args.validate:
        return _validate_all(args)
    for option in ("only", "json", "markdown"):
        if getattr(args, option) is not None:
            raise UsageError(f"armdyn robots: --{option} goes with --validate")
    return _list()


def _validate_all(args) -> int:
    """Validate each robot, a line each as it is done; write --json and --markdown."""
    if not 0 <= args.samples <= 10_000:
        raise UsageError(f"armdyn robots: --samples must be in 0..10000, got {args.samples}")
    if not args.timeout > 0:
        raise UsageError(f"armdyn robots: --timeout must be > 0 s, got {args.timeout}")
    names = ([name.strip() for name in args.only.split(",") if name.strip()]
             if args.only else None)
    stream = sys.stderr if args.json == "-" else sys.stdout
    print(HEADER, file=stream, flush=True)
    rows = sweep_robots(names, args.samples, args.timeout,
                        on_row=lambda row: print(row.line(), file=stream, flush=True))
    document = sweep_document(rows, args.samples, args.timeout, every_robot=names is None)
    counts = document["counts"]
    print(f"{sum(counts.values())} robots: {counts['PASS']} PASS, {counts['FAIL']} FAIL, "
          f"{counts['REFUSED']} REFUSED (default runs)", file=stream)
    if args.json == "-":
        sys.stdout.write(json.dumps(document, indent=1) + "\n")
    elif args.json:
        write_output(args.json, json.dumps(document, indent=1) + "\n", "--json")
    if args.markdown:
        write_output(args.markdown, sweep_markdown(document), "--markdown")
    return ExitCode.OK


def _list() -> int:
    """Print one line per robot, and a note on free-flyer robots.

    Each line: name, base in example-robot-data, joints of the whole robot, base -> tip (a
    tree: its number of ends), or why it is not loadable.
    """
    names = robot_names()
    lines = [f"{'robot':<28} {'base':<10} {'joints':>6}  model (base -> tip, or a tree)"]
    for name in names:
        kind = "free-flyer" if free_flyer(name) else "fixed"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chain = load_urdf(robot_urdf(name)).chain
        except ChainSelectionError as exc:
            several = exc.element == "tip link" and exc.name is None
            why = ("several actuated paths: give --tip LINK" if several else
                   f"{exc.element} '{exc.name}' {exc.problem}")
            if kind == "free-flyer" and exc.element == "base link" and not several:
                why += " (--root-joint free-flyer: one floating body)"  # a drone
            lines.append(f"{name:<28} {kind:<10} {'-':>6}  {why}")
        except URDFError as exc:
            lines.append(f"{name:<28} {kind:<10} {'-':>6}  not loadable: {exc.problem}")
        else:
            shape = (f"{chain.base} -> {chain.tip}" if chain.is_serial else
                     f"{chain.base}: a tree, {len(chain.tips)} ends")
            lines.append(f"{name:<28} {kind:<10} {chain.dof:>6}  {shape}")
    lines.append(f"{len(names)} robots. free-flyer: example-robot-data gives the robot a "
                 "floating root joint; armdyn holds its root link fixed (--tip picks a limb, "
                 "--tips several).")
    print("\n".join(lines))
    return ExitCode.OK
