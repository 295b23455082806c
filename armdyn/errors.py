"""Every error and warning armdyn raises, in one tree.

All exceptions derive from :class:`ArmdynError`; each kind of failure has one class, and the
command line maps classes to exit codes in one table (:mod:`armdyn.cli`). URDF problems derive from
:class:`URDFError` and carry the pieces of their message as attributes
(``path``, ``element``, ``name``) so that callers never parse strings. Their
message has the form::

    <file>: <element> '<name>': <what is wrong>; <what would be valid>

with control characters escaped (:func:`one_line`), so that it is always one line whatever
the file's names hold.
"""

from __future__ import annotations

import difflib
import os
import re
from collections.abc import Iterable

# Characters that would break a one-line message: C0/C1 controls (newline, NUL, escape, ...)
# and the Unicode line and paragraph separators.
_LINE_BREAKING = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def one_line(text: object) -> str:
    r"""``str(text)`` with every control character escaped.

    A newline becomes ``\n``, NUL ``\x00``, so that a quoted name can never start a second
    line of a message.
    """
    return _LINE_BREAKING.sub(lambda match: match.group().encode("unicode_escape").decode(),
                              str(text))


class ArmdynError(Exception):
    """Root of every exception raised by armdyn."""


class ArmdynWarning(UserWarning):
    """Soft problems (a massless leaf link, an unnormalised axis): the model is still right."""


class URDFWarning(ArmdynWarning):
    """Something in a URDF that armdyn reads but that looks wrong (off the chain, say)."""


class NonPhysicalWarning(URDFWarning):
    """A link with a mass or inertia no rigid body has, modelled as given on request.

    ``allow_nonphysical=True`` (``--allow-nonphysical``): Pinocchio computes with such a
    tensor, so armdyn does too, and says so once per link.
    """


class ParameterWarning(ArmdynWarning):
    """A parameter file whose nominal values do not reproduce the URDF's numbers.

    The model without ``p`` (at the nominal values) is then not the URDF's.
    """


class FallbackWarning(ArmdynWarning):
    """A slower compiled backend is used because the preferred one is unavailable."""


class DataWarning(ArmdynWarning):
    """Measured data changed on the way in: resampled, split at gaps, bad rows dropped.

    Each is said in one line, so that nothing the user gave changes unseen.
    """


class URDFError(ArmdynError):
    """A URDF that cannot be turned into a correct chain.

    Attributes:
        path: the file (or ``"<string>"``) the URDF came from.
        element: the XML element kind, e.g. ``"joint"``, ``"link"``, ``"inertia"``.
        name: the ``name`` attribute of that element (or of its link/joint), if any.
        problem: what is wrong.
        valid: what would be valid instead.
    """

    def __init__(self, path: str | os.PathLike[str], element: str, name: str | None,
                 problem: str, valid: str = "") -> None:
        self.path = str(path)
        self.element = element
        self.name = name
        self.problem = problem
        self.valid = valid
        where = f"{element} '{name}'" if name is not None else element
        message = f"{self.path}: {where}: {problem}"
        if valid:
            message += f"; {valid}"
        super().__init__(one_line(message))


class URDFSyntaxError(URDFError):
    """Not well-formed XML, or not a ``<robot>`` document."""


class URDFSecurityError(URDFError):
    """A DTD, entity declaration or external reference: refused for untrusted files."""


class URDFValueError(URDFError):
    """A number that is missing, not a number, not finite, or out of its valid range."""


class URDFInertiaError(URDFValueError):
    """A negative mass, or an inertia tensor that no rigid body can have."""


class URDFAxisError(URDFValueError):
    """A joint axis of zero length."""


class UnsupportedJointError(URDFError):
    """A joint type (floating, planar, mimic on the chain) that armdyn does not model."""


class URDFStructureError(URDFError):
    """Missing parent/child links, duplicate names, cycles, several roots."""


class XacroError(URDFError):
    """A ``.xacro`` file that xacro cannot expand (a missing argument, ``$(find PKG)``, ...).

    Attributes:
        argument: the missing argument's name, when that is the problem (else ``None``).
    """

    def __init__(self, path: str | os.PathLike[str], element: str, name: str | None,
                 problem: str, valid: str = "", argument: str | None = None) -> None:
        self.argument = argument
        super().__init__(path, element, name, problem, valid)


class InputError(ArmdynError, ValueError):
    """Input of the wrong shape or value: arrays, options, tolerances, names."""


class BadRowError(InputError):
    """A row of measured data that cannot be used.

    A value that is not a number, not finite or absurd for its column, a row with the wrong
    number of fields, a truncated last line. The message names the file, the row (its line in
    a file, its sample for arrays) and the column, and ends with how to skip such rows
    (``drop_bad_rows=True``; the command line says ``--drop-bad-rows``: :meth:`with_skip`).

    Attributes:
        path: the file (or ``"<arrays>"``); row: ``"line 12"`` or ``"sample 11"``;
        column: the column's name (None: the whole row); value: the cell's text (or None);
        problem: what is wrong; valid: what would be valid; skip: how to skip such rows.
    """

    def __init__(self, path: object, row: str, column: str | None, value: str | None,
                 problem: str, valid: str, skip: str = "drop_bad_rows=True") -> None:
        self.path, self.row, self.column, self.value = str(path), row, column, value
        self.problem, self.valid, self.skip = problem, valid, skip
        where = f"{row}, column '{column}'" if column is not None else row
        super().__init__(one_line(f"{self.path}: {where}: {problem}; {valid} (or {skip} to "
                                  "skip such rows)"))

    def with_skip(self, skip: str) -> BadRowError:
        """The same error, naming another way to skip such rows (a command-line flag)."""
        return BadRowError(self.path, self.row, self.column, self.value, self.problem,
                           self.valid, skip)


