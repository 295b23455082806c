"""The ``armdyn`` command line: ``inspect``, ``derive``, ``validate``, and the commands of
:data:`MODULE_COMMANDS` (``bench``, ...).

Exit codes (the whole CLI):

* 0 ok
* 1 validation mismatch, or changed dynamics (``check``)
* 2 usage error (bad arguments, unknown robot name, bad numeric option)
* 3 bad URDF or snapshot (the message names the file, the element and what would be valid)
* 4 missing optional dependency
* 5 the environment failed (no C compiler, compilation failed)

Errors are one line on stderr; ``-v`` adds the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import traceback
import warnings
from pathlib import Path

from . import __version__
from .errors import ArmdynError, InputError, MissingDependencyError, URDFError

EXIT_OK, EXIT_MISMATCH, EXIT_USAGE, EXIT_BAD_URDF, EXIT_MISSING_DEPENDENCY, EXIT_ENVIRONMENT = (
    range(6))

# Commands that live in their own module: (name, module, help). Each module has
# ``add_arguments(parser)`` and ``run(args) -> int``.
MODULE_COMMANDS = (
    ("bench", "armdyn.bench", "time the compiled model against Pinocchio"),
    ("export", "armdyn.export", "write the model as self-contained C99 (source and header)"),
    ("snapshot", "armdyn.snapshot", "record the dynamics of a URDF for armdyn check"),
    ("check", "armdyn.snapshot_check", "compare the dynamics of a URDF with its snapshot"),
)


class UsageError(ArmdynError):
    """Bad command-line arguments."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, our exit code, no usage dump
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _add_chain_options(parser):
    parser.add_argument("--base", metavar="LINK", help="base link (default: the URDF's root)")
    parser.add_argument("--tip", metavar="LINK",
                        help="tip link (default: the end of the only actuated path)")
    parser.add_argument("--xacro-arg", metavar="NAME:=VALUE", action="append", default=[],
                        help="argument of a .xacro input (repeatable)")


