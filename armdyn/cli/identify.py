"""``armdyn identify URDF|--robot NAME --data measured.csv``: the arm's parameters from data.

The command line of :func:`armdyn.identification.identify`: prints the base parameters with their
standard deviations and the torque RMS per joint; ``--json`` writes the JSON report
(schema ``armdyn.identify/2``), ``--plots`` a PNG of measured vs predicted torque, ``-o`` the
identified URDF (and its armature sidecar). Every input is checked before anything is
written: bad data write nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings

from armdyn._files import check_output, write_output
from armdyn.cli._options import (
    add_backend_option,
    add_chain_options,
    add_input_options,
    add_joint_terms_options,
    chain_tips,
    model_keywords,
    resolve_input,
    xacro_args,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import BadRowError, UsageError
from armdyn.identification import FIT_METHODS, FilterSettings, identify, write_identified
from armdyn.identification.pipeline import DEFAULT_METHOD, DEFAULT_VALIDATION
from armdyn.identification.terms import DEFAULT_TERMS
from armdyn.loading import load_urdf

HELP = "identify the arm's parameters from measured joint data (CSV of t, q, tau)"


def add_arguments(parser) -> None:
    """Options of ``armdyn identify URDF|--robot NAME --data FILE``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("--data", metavar="FILE", required=True, action="append",
                        help="CSV: t, q.<joint>, optionally dq.<joint>, ddq.<joint>, and "
                             "tau.<joint> or current.<joint> (SI units); repeat it for "
                             "several recordings, fitted together, each prepared on its own")
    parser.add_argument("--payload", action=_AfterData, metavar="LINK=KG[,X,Y,Z]",
                        help="a known payload the --data just before carries (a point mass "
                             "on LINK, its centre of mass X,Y,Z in the link's frame, m): the "
                             "drive gains of the current.<joint> recordings are then "
                             "identified; needs a recording without it (or another payload)")
    parser.add_argument("--drive-gains", metavar="JOINT=GAIN,...|FILE",
                        help="tau = gain x current for current.<joint> columns: N·m/A (N/A "
                             "for a prismatic joint) per joint, or a TOML file with a "
                             "[drive_gains] table")
    parser.add_argument("--drop-bad-rows", action="store_true",
                        help="skip rows with a value that is not a number, not finite or "
                             "absurd, or the wrong number of fields (saying how many), "
                             "instead of refusing the first")
    add_joint_terms_options(
        parser, default=",".join(DEFAULT_TERMS),
        joint_terms_help=("joint terms identified: armature, viscous, coulomb, offset "
                          f"(default {','.join(DEFAULT_TERMS)}; '' for none)"),
        file_help=("the armature of an earlier identification (the .joint_terms.toml beside "
                   "its URDF): the prior, like the URDF's values"))
    parser.add_argument("--method", choices=FIT_METHODS, default=DEFAULT_METHOD,
                        help="consistent (the default: every body physically valid, so -o "
                             "can write it; needs armdyn[identify]), ols, or wls (per-joint "
                             "noise from the residuals); ols and wls may leave bodies "
                             "non-physical, which -o refuses")
    parser.add_argument("--validation", action="append", metavar="FRACTION|FILE",
                        help="fraction of each recording's samples held out at its end "
                             f"(default {DEFAULT_VALIDATION}; 0: none), or a CSV to validate "
                             "on (repeat it for several)")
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


class _AfterData(argparse.Action):
    """Records ``(index of the last --data so far, value)``: the option is that file's."""

    def __call__(self, parser, namespace, values, option_string=None):
        data = getattr(namespace, "data", None) or []
        found = list(getattr(namespace, self.dest, None) or [])
        found.append((len(data) - 1, values))
        setattr(namespace, self.dest, found)


def _payloads(args):
    """The payload of each --data (None where none), or None when no --payload is given."""
    if not args.payload:
        return None
    payloads = [None] * len(args.data)
    for index, spec in args.payload:
        if index < 0:
            raise UsageError(f"armdyn identify: --payload {spec} before any --data; give it "
                             "after the --data of the recording that carries it")
        if payloads[index] is not None:
            raise UsageError(f"armdyn identify: two --payload after --data {args.data[index]}; "
                             "give one per recording")
        payloads[index] = spec
    return payloads[0] if len(payloads) == 1 else payloads


def _validation(given: list[str] | None):
    """A fraction, or the validation files (a fraction given once, files any number of times)."""
    if not given:
        return DEFAULT_VALIDATION
    numbers = []
    for text in given:
        try:
            numbers.append(float(text))
        except ValueError:
            pass
    if numbers and len(given) > 1:
        raise UsageError(f"armdyn identify: --validation {numbers[0]:g} given with other "
                         "--validation; give one fraction, or validation files")
    return numbers[0] if numbers else given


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
                    joint_terms_file=args.joint_terms_file, tips=chain_tips(args, "identify"),
                    **model_keywords(args))
    data = args.data[0] if len(args.data) == 1 else args.data
    try:
        result = identify(arm, data, args.joint_terms, args.method,
                          _validation(args.validation),
                          FilterSettings(cutoff=args.cutoff, decimate=args.decimate),
                          args.backend, drop_bad_rows=args.drop_bad_rows,
                          drive_gains=args.drive_gains, payload=_payloads(args))
    except BadRowError as exc:
        raise exc.with_skip("--drop-bad-rows") from None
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