class ChainSelectionError(URDFError, InputError):
    """Unknown base/tip link names, a tip that is not below the base, or no single default tip.

    A choice of the caller's (``base=``/``tip=``, ``--base``/``--tip``) that does not fit the
    file: an :class:`InputError` (a usage error, exit code 2) as well as a :class:`URDFError`
    (it carries the same attributes).
    """


class UsageError(InputError):
    """Bad command-line arguments."""


class UnknownRobotError(InputError):
    """No robot of that name in example-robot-data."""

    def __init__(self, name: str, names: Iterable[str],
                 problem: str = "is not in example-robot-data") -> None:
        self.name = name
        self.names = sorted(names)
        lowered = {n.lower(): n for n in self.names}
        self.closest = [lowered[n] for n in difflib.get_close_matches(
            str(name).lower(), list(lowered), n=3, cutoff=0.6)]
        listed = ("closest: " + ", ".join(self.closest) if self.closest else
                  "valid names: e.g. " + ", ".join([n for n in ("ur5", "panda") if n in self.names]
                                                   or self.names[:3]))
        super().__init__(one_line(f"robot '{name}' {problem}; {listed} (armdyn robots lists "
                                  f"all {len(self.names)})"))


class FrameNotFoundError(InputError):
    """A frame name that is no link of the URDF.

    Attributes:
        name: the name given; frames: every frame's name; closest: the closest of them.
    """

    def __init__(self, name: object, frames: Iterable[str]) -> None:
        self.name = name
        self.frames = list(frames)
        self.closest = difflib.get_close_matches(str(name), self.frames, n=3, cutoff=0.4)
        listed = ("closest: " + ", ".join(self.closest) if self.closest
                  else "frames: " + ", ".join(self.frames[:8])
                  + (", ..." if len(self.frames) > 8 else ""))
        super().__init__(one_line(f"frame {name!r:.60} is not a link of the URDF; {listed} "
                                  f"({len(self.frames)} frames: arm.frames)"))


class SingularJacobianError(InputError):
    """A frame's Jacobian of less than full row rank at a state: no task-space inertia there.

    Attributes:
        frame: the frame; rank: the Jacobian's rank; rows: its rows (6, or 3 linear);
        state: the index of the state in the batch (0 for one state); q: that state.
    """

    def __init__(self, frame: str, rank: int, rows: int, state: int, q: Iterable[float]) -> None:
        self.frame, self.rank, self.rows, self.state = frame, rank, rows, state
        self.q = [float(x) for x in q]
        shown = ", ".join(f"{x:.6g}" for x in self.q)
        super().__init__(one_line(
            f"frame '{frame}': Jacobian of rank {rank} < {rows} at state {state} "
            f"(q = [{shown}]), so J M⁻¹ Jᵀ is singular there; give a state away from "
            "the singularity" + ("" if rows == 3 else ", or linear=True for the 3 linear rows")))


class SnapshotError(ArmdynError):
    """A snapshot file that cannot be used: unreadable, corrupt, edited, or from a newer armdyn.

    Attributes:
        path: the snapshot file (or ``"<snapshot>"``).
        problem: what is wrong.
        valid: what would be valid instead.
    """

    def __init__(self, path: str | os.PathLike[str], problem: str, valid: str = "") -> None:
        self.path = str(path)
        self.element = "snapshot"
        self.name = None
        self.problem = problem
        self.valid = valid
        super().__init__(f"{self.path}: snapshot: {problem}" + (f"; {valid}" if valid else ""))


class SingularMassMatrixError(ArmdynError):
    """M(q) is not positive definite at a state, so forward dynamics is undefined there."""


class BackendError(ArmdynError):
    """An unknown backend or method, or one not available here (no C compiler, no LLVM)."""


class CompilationError(ArmdynError):
    """The C compiler or linker failed on generated code.

    The message is one line (the compiler's first error); the full output is kept apart and
    shown with tracebacks (``armdyn -v``).

    Attributes:
        command: the command line that failed, as a list of words.
        stderr: the compiler's full output.
    """

    def __init__(self, message: str, command: Iterable[str] = (), stderr: str = "") -> None:
        self.command = list(command)
        self.stderr = stderr
        super().__init__(message)
        if stderr and hasattr(self, "add_note"):  # Python >= 3.11: shown in tracebacks
            self.add_note(" ".join(self.command) + "\n" + stderr.rstrip())


class IdentificationError(ArmdynError):
    """Identification found no result it can stand by in the data, or could not write it.

    The consistent fit's solver stopped without an optimal solution (outliers, a trajectory
    that does not excite the arm), or the identified URDF does not read back as the fit (its
    text could not be edited safely). Exit code 3, like a bad input file: the measured data
    or the URDF are what to look at.
    """


class BenchmarkError(ArmdynError):
    """A benchmark could not be measured (exit code 5, the environment).

    Its fresh child process failed, or its build cache was not as the measurement needs it.
    """


class PinocchioMismatchError(ArmdynError):
    """Pinocchio's model of the chain disagrees with armdyn's on a convention (gravity, nv)."""


class MissingDependencyError(ArmdynError, ImportError):
    """An optional dependency is not installed; the message says how to install it."""
