"""Options several commands share, the input they name, and the writing of their reports."""

from __future__ import annotations

import json
import math
import sys

from armdyn._files import check_output, check_output_folder, write_output
from armdyn.checks.states import MAX_SAMPLES
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL
from armdyn.errors import UsageError, one_line
from armdyn.loading import ROOT_JOINTS, load_urdf
from armdyn.urdf.example_robots import robot_urdf

BACKEND_CHOICES = ("c", "llvm", "numpy")
# The URDF path of each --robot of the running command, and the name messages give it instead
# of the path into site-packages (see :func:`shown`).
_ROBOT_LABELS: dict[str, str] = {}
ROBOT_HELP = ("a robot of example-robot-data by loader name, e.g. ur5, panda (needs "
              "armdyn[robots]; armdyn robots lists them)")


def add_input_options(parser, urdf_help: str = "URDF or .xacro file") -> None:
    """``URDF`` or ``--robot NAME``: the input of every command that takes an arm."""
    parser.add_argument("urdf", metavar="URDF", nargs="?", help=urdf_help)
    parser.add_argument("--robot", metavar="NAME", help=ROBOT_HELP)


def add_chain_options(parser, base_help: str = "base link (default: the URDF's root)",
                      tip_help: str = ("tip link of one chain, the other joints locked "
                                       "(default: every actuated joint below the base)"),
                      xacro_help: str = "argument of a .xacro input (repeatable)",
                      tips: bool = True) -> None:
    """--base, --tip, --tips (unless ``tips`` is false), --xacro-arg."""
    parser.add_argument("--base", metavar="LINK", help=base_help)
    parser.add_argument("--tip", metavar="LINK", help=tip_help)
    if tips:
        parser.add_argument("--tips", metavar="LINK,LINK", help=(
            "end links of several chains, comma-separated: their union is modelled, the other "
            "joints locked (not with --tip)"))
    parser.add_argument("--xacro-arg", metavar="NAME:=VALUE", action="append", default=[],
                        help=xacro_help)
    add_model_options(parser)


def add_model_options(parser) -> None:
    """--root-joint, --allow-nonphysical, --mimic: how the URDF is modelled (every command)."""
    parser.add_argument("--root-joint", metavar="NAME", default="fixed",
                        help="how the base link is attached to the world: 'fixed' (default), "
                             "'free-flyer' (the URDF's root link floats, Pinocchio's "
                             "JointModelFreeFlyer: q is [x, y, z, qx, qy, qz, qw, joints], v "
                             "[linear, angular, dq]) or 'planar' (it moves in the x-y plane, "
                             "JointModelPlanar: q is [x, y, cos, sin, joints], v [vx, vy, w, "
                             "dq])")
    parser.add_argument("--allow-nonphysical", action="store_true",
                        help="model links whose inertia breaks the triangle inequality or is "
                             "not positive semi-definite (or whose mass is negative) as given, "
                             "as Pinocchio does, with a warning each; default: refused")
    parser.add_argument("--mimic", action="store_true",
                        help="model the joints with a <mimic> as following their leader "
                             "(no coordinate of their own), as Pinocchio's "
                             "buildModelFromUrdf(..., mimic=True); default: every joint "
                             "independent")


# The commands whose models take --mimic (the others refuse it: their stages, snapshots and
# identification among them, model every joint independent).
MIMIC_COMMANDS = ("validate", "inspect", "compare")


def model_keywords(args) -> dict:
    """``root_joint=``, ``allow_nonphysical=`` (and ``mimic=True``) of :func:`armdyn.load_urdf`.

    Raises:
        UsageError: a --root-joint armdyn does not model (the valid names listed); --mimic
            with a command that does not model mimic joints.
    """
    root_joint = getattr(args, "root_joint", "fixed")
    if root_joint is not None and root_joint not in ROOT_JOINTS:  # None: check's default
        raise UsageError(one_line(
            f"--root-joint {root_joint}: not a root joint armdyn models; valid: "
            + ", ".join(ROOT_JOINTS)))
    keywords = {"root_joint": root_joint,
                "allow_nonphysical": bool(getattr(args, "allow_nonphysical", False))}
    if getattr(args, "mimic", False):
        command = getattr(args, "command", None)
        if command not in MIMIC_COMMANDS:
            raise UsageError("--mimic: this command does not model mimic joints yet; "
                             f"leave --mimic out (it works with {', '.join(MIMIC_COMMANDS)})")
        keywords["mimic"] = True
    return keywords


