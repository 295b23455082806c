"""``armdyn bench``: time the compiled model against Pinocchio; figures and ratios only.

``benchmarks/run.py`` reuses :func:`add_arguments`, :func:`measure` and :func:`write`, and
adds the comparison with the benchmarks' performance goals (:mod:`armdyn.bench.targets`).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from armdyn._files import write_output
from armdyn.bench import Config, ModelSpec, benchmark_suite, markdown, plot
from armdyn.cli._options import (
    add_input_options,
    add_joint_terms_options,
    add_model_options,
    add_parameter_option,
    joint_terms_choice,
    model_keywords,
    resolve_input,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import InputError, MissingDependencyError, UsageError
from armdyn.loading import load_urdf

HELP = "time the compiled model against Pinocchio"


def add_arguments(parser) -> None:
    """Add the options of ``armdyn bench`` to an argparse (sub)parser."""
    add_input_options(parser, urdf_help="URDF to benchmark (default: the design arm, UR5, Panda "
                                        "and a generated general 7-DoF arm)")
    parser.add_argument("--base", metavar="LINK", help="base link (default: the URDF's root)")
    parser.add_argument("--tip", metavar="LINK",
                        help="tip link (default: the end of the only actuated path)")
    add_model_options(parser)
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: few calls, N = 10 and 100, one 2-joint scaling chain")
    parser.add_argument("--json", metavar="PATH", help="write all figures as JSON ('-': stdout, "
                                                       "instead of the table)")
    parser.add_argument("--markdown", metavar="PATH", help="write the markdown table to PATH")
    parser.add_argument("--plots", metavar="DIR", help="write PNG plots (needs matplotlib)")
    parser.add_argument("--no-scaling", action="store_true",
                        help="skip the generated chains of 1 to 10 joints")
    parser.add_argument("--calls", type=int, metavar="N",
                        help=f"timed calls per quantity and library (default "
                             f"{Config().calls}; {Config.quick_mode().calls} with --quick)")
    add_parameter_option(parser)
    add_joint_terms_options(parser, joint_terms_help=(
        "also time the model with these joint terms against the plain one: armature (from "
        "--joint-terms-file), viscous, coulomb (the URDF's <dynamics>)"))
    parser.description = ("Time armdyn's compiled model against Pinocchio; with --parameters, "
                          "also its parametric model (p at the nominal values) against the "
                          "plain one, tau and M per call and batched; with --joint-terms, the "
                          "model with armature and friction likewise.")


def models_from_args(args):
    """The models an ``armdyn bench`` command line names (None: the default set)."""
    path, tip = resolve_input(args, "bench", required=False)
    terms = joint_terms_choice(args, "bench")
    if path is None:
        if args.base or args.tip or args.parameters or terms:
            raise InputError("armdyn bench: --base, --tip, --parameters and --joint-terms "
                             "need a URDF or --robot")
        return None
    # bad input fails here, before any timing
    arm = load_urdf(path, base=args.base, tip=tip, joint_terms_file=args.joint_terms_file,
                    **model_keywords(args))
    if arm.chain.floating:  # (--mimic is refused above) ModelSpec has no root joint
        raise UsageError(f"armdyn bench: --root-joint {arm.root_joint} is not timed by armdyn "
                         "bench yet (it would time the fixed-base model); "
                         "benchmarks/trees_timing.py times floating bases")
    if args.parameters:
        arm.parameter_map(args.parameters)  # an unknown name or a bad file, likewise
    arm.joint_terms(terms or None)  # a bad kind, likewise
    return [ModelSpec(args.robot or arm.chain.robot_name, Path(path), base=args.base, tip=tip,
                      parameters=args.parameters, joint_terms=terms or None,
                      joint_terms_file=args.joint_terms_file,
                      allow_nonphysical=args.allow_nonphysical)]


def progress(message: str) -> None:
    """A progress line on stderr."""
    print(f"armdyn bench: {message}", file=sys.stderr, flush=True)


def measure(args) -> dict:
    """The benchmark document of an ``armdyn bench`` command line (figures and ratios)."""
    if args.calls is not None and args.calls < 1:
        raise InputError(f"armdyn bench: --calls must be >= 1, got {args.calls}")
    config = Config.quick_mode(args.calls) if args.quick else (
        Config(calls=args.calls) if args.calls else Config())
    models = models_from_args(args)
    return benchmark_suite(models, config, scaling=not args.no_scaling, progress=progress)


def write(document: dict, args) -> None:
    """Print the markdown tables (or the JSON for ``--json -``), write the requested files."""
    table = markdown(document)
    if args.json == "-":
        sys.stdout.write(json.dumps(document, indent=1) + "\n")
    else:
        sys.stdout.write(table)
        if args.json:
            write_output(args.json, json.dumps(document, indent=1) + "\n", "--json")
    if args.markdown:
        write_output(args.markdown, table, "--markdown")
    if args.plots:
        try:
            for path in plot(document, args.plots):
                progress(f"wrote {path}")
        except MissingDependencyError as exc:
            progress(f"no plots: {exc}")
        except OSError as exc:
            raise UsageError(f"--plots {args.plots}: cannot write the plots ({exc.strerror}); "
                             "give an existing, writable folder") from exc


def run(args) -> int:
    """Measure, print the markdown tables, write the requested files."""
    write(measure(args), args)
    return ExitCode.OK