def xacro_args(args) -> dict:
    """``--xacro-arg name:=value`` options as a dict."""
    out = {}
    for item in getattr(args, "xacro_arg", None) or []:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            raise UsageError(f"--xacro-arg {item!r}: write NAME:=VALUE")
        out[name] = value
    return out


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="armdyn", description="Euler-Lagrange dynamics of serial arms from "
                     "URDF, checked against Pinocchio.")
    parser.add_argument("--version", action="version", version=f"armdyn {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    commands = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    inspect = commands.add_parser("inspect", help="print the chain of a URDF")
    inspect.add_argument("urdf", metavar="URDF")
    _add_chain_options(inspect)

    derive = commands.add_parser("derive", help="print or write the symbolic M, C, g, tau")
    derive.add_argument("urdf", metavar="URDF")
    _add_chain_options(derive)
    derive.add_argument("--quantity", "-q", choices=("M", "C", "g", "tau"), action="append",
                        help="quantity to print (repeatable; default M and g)")
    derive.add_argument("--entry", metavar="I[,J]", action="append",
                        help="1-based entry to print, e.g. 1,2 (repeatable; default all)")
    derive.add_argument("--format", choices=("text", "latex"), default="text")
    derive.add_argument("--simplify", action="store_true",
                        help="apply sympy.trigsimp to each entry (slow for large arms)")
    derive.add_argument("-o", "--output", metavar="FILE", help="write to FILE instead of stdout")

    validate = commands.add_parser("validate", help="compare the model with Pinocchio")
    validate.add_argument("urdf", metavar="URDF", nargs="?")
    validate.add_argument("--robot", metavar="NAME",
                          help="a robot of example-robot-data by loader name (e.g. ur5, panda)")
    _add_chain_options(validate)
    from .validate import DEFAULT_SAMPLES, DEFAULT_SEED

    validate.add_argument("--samples", type=int, default=DEFAULT_SAMPLES,
                          help=f"random states (default {DEFAULT_SAMPLES}, plus 6 hand-picked)")
    validate.add_argument("--seed", type=int, default=DEFAULT_SEED,
                          help=f"seed of the states (default {DEFAULT_SEED})")
    add_report_options(validate)

    for name, module, summary in MODULE_COMMANDS:
        importlib.import_module(module).add_arguments(commands.add_parser(name, help=summary))
    return parser


def _load(args):
    from .arm import load_urdf

    return load_urdf(args.urdf, base=args.base, tip=args.tip, xacro_args=xacro_args(args))


def _inspect(args) -> int:
    arm = _load(args)
    chain = arm.chain
    out = [f"robot '{chain.robot_name}' from {chain.source}: {chain.dof} joints, "
           f"{chain.base} -> {chain.tip}, moving mass {chain.total_mass:.6g} kg",
           "joints (coordinate order):",
           f"  {'#':>2}  {'name':<24} {'type':<10} {'axis':<24} {'lower':>9} {'upper':>9} "
           f"{'effort':>8} {'velocity':>8}"]

    def number(value):
        return "-" if value is None else f"{value:.4g}"

    for i, joint in enumerate(chain.joints):
        axis = "(" + ", ".join(f"{v:.4g}" for v in joint.axis) + ")"
        out.append(f"  {i + 1:>2}  {joint.name:<24} {joint.type:<10} {axis:<24} "
                   f"{number(joint.lower):>9} {number(joint.upper):>9} {number(joint.effort):>8} "
                   f"{number(joint.velocity):>8}")
    out.append("bodies (mass in kg, centre of mass in m in the joint frame):")
    for i, body in enumerate(chain.bodies):
        com = "(" + ", ".join(f"{v:.4g}" for v in body.inertia.com) + ")"
        merged = f"  + {', '.join(body.links[1:])}" if len(body.links) > 1 else ""
        out.append(f"  {i + 1:>2}  {body.links[0]:<24} mass {body.inertia.mass:<10.6g} "
                   f"CoM {com}{merged}")
    if chain.locked_joints:
        out.append("locked at 0 (not on the chain): " + ", ".join(chain.locked_joints))
    print("\n".join(out))
    return EXIT_OK


def _parse_entry(text: str, size: int, vector: bool):
    try:
        parts = [int(p) for p in text.split(",")]
    except ValueError:
        raise UsageError(f"--entry {text!r}: give 1-based indices like 1,2") from None
    if vector and len(parts) == 2 and parts[1] == 1:
        parts = parts[:1]
    if len(parts) != (1 if vector else 2) or not all(1 <= p <= size for p in parts):
        shape = f"i in 1..{size}" if vector else f"i,j in 1..{size}"
        raise UsageError(f"--entry {text!r}: expected {shape}")
    return tuple(p - 1 for p in parts)


def _derive(args) -> int:
    import sympy

    from .derive import derive
    from .symbolic import SymbolicModel

    arm = _load(args)
    model = SymbolicModel(derive(arm.chain))
    n = arm.dof
    lines = [f"# {arm.chain.robot_name}: coordinates " + ", ".join(
        f"q{i + 1} = {name}" for i, name in enumerate(arm.joint_names))]
    quantities = args.quantity
    if not quantities:
        # Without -q: M and g, or only those an --entry I,J (matrix) / I (vector) fits.
        arity = {len(e.split(",")) for e in args.entry or []}
        quantities = [q for q, size in (("M", 2), ("g", 1)) if not arity or size in arity]
        if not quantities:
            raise UsageError(f"--entry {args.entry[0]!r}: give I for g or I,J for M (1-based)")
    for quantity in quantities:
        rows = {"M": model.derivation.M, "C": model.derivation.C,
                "g": [[e] for e in model.derivation.g]}
        vector = quantity in ("g", "tau")
        if args.entry:
            entries = [_parse_entry(e, n, vector) for e in args.entry
                       if args.quantity or len(e.split(",")) == (1 if vector else 2)]
        else:
            entries = [(i,) for i in range(n)] if vector else [
                (i, j) for i in range(n) for j in range(n)]
        for entry in entries:
            if quantity == "tau":
                value = model.tau[entry[0]]
            else:
                source = rows[quantity]
                value = model.expand(source[entry[0]][entry[1] if len(entry) > 1 else 0])
            if args.simplify:
                value = sympy.trigsimp(value)
            label = f"{quantity}[{','.join(str(i + 1) for i in entry)}]"
            text = sympy.latex(value) if args.format == "latex" else sympy.sstr(value)
            lines.append(f"{label} = {text}")
    output = "\n".join(lines) + "\n"
    if args.output:
        write_output(args.output, output, "-o")
    else:
        sys.stdout.write(output)
    return EXIT_OK


def _validate(args) -> int:
    from .arm import load_urdf
    from .validate import validate

    if (args.urdf is None) == (args.robot is None):
        raise UsageError("armdyn validate: give a URDF path or --robot NAME (one of them)")
    if args.samples < 0:
        raise UsageError(f"armdyn validate: --samples must be >= 0, got {args.samples}")
    if not (args.rtol >= 0 and args.atol >= 0):
        raise UsageError("armdyn validate: --rtol and --atol must be >= 0")
    tip = args.tip
    if args.robot is not None:
        from .robots import DEFAULT_TIPS, robot_urdf

        path = robot_urdf(args.robot)
        tip = tip or DEFAULT_TIPS.get(args.robot)
    else:
        path = args.urdf
    arm = load_urdf(path, base=args.base, tip=tip, xacro_args=xacro_args(args))
    report = validate(arm, samples=args.samples, seed=args.seed, rtol=args.rtol, atol=args.atol,
                      backend=args.backend)
    print(report.table(), file=sys.stderr if args.json == "-" else sys.stdout)
    write_reports(report, args)
    return EXIT_OK if report.passed else EXIT_MISMATCH


def add_report_options(parser, what: str = "the report") -> None:
    """--rtol, --atol, --backend, --json, --junit: shared by validate and check."""
    from .validate import DEFAULT_ATOL, DEFAULT_RTOL

    parser.add_argument("--rtol", type=float, default=DEFAULT_RTOL,
                        help=f"relative tolerance (default {DEFAULT_RTOL:g})")
    parser.add_argument("--atol", type=float, default=DEFAULT_ATOL,
                        help=f"absolute floor (default {DEFAULT_ATOL:g})")
    parser.add_argument("--backend", choices=("c", "llvm", "numpy"), default=None,
                        help="compiled backend (default: c when a compiler is found)")
    parser.add_argument("--json", metavar="PATH", help=f"write {what} as JSON ('-': stdout)")
    parser.add_argument("--junit", metavar="PATH",
                        help="write JUnit XML, a testcase per quantity")


def write_output(path, text: str, option: str) -> None:
    """Write a file the user named; one clear line (exit 2) when that is impossible."""
    try:
        Path(path).write_text(text)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write it ({exc.strerror}); give a path in an "
                         "existing, writable folder") from exc


