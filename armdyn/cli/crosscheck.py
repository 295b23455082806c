"""``armdyn crosscheck URDF|--robot NAME``: armdyn against Pinocchio, iDynTree and MuJoCo.

Prints one line per engine and quantity, each refusal or disagreement explained in a line;
exits 0 when every engine agrees, 1 on a disagreement or refusal, 4 when an engine is missing.
"""

from __future__ import annotations

from armdyn.checks.crosscheck import DEFAULT_CROSSCHECK_SAMPLES, crosscheck
from armdyn.checks.engines import ENGINES
from armdyn.checks.validate import DEFAULT_SEED
from armdyn.cli import _options as options
from armdyn.cli.exit_codes import passed
from armdyn.errors import UsageError

HELP = "compare the model with Pinocchio, iDynTree and MuJoCo"


def add_arguments(parser) -> None:
    """Options of ``armdyn crosscheck URDF|--robot NAME``."""
    options.add_input_options(parser)
    options.add_chain_options(parser)
    parser.add_argument("--engines", default=",".join(ENGINES),
                        help=f"comma-separated engines (default {','.join(ENGINES)}; iDynTree "
                        "and MuJoCo need armdyn[engines])")
    options.add_state_options(parser, DEFAULT_CROSSCHECK_SAMPLES, DEFAULT_SEED)
    options.add_report_options(parser)


def run(args) -> int:
    """Print the table, write the reports; 0 when every engine agrees, else 1."""
    options.check_numbers(args, "crosscheck")
    engines = [name.strip() for name in args.engines.split(",") if name.strip()]
    unknown = [name for name in engines if name not in ENGINES]
    if unknown or not engines:
        raise UsageError(f"armdyn crosscheck: --engines {args.engines!r}: give some of "
                         f"{', '.join(ENGINES)}")
    arm = options.load_arm(args, "crosscheck")
    report = crosscheck(arm, engines, samples=args.samples, seed=args.seed, rtol=args.rtol,
                        atol=args.atol, backend=args.backend)
    print(options.shown(report.table()), file=options.table_stream(args))
    options.write_reports(report, args)
    return passed(report.passed)
