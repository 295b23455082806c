"""``armdyn validate URDF|--robot NAME``: compare the compiled model with Pinocchio.

Prints the table of :meth:`~armdyn.checks.validate.ValidationReport.table` and writes the JSON
and JUnit reports; exits 0 when every quantity passes, 1 when one does not.
"""

from __future__ import annotations

from armdyn.checks.validate import DEFAULT_SAMPLES, DEFAULT_SEED, validate
from armdyn.cli import _options as options
from armdyn.cli.exit_codes import passed
from armdyn.errors import UsageError
from armdyn.loading import load_urdf

HELP = "compare the model with Pinocchio"


def add_arguments(parser) -> None:
    """Options of ``armdyn validate URDF|--robot NAME``."""
    options.add_input_options(parser)
    options.add_chain_options(parser)
    options.add_state_options(parser, DEFAULT_SAMPLES, DEFAULT_SEED)
    options.add_report_options(parser)
    options.add_parameter_option(parser)
    options.add_joint_terms_options(parser)
    parser.add_argument("--no-derivatives", dest="derivatives", action="store_false",
                        help="compare M, C, g, tau and ddq only (the derivative functions are "
                             "then not built)")
    parser.add_argument("--frames", metavar="LINKS",
                        help="also compare these frames' placement, Jacobian (world axes) and "
                             "drift with Pinocchio: comma-separated link names (tool0,...)")


def run(args) -> int:
    """Print the table, write the reports; 0 when every quantity passes, else 1."""
    options.check_numbers(args, "validate")
    terms = options.joint_terms_choice(args, "validate")
    if terms and args.parameters:
        raise UsageError("armdyn validate: --joint-terms and --parameters together are not "
                         "compared with Pinocchio; validate them one at a time")
    path, tip = options.resolve_input(args, "validate")
    arguments = options.xacro_args(args)
    arm = load_urdf(path, base=args.base, tip=tip, xacro_args=arguments,
                    joint_terms_file=args.joint_terms_file,
                    tips=options.chain_tips(args, "validate"), **options.model_keywords(args))
    report = validate(arm, samples=args.samples, seed=args.seed, rtol=args.rtol, atol=args.atol,
                      backend=args.backend, xacro_args=arguments, parameters=args.parameters,
                      joint_terms=terms or None, derivatives=args.derivatives,
                      frames=args.frames)
    print(options.shown(report.table()), file=options.table_stream(args))
    note = arm.left_out_note(arm.joint_terms(terms or None) or None,
                             "--joint-terms viscous,coulomb" + (
                                 " and --root-joint fixed (not yet for a floating base)"
                                 if arm.chain.floating else ""))
    if note:  # Pinocchio's rnea leaves them out too: the comparison is of rigid bodies
        print(note, file=options.table_stream(args))
    options.write_reports(report, args)
    return passed(report.passed)
