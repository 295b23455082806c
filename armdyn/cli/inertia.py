"""``armdyn inertia URDF --mass LINK=KG ... | --density KG/M3 -o OUT``: inertials from shapes.

Each link named (or, with ``--density``, each link with geometry) gets the mass, centre of
mass and inertia of a uniform solid filling its collision geometry (visual when it has none);
the URDF is written to ``-o`` with only those ``<inertial>`` numbers changed, and a table of
old against new is printed (:mod:`armdyn.identification.mesh_inertials`).
"""

from __future__ import annotations

from armdyn._files import check_output
from armdyn.cli import _options as options
from armdyn.cli.exit_codes import ExitCode
from armdyn.cli.lint import _package_paths
from armdyn.errors import UsageError, one_line
from armdyn.identification.mesh_inertials import mesh_inertials, write_inertials

HELP = "compute links' inertials from their meshes and write them into a copy of the URDF"


def add_arguments(parser) -> None:
    """Options of ``armdyn inertia``."""
    options.add_input_options(parser)
    parser.add_argument("--mass", metavar="LINK=KG", action="append", default=[],
                        help="a link's mass, spread uniformly over its shape (repeatable)")
    parser.add_argument("--density", type=float, metavar="KG/M3",
                        help="density of every other link with geometry")
    parser.add_argument("--package-path", metavar="NAME=DIR", action="append", default=[],
                        help="folder of the package NAME of package://NAME/... meshes")
    parser.add_argument("-o", "--output", metavar="URDF", required=True,
                        help="the URDF to write (the input with the new inertials)")
    parser.set_defaults(tip=None)  # resolve_input reads it; inertia takes no chain


def run(args) -> int:
    """Compute, print the table, write the URDF."""
    path, _ = options.resolve_input(args, "inertia")
    masses = {}
    for item in args.mass:
        link, sep, value = item.rpartition("=")
        try:
            masses[link] = float(value)
        except ValueError:
            link = ""
        if not sep or not link:
            raise UsageError(one_line(f"armdyn inertia: --mass {item!r}: write LINK=KG, e.g. "
                                      "--mass forearm=2.3"))
    if not masses and args.density is None:
        raise UsageError("armdyn inertia: give --mass LINK=KG (repeatable) or --density KG/M3")
    check_output(args.output, "-o")
    result = mesh_inertials(path, masses, args.density, _package_paths(args, path))
    print(result.table())
    write_inertials(result, args.output)
    print(f"wrote {args.output} ({len(result.links)} link inertial(s) changed)")
    return ExitCode.OK
