"""The result of ``check``: per quantity and library, per change of the chain, and the whole.

:class:`CheckResult` is what :func:`armdyn.checks.regression.check_snapshot` returns: a verdict,
the text, JSON (schema ``armdyn.check/1``) and JUnit forms; :class:`QuantityCheck` one
quantity of one library against the snapshot, :class:`ModelChange` one difference of the
chain (:mod:`armdyn.checks.model_changes`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from armdyn.checks.comparison import compare_states
from armdyn.checks.junit import junit, suite_name
from armdyn.checks.snapshot import SOURCE_LABELS, SOURCES

__all__ = ["CHECK_SCHEMA", "CheckResult", "ModelChange", "QuantityCheck", "pair_text",
           "quantity_check"]

CHECK_SCHEMA = "armdyn.check/1"


@dataclass(frozen=True)
class QuantityCheck:
    """One quantity of one library, now against the snapshot.

    Attributes:
        quantity: ``"M"``, ``"C"``, ``"g"`` or ``"tau"``.
        source: ``"armdyn"`` or ``"pinocchio"``.
        passed: every state within ``atol + rtol * max|recorded|``.
        max_abs_error: largest ``|now - recorded|`` over states and entries (units of the
            quantity).
        max_rel_error: largest per-state error relative to ``max(max|recorded|, atol/rtol)``.
        worst_state: index of the recorded state with the worst margin.
        worst_entry: joint names of the worst entry there: (row, column) for M and C, (row,)
            for g and tau.
        recorded, current: that entry's value in the snapshot and now.
        joints: joints (rows or columns) with an entry out of tolerance at some state, in
            chain order.
        failed_states: how many of the ``states`` compared are out of tolerance.
    """

    quantity: str
    source: str
    passed: bool
    max_abs_error: float
    max_rel_error: float
    worst_state: int
    worst_entry: tuple
    recorded: float
    current: float
    joints: tuple
    failed_states: int
    states: int

    @property
    def entry_label(self) -> str:
        """The worst entry as text: the quantity and the joint names, e.g. ``M[j1, j2]``."""
        return f"{self.quantity}[{', '.join(self.worst_entry)}]"

    def summary(self) -> str:
        """One line: what changed, where, by how much."""
        label = SOURCE_LABELS[self.source]
        if self.passed:
            return (f"{self.quantity:<4} {label:<9} PASS  max abs diff {self.max_abs_error:.3g}, "
                    f"rel {self.max_rel_error:.3g}")
        return (f"{self.quantity:<4} {label:<9} FAIL  at {self.failed_states} of {self.states} "
                f"states, joints {', '.join(self.joints)}; worst {self.entry_label} at state "
                f"{self.worst_state}: {pair_text(self.recorded, self.current)} (rel "
                f"{self.max_rel_error:.3g}); largest abs diff {self.max_abs_error:.3g}")


@dataclass(frozen=True)
class ModelChange:
    """A difference between the chain now and the snapshot's.

    Attributes:
        kind: ``"mass"``, ``"centre of mass"``, ``"inertia"``, ``"geometry"`` (a joint's
            origin, which places the next link), ``"joint"`` (type, axis, links), ``"body"``
            (the links merged into it) or ``"chain"`` (base, tip, locked joints, gravity).
        link: the URDF link concerned (for geometry: the link the joint's origin is given
            in), or ``None``.
        joint: the joint concerned, or ``None``.
        detail: what changed, with old and new values and units.
    """

    kind: str
    link: str | None
    joint: str | None
    detail: str

    def __str__(self) -> str:
        if self.link is not None:
            return f"link '{self.link}': {self.kind}: {self.detail}"
        if self.joint is not None:
            return f"joint '{self.joint}': {self.kind}: {self.detail}"
        return f"{self.kind}: {self.detail}"


@dataclass(frozen=True)
class CheckResult:
    """The arm now against a snapshot; ``passed`` when the dynamics are unchanged.

    Built once, by :func:`check_snapshot`, with every field named; frozen.

    Attributes:
        source: the URDF checked; snapshot: the snapshot file (or ``"<snapshot>"``).
        robot: the robot's name; joint_names: its coordinates now; recorded_joint_names: in
            the snapshot.
        urdf_sha256, recorded_urdf_sha256: of the URDF bytes now and when recorded.
        states: number of recorded states compared.
        rtol, atol: tolerances.
        quantities: one :class:`QuantityCheck` per quantity and library (empty when the
            joints changed, see ``structure``).
        changes: :class:`ModelChange` per difference of the chain.
        structure: why the values could not be compared (other joints), else ``None``.
        versions, recorded_versions: library versions now and when recorded.
        xacro_args: the arguments the ``.xacro`` input was expanded with.
        base, tip: the chain checked (with ``xacro_args``, for the JUnit suite's name).
        parameters: the ``inputs.parameters`` record of the parametric model checked, or
            ``None``; parameter_change: one line when it differs from the recorded one (or
            its nominal values no longer reproduce the URDF), else ``None``.
        rewrite: how to rewrite the snapshot, said when the check fails (the ``rewrite`` of
            :func:`check_urdf`), or ``""``.
    """

    source: str
    snapshot: str
    robot: str
    joint_names: list[str]
    recorded_joint_names: list[str]
    urdf_sha256: str
    recorded_urdf_sha256: str
    states: int
    rtol: float
    atol: float
    quantities: tuple[QuantityCheck, ...]
    changes: tuple[ModelChange, ...]
    structure: str | None = None
    versions: dict = field(default_factory=dict)
    recorded_versions: dict = field(default_factory=dict)
    xacro_args: dict = field(default_factory=dict)
    base: str = ""
    tip: str = ""
    parameters: dict | None = None
    parameter_change: str | None = None
    rewrite: str = ""

    @property
    def passed(self) -> bool:
        """Whether the structure matches and every quantity is within tolerance."""
        return self.structure is None and all(q.passed for q in self.quantities)

    def failed(self) -> list:
        """``"M (armdyn)"``-style labels of the quantities that changed."""
        return [f"{q.quantity} ({SOURCE_LABELS[q.source]})" for q in self.quantities
                if not q.passed]

    def version_changes(self) -> list:
        """``"pinocchio 3.1.0 -> 3.2.0"`` for each library whose version changed."""
        out = []
        for name in sorted(set(self.versions) | set(self.recorded_versions)):
            old, new = self.recorded_versions.get(name, "-"), self.versions.get(name, "-")
            if old != new:
                out.append(f"{name} {old} -> {new}")
        return out

    def cause(self) -> str | None:
        """Which side changed: the URDF's model (both libraries agree) or one library."""
        if self.passed or self.structure is not None:
            return None
        changed = {source for source in SOURCES
                   if any(not q.passed for q in self.quantities if q.source == source)}
        same_bytes = self.urdf_sha256 == self.recorded_urdf_sha256
        versions = "; ".join(self.version_changes()) or "same versions"
        if changed == set(SOURCES):
            if same_bytes:
                return ("armdyn and Pinocchio both changed with the same URDF bytes: the "
                        f"libraries read the URDF differently now ({versions})")
            return "armdyn and Pinocchio both changed: the arm's model in the URDF changed"
        if changed == {"armdyn"}:
            return ("only armdyn's values changed, Pinocchio's did not: a change in armdyn "
                    f"({versions}); run armdyn validate on this URDF")
        return (f"only Pinocchio's values changed, armdyn's did not: a change in Pinocchio "
                f"({versions})")

    def _compared(self) -> str:
        """What was compared: ``"M, C, g, tau"``, and the recorded frames' quantities."""
        frames = list(dict.fromkeys(q.quantity.rsplit(" ", 1)[0] for q in self.quantities
                                    if " " in q.quantity))
        if not frames:
            return "M, C, g, tau"
        return (f"M, C, g, tau and the placement, Jacobian and drift of frame"
                f"{'s' if len(frames) != 1 else ''} {', '.join(frames)}")

    def message(self) -> str:
        """Readable text: verdict, what changed in the URDF per link, and per quantity."""
        tolerance = f"tolerance {self.atol:g} + {self.rtol:g}*|recorded|"
        joints = len(self.joint_names)
        what = (f"{self.robot}, {joints} joint{'s' if joints != 1 else ''}, {self.states} "
                f"states, {tolerance}")
        lines = []
        if self.passed:
            lines.append(f"PASS: {self.source} matches {self.snapshot}: {self._compared()} of "
                         f"armdyn and Pinocchio unchanged ({what})")
        else:
            lines.append(f"FAIL: {self.source} differs from {self.snapshot} ({what})")
            if self.structure is not None:
                lines.append(f"  {self.structure}")
        if self.parameter_change:
            lines.append(f"  {self.parameter_change}")
        if self.urdf_sha256 != self.recorded_urdf_sha256:
            lines.append(f"  the URDF changed (sha256 {self.recorded_urdf_sha256[:12]}... -> "
                         f"{self.urdf_sha256[:12]}...)" + (":" if self.changes else
                                                          ", its chain did not"))
        elif self.changes:
            lines.append("  the chain changed, with the same URDF bytes:")
        for change in self.changes:
            lines.append(f"    {change}")
        if self.passed and self.changes:
            lines.append("  (these changes do not affect M, C, g, tau at the recorded states)")
        if not self.passed and self.quantities:
            lines.append("  dynamics now vs recorded:")
            lines += [f"    {q.summary()}" for q in self.quantities]
        cause = self.cause()
        if cause:
            lines.append(f"  cause: {cause}")
        if self.version_changes() and (self.passed or cause is None):
            lines.append("  versions changed since the snapshot: " + "; ".join(
                self.version_changes()))
        if not self.passed:
            lines.append("  if the change is intended, rewrite the snapshot"
                         + (f": {self.rewrite}" if self.rewrite else ""))
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The check as JSON, schema ``armdyn.check/1``."""

        def finite(value: Any) -> Any:
            return value if not isinstance(value, float) or math.isfinite(value) else str(value)

        return {
            "schema": CHECK_SCHEMA, "passed": self.passed, "urdf": self.source,
            "snapshot": self.snapshot, "robot": self.robot, "base": self.base, "tip": self.tip,
            "xacro_args": dict(self.xacro_args), "joint_names": list(self.joint_names),
            "recorded_joint_names": list(self.recorded_joint_names),
            "urdf_sha256": self.urdf_sha256, "recorded_urdf_sha256": self.recorded_urdf_sha256,
            "states": self.states, "rtol": self.rtol, "atol": self.atol,
            "structure": self.structure, "cause": self.cause(),
            "quantities": [{k: finite(v) if not isinstance(v, tuple) else list(v)
                            for k, v in asdict(q).items()} for q in self.quantities],
            "changes": [{**asdict(c), "text": str(c)} for c in self.changes],
            "versions": dict(self.versions), "recorded_versions": dict(self.recorded_versions),
            "parameters": self.parameters, "parameter_change": self.parameter_change,
        }

    def to_junit(self) -> str:
        """JUnit XML: a testcase for the chain and one per quantity and library."""
        changes = "\n".join(str(c) for c in self.changes)
        rows = [("chain (joints of the snapshot)", self.structure)]
        rows += [(f"{q.quantity} ({SOURCE_LABELS[q.source]}) vs {self.snapshot}",
                  None if q.passed else q.summary()) for q in self.quantities]
        cases = [(name, failure, failure + ("\n" + changes if changes else "")
                  if failure is not None else "") for name, failure in rows]
        return junit(suite_name("check", self.robot, self.base, self.tip, self.xacro_args), cases,
                     system_out=self.message())


def quantity_check(quantity: str, source: str, current: np.ndarray, recorded: np.ndarray,
                   names: Sequence[str], rtol: float, atol: float) -> QuantityCheck:
    """One quantity of one library, now against the recorded values (joint names for rows)."""
    c = compare_states(current, recorded, rtol, atol, names)
    return QuantityCheck(
        quantity=quantity, source=source, passed=c.passed, max_abs_error=c.max_abs,
        max_rel_error=c.max_rel, worst_state=c.worst_state, worst_entry=c.worst_names,
        recorded=c.reference, current=c.current, joints=c.joints,
        failed_states=c.failed_states, states=c.states)


def pair_text(old: Any, new: Any, unit: str = "") -> str:
    """``old -> new unit`` with enough digits that the two differ on the page."""
    old, new = np.atleast_1d(np.asarray(old, dtype=float)), np.atleast_1d(
        np.asarray(new, dtype=float))

    def text(values: np.ndarray, digits: int) -> str:
        parts = [f"{v:.{digits}g}" for v in values]
        return parts[0] if len(parts) == 1 else "(" + ", ".join(parts) + ")"

    for digits in (6, 10, 17):
        if text(old, digits) != text(new, digits):
            break
    return f"{text(old, digits)} -> {text(new, digits)}" + (f" {unit}" if unit else "")
