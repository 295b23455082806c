"""The ``armdyn`` command line: parse arguments, call the library, print, return an exit code.

One module per command (``inspect``, ``derive``, ``validate``, ``snapshot``/``check``,
``bench``, ``export``), each with ``add_arguments(parser)`` and ``run(args) -> int``.

Exit codes (the whole CLI, :class:`ExitCode`):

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
import enum
import sys
import traceback
import warnings

from armdyn import __version__
from armdyn.cli import bench, derive, export, inspect, snapshot, validate
from armdyn.errors import (
    ArmdynError,
    BackendError,
    CompilationError,
    InputError,
    MissingDependencyError,
    SingularMassMatrixError,
    SnapshotError,
    URDFError,
    UsageError,
)


class ExitCode(enum.IntEnum):
    """The exit codes of every command."""

    OK = 0
    MISMATCH = 1
    USAGE = 2
    BAD_INPUT_FILE = 3
    MISSING_DEPENDENCY = 4
    ENVIRONMENT = 5


# Error class -> exit code, most specific first. Any other ArmdynError is the environment's.
EXIT_CODES = (
    (InputError, ExitCode.USAGE),
    ((URDFError, SnapshotError, SingularMassMatrixError), ExitCode.BAD_INPUT_FILE),
    (MissingDependencyError, ExitCode.MISSING_DEPENDENCY),
    ((BackendError, CompilationError, ArmdynError), ExitCode.ENVIRONMENT),
)

# name -> (add_arguments, run, help)
COMMANDS = {
    "inspect": (inspect.add_arguments, inspect.run, inspect.HELP),
    "derive": (derive.add_arguments, derive.run, derive.HELP),
    "validate": (validate.add_arguments, validate.run, validate.HELP),
    "bench": (bench.add_arguments, bench.run, bench.HELP),
    "export": (export.add_arguments, export.run, export.HELP),
    "snapshot": (snapshot.add_arguments, snapshot.run, snapshot.HELP),
    "check": (snapshot.add_check_arguments, snapshot.run_check, snapshot.CHECK_HELP),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, our exit code, no usage dump
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="armdyn", description="Euler-Lagrange dynamics of serial arms from "
                     "URDF, checked against Pinocchio.")
    parser.add_argument("--version", action="version", version=f"armdyn {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    commands = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    for name, (add_arguments, _, summary) in COMMANDS.items():
        add_arguments(commands.add_parser(name, help=summary))
    return parser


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
            raise UsageError("armdyn: give a command: " + ", ".join(COMMANDS)
                             + " (see armdyn --help)")
        return COMMANDS[args.command][1](args)
    except SystemExit as exc:  # --help and --version
        return int(exc.code or 0)
    except Exception as exc:
        code = exit_code(exc)
        if verbose:
            traceback.print_exc()
        print(f"armdyn: error: {exc}" if not isinstance(exc, UsageError) else f"{exc}",
              file=sys.stderr)
        return code


def exit_code(exc: Exception) -> int:
    """The exit code of an armdyn error; anything else is a bug and re-raised."""
    for classes, code in EXIT_CODES:
        if isinstance(exc, classes):
            return int(code)
    raise exc  # a bug in armdyn: let the traceback show


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
