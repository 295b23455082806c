"""The exit codes of the ``armdyn`` command, and the one table from error class to exit code."""

from __future__ import annotations

import enum

from armdyn.errors import (
    ArmdynError,
    BackendError,
    BenchmarkError,
    CompilationError,
    IdentificationError,
    InputError,
    MissingDependencyError,
    PinocchioMismatchError,
    SingularMassMatrixError,
    SnapshotError,
    URDFError,
)


class ExitCode(enum.IntEnum):
    """The exit codes of every command."""

    OK = 0
    MISMATCH = 1
    USAGE = 2
    BAD_INPUT_FILE = 3
    MISSING_DEPENDENCY = 4
    ENVIRONMENT = 5
    INTERRUPTED = 130  # 128 + SIGINT, as shells report a process ended by Ctrl-C


# Error class -> exit code, most specific first. Every class of armdyn.errors has its row
# (tests/cli/test_cli.py checks it); a bare ArmdynError (none is raised) is the environment's.
EXIT_CODES = (
    (InputError, ExitCode.USAGE),
    ((URDFError, SnapshotError, SingularMassMatrixError, IdentificationError),
     ExitCode.BAD_INPUT_FILE),
    (MissingDependencyError, ExitCode.MISSING_DEPENDENCY),
    ((BackendError, CompilationError, BenchmarkError, PinocchioMismatchError, ArmdynError),
     ExitCode.ENVIRONMENT),
)


def exit_code(exc: Exception) -> ExitCode:
    """The exit code of an armdyn error.

    Raises:
        Exception: ``exc`` itself when it is not an :class:`~armdyn.errors.ArmdynError` (a bug
            in armdyn: its traceback should show).
    """
    for classes, code in EXIT_CODES:
        if isinstance(exc, classes):
            return code
    raise exc


def passed(ok: bool) -> ExitCode:
    """:attr:`ExitCode.OK` when a check passed, else :attr:`ExitCode.MISMATCH`."""
    return ExitCode.OK if ok else ExitCode.MISMATCH
