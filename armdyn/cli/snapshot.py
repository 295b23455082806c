"""``armdyn snapshot`` and ``armdyn check``: record the dynamics of a URDF, and compare with it.

For ``--robot NAME`` the snapshot defaults to ``NAME.dyn.json`` in the current folder (the
robot's URDF is in the installed package, not the user's repository).
"""

from __future__ import annotations

import functools
import sys

import numpy as np

from armdyn._files import check_output
from armdyn.checks.regression import check_urdf, quantity_check
from armdyn.checks.snapshot import (
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    SNAPSHOT_QUANTITIES,
    SUFFIX,
    default_snapshot_path,
    snapshot_urdf,
)
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL
from armdyn.cli._options import (
    add_backend_option,
    add_chain_options,
    add_input_options,
    add_joint_terms_options,
    add_parameter_option,
    add_report_options,
    add_state_options,
    chain_tips,
    check_numbers,
    joint_terms_choice,
    model_keywords,
    resolve_input,
    shown,
    table_stream,
    write_reports,
    xacro_args,
)
from armdyn.cli.exit_codes import ExitCode, passed
from armdyn.compiled.floating_state import coordinates
from armdyn.errors import InputError, UsageError

HELP = "record the dynamics of a URDF for armdyn check"
CHECK_HELP = "compare the dynamics of a URDF with its snapshot"


def add_arguments(parser) -> None:
    """Options of ``armdyn snapshot URDF|--robot NAME [-o SNAPSHOT]``."""
    parser.description = ("Record M, C, g, tau of armdyn and Pinocchio at fixed states, the "
                          "chain, the URDF's sha256 and the versions, for armdyn check.")
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("-o", "--output", metavar="SNAPSHOT",
                        help=f"file to write (default: next to the URDF, NAME{SUFFIX})")
    add_state_options(parser, DEFAULT_SAMPLES, DEFAULT_SEED)
    add_backend_option(parser)
    add_parameter_option(parser)
    add_joint_terms_options(parser)
    parser.add_argument("--frames", metavar="LINKS",
                        help="also record these frames' placement, Jacobian (world axes) and "
                             "drift (comma-separated link names), which armdyn check compares")


def run(args) -> int:
    """Write the snapshot, print what was recorded."""
    check_numbers(args, "snapshot")
    terms = joint_terms_choice(args, "snapshot")
    if terms and args.parameters:
        raise UsageError("armdyn snapshot: --joint-terms and --parameters together are not "
                         "recorded; give one of them")
    if args.output:
        check_output(args.output, "-o")
    urdf, tip = resolve_input(args, "snapshot")
    document, path = snapshot_urdf(urdf, args.output or _robot_snapshot(args), base=args.base,
                                   tip=tip, xacro_args=xacro_args(args), samples=args.samples,
                                   seed=args.seed, backend=args.backend,
                                   parameters=args.parameters, joint_terms=terms or None,
                                   joint_terms_file=args.joint_terms_file,
                                   tips=chain_tips(args, "snapshot"), frames=args.frames,
                                   **model_keywords(args))
    names = document["joint_names"]
    root_joint = document["inputs"].get("root_joint", "fixed")
    agreement = [quantity_check(q, "armdyn", np.array(document["armdyn"][q]),
                                np.array(document["pinocchio"][q]),
                                coordinates(root_joint, names), DEFAULT_RTOL, DEFAULT_ATOL)
                 for q in SNAPSHOT_QUANTITIES]
    worst = max(c.max_rel_error for c in agreement)
    print(f"wrote {path}: {document['robot']} ({len(names)} joints: {', '.join(names)}"
          f"{_root_note(document)}), "
          f"{len(document['states']['q'])} states, URDF sha256 "
          f"{document['inputs']['urdf_sha256'][:12]}...; armdyn and Pinocchio agree to "
          f"{worst:.2g} relative{_parameters_note(document)}{_joint_terms_note(document)}"
          f"{_frames_note(document)}")
    for check in agreement:
        if not check.passed:
            print(f"armdyn: warning: armdyn and Pinocchio differ on {check.entry_label} by "
                  f"{check.max_abs_error:.3g} at state {check.worst_state}; run armdyn validate "
                  f"{args.urdf or '--robot ' + args.robot}", file=sys.stderr)
    return ExitCode.OK


def _root_note(document: dict) -> str:
    """``; on a free-flyer base, q of 19 and v of 18 entries``, or ``""`` (a fixed base)."""
    root_joint = document["inputs"].get("root_joint")
    if not root_joint:
        return ""
    states = document["states"]
    return (f"; on a {root_joint} base, q of {len(states['q'][0])} and v of "
            f"{len(states['dq'][0])} entries")


def _parameters_note(document: dict) -> str:
    """``; parametric model at the nominal values of k parameters (from FILE)``, or ``""``."""
    record = document["inputs"].get("parameters")
    if not record:
        return ""
    source = f" from {record['file']}" if "file" in record else ""
    return f"; parametric model at the nominal values of {len(record['names'])} parameters{source}"


