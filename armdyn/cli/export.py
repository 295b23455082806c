"""``armdyn export``: write the model as self-contained C99 (source and header)."""

from __future__ import annotations

from armdyn.cli._options import add_chain_options, load_arm

HELP = "write the model as self-contained C99 (source and header)"


def add_arguments(parser) -> None:
    """Options of ``armdyn export URDF -o DIR``."""
    parser.add_argument("urdf", metavar="URDF")
    add_chain_options(parser)
    parser.add_argument("--lang", choices=("c",), default="c", help="output language (C99)")
    parser.add_argument("-o", "--output", metavar="DIR", required=True,
                        help="folder for <name>.c and <name>.h")
    parser.add_argument("--name", help="file and function prefix (default: the robot name)")


def run(args) -> int:
    """Write ``<name>.h`` and ``<name>.c``."""
    from armdyn.compiled.export import export_c

    arm = load_arm(args)
    header, source = export_c(arm, args.output, args.name)
    print(f"wrote {header} and {source} ({arm.dof} joints: {', '.join(arm.joint_names)})")
    return 0
