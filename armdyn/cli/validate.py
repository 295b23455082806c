"""``armdyn validate URDF|--robot NAME``: compare the compiled model with Pinocchio.

Prints the table of :meth:`~armdyn.checks.validate.ValidationReport.table` and writes the JSON
and JUnit reports; exits 0 when every quantity passes, 1 when one does not.
"""

from __future__ import annotations

from armdyn.arm import load_urdf
from armdyn.checks.validate import DEFAULT_SAMPLES, DEFAULT_SEED, validate
from armdyn.cli._options import (
    add_chain_options,
    add_input_options,
    add_report_options,
    add_state_options,
    check_numbers,
    resolve_input,
    table_stream,
    write_reports,
    xacro_args,
)
from armdyn.cli.exit_codes import passed

HELP = "compare the model with Pinocchio"


def add_arguments(parser) -> None:
    """Options of ``armdyn validate URDF|--robot NAME``."""
    add_input_options(parser)
    add_chain_options(parser)
    add_state_options(parser, DEFAULT_SAMPLES, DEFAULT_SEED)
    add_report_options(parser)


def run(args) -> int:
    """Print the table, write the reports; 0 when every quantity passes, else 1."""
    check_numbers(args, "validate")
    path, tip = resolve_input(args, "validate")
    arguments = xacro_args(args)
    arm = load_urdf(path, base=args.base, tip=tip, xacro_args=arguments)
    report = validate(arm, samples=args.samples, seed=args.seed, rtol=args.rtol, atol=args.atol,
                      backend=args.backend, xacro_args=arguments)
    print(report.table(), file=table_stream(args))
    write_reports(report, args)
    return passed(report.passed)