def _frames_note(document: dict) -> str:
    """``; frames tool0, wrist_2_link``, or ``""``."""
    frames = document["inputs"].get("frames", [])
    return f"; frames {', '.join(frames)}" if frames else ""


def _joint_terms_note(document: dict) -> str:
    """``; joint terms armature, viscous``, or ``""``."""
    kinds = list(document["inputs"].get("joint_terms", {}))
    return f"; joint terms {', '.join(kinds)}" if kinds else ""


def _robot_snapshot(args):
    """The default snapshot of ``--robot NAME``: ``NAME.dyn.json`` here (else None)."""
    return f"{args.robot}{SUFFIX}" if args.robot else None


def add_check_arguments(parser) -> None:
    """Options of ``armdyn check URDF|--robot NAME [--against SNAPSHOT]``."""
    parser.description = ("Compare M, C, g, tau of armdyn and Pinocchio now with a snapshot "
                          "(exit 1 when they changed). --base, --tip, --xacro-arg and "
                          "--parameters default to the snapshot's.")
    add_input_options(parser)
    add_chain_options(parser, base_help="base link (default: the snapshot's)",
                      tip_help="tip link (default: the snapshot's)",
                      xacro_help="argument of a .xacro input, over the snapshot's (repeatable)",
                      tips=False)
    parser.add_argument("--against", metavar="SNAPSHOT",
                        help=f"snapshot to compare with (default: next to the URDF, NAME{SUFFIX})")
    add_report_options(parser, "the result")
    add_parameter_option(parser)
    add_joint_terms_options(parser, joint_terms_help=(
        "joint terms in the model checked (default: the kinds the snapshot records, their "
        "values from the URDF's <dynamics> and --joint-terms-file now)"))
    parser.set_defaults(root_joint=None)  # --root-joint: default the snapshot's


def run_check(args) -> int:
    """Print the comparison; 0 unchanged, 1 changed."""
    check_numbers(args, "check")
    terms = joint_terms_choice(args, "check") if args.joint_terms else None
    urdf, _ = resolve_input(args, "check")  # the tip defaults to the snapshot's, not the robot's
    try:
        result = check_urdf(urdf, args.against or _robot_snapshot(args), base=args.base,
                            tip=args.tip, xacro_args=xacro_args(args), rtol=args.rtol,
                            atol=args.atol, backend=args.backend, parameters=args.parameters,
                            rewrite=functools.partial(snapshot_command, robot=args.robot),
                            joint_terms=terms, joint_terms_file=args.joint_terms_file,
                            **model_keywords(args))
    except InputError as exc:
        if "records the armature" not in str(exc):
            raise
        raise UsageError(f"armdyn check: {exc}: give --joint-terms-file FILE") from exc
    print(shown(result.message()), file=table_stream(args))
    write_reports(result, args)
    return passed(result.passed)


def snapshot_command(urdf, snapshot=None, base: str | None = None, tip: str | None = None,
                     xacro_args: dict | None = None, parameters: str | None = None,
                     robot: str | None = None, joint_terms: str | None = None,
                     joint_terms_file: str | None = None, frames: str | None = None,
                     allow_nonphysical: bool = False, root_joint: str | None = None) -> str:
    """The ``armdyn snapshot`` command that (re)writes ``snapshot`` of the same chain.

    The ``rewrite`` of :func:`armdyn.checks.check_urdf` for the command line: it repeats
    ``--base``, ``--tip``, ``--xacro-arg``, ``--parameters``, ``--joint-terms``,
    ``--joint-terms-file``, ``--frames``, ``--allow-nonphysical`` and ``--root-joint``
    (``None``/``False``: left out); with
    ``robot`` (an example-robot-data name) the input is ``--robot ROBOT`` instead of ``urdf``.
    ``snapshot`` ``None`` is the default (``ROBOT.dyn.json`` here, or next to the URDF).
    """
    if snapshot is None:
        snapshot = f"{robot}{SUFFIX}" if robot else default_snapshot_path(urdf)
    options = [f"--base {base}"] * (base is not None) + [f"--tip {tip}"] * (tip is not None)
    options += [f"--xacro-arg {k}:={v}" for k, v in (xacro_args or {}).items()]
    options += [f"--parameters {parameters}"] * bool(parameters)
    options += [f"--joint-terms {joint_terms}"] * bool(joint_terms)
    options += [f"--joint-terms-file {joint_terms_file}"] * bool(joint_terms_file)
    options += [f"--frames {frames}"] * bool(frames)
    options += ["--allow-nonphysical"] * bool(allow_nonphysical)
    options += [f"--root-joint {root_joint}"] * bool(root_joint)
    source = f"--robot {robot}" if robot else str(urdf)
    return " ".join([f"armdyn snapshot {source}", *options, f"-o {snapshot}"])
