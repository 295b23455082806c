"""Measured joint data in: the CSV format, arrays, and the checks every input gets.

The CSV's first line is its header; the columns are named, in any order::

    t, q.<joint>, ..., [dq.<joint>, ...], [ddq.<joint>, ...], [tau.<joint>, ...]

``t`` in s, strictly increasing; ``q`` in rad (revolute, continuous) or m (prismatic), ``dq``
in rad/s or m/s, ``ddq`` in rad/s² or m/s², ``tau`` in N·m or N: SI throughout. Every chain
joint needs its ``q`` column; ``dq``, ``ddq`` and ``tau`` are each given for every joint or
for none. A header naming a joint the chain does not have, or a column of no known kind, is
refused, as is a value that is not a finite number (NaN, inf, empty) or a time that does not
increase: one line naming the file, the column or row, and what would be valid.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from armdyn.errors import InputError, one_line

__all__ = ["KINDS", "Measurements", "measurements", "read_csv"]

# The column kinds of the CSV, in the order they are written.
KINDS = ("q", "dq", "ddq", "tau")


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
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    ddq: np.ndarray | None
    tau: np.ndarray | None
    joint_names: tuple
    source: str = "<arrays>"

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
        pick = {kind: None if getattr(self, kind) is None else getattr(self, kind)[index]
                for kind in KINDS}
        return dataclasses.replace(self, t=self.t[index], **pick)


def measurements(t, q, tau=None, dq=None, ddq=None, joint_names=(), source: str = "<arrays>"
                 ) -> Measurements:
    """Checked :class:`Measurements` of arrays (shapes as in its attributes).

    Raises:
        InputError: a shape that does not fit ``joint_names``, a value not finite, or a time
            that does not increase.
    """
    joint_names = tuple(joint_names)
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or len(t) < 2:
        raise InputError(f"{source}: t has shape {t.shape}; give a 1-D array of at least two "
                         "times (s)")
    arrays = {}
    for kind, value in zip(KINDS, (q, dq, ddq, tau)):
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
    data = Measurements(t, joint_names=joint_names, source=source, **arrays)
    check(data)
    return data


def check(data: Measurements) -> None:
    """Refuse data with a value that is not finite or a time that does not increase."""
    for column, values in zip(["t"] + data.header()[1:], _columns(data)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise InputError(one_line(
                f"{data.source}: column '{column}', sample {bad[0] + 1} (of {data.samples}): "
                f"{values[bad[0]]} is not a finite number; every value must be one (no NaN, "
                "inf or empty cell)"))
    steps = np.diff(data.t)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        k = bad[0] + 1
        raise InputError(f"{data.source}: column 't', sample {k + 1}: t = {data.t[k]:.9g} s "
                         f"does not come after the previous sample's {data.t[k - 1]:.9g} s; t "
                         "must increase strictly")


def _columns(data: Measurements):
    yield data.t
    for kind in KINDS:
        if getattr(data, kind) is not None:
            yield from getattr(data, kind).T


def read_csv(path, joint_names) -> Measurements:
    """Read measured joint data from a CSV file (the format in the module's description).

    Args:
        path: the CSV file.
        joint_names: the chain's joints, in coordinate order (``arm.joint_names``).

    Raises:
        InputError: the file cannot be read, its header does not fit the joints (naming what
            is missing or not known), or a value is not a finite number, or t does not
            increase.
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
    table = _numbers(path, lines[1:], len(header))
    arrays = {kind: None if order.get(kind) is None else table[:, order[kind]] for kind in KINDS}
    return measurements(table[:, header.index("t")], arrays["q"], arrays["tau"], arrays["dq"],
                        arrays["ddq"], joint_names, str(path))


def _header_order(path: Path, header: list[str], joint_names: tuple) -> dict:
    """``{kind: column indices in joint order}`` of a header; refuse what does not fit."""
    expected = f"t, q.<joint> (joints {', '.join(joint_names)}), optionally dq., ddq., tau."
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


def _numbers(path: Path, lines: list[str], width: int) -> np.ndarray:
    """The rows of the table as floats, shape (rows, width); refuse a row that is not."""
    rows = []
    for number, line in enumerate(lines, 2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != width:
            raise InputError(f"{path}: line {number}: {len(cells)} values for {width} columns; "
                             "give one value per column of the header")
        try:
            rows.append([float(cell) for cell in cells])
        except ValueError:
            bad = next(cell for cell in cells if not _is_number(cell))
            raise InputError(one_line(f"{path}: line {number}: {bad.strip()!r} is not a number; "
                                      "give every value as a decimal number (SI units)")) \
                from None
    if len(rows) < 2:
        raise InputError(f"{path}: {len(rows)} data row{'s' * (len(rows) != 1)}; give at least "
                         "two samples")
    return np.array(rows)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
