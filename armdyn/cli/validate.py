"""``armdyn validate``: compare the compiled model with Pinocchio."""

from __future__ import annotations

import sys

from armdyn.cli._options import (
    add_chain_options,
    add_report_options,
    add_state_options,
    check_numbers,
    resolve_input,
    write_reports,
    xacro_args,
)

HELP = "compare the model with Pinocchio"


def add_arguments(parser) -> None:
    """Options of ``armdyn validate URDF|--robot NAME``."""
    from armdyn.checks.validate import DEFAULT_SAMPLES, DEFAULT_SEED

    parser.add_argument("urdf", metavar="URDF", nargs="?")
    parser.add_argument("--robot", metavar="NAME",
                        help="a robot of example-robot-data by loader name (e.g. ur5, panda)")
    add_chain_options(parser)
    add_state_options(parser, DEFAULT_SAMPLES, DEFAULT_SEED)
    add_report_options(parser)


def run(args) -> int:
    """Print the table, write the reports; 0 when every quantity passes, else 1."""
    from armdyn.arm import load_urdf
    from armdyn.checks.validate import validate

    check_numbers(args, "validate")
    path, tip = resolve_input(args, "validate")
    arguments = xacro_args(args)
    arm = load_urdf(path, base=args.base, tip=tip, xacro_args=arguments)
    report = validate(arm, samples=args.samples, seed=args.seed, rtol=args.rtol, atol=args.atol,
                      backend=args.backend, xacro_args=arguments)
    print(report.table(), file=sys.stderr if args.json == "-" else sys.stdout)
    write_reports(report, args)
    return 0 if report.passed else 1
