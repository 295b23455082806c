"""Measured joint data in: the CSV format, arrays, and the checks every input gets.

The CSV's first line is its header; the columns are named, in any order::

    t, q.<joint>, ..., [dq.<joint>, ...], [ddq.<joint>, ...], [tau.<joint> | current.<joint>, ...]

``t`` in s, strictly increasing; ``q`` in rad (revolute, continuous) or m (prismatic), ``dq``
in rad/s or m/s, ``ddq`` in rad/s² or m/s², ``tau`` in N·m or N, ``current`` (motor current,
turned into τ by the drive gains, :mod:`armdyn.identification.drives`) in A: SI throughout.
Every chain joint needs its ``q`` column; ``dq``, ``ddq``, ``tau`` and ``current`` are each
given for every joint or for none, and a joint's torque once (``tau`` or ``current``). A header
naming a joint the chain does not have, or a column of no known kind, is refused, as is a time
that does not increase: one line naming the file, the column or row, and what would be valid.

A bad row (:class:`~armdyn.errors.BadRowError`): a value that is not a number, not finite or
absurd for its column (:data:`ABSURD`), a row with the wrong number of fields, a truncated
last line. By default the first is refused in one line naming the file, the line and the
column; with ``drop_bad_rows`` every bad row is skipped, and a
:class:`~armdyn.errors.DataWarning` says how many and where (the hole a dropped row leaves in
the time stamps is then handled like any other: :mod:`armdyn.identification.sampling`).
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from armdyn.errors import BadRowError, DataWarning, InputError, one_line

__all__ = ["ABSURD", "KINDS", "Measurements", "measurements", "read_csv"]

# The column kinds of the CSV, in the order they are written.
KINDS = ("q", "dq", "ddq", "tau", "current")
UNITS = {"t": "s", "q": "rad or m", "dq": "rad/s or m/s", "ddq": "rad/s² or m/s²",
         "tau": "N·m or N", "current": "A"}
# |value| beyond which a value is absurd for its column kind: orders of magnitude beyond any
# arm (1e4 rad/s is 95,000 rpm at a joint; 1e6 N·m ten times a 1000 kg-payload robot's base;
# 1e6 rad keeps a continuous joint's thousands of turns), so only garbage (1e154, an
# uninitialised double, a sentinel -1e30) is caught, never a real reading. t up to 1e10 s
# admits Unix time in s (1.7e9), not milli- or nanoseconds.
ABSURD = {"t": 1e10, "q": 1e6, "dq": 1e4, "ddq": 1e6, "tau": 1e6, "current": 1e4}


@dataclasses.dataclass(frozen=True)
class Measurements:
    """Joint data sampled at times ``t`` (checked: finite, ``t`` strictly increasing).

    Attributes:
        t: times, shape (N,), s.
        q: joint positions, shape (N, n), rad or m, in ``joint_names`` order.
        dq, ddq: velocities and accelerations of the same shape, or None (not measured).
        tau: joint torques or forces, shape (N, n), N·m or N, or None.
        joint_names: the columns' joints, the chain's coordinate order.
        source: the file the data came from, or ``"<arrays>"``.
        current: motor currents, shape (N, n), A, or None (τ is then
            :func:`~armdyn.identification.drives.with_drive_gains`'s gain × current).
        lines: the file's line of each sample, shape (N,), or None (arrays): for messages.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    ddq: np.ndarray | None
    tau: np.ndarray | None
    joint_names: tuple
    source: str = "<arrays>"
    current: np.ndarray | None = None
    lines: np.ndarray | None = None

    @property
    def samples(self) -> int:
        """Number of samples N."""
        return len(self.t)

    def header(self) -> list[str]:
        """The CSV header of these data: ``t``, then each kind given, joint by joint."""
        return ["t"] + [f"{kind}.{joint}" for kind in KINDS if getattr(self, kind) is not None
                        for joint in self.joint_names]

    def to_csv(self, path) -> Path:
        """Write the data as CSV (the format of :func:`read_csv`, 17 significant digits)."""
        columns = [self.t[:, None]] + [getattr(self, kind) for kind in KINDS
                                       if getattr(self, kind) is not None]
        path = Path(path)
        np.savetxt(path, np.hstack(columns), delimiter=",", fmt="%.17g",
                   header=",".join(self.header()), comments="")
        return path

    def rows(self, index) -> Measurements:
        """The samples at ``index`` (a slice or index array), as Measurements."""
        pick: dict[str, Any] = {kind: None if getattr(self, kind) is None
                                else getattr(self, kind)[index]
                for kind in KINDS}
        lines = None if self.lines is None else self.lines[index]
        return dataclasses.replace(self, t=self.t[index], lines=lines, **pick)

    def row_name(self, index: int) -> str:
        """``"line L"`` of the file (or ``"sample k"`` of arrays) of sample ``index``."""
        if self.lines is None:
            return f"sample {index + 1}"
        return f"line {int(self.lines[index])}"


def measurements(t, q, tau=None, dq=None, ddq=None, joint_names=(), source: str = "<arrays>",
                 current=None, drop_bad_rows: bool = False) -> Measurements:
    """Checked :class:`Measurements` of arrays (shapes as in its attributes).

    Args:
        drop_bad_rows: skip the samples with a value not finite or absurd (:data:`ABSURD`),
            saying how many in a :class:`~armdyn.errors.DataWarning`, instead of refusing them.

    Raises:
        InputError: a shape that does not fit ``joint_names``, or a time that does not
            increase; BadRowError: a value not finite or absurd (unless ``drop_bad_rows``).
    """
    joint_names = tuple(joint_names)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise InputError(f"{source}: t has shape {t.shape}; give a 1-D array of at least two "
                         "times (s)")
    arrays: dict[str, Any] = {}  # {kind: its array or None}, Measurements' keywords
    for kind, value in zip(KINDS, (q, dq, ddq, tau, current)):
        if value is None:
            arrays[kind] = None
            continue
        value = np.asarray(value, dtype=float)
        if value.ndim == 1 and len(joint_names) == 1:
            value = value[:, None]
        if value.shape != (len(t), len(joint_names)):
            raise InputError(f"{source}: {kind} has shape {value.shape}; give shape "
                             f"({len(t)}, {len(joint_names)}): one row per time, one column per "
                             f"joint ({', '.join(joint_names)})")
        arrays[kind] = value
    if arrays["q"] is None:
        raise InputError(f"{source}: q is missing; the joint positions are needed")
    if arrays["tau"] is not None and arrays["current"] is not None:
        raise InputError(f"{source}: both tau and current given; give each joint's torque "
                         "once: tau (N·m or N) or current (A, with drive gains)")
    data = Measurements(t, joint_names=joint_names, source=source, **arrays)
    return _screened(data, drop_bad_rows)


def _screened(data: Measurements, drop_bad_rows: bool, found=()) -> Measurements:
    """The data without bad rows (dropped, or the first refused), checked.

    Args:
        found: bad rows the caller found already (a CSV's unparsable lines), as
            ``(line, column, value, problem, valid)``.
    """
    bad = _bad_values(data)
    if found or bad:
        named: list[tuple[Any, ...]] = [
            (int(data.lines[i]) if data.lines is not None else i + 1, data.row_name(i),
             column, value, problem, valid) for i, column, value, problem, valid in bad]
        named += [(line, f"line {line}", *rest) for line, *rest in found]
        named.sort(key=lambda row: row[0])
        first = named[0]
        if not drop_bad_rows:
            raise BadRowError(data.source, *first[1:])
        where = sorted({row[1] for row in named}, key=lambda name: int(name.split()[1]))
        keep = np.ones(data.samples, bool)
        keep[[i for i, *_ in bad]] = False
        listed = ", ".join(name.split()[1] for name in where[:6]) + (
            ", ..." if len(where) > 6 else "")
        noun = where[0].split()[0]
        warnings.warn(one_line(
            f"{data.source}: dropped {len(where)} bad row{'s' * (len(where) > 1)} of "
            f"{data.samples + len(found)} ({noun}{'s' * (len(where) > 1)} {listed}; the first, "
            f"{first[1]}{f', column {first[2]!r}' if first[2] else ''}: {first[4]})"),
            DataWarning, stacklevel=3)
        data = data.rows(np.flatnonzero(keep))
    if data.samples < 2:
        raise InputError(f"{data.source}: {data.samples} data row{'s' * (data.samples != 1)}"
                         f"{' left' if found or bad else ''}; give at least two samples")
    check(data)
    return data


def _bad_values(data: Measurements) -> list:
    """``(index, column, value, problem, valid)`` of the first bad value of every bad sample."""
    names = data.header()
    values = np.column_stack(list(_columns(data)))
    kinds = [name.split(".")[0] for name in names]
    limits = np.array([ABSURD[kind] for kind in kinds])
    with np.errstate(invalid="ignore"):
        wrong = ~np.isfinite(values) | (np.abs(values) > limits)
    rows = np.flatnonzero(wrong.any(axis=1))
    out = []
    for i in rows:
        j = int(np.argmax(wrong[i]))
        value, kind = values[i, j], kinds[j]
        if not np.isfinite(value):
            out.append((int(i), names[j], value, f"{value} is not a finite number",
                        "every value must be one (no NaN, inf or empty cell)"))
        else:
            out.append((int(i), names[j], value,
                        f"{value:.6g} is absurd for a {_KIND_NAMES[kind]}",
                        f"give |{kind}| <= {ABSURD[kind]:g} {UNITS[kind]}"))
    return out


_KIND_NAMES = {"t": "time", "q": "joint position", "dq": "joint velocity",
               "ddq": "joint acceleration", "tau": "joint torque", "current": "motor current"}


def check(data: Measurements) -> None:
    """Refuse data with a value that is not finite or a time that does not increase."""
    bad = _bad_values(data)
    if bad:
        i, column, value, problem, valid = bad[0]
        raise BadRowError(data.source, data.row_name(i), column, value, problem, valid)
    steps = np.diff(data.t)
    backwards = np.flatnonzero(steps <= 0)
    if backwards.size:
        k = backwards[0] + 1
        raise InputError(f"{data.source}: column 't', {data.row_name(k)}: t = {data.t[k]:.9g} s "
                         f"does not come after the previous sample's {data.t[k - 1]:.9g} s; t "
                         "must increase strictly")


def _columns(data: Measurements):
    yield data.t
    for kind in KINDS:
        if getattr(data, kind) is not None:
            yield from getattr(data, kind).T


def read_csv(path, joint_names, drop_bad_rows: bool = False) -> Measurements:
    """Read measured joint data from a CSV file (the format in the module's description).

    Args:
        path: the CSV file.
        joint_names: the chain's joints, in coordinate order (``arm.joint_names``).
        drop_bad_rows: skip bad rows (saying how many and where, in a
            :class:`~armdyn.errors.DataWarning`) instead of refusing the first.

    Raises:
        InputError: the file cannot be read, its header does not fit the joints (naming what
            is missing or not known), or t does not increase; BadRowError: a bad row (unless
            ``drop_bad_rows``).
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise InputError(f"{path}: cannot read it ({why}); give a CSV file of joint data") \
            from exc
    lines = text.splitlines()
    if not lines:
        raise InputError(f"{path}: the file is empty; the first line must be the header "
                         f"(t, {', '.join('q.' + j for j in joint_names)}, ...)")
    header = [name.strip() for name in lines[0].split(",")]
    order = _header_order(path, header, tuple(joint_names))
    ended = text.endswith(("\n", "\r"))
    table, numbers, found = _numbers(path, lines[1:], header, ended)
    arrays: dict[str, Any] = {kind: None if order.get(kind) is None else table[:, order[kind]]
                              for kind in KINDS}
    data = Measurements(table[:, header.index("t")], joint_names=tuple(joint_names),
                        source=str(path), lines=numbers, **arrays)
    return _screened(data, drop_bad_rows, found)


def _header_order(path: Path, header: list[str], joint_names: tuple) -> dict:
    """``{kind: column indices in joint order}`` of a header; refuse what does not fit."""
    expected = (f"t, q.<joint> (joints {', '.join(joint_names)}), optionally dq., ddq., and "
                "tau. or current.")
    if "t" not in header:
        raise InputError(f"{path}: header: column 't' is missing; the header is {expected}")
    duplicate = sorted({name for name in header if header.count(name) > 1})
    if duplicate:
        raise InputError(f"{path}: header: column '{duplicate[0]}' appears more than once; "
                         "give each column once")
    known = {f"{kind}.{joint}" for kind in KINDS for joint in joint_names} | {"t"}
    extra = [name for name in header if name not in known]
    if extra:
        raise InputError(one_line(f"{path}: header: column{'s' * (len(extra) > 1)} "
                                  f"{', '.join(repr(e) for e in extra)} not known; the header is "
                                  f"{expected}"))
    both = [joint for joint in joint_names
            if f"tau.{joint}" in header and f"current.{joint}" in header]
    if both:
        raise InputError(f"{path}: header: columns tau.{both[0]} and current.{both[0]} both "
                         "given; give each joint's torque once: tau.<joint> (N·m or N) or "
                         "current.<joint> (A, with drive gains)")
    mixed = [[joint for joint in joint_names if f"{kind}.{joint}" in header]
             for kind in ("tau", "current")]
    if all(mixed):
        raise InputError(f"{path}: header: tau for {', '.join(mixed[0])} but current for "
                         f"{', '.join(mixed[1])}; give tau.<joint> for every joint or "
                         "current.<joint> for every joint")
    order = {}
    for kind in KINDS:
        given = [joint for joint in joint_names if f"{kind}.{joint}" in header]
        missing = [f"{kind}.{joint}" for joint in joint_names if joint not in given]
        if kind == "q" or (given and missing):
            if missing:
                raise InputError(f"{path}: header: column{'s' * (len(missing) > 1)} "
                                 f"{', '.join(missing)} missing; {kind} is given for every joint"
                                 + (" (the positions are needed)" if kind == "q" else
                                    " or for none"))
        order[kind] = [header.index(f"{kind}.{joint}") for joint in joint_names] if given \
            else None
    return order


def _numbers(path: Path, lines: list[str], header: list[str], ended: bool):
    """``(table (rows, width), each row's line, bad lines)`` of the CSV's data lines.

    A bad line (the wrong number of fields, a cell that is not a number) is left out of the
    table and listed as ``(line, column, value, problem, valid)``; the last line, when the
    file does not end with a line break and it is short, is reported as truncated.
    """
    width = len(header)
    filled = [(number, line) for number, line in enumerate(lines, 2) if line.strip()]
    try:  # NumPy's parser in C: 20 times faster than line by line; any bad line falls back
        table = np.loadtxt([line for _, line in filled], delimiter=",", comments=None,
                           dtype=float, ndmin=2)
        if table.shape == (len(filled), width):
            return table, np.array([number for number, _ in filled], dtype=int), []
    except ValueError:
        pass
    rows: list[list[float]] = []
    numbers: list[int] = []
    # (line, column or None, value or None, problem, valid) of the lines that did not parse
    found: list[tuple[int, str | None, str | None, str, str]] = []
    last = filled[-1][0] if filled else 0
    cut = " (the file ends in this line without a line break: truncated?)"
    for number, line in enumerate(lines, 2):
        if not line.strip():
            continue
        cells = line.split(",")
        truncated = number == last and not ended
        if len(cells) != width:
            found.append((number, None, None, f"{len(cells)} values for {width} columns"
                          + (cut if truncated and len(cells) < width else ""),
                          "give one value per column of the header"))
            continue
        try:
            rows.append([float(cell) for cell in cells])
            numbers.append(number)
        except ValueError:
            column, bad = next((name, cell) for name, cell in zip(header, cells)
                               if not _is_number(cell))
            found.append((number, column, bad.strip(), f"{bad.strip()!r} is not a number"
                          + (cut if truncated else ""),
                          "give every value as a decimal number (SI units)"))
    table = np.array(rows, dtype=float).reshape(len(rows), width)
    return table, np.array(numbers, dtype=int), found


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
