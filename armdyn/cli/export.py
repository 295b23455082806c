"""``armdyn export URDF|--robot NAME -o DIR``: write the model as self-contained C99.

The command line of :func:`armdyn.compiled.export.export_c`: ``<name>.h`` and ``<name>.c``.
"""

from __future__ import annotations

from armdyn.cli._options import (
    add_chain_options,
    add_input_options,
    add_parameter_option,
    load_arm,
)
from armdyn.cli.exit_codes import ExitCode
from armdyn.compiled.export import export_c

HELP = "write the model as self-contained C99 (source and header)"


def add_arguments(parser) -> None:
    """Options of ``armdyn export URDF|--robot NAME -o DIR``."""
    add_input_options(parser)
    add_chain_options(parser)
    parser.add_argument("--lang", choices=("c",), default="c", help="output language (C99)")
    parser.add_argument("-o", "--output", metavar="DIR", required=True,
                        help="folder for <name>.c and <name>.h")
    parser.add_argument("--name", help="file and function prefix (default: the robot name)")
    add_parameter_option(parser)


def run(args) -> int:
    """Write ``<name>.h`` and ``<name>.c``."""
    arm = load_arm(args, "export")
    header, source = export_c(arm, args.output, args.name, parameters=args.parameters)
    taking = ""
    if args.parameters:
        taking = f"; functions take p[{len(arm.parameter_map(args.parameters).inputs)}]"
    print(f"wrote {header} and {source} ({arm.dof} joints: {', '.join(arm.joint_names)}"
          f"{taking})")
    return ExitCode.OK
