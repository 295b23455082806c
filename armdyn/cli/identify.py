"""``armdyn identify URDF|--robot NAME --data measured.csv``: the arm's parameters from data.

The command line of :func:`armdyn.identification.identify`: prints the base parameters with their
standard deviations and the torque RMS per joint; ``--json`` writes the JSON report
(schema ``armdyn.identify/1``), ``--plots`` a PNG of measured vs predicted torque, ``-o`` the
identified URDF (and its armature sidecar). Every input is checked before anything is
written: bad data write nothing.
"""

from __future__ import annotations

import json
import sys
import warnings

from armdyn._files import check_output, write_output
from armdyn.arm import load_urdf
from armdyn.cli._options import (
    add_backend_option,
    add_chain_options,
    add_input_options,
    resolve_input,
    xacro_args,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import UsageError
from armdyn.identification import FIT_METHODS, FilterSettings, identify, write_identified
from armdyn.identification.pipeline import DEFAULT_VALIDATION
from armdyn.identification.terms import DEFAULT_TERMS

HELP = "identify the arm's parameters from measured joint data (CSV of t, q, tau)"


def add_arguments(parser) -> None:
    """Options of ``armdyn identify URDF|--robot NAME --data FILE``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("--data", metavar="FILE", required=True,
                        help="CSV: t, q.<joint>, optionally dq.<joint>, ddq.<joint>, and "
                             "tau.<joint> (SI units)")
    parser.add_argument("--joint-terms-file", metavar="FILE",
                        help="the armature of an earlier identification (the .joint_terms.toml "
                             "beside its URDF): the prior, like the URDF's values")
    parser.add_argument("--joint-terms", default=",".join(DEFAULT_TERMS), metavar="KINDS",
                        help="joint terms identified: armature, viscous, coulomb, offset "
                             f"(default {','.join(DEFAULT_TERMS)}; '' for none)")
    parser.add_argument("--method", choices=FIT_METHODS, default="ols",
                        help="ols, wls (per-joint noise from the residuals) or consistent "
                             "(every body physically valid; needs armdyn[identify])")
    parser.add_argument("--validation", default=str(DEFAULT_VALIDATION),
                        metavar="FRACTION|FILE",
                        help="fraction of the samples held out at the end (default "
                             f"{DEFAULT_VALIDATION}; 0: none), or a CSV to validate on")
    parser.add_argument("-o", "--output", metavar="URDF",
                        help="write the identified URDF (the armature in a joint-terms file "
                             "beside it)")
    parser.add_argument("--json", metavar="FILE", help="write the JSON report ('-': stdout)")
    parser.add_argument("--report", metavar="FILE",
                        help="deprecated: the old spelling of --json (warns; removed in 0.3)")
    parser.add_argument("--plots", metavar="DIR", help="write torques.png into this folder")
    parser.add_argument("--cutoff", type=float, default=None, metavar="HZ",
                        help="low-pass cut-off when dq/ddq are computed (default 5 Hz)")
    parser.add_argument("--decimate", type=int, default=None, metavar="K",
                        help="keep every K-th sample (default: down to about twice the cut-off "
                             "frequency)")
    add_backend_option(parser)


def _validation(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def _json_option(args) -> None:
    """``--report``, the old spelling of ``--json``: warn and use it as ``--json``."""
    if args.report is None:
        return
    if args.json is not None:
        raise UsageError("armdyn identify: give --json alone (--report is its old spelling)")
    warnings.warn("armdyn identify: --report is deprecated, use --json (the same report); "
                  "--report is removed in 0.3", FutureWarning, stacklevel=2)
    args.json, args.report = args.report, None


def run(args) -> int:
    """Identify, print the table, write what the options ask for."""
    _json_option(args)
    for path, option in ((args.output, "-o"), (args.json, "--json")):
        if path is not None and path != "-":
            check_output(path, option)
    if args.output == "-":
        raise UsageError("armdyn identify: -o is the identified URDF's path; give a file")
    if args.decimate is not None and args.decimate < 1:
        raise UsageError(f"armdyn identify: --decimate must be >= 1, got {args.decimate}")
    path, tip = resolve_input(args, "identify")
    arm = load_urdf(path, base=args.base, tip=tip, xacro_args=xacro_args(args),
                    joint_terms_file=args.joint_terms_file)
    result = identify(arm, args.data, args.joint_terms, args.method,
                      _validation(args.validation),
                      FilterSettings(cutoff=args.cutoff, decimate=args.decimate),
                      args.backend)
    table = result.table()
    if args.output and result.non_physical:
        print(table, file=sys.stderr if args.json == "-" else sys.stdout)
        raise UsageError(f"armdyn identify: -o {args.output}: not written: with --method "
                         f"{args.method} the bodies {', '.join(result.non_physical)} are not "
                         "physically consistent; use --method consistent to write a URDF")
    if args.output:
        sidecar = write_identified(None, args.output, arm, result.parameters,
                                   result.parameter_names)
        table += f"\nwrote {args.output}" + (f" and {sidecar}" if sidecar else "")
    if args.plots:
        from armdyn.identification.plots import plot_torques  # matplotlib costs ~0.3 s

        table += f"\nwrote {plot_torques(result, args.plots)}"
    print(table, file=sys.stderr if args.json == "-" else sys.stdout)
    if args.json == "-":
        print(json.dumps(result.to_json(), indent=1))
    elif args.json:
        write_output(args.json, json.dumps(result.to_json(), indent=1) + "\n", "--json")
    return ExitCode.OK
