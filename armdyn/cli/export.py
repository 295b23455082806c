"""``armdyn export URDF|--robot NAME -o DIR``: write the model as self-contained C99.

The command line of :func:`armdyn.compiled.export.export_c`: ``<name>.h`` and ``<name>.c``;
with ``--lang jax|torch|casadi -o FILE.py``, of
:func:`armdyn.compiled.python_export.export_python`: one standalone Python module.
"""

from __future__ import annotations

import warnings
from pathlib import Path

from armdyn.cli._options import (
    add_chain_options,
    add_input_options,
    add_joint_terms_options,
    add_parameter_option,
    joint_terms_choice,
    load_arm,
    resolve_input,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.compiled.export import export_c
from armdyn.compiled.frame_export import export_frames_c
from armdyn.compiled.python_export import FRAMEWORKS, export_python, framework
from armdyn.errors import ArmdynWarning, FrameNotFoundError, UsageError

HELP = ("write the model as self-contained C99 (source and header), or as a Python module for "
        "JAX, PyTorch or CasADi")
HINT = {"friction": "--joint-terms viscous,coulomb",
        "armature": "--joint-terms armature,... --joint-terms-file FILE"}


def add_arguments(parser) -> None:
    """Options of ``armdyn export URDF|--robot NAME -o DIR``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("--lang", choices=("c", *FRAMEWORKS), default="c",
                        help="output language: C99 (default), or a Python module for jax, "
                             "torch or casadi")
    parser.add_argument("-o", "--output", metavar="DIR|FILE.py", required=True,
                        help="folder for <name>.c and <name>.h; with --lang jax|torch|casadi "
                             "the .py file to write")
    parser.add_argument("--name", help="file and function prefix (default: the robot name)")
    add_parameter_option(parser)
    add_joint_terms_options(parser)
    parser.add_argument("--frames", metavar="LINKS",
                        help="also write <name>_frames.h/.c: placement, Jacobian (world axes) "
                             "and classical acceleration of these links (comma-separated); "
                             "with --lang jax|torch|casadi every frame function of them in "
                             "the module")


def run(args) -> int:
    """Write ``<name>.h`` and ``<name>.c``."""
    terms = joint_terms_choice(args, "export")
    if terms and args.parameters:
        raise UsageError("armdyn export: --joint-terms and --parameters together are not "
                         "exported; give one of them")
    if args.lang != "c":
        return _python(args, terms)
    arm = load_arm(args, "export")
    frames = _frames(args, arm)
    _beside(args)
    header, source = export_c(arm, args.output, args.name, parameters=args.parameters,
                              joint_terms=terms or None, hint=HINT)
    taking = ""
    if args.parameters:
        taking = f"; functions take p[{len(arm.parameter_map(args.parameters).inputs)}]"
    print(f"wrote {header} and {source} ({arm.dof} joints: {', '.join(arm.joint_names)}"
          f"{taking})")
    if frames:
        written = export_frames_c(arm.chain, args.output, frames, header.stem)
        print(f"wrote {written[0]} and {written[1]} (frames {', '.join(frames)})")
    return ExitCode.OK


def _python(args, terms) -> int:
    """Write the standalone module of ``--lang jax|torch|casadi``."""
    if args.name:
        raise UsageError("armdyn export: --name names the C files and functions; with "
                         f"--lang {args.lang} give the file with -o FILE.py")
    if not str(args.output).endswith(".py"):
        raise UsageError(f"-o {args.output}: with --lang {args.lang} give the .py file to write")
    framework(args.lang)  # now, not after the derivation: exit 4 naming the extra
    arm = load_arm(args, "export")
    frames = _frames(args, arm)
    _beside(args)
    path = export_python(arm, args.output, args.lang, parameters=args.parameters,
                         joint_terms=terms or None, option="-o", frames=frames)
    taking = ""
    if args.parameters:
        taking = f"; functions take p ({len(arm.parameter_map(args.parameters).inputs)}) last"
    if frames:
        taking += f"; frames {', '.join(frames)}"
    print(f"wrote {path} for {args.lang} ({arm.dof} joints: {', '.join(arm.joint_names)}"
          f"{taking})")
    return ExitCode.OK


def _frames(args, arm) -> list[str]:
    """The links of ``--frames``, checked before anything is written."""
    frames = [name.strip() for name in (args.frames or "").split(",") if name.strip()]
    for frame in frames:
        if frame not in arm.frames:
            raise FrameNotFoundError(frame, arm.frames)
    return frames


def _beside(args) -> None:
    """Warn about an armature file beside the URDF (``identified.joint_terms.toml``) not given."""
    path, _ = resolve_input(args, "export")
    if args.joint_terms_file or path is None:
        return
    # armdyn identify -o NAME.urdf writes NAME.joint_terms.toml beside it (write_back's rule)
    beside = Path(path).with_name(f"{Path(path).stem}.joint_terms.toml")
    if beside.is_file():
        warnings.warn(f"{beside} beside the URDF holds armature this export leaves out; add "
                      f"--joint-terms armature,viscous,coulomb --joint-terms-file {beside}",
                      ArmdynWarning, stacklevel=2)