def add_state_options(parser, samples: int, seed: int) -> None:
    """--samples, --seed."""
    parser.add_argument("--samples", type=int, default=samples,
                        help=f"random states (default {samples}, plus 6 hand-picked)")
    parser.add_argument("--seed", type=int, default=seed,
                        help=f"seed of the states (default {seed})")


def check_numbers(args, command: str) -> None:
    """Refuse --samples outside [0, MAX_SAMPLES], --seed < 0, --rtol/--atol not finite >= 0.

    Only the options the command has are checked (one line, exit 2).
    """
    samples = getattr(args, "samples", 0)
    if samples < 0:
        raise UsageError(f"armdyn {command}: --samples must be >= 0, got {samples}")
    if samples > MAX_SAMPLES:
        raise UsageError(f"armdyn {command}: --samples must be <= {MAX_SAMPLES:,}, got {samples}")
    if getattr(args, "seed", 0) < 0:
        raise UsageError(f"armdyn {command}: --seed must be an integer >= 0, got {args.seed}")
    for option in ("rtol", "atol"):
        value = getattr(args, option, 0.0)
        if not 0 <= value < math.inf:
            raise UsageError(f"armdyn {command}: --{option} must be a finite number >= 0, "
                             f"got {value}")


def add_parameter_option(parser) -> None:
    """--parameters NAMES|FILE: a parametric model (names and globs, or a TOML file)."""
    parser.add_argument("--parameters", metavar="NAMES|FILE",
                        help="URDF numbers kept as parameters: comma-separated names or globs "
                             "(link2.mass,*.com.*,gravity.z), or a TOML parameter file")


JOINT_TERMS_HELP = ("joint terms in the model, comma-separated: armature (from "
                    "--joint-terms-file), viscous, coulomb (the URDF's <dynamics damping "
                    "friction>); default none: rigid bodies, as Pinocchio's rnea")
JOINT_TERMS_FILE_HELP = ("the armature per joint, which URDF has no tag for: the "
                         ".joint_terms.toml armdyn identify writes beside its URDF")


def add_joint_terms_options(parser, default: str = "", joint_terms_help: str = JOINT_TERMS_HELP,
                            file_help: str | None = JOINT_TERMS_FILE_HELP) -> None:
    """--joint-terms KINDS and --joint-terms-file FILE (the armature file beside a URDF).

    The one definition of both for every command; ``file_help=None``: --joint-terms only (a
    command whose joint terms are columns, not values: ``excite``).
    """
    parser.add_argument("--joint-terms", default=default, metavar="KINDS", help=joint_terms_help)
    if file_help is not None:
        parser.add_argument("--joint-terms-file", metavar="FILE", help=file_help)


def joint_terms_choice(args, command: str) -> str:
    """The ``--joint-terms`` kinds for ``arm.dynamics(joint_terms=...)`` ('' for none).

    Raises:
        UsageError: armature asked without --joint-terms-file (URDF has no tag for it), or a
            --joint-terms-file whose armature --joint-terms leaves out (it would be ignored).
    """
    kinds = [kind.strip() for kind in (args.joint_terms or "").split(",") if kind.strip()]
    if "armature" in kinds and not args.joint_terms_file:
        raise UsageError(f"armdyn {command}: --joint-terms armature: URDF has no tag for the "
                         "armature; give --joint-terms-file FILE (the .joint_terms.toml armdyn "
                         "identify writes beside its URDF)")
    if args.joint_terms_file and "armature" not in kinds:
        raise UsageError(f"armdyn {command}: --joint-terms-file {args.joint_terms_file} gives "
                         "the armature, which --joint-terms leaves out; add armature to "
                         "--joint-terms (e.g. --joint-terms armature,viscous,coulomb)")
    return ",".join(kinds)


def add_backend_option(parser) -> None:
    """--backend."""
    parser.add_argument("--backend", choices=BACKEND_CHOICES, default=None,
                        help="compiled backend (default: c when a compiler is found)")


