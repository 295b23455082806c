"""``armdyn lint URDF|--robot NAME``: physically implausible links and joints of a URDF.

Prints one line per finding (level, id, link or joint, value, expected range); exits 0 with no
errors, 1 with errors (``--strict``: warnings too). ``--ignore ID,...`` silences findings;
``--package-path NAME=DIR`` says where the meshes of ``package://NAME/...`` are.
"""

from __future__ import annotations

from pathlib import Path

from armdyn._files import check_output, check_output_folder
from armdyn.checks.pictures import write_html, write_plot
from armdyn.checks.plausibility import lint
from armdyn.cli import _options as options
from armdyn.cli._flags import flag_words
from armdyn.cli.exit_codes import passed
from armdyn.errors import UsageError, one_line

HELP = "find physically implausible masses, inertias and limits in a URDF"


def add_arguments(parser) -> None:
    """Options of ``armdyn lint URDF|--robot NAME``."""
    options.add_input_options(parser)
    options.add_chain_options(parser, tips=False)
    parser.add_argument("--mass", type=float, metavar="KG",
                        help="the robot's total mass from its datasheet")
    parser.add_argument("--strict", action="store_true", help="warnings fail too (exit 1)")
    parser.add_argument("--ignore", metavar="ID,...", default="",
                        help="finding ids to leave out, comma-separated")
    parser.add_argument("--package-path", metavar="NAME=DIR", action="append", default=[],
                        help="folder of the package NAME of package://NAME/... meshes "
                             "(repeatable; looked in first)")
    parser.add_argument("--plot", metavar="DIR",
                        help="write DIR/<robot>.png: each link's shape, the box of its URDF "
                             "inertia and its CoM at the zero pose (findings in red)")
    parser.add_argument("--html", metavar="FILE",
                        help="write the same as an interactive 3-D view for a browser")
    parser.add_argument("--json", metavar="PATH", help="write the findings as JSON ('-': stdout)")
    parser.add_argument("--junit", metavar="PATH",
                        help="write JUnit XML, a testcase per finding ('-': stdout)")


def run(args) -> int:
    """Print the findings, write the reports; 0 when none fails, else 1."""
    path, tip = options.resolve_input(args, "lint")
    if args.plot is not None:
        check_output_folder(args.plot, "--plot")
    if args.html is not None:
        check_output(args.html, "--html")
    packages = _package_paths(args, path)
    ignore = [item.strip() for item in args.ignore.split(",") if item.strip()]
    report = lint(path, base=args.base, tip=tip, mass=args.mass, ignore=ignore,
                  strict=args.strict, xacro_args=options.xacro_args(args),
                  package_paths=packages, **options.model_keywords(args))
    print(options.shown(flag_words(report.table())), file=options.table_stream(args))
    if args.plot is not None:
        out = write_plot(path, report, args.plot, packages, options.xacro_args(args))
        print(f"wrote {out}", file=options.table_stream(args))
    if args.html is not None:
        out = write_html(path, report, args.html, packages, options.xacro_args(args))
        print(f"wrote {out}", file=options.table_stream(args))
    options.write_reports(report, args)
    return passed(report.passed)


def _package_paths(args, path) -> dict:
    """``--package-path NAME=DIR`` options; for ``--robot``, example-robot-data's own folder."""
    out = {}
    if args.robot is not None:
        for folder in Path(path).parents:  # share/example-robot-data/robots/.../urdf/x.urdf
            if folder.name == "example-robot-data":
                out["example-robot-data"] = str(folder)
                break
    for item in args.package_path:
        name, sep, folder = item.partition("=")
        if not sep or not name or not folder or "/" in name:
            raise UsageError(one_line(f"armdyn lint: --package-path {item!r}: write NAME=DIR "
                                      "(the package's name, its folder)"))
        if not Path(folder).is_dir():
            raise UsageError(one_line(f"armdyn lint: --package-path {item!r}: {folder!r} is "
                                      "not a folder"))
        out[name] = folder
    return out
