"""The ``armdyn`` command line: parse arguments, call the library, print, return an exit code.

One module per command (``inspect``, ``derive``, ``validate``, ``compare``, ``snapshot``/``check``,
``bench``, ``export``, ``robots``, ``excite``, ``identify``, ...), each with ``HELP``,
``add_arguments(parser)`` and ``run(args) -> ExitCode``; the options several commands share
are in :mod:`armdyn.cli._options`.

Exit codes (the whole CLI, :class:`ExitCode`; errors map to them in one table,
:data:`armdyn.cli.exit_codes.EXIT_CODES`):

* 0 ok
* 1 validation mismatch, or changed dynamics (``check``)
* 2 usage error (bad arguments, unknown robot name, bad numeric option)
* 3 bad URDF or snapshot (the message names the file, the element and what would be valid),
  or measured data the identification finds no result in
* 4 missing optional dependency
* 5 the environment failed (no C compiler, compilation failed)
* 130 interrupted (Ctrl-C, SIGINT): one line ``armdyn: interrupted``

Errors are one line on stderr; ``-v`` adds the traceback. A standard output closed early
(``armdyn validate ... | head``) is not an error: what is left of the output is dropped and
the exit code stays the command's.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
import warnings

from armdyn._version import __version__
from armdyn.cli import (
    base_parameters,
    bench,
    compare,
    crosscheck,
    derive,
    excite,
    export,
    identify,
    inertia,
    inspect,
    lint,
    robots,
    snapshot,
    validate,
)
from armdyn.cli._flags import flag_words
from armdyn.cli._options import check_outputs, forget_robots, shown
from armdyn.cli.exit_codes import EXIT_CODES, ExitCode, exit_code
from armdyn.errors import UsageError, one_line

__all__ = ["COMMANDS", "EXIT_CODES", "ExitCode", "exit_code", "main"]

# name -> (add_arguments, run, help)
COMMANDS = {
    "inspect": (inspect.add_arguments, inspect.run, inspect.HELP),
    "derive": (derive.add_arguments, derive.run, derive.HELP),
    "validate": (validate.add_arguments, validate.run, validate.HELP),
    "compare": (compare.add_arguments, compare.run, compare.HELP),
    "bench": (bench.add_arguments, bench.run, bench.HELP),
    "export": (export.add_arguments, export.run, export.HELP),
    "snapshot": (snapshot.add_arguments, snapshot.run, snapshot.HELP),
    "check": (snapshot.add_check_arguments, snapshot.run_check, snapshot.CHECK_HELP),
    "robots": (robots.add_arguments, robots.run, robots.HELP),
    "lint": (lint.add_arguments, lint.run, lint.HELP),
    "inertia": (inertia.add_arguments, inertia.run, inertia.HELP),
    "crosscheck": (crosscheck.add_arguments, crosscheck.run, crosscheck.HELP),
    "base-parameters": (base_parameters.add_arguments, base_parameters.run, base_parameters.HELP),
    "excite": (excite.add_arguments, excite.run, excite.HELP),
    "identify": (identify.add_arguments, identify.run, identify.HELP),
}


class _Parser(argparse.ArgumentParser):
    subcommands: dict[str, argparse.ArgumentParser]  # the top parser's: {command: its parser}

    def error(self, message):  # one line, our exit code, no usage dump
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _parser() -> _Parser:
    """The ``armdyn`` parser; its ``subcommands`` is ``{command: its subparser}``."""
    parser = _Parser(prog="armdyn", description="Euler-Lagrange dynamics of robots from URDF "
                     "(serial arms, kinematic trees, floating bases), checked against "
                     "Pinocchio.")
    parser.add_argument("--version", action="version", version=f"armdyn {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="tracebacks on errors")
    commands = parser.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    subparsers: dict[str, argparse.ArgumentParser] = {}
    for name, (add_arguments, _, summary) in COMMANDS.items():
        subparsers[name] = commands.add_parser(name, help=summary)
        add_arguments(subparsers[name])
    parser.subcommands = subparsers
    return parser


def _parse(argv: list[str]):
    """Parsed arguments; an unknown argument is the command's usage error (``armdyn CMD: ...``)."""
    parser = _parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:
        parser.subcommands.get(args.command, parser).error(
            "unrecognized arguments: " + " ".join(unknown))
    return args


def error_message(exc: Exception, command: str | None) -> str:
    """The one line printed for an error: usage errors as ``armdyn COMMAND: ...``.

    Every control character is escaped (:func:`armdyn.errors.one_line`), so that a quoted
    value of the user's cannot split the line; the Python arguments a library message names
    are given as their flags (:func:`armdyn.cli._flags.flag_words`).
    """
    text = flag_words(shown(one_line(exc)))
    if not isinstance(exc, UsageError):
        return f"armdyn: error: {text}"
    if text.startswith("armdyn"):
        return text
    return f"armdyn {command}: {text}" if command else f"armdyn: {text}"


def main(argv: list[str] | None = None) -> int:
    """Run the ``armdyn`` command.

    Args:
        argv: the arguments after the program name (default: ``sys.argv[1:]``).

    Returns:
        The exit code (see the module docstring).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    verbose = "-v" in argv or "--verbose" in argv
    # -v anywhere on the line, before or after the command.
    argv = [arg for arg in argv if arg not in ("-v", "--verbose")]
    forget_robots()
    stdout = sys.stdout
    sys.stdout = _PipeGuard(stdout)
    try:
        with warnings.catch_warnings():
            if not verbose:
                warnings.showwarning = _one_line_warning
            code = _main(argv, verbose)
        sys.stdout.flush()
    except KeyboardInterrupt:
        # Ctrl-C: one line, the shell's code for SIGINT. Compiler jobs are killed where they
        # are waited for, and cache entries are renamed into place whole, so none is half-written.
        if verbose:
            traceback.print_exc()
        print("armdyn: interrupted", file=sys.stderr)
        code = ExitCode.INTERRUPTED
    finally:
        sys.stdout = stdout
    return int(code)


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"armdyn: warning: {flag_words(shown(one_line(message)))}", file=sys.stderr)


def _main(argv: list[str], verbose: bool) -> int:
    try:
        args = _parse(argv)
        if args.command is None:
            raise UsageError("armdyn: give a command: " + ", ".join(COMMANDS)
                             + " (see armdyn --help)")
        if getattr(args, "json", None) == "-" and getattr(args, "junit", None) == "-":
            raise UsageError(f"armdyn {args.command}: --json - and --junit - both want standard "
                             "output; give one of them a file")
        check_outputs(args)
        return COMMANDS[args.command][1](args)
    except SystemExit as exc:  # --help and --version
        return ExitCode(int(exc.code or 0))
    except Exception as exc:
        code = exit_code(exc)
        if verbose:
            traceback.print_exc()
        command = next((arg for arg in argv if arg in COMMANDS), None)
        print(error_message(exc, command), file=sys.stderr)
        return code


class _PipeGuard:
    """Standard output that a reader may close early: the rest of the output is dropped."""

    def __init__(self, stream):
        self._stream = stream
        self._closed = False

    def write(self, text: str) -> int:
        if not self._closed:
            try:
                self._stream.write(text)
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self._closed:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._drop()

    def _drop(self) -> None:
        # What is still buffered would fail again when Python flushes at exit: send it to
        # the null device instead (a stream without a file descriptor has nothing to flush).
        self._closed = True
        try:
            descriptor = self._stream.fileno()
        except (AttributeError, OSError, ValueError):
            return
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, descriptor)
        os.close(null)

    def __getattr__(self, name):
        return getattr(self._stream, name)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