def add_report_options(parser, what: str = "the report", backend: bool = True) -> None:
    """--rtol, --atol, --backend (unless ``backend`` is false), --json, --junit."""
    parser.add_argument("--rtol", type=float, default=DEFAULT_RTOL,
                        help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    parser.add_argument("--atol", type=float, default=DEFAULT_ATOL,
                        help=f"absolute floor (default {DEFAULT_ATOL:g})")
    if backend:
        add_backend_option(parser)
    parser.add_argument("--json", metavar="PATH", help=f"write {what} as JSON ('-': stdout)")
    parser.add_argument("--junit", metavar="PATH",
                        help="write JUnit XML, a testcase per quantity ('-': stdout)")


def xacro_args(args) -> dict:
    """``--xacro-arg name:=value`` options as a dict."""
    out = {}
    for item in getattr(args, "xacro_arg", None) or []:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise UsageError(f"--xacro-arg {item!r}: write NAME:=VALUE")
        out[name] = value
    return out


def resolve_input(args, command: str, required: bool = True):
    """The URDF path and tip link a command line names.

    Args:
        args: parsed arguments with ``urdf``, ``robot`` and ``tip``.
        command: the command's name, for the message.
        required: whether one of ``URDF`` and ``--robot`` must be given.

    Returns:
        ``(path, tip)``: the path given, or the URDF of the ``--robot``, whose tip defaults to
        the one armdyn picks for it (Panda: ``panda_hand``); ``(None, tip)`` when neither was
        given and ``required`` is false.

    Raises:
        UsageError: both given, or neither while ``required``.
        UnknownRobotError: no robot of that name.
        MissingDependencyError: ``--robot`` without example-robot-data.
    """
    if args.urdf is not None and args.robot is not None:
        raise UsageError(f"armdyn {command}: give a URDF path or --robot NAME, not both")
    if args.robot is None:
        if args.urdf is None and required:
            raise UsageError(f"armdyn {command}: give a URDF path or --robot NAME (one of them)")
        if args.urdf is not None and args.urdf.lstrip().startswith("<"):
            start = one_line(" ".join(args.urdf.split())[:40])
            raise UsageError(f"armdyn {command}: got URDF text ('{start}...'), not a path; give "
                             "the path of a URDF file")
        return args.urdf, args.tip
    path = robot_urdf(args.robot)
    _ROBOT_LABELS[str(path)] = f"robot {args.robot} ({path.name})"
    return path, args.tip


def chain_tips(args, command: str) -> list[str] | None:
    """The links of ``--tips a,b`` (None: not given).

    Raises:
        UsageError: an empty name in the list.
    """
    text = getattr(args, "tips", None)
    if text is None:
        return None
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise UsageError(one_line(f"armdyn {command}: --tips {text!r}: an empty link name; give "
                                  "link names separated by commas, e.g. --tips left_tool,"
                                  "right_tool"))
    return names


def shown(text: str) -> str:
    """A message with each ``--robot``'s URDF path replaced by the robot's name.

    ``robot ur5 (ur5_robot.urdf)`` instead of the path into site-packages, for errors and
    warnings.
    """
    for path, label in _ROBOT_LABELS.items():
        text = text.replace(path, label)
    return text


def forget_robots() -> None:
    """Start a command line afresh (:func:`shown` names no robot)."""
    _ROBOT_LABELS.clear()


def load_arm(args, command: str):
    """The :class:`~armdyn.arm.Arm` a command line names (input, chain options, xacro args)."""
    path, tip = resolve_input(args, command)
    return load_urdf(path, base=args.base, tip=tip, xacro_args=xacro_args(args),
                     joint_terms_file=getattr(args, "joint_terms_file", None),
                     tips=chain_tips(args, command), **model_keywords(args))


def check_outputs(args) -> None:
    """Refuse, before any work, the files and folders --json, --junit, --markdown, --plots name.

    Raises:
        UsageError: a path that is a folder, or in a folder that is missing or not writable.
    """
    for option in ("json", "junit", "markdown"):
        path = getattr(args, option, None)
        if path is not None and path != "-":
            check_output(path, f"--{option}")
    if getattr(args, "plots", None) is not None:
        check_output_folder(args.plots, "--plots")


def table_stream(args):
    """Where a command prints its table: standard error when a report goes to standard output."""
    to_stdout = "-" in (getattr(args, "json", None), getattr(args, "junit", None))
    return sys.stderr if to_stdout else sys.stdout


def write_reports(result, args) -> None:
    """Write ``result.to_json()`` and ``result.to_junit()`` where --json/--junit say.

    ``-`` is standard output (for one of the two; the command line refuses both).
    """
    if args.json:
        text = json.dumps(result.to_json(), indent=2) + "\n"
        if args.json == "-":
            sys.stdout.write(text)
        else:
            write_output(args.json, text, "--json")
    if args.junit:
        if args.junit == "-":
            sys.stdout.write(result.to_junit())
        else:
            write_output(args.junit, result.to_junit(), "--junit")