def write_reports(result, args) -> None:
    """Write ``result.to_json()`` and ``result.to_junit()`` where --json/--junit say
    (``--json -``: standard output, and the table goes to standard error)."""
    if args.json:
        text = json.dumps(result.to_json(), indent=2) + "\n"
        if args.json == "-":
            sys.stdout.write(text)
        else:
            write_output(args.json, text, "--json")
    if args.junit:
        write_output(args.junit, result.to_junit(), "--junit")


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit code (see the module docstring)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    verbose = "-v" in argv or "--verbose" in argv
    # -v anywhere on the line, before or after the command.
    argv = [arg for arg in argv if arg not in ("-v", "--verbose")]
    with warnings.catch_warnings():
        if not verbose:
            warnings.showwarning = _one_line_warning
        return _main(argv, verbose)


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"armdyn: warning: {message}", file=sys.stderr)


def _main(argv: list[str], verbose: bool) -> int:
    try:
        args = _parser().parse_args(argv)
        if args.command is None:
            raise UsageError("armdyn: give a command: inspect, derive, validate, ... "
                             "(see armdyn --help)")
        handlers = {"inspect": _inspect, "derive": _derive, "validate": _validate}
        for name, module, _ in MODULE_COMMANDS:
            handlers[name] = importlib.import_module(module).run
        return handlers[args.command](args)
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    except Exception as exc:
        code = _exit_code(exc)
        if verbose:
            traceback.print_exc()
        print(f"armdyn: error: {exc}" if not isinstance(exc, UsageError) else f"{exc}",
              file=sys.stderr)
        return code


def _exit_code(exc: Exception) -> int:
    from .robots import UnknownRobotError

    if isinstance(exc, (UsageError, UnknownRobotError, InputError)):
        return EXIT_USAGE
    if isinstance(exc, URDFError):
        return EXIT_BAD_URDF
    if isinstance(exc, MissingDependencyError):
        return EXIT_MISSING_DEPENDENCY
    if isinstance(exc, ArmdynError):
        return EXIT_ENVIRONMENT
    raise exc  # a bug in armdyn: let the traceback show


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
