"""``check``: an arm now against its snapshot: did M, C, g, τ change, and why.

:func:`check_snapshot` evaluates the arm as it is now at the recorded states and compares
both armdyn's and Pinocchio's values with the recorded ones, state by state, with the rule of
:mod:`armdyn.checks.comparison`: a state passes when ``max|now − recorded| <= atol + rtol ·
max|recorded|`` (defaults rtol 1e-9, atol 1e-10: the recorded values are exact doubles, so
only round-off of another machine's libm or of another backend has to fit in). The result
names the quantities and joints that changed and by how much, and what changed in the chain
per link (mass, centre of mass, inertia, geometry). Whether armdyn's values, Pinocchio's or
both changed tells a change of the URDF from a change of one library.

The check passes on the dynamics alone: a change of the URDF that does not change M, C, g, τ
at the recorded states (an inertia entry about an axis a planar arm never turns about, a
comment) is reported but passes.

A parametric model's snapshot (``inputs.parameters``) is checked with the same parameters,
rebuilt from the record (names: from the URDF as it is now; a file: from the recorded
expressions and nominal values), or with the ``parameters`` given; one line says when those
differ from the recorded ones.
"""

from __future__ import annotations

import functools
import json
import math
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from armdyn.arm import Arm, JointTermsChoice, Model, Parameters, load_urdf
from armdyn.chain import Body, Chain, Inertia, Joint, LinkPart, rpy
from armdyn.checks.comparison import compare_states
from armdyn.checks.junit import junit, suite_name
from armdyn.checks.snapshot import (
    SNAPSHOT_QUANTITIES,
    SOURCE_LABELS,
    SOURCES,
    Recorded,
    check_nominal,
    evaluate,
    find_snapshot,
    library_versions,
    load_snapshot,
    parameter_map_of,
    parameter_record,
    read_document,
)
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL, check_tolerances
from armdyn.description import JointTerms, ParameterMap
from armdyn.errors import (
    ChainSelectionError,
    InputError,
    ParameterWarning,
    SnapshotError,
    URDFError,
    one_line,
)

__all__ = ["CHECK_SCHEMA", "CheckResult", "ModelChange", "QuantityCheck", "check_snapshot",
           "check_urdf", "model_changes", "quantity_check", "rewrite_call"]

CHECK_SCHEMA = "armdyn.check/1"
INERTIA_ENTRIES = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
                   ("izz", 2, 2))


def rewrite_call(urdf: str | os.PathLike[str], snapshot: str | os.PathLike[str] | None = None,
                 base: str | None = None, tip: str | None = None,
                 xacro_args: dict[str, str] | None = None, parameters: str | None = None,
                 joint_terms: str | None = None, joint_terms_file: str | None = None) -> str:
    """The Python call that (re)writes ``snapshot`` of the same chain, for messages.

    It repeats ``base``, ``tip``, ``xacro_args``, ``parameters``, ``joint_terms`` and
    ``joint_terms_file`` (``None``: left out; the last two are passed by keyword, and only
    when the snapshot has joint terms);
    ``snapshot`` ``None`` is the default file next to the URDF. This is the default
    ``rewrite`` of :func:`check_urdf`; the command line and the pytest plugin pass a function
    of the same arguments that says it in their own words.
    """
    arguments = [repr(str(urdf))] + [repr(str(snapshot))] * (snapshot is not None)
    for name, value in (("base", base), ("tip", tip)):
        if value is not None:
            arguments.append(f"{name}={value!r}")
    if xacro_args:
        arguments.append(f"xacro_args={dict(xacro_args)!r}")
    for name, value in (("parameters", parameters or None), ("joint_terms", joint_terms or None),
                        ("joint_terms_file", joint_terms_file or None)):
        if value is not None:
            arguments.append(f"{name}={value!r}")
    return f"armdyn.checks.snapshot_urdf({', '.join(arguments)})"


# (urdf, snapshot, base, tip, xacro_args, parameters[, joint_terms=, joint_terms_file=]) -> how
# to (re)write that snapshot.
Rewrite = Callable[..., str]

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
                f"{self.worst_state}: {_pair(self.recorded, self.current)} (rel "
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

    def message(self) -> str:
        """Readable text: verdict, what changed in the URDF per link, and per quantity."""
        tolerance = f"tolerance {self.atol:g} + {self.rtol:g}*|recorded|"
        joints = len(self.joint_names)
        what = (f"{self.robot}, {joints} joint{'s' if joints != 1 else ''}, {self.states} "
                f"states, {tolerance}")
        lines = []
        if self.passed:
            lines.append(f"PASS: {self.source} matches {self.snapshot}: M, C, g, tau of armdyn "
                         f"and Pinocchio unchanged ({what})")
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


def _pair(old: Any, new: Any, unit: str = "") -> str:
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


def model_changes(chain: Chain, recorded: Chain, rtol: float, atol: float) -> list:
    """Per link and joint, what differs between the chain now and the recorded one.

    Joints are matched by name; a joint of one chain not in the other is not compared here
    (the result's ``structure`` says that the joints changed).
    """
    differs = _differs(rtol, atol)
    changes = _chain_level_changes(chain, recorded, differs)
    old = {joint.name: (joint, body) for joint, body in zip(recorded.joints, recorded.bodies)}
    for joint, body in zip(chain.joints, chain.bodies):
        if joint.name in old:
            old_joint, old_body = old[joint.name]
            changes += _joint_changes(joint, old_joint, differs)
            changes += _body_changes(joint, body, old_body, differs, chain.locked_joints)
    return changes


# (new, old) -> whether they differ beyond the tolerances.
Differs = Callable[[Any, Any], bool]


def _differs(rtol: float, atol: float) -> Differs:
    def differs(new: Any, old: Any) -> bool:
        return not np.allclose(np.asarray(new, dtype=float), np.asarray(old, dtype=float),
                               rtol=rtol, atol=atol)
    return differs


def _chain_level_changes(chain: Chain, recorded: Chain, differs: Differs) -> list[ModelChange]:
    """Base, tip, base placement, gravity, locked joints."""
    changes = []
    for key in ("base", "tip"):
        if getattr(chain, key) != getattr(recorded, key):
            changes.append(ModelChange("chain", None, None, f"{key} link "
                                       f"'{getattr(recorded, key)}' -> '{getattr(chain, key)}'"))
    if differs(chain.base_translation, recorded.base_translation) or differs(
            chain.base_rotation, recorded.base_rotation):
        changes.append(ModelChange("geometry", chain.base, None, "placement of the base link "
                                   "in the root's frame: xyz " + _pair(
                                       recorded.base_translation, chain.base_translation, "m")))
    if differs(chain.gravity, recorded.gravity):
        changes.append(ModelChange("chain", None, None, "gravity " + _pair(
            recorded.gravity, chain.gravity, "m/s^2")))
    old_locked, new_locked = set(recorded.locked_joints), set(chain.locked_joints)
    if old_locked != new_locked:
        parts = [f"+{name}" for name in sorted(new_locked - old_locked)]
        parts += [f"-{name}" for name in sorted(old_locked - new_locked)]
        changes.append(ModelChange("chain", None, None, "joints locked off the chain: "
                                   + ", ".join(parts)))
    return changes


def _joint_changes(joint: Joint, old: Joint, differs: Differs) -> list[ModelChange]:
    """Type, links, axis and origin of one actuated joint."""
    changes = []
    if joint.type != old.type:
        changes.append(ModelChange("joint", None, joint.name,
                                   f"type '{old.type}' -> '{joint.type}'"))
    if (joint.parent, joint.child) != (old.parent, old.child):
        changes.append(ModelChange("joint", None, joint.name, f"links {old.parent} -> "
                                   f"{old.child} became {joint.parent} -> {joint.child}"))
    if differs(joint.axis, old.axis):
        changes.append(ModelChange("joint", None, joint.name,
                                   "axis " + _pair(old.axis, joint.axis)))
    if differs(joint.origin_translation, old.origin_translation):
        changes.append(ModelChange("geometry", joint.parent, joint.name,
                                   f"joint '{joint.name}' origin xyz " + _pair(
                                       old.origin_translation, joint.origin_translation, "m")))
    if differs(joint.origin_rotation, old.origin_rotation):
        changes.append(ModelChange("geometry", joint.parent, joint.name,
                                   f"joint '{joint.name}' origin rpy " + _pair(
                                       np.array(rpy(old.origin_rotation)),
                                       np.array(rpy(joint.origin_rotation)), "rad")))
    return changes


def _body_changes(joint: Joint, body: Body, old: Body, differs: Differs,
                  locked: Sequence[str] = ()) -> list[ModelChange]:
    """What changed in the body the joint ``joint`` moves.

    Link by link where both records have the links one by one (a moved fixed joint, a merged
    link's inertial, named as such), else its merged mass properties.
    """
    link = body.links[0]
    if list(body.links) != list(old.links):
        return [ModelChange("body", link, joint.name, "links merged into it: "
                            f"{', '.join(old.links)} -> {', '.join(body.links)}")]
    if body.parts and old.parts:
        changes = []
        for part, was in zip(body.parts, old.parts):
            changes += _part_changes(joint, part, was, differs, part.link == link, locked)
        return changes
    merged = f" (body with {', '.join(body.links[1:])})" if len(body.links) > 1 else ""
    return _inertia_changes(link, joint.name, body.inertia, old.inertia, differs,
                            f"the frame of joint '{joint.name}'", merged)


def _part_changes(joint: Joint, part: LinkPart, was: LinkPart, differs: Differs, first: bool,
                  locked: Sequence[str]) -> list[ModelChange]:
    """What changed in one merged link: the origin of the joint above it and its own inertial.

    The origin of the joint above it is compared unless that is the chain joint (compared as
    such).
    """
    changes = []
    if not first:
        kind = "locked joint" if part.joint in locked else "fixed joint"
        if differs(part.origin_translation, was.origin_translation):
            changes.append(ModelChange("geometry", part.parent, joint.name,
                                       f"{kind} '{part.joint}' origin xyz " + _pair(
                                           was.origin_translation, part.origin_translation,
                                           "m")))
        if differs(part.origin_rotation, was.origin_rotation):
            changes.append(ModelChange("geometry", part.parent, joint.name,
                                       f"{kind} '{part.joint}' origin rpy " + _pair(
                                           np.array(rpy(was.origin_rotation)),
                                           np.array(rpy(part.origin_rotation)), "rad")))
    merged = "" if first else f" (merged into the body of joint '{joint.name}')"
    return changes + _inertia_changes(part.link, joint.name, part.inertia, was.inertia, differs,
                                      f"the frame of link '{part.link}'", merged)


def _inertia_changes(link: str, joint: str, new: Inertia, was: Inertia, differs: Differs,
                     frame: str, note: str) -> list[ModelChange]:
    """Mass, centre of mass and inertia entries that differ."""
    changes = []
    if differs(new.mass, was.mass):
        changes.append(ModelChange("mass", link, joint, _pair(was.mass, new.mass, "kg") + note))
    if differs(new.com, was.com):
        changes.append(ModelChange("centre of mass", link, joint,
                                   _pair(was.com, new.com, f"m in {frame}") + note))
    if differs(new.inertia, was.inertia):
        entries = [f"{name} " + _pair(was.inertia[i, j], new.inertia[i, j])
                   for name, i, j in INERTIA_ENTRIES
                   if differs(new.inertia[i, j], was.inertia[i, j])]
        changes.append(ModelChange("inertia", link, joint, ", ".join(entries)
                                   + f" kg*m^2 (about the CoM, in {frame})" + note))
    return changes


def _renames(chain: Chain, recorded: Chain, rtol: float, atol: float) -> list | None:
    """The renamed joints, when a renaming by position is the only change; else None.

    The recorded joints are renamed position by position to the current names; when that
    leaves no other change, values compare by position.
    """
    if chain.dof != recorded.dof:
        return None
    names = dict(zip(recorded.joint_names, chain.joint_names))

    def renamed(body: Body) -> Body:
        return replace(body, parts=tuple(replace(p, joint=names.get(p.joint, p.joint))
                                         for p in body.parts))

    mapped = replace(recorded, joints=tuple(replace(j, name=names[j.name])
                                            for j in recorded.joints),
                     bodies=tuple(renamed(b) for b in recorded.bodies))
    if model_changes(chain, mapped, rtol, atol):
        return None
    return [ModelChange("joint", None, new, f"renamed: '{old}' -> '{new}' (same place in the "
                        "chain)") for old, new in names.items() if old != new]


def _joint_list_change(recorded: list, names: list) -> ModelChange:
    """Which joints were added or removed (or, with the same set, reordered)."""
    added = [f"+{name}" for name in names if name not in recorded]
    removed = [f"-{name}" for name in recorded if name not in names]
    if added or removed:
        return ModelChange("chain", None, None, "joints: " + ", ".join(added + removed))
    return ModelChange("chain", None, None, f"joints in another order: {', '.join(recorded)} "
                       f"-> {', '.join(names)}")


def quantity_check(quantity: str, source: str, current: np.ndarray, recorded: np.ndarray,
                   names: Sequence[str], rtol: float, atol: float) -> QuantityCheck:
    """One quantity of one library, now against the recorded values (joint names for rows)."""
    c = compare_states(current, recorded, rtol, atol, names)
    return QuantityCheck(
        quantity=quantity, source=source, passed=c.passed, max_abs_error=c.max_abs,
        max_rel_error=c.max_rel, worst_state=c.worst_state, worst_entry=c.worst_names,
        recorded=c.reference, current=c.current, joints=c.joints,
        failed_states=c.failed_states, states=c.states)


def _describe(record: dict | None) -> str:
    """A parameter record in a few words: how many, the first names, the file."""
    if not record:
        return "none"
    names = record["names"]
    text = f"{len(names)} ({', '.join(names[:4])}{', ...' if len(names) > 4 else ''})"
    if "file" in record:
        text += f" from {record['file']} (sha256 {record['file_sha256'][:12]}...)"
    return text


def _parameters_now(arm: Arm, recorded: dict | None, parameters: Parameters
                    ) -> tuple[ParameterMap | None, dict | None, str | None]:
    """``(map, record, change)``: the parameters checked, their record, the one-line change."""
    if parameters:
        with warnings.catch_warnings():  # nominal values not the URDF's: a change line below
            warnings.simplefilter("ignore", ParameterWarning)
            chosen = arm.parameter_map(parameters)
        now = parameter_record(chosen)
    elif recorded and "file" not in recorded:  # names: nominal values from the URDF now
        try:
            chosen = arm.parameter_map(list(recorded["names"]))
        except InputError as exc:  # renamed links or joints: the plain model is checked
            return None, None, (f"the snapshot's parameters {_describe(recorded)} are not all "
                                f"this URDF's ({exc}); checked without parameters")
        now = parameter_record(chosen)
    elif recorded:
        chosen, now = parameter_map_of(recorded), recorded
    else:
        return None, None, None
    keys = ("names", "file_sha256", "expressions")
    change = None
    if (recorded is None) or any(now.get(k) != recorded.get(k) for k in keys):
        change = (f"parameters differ from the snapshot's: recorded {_describe(recorded)}; now "
                  f"{_describe(now)}")
    try:
        check_nominal(arm, chosen)
    except InputError as exc:
        change = (change + "; " if change else "") + str(exc)
    return chosen, now, change


def check_snapshot(arm: Arm, snapshot: dict | str | os.PathLike[str],
                   rtol: float | None = None, atol: float | None = None,
                   backend: str | None = None, dynamics: Model | None = None,
                   snapshot_path: str | None = None, parameters: Parameters = None,
                   xacro_args: dict | None = None, rewrite: Rewrite | None = None,
                   joint_terms: JointTermsChoice = None) -> CheckResult:
    """Compare the arm now with a snapshot, at the snapshot's states.

    Args:
        arm: from :func:`armdyn.load_urdf`.
        snapshot: a snapshot document (:func:`make_snapshot`, :func:`load_snapshot`) or the
            path of a snapshot file.
        rtol, atol: a state passes when ``max|now - recorded| <= atol + rtol *
            max|recorded|``; defaults those of :mod:`armdyn.validate` (1e-9, 1e-10).
        backend: compiled backend of armdyn's values now.
        dynamics: compiled model to check (default ``arm.dynamics(backend)``); tests pass a
            deliberately wrong one.
        snapshot_path: how to name the snapshot in messages (default its path, or
            ``"<snapshot>"`` for a document).
        parameters: the parametric model to check (as for :meth:`armdyn.Arm.dynamics`);
            default the snapshot's (``inputs.parameters``), none for a plain snapshot.
        xacro_args: the arguments the arm's ``.xacro`` was expanded with (default the
            snapshot's).
        rewrite: how messages say to rewrite the snapshot (default :func:`rewrite_call`).
        joint_terms: the joint terms of the model checked (as for
            :meth:`armdyn.Arm.dynamics`); default the kinds the snapshot records
            (``inputs.joint_terms``), their values taken from the URDF now and the joint-terms
            file loaded with ``arm``.

    Raises:
        SnapshotError: the snapshot is unusable (see :func:`load_snapshot`).
        InputError: the snapshot records armature and ``arm`` was loaded without a
            joint-terms file.
    """
    rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    check_tolerances(rtol, atol)
    if isinstance(snapshot, (str, os.PathLike)):
        snapshot_path = snapshot_path or str(snapshot)
        snapshot = load_snapshot(snapshot)
    name = snapshot_path or "<snapshot>"
    recorded = read_document(snapshot, name)
    names = list(arm.joint_names)
    chosen, record, change = _parameters_now(arm, recorded.inputs.get("parameters"), parameters)
    given = None
    if chosen is not None:
        given = (_given(parameters) or (record or {}).get("file")
                 or ",".join(chosen.inputs))
    kinds = list(recorded.inputs.get("joint_terms", {}))
    if joint_terms is None and "armature" in kinds and not arm.file_joint_terms:
        raise InputError(one_line(
            f"{name}: records the armature of its joints, which URDF has no tag for; load "
            f"{arm.source} with the joint-terms file the snapshot was made with"))
    terms = arm.joint_terms(joint_terms if joint_terms is not None else kinds) or None
    rewrite = rewrite or rewrite_call
    if terms:  # only then by keyword: a rewrite of six arguments still serves the rest
        rewrite = functools.partial(rewrite, joint_terms=",".join(terms.kinds))
    arguments = dict(recorded.inputs["xacro_args"] if xacro_args is None else xacro_args)
    base, tip = arm.chain.base, arm.chain.tip
    changes, structure, quantities = _compared(arm, recorded, rtol, atol, backend, dynamics,
                                               chosen, terms)
    return CheckResult(
        source=arm.source, snapshot=name, robot=arm.chain.robot_name, joint_names=names,
        recorded_joint_names=list(recorded.joint_names), urdf_sha256=arm.urdf_sha256,
        recorded_urdf_sha256=recorded.inputs["urdf_sha256"],
        states=int(recorded.states["q"].shape[0]), rtol=rtol, atol=atol,
        quantities=quantities, changes=changes, structure=structure,
        versions=library_versions(arm), recorded_versions=recorded.versions,
        xacro_args=arguments, base=base, tip=tip, parameters=record, parameter_change=change,
        rewrite=rewrite(arm.source, name, base or None,
                        (tip if arm.chain.is_serial else None) or None, arguments, given))


def _given(parameters: Parameters) -> str | None:
    """Parameters as a rewrite names them: the file, or the names comma-separated."""
    if not parameters:
        return None
    if isinstance(parameters, (str, os.PathLike)):
        return str(parameters)
    if isinstance(parameters, ParameterMap):
        return ",".join(parameters.inputs)
    return ",".join(parameters)


def _compared(arm: Arm, recorded: Recorded, rtol: float, atol: float, backend: str | None,
              dynamics: Model | None, chosen: ParameterMap | None,
              terms: JointTerms | None = None
              ) -> tuple[tuple[ModelChange, ...], str | None, tuple[QuantityCheck, ...]]:
    """``(changes, structure, quantities)``: the arm now against the recorded chain and values.

    The values are compared only when the joints are the same (or only renamed).
    """
    names = list(arm.joint_names)
    changes = tuple(model_changes(arm.chain, recorded.chain, rtol, atol))
    if names != recorded.joint_names:
        renames = _renames(arm.chain, recorded.chain, rtol, atol)
        if renames is None:
            structure = ("the chain's joints changed: recorded "
                         f"{', '.join(recorded.joint_names)}; now {', '.join(names)} "
                         "(values cannot be compared)")
            return (_joint_list_change(recorded.joint_names, names), *changes), structure, ()
        changes = tuple(renames)  # the chains are the same but for these names
    from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

    dynamics = dynamics if dynamics is not None else arm.dynamics(
        backend, parameters=chosen, joint_terms=terms)
    values = evaluate(arm, recorded.states, dynamics, PinocchioReference(arm, joint_terms=terms))
    quantities = tuple(
        quantity_check(quantity, source, values[source][quantity],
                       recorded.values[source][quantity], names, rtol, atol)
        for quantity in SNAPSHOT_QUANTITIES for source in SOURCES)
    return changes, None, quantities


def check_urdf(urdf: str | os.PathLike, against: str | os.PathLike | None = None,
               base: str | None = None, tip: str | None = None, xacro_args: dict | None = None,
               rtol: float | None = None, atol: float | None = None,
               backend: str | None = None, parameters: Parameters = None,
               rewrite: Rewrite | None = None, joint_terms: JointTermsChoice = None,
               joint_terms_file: str | os.PathLike[str] | None = None, *,
               root_joint: str = "fixed", allow_nonphysical: bool = False) -> CheckResult:
    """Load a URDF (or ``.xacro``) and check it against a snapshot.

    The snapshot defaults to :func:`armdyn.checks.snapshot.find_snapshot`. ``base``, ``tip``
    default to the snapshot's, and so does ``allow_nonphysical=True``; ``xacro_args`` are
    merged over the recorded ones.
    ``parameters``, ``joint_terms``: see :func:`check_snapshot`; ``joint_terms_file``,
    ``root_joint``, ``allow_nonphysical``: as for :func:`armdyn.load_urdf`.
    ``rewrite(urdf, snapshot, base, tip, xacro_args, parameters)`` says how to (re)write a
    snapshot in messages (default :func:`rewrite_call`, the Python call; ``snapshot``
    ``None``: the default file); with joint terms it is also passed ``joint_terms=`` and
    ``joint_terms_file=``.

    Raises:
        SnapshotError: the snapshot cannot be used (the hint is the command that rewrites it).
        InputError: the snapshot's chain is not one of this URDF (another robot's snapshot).
    """
    rewrite = rewrite or rewrite_call
    path = Path(against) if against is not None else find_snapshot(urdf)
    given = _given(parameters)
    try:
        document = load_snapshot(path, _PENDING)
    except SnapshotError as exc:  # the hint's command, worked out only now that it is needed
        command = _working_command(rewrite, urdf, path, base, tip, xacro_args, given,
                                   _recorded_inputs(path))
        raise SnapshotError(exc.path, exc.problem,
                            exc.valid.replace(_PENDING, command)) from exc
    inputs = document["inputs"]
    # Recorded with non-physical inertias allowed: checked so too, as base and tip default.
    allow_nonphysical = allow_nonphysical or inputs.get("allow_nonphysical") is True
    arguments = {**inputs["xacro_args"], **{str(k): str(v) for k, v in (xacro_args or {}).items()}}
    try:
        recorded_tips = inputs.get("tips") if tip is None else None  # a tree's end links
        arm = load_urdf(urdf, base=base if base is not None else inputs["base"],
                        tip=tip if tip is not None or recorded_tips else inputs["tip"],
                        xacro_args=arguments or None, joint_terms_file=joint_terms_file,
                        tips=recorded_tips or None, root_joint=root_joint,
                        allow_nonphysical=allow_nonphysical)
    except ChainSelectionError as exc:
        if base is not None and tip is not None:
            raise
        raise _other_chain(path, document, urdf, exc, _working_command(
            rewrite, urdf, None, base, tip, xacro_args, given)) from exc
    if joint_terms_file:  # the check's rewrite repeats it
        rewrite = functools.partial(rewrite, joint_terms_file=str(joint_terms_file))
    return check_snapshot(arm, document, rtol=rtol, atol=atol, backend=backend,
                          snapshot_path=str(path), parameters=parameters, xacro_args=arguments,
                          rewrite=rewrite, joint_terms=joint_terms)


# Stands for the rewrite command in the hints of load_snapshot until check_urdf knows it.
_PENDING = "\x00armdyn snapshot command\x00"


def _recorded_inputs(path: str | os.PathLike[str]) -> dict:
    """The ``inputs`` block of an unusable snapshot, as far as it can still be read, or ``{}``.

    A truncated or edited file usually keeps its ``inputs`` (written first) whole: the JSON
    value after ``"inputs":`` is decoded on its own.
    """
    try:
        text = Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return {}
    start = text.find('"inputs"')
    colon = text.find(":", start) if start >= 0 else -1
    if colon < 0:
        return {}
    value = colon + 1
    while value < len(text) and text[value].isspace():
        value += 1
    try:
        inputs, _ = json.JSONDecoder().raw_decode(text, value)
    except ValueError:
        return {}
    return inputs if isinstance(inputs, dict) else {}


def _working_command(rewrite: Rewrite, urdf: str | os.PathLike[str],
                     snapshot: str | os.PathLike[str] | None, base: str | None,
                     tip: str | None, xacro_args: dict | None, parameters: str | None,
                     recorded: dict | None = None) -> str:
    """``rewrite``'s words for (re)writing ``snapshot``, with the inputs that make it work.

    Inputs not given (``None``) come from ``recorded`` (a snapshot's readable ``inputs``)
    when the URDF takes them; a URDF with several actuated paths and no tip known gets the
    gripper's hand the chain's error proposes, else the tip ``TIP`` and the tips to choose from.
    """
    recorded = recorded or {}

    def text(value: object) -> str | None:
        return value if isinstance(value, str) and value else None

    recorded_args = recorded.get("xacro_args")
    arguments = {**({str(k): str(v) for k, v in recorded_args.items()}
                    if isinstance(recorded_args, dict) else {}),
                 **{str(k): str(v) for k, v in (xacro_args or {}).items()}}
    if parameters is None and isinstance(recorded.get("parameters"), dict):
        record = recorded["parameters"]
        names = record.get("names")
        parameters = text(record.get("file")) or (",".join(map(str, names))
                                                  if isinstance(names, list) else None)
    choices = [(base if base is not None else text(recorded.get("base")),
                tip if tip is not None else text(recorded.get("tip"))), (base, tip)]
    choices = list(dict.fromkeys(choices))
    last = None
    for chosen_base, chosen_tip in choices:
        try:
            with warnings.catch_warnings():  # the URDF's warnings come with the command's run
                warnings.simplefilter("ignore")
                arm = load_urdf(urdf, base=chosen_base, tip=chosen_tip,
                                xacro_args=arguments or None)
            # A recorded base or tip that is the default anyway is left out of the command.
            if base is None and chosen_base == arm.chain.root:
                chosen_base = None
            if tip is None and chosen_tip is not None and chosen_tip == _default_tip(
                    urdf, chosen_base, arguments):
                chosen_tip = None
        except ChainSelectionError as exc:
            last = exc
            continue
        except URDFError as exc:  # the command will say what is wrong with the URDF itself
            missing = getattr(exc, "argument", None)  # a .xacro argument without a value
            if missing and missing not in arguments:
                arguments[missing] = "VALUE"
            break
        return rewrite(urdf, snapshot, chosen_base, chosen_tip, arguments, parameters)
    else:
        proposed, ends = getattr(last, "proposed", None), getattr(last, "choices", None)
        if proposed and tip is None:  # a gripper's hand, as the chain's own error proposes
            return rewrite(urdf, snapshot, base, proposed, arguments, parameters)
        if ends and tip is None:
            return (rewrite(urdf, snapshot, base, "TIP", arguments, parameters)
                    + f" (TIP: one of {', '.join(ends)})")
    return rewrite(urdf, snapshot, base, tip, arguments, parameters)


def _default_tip(urdf: str | os.PathLike[str], base: str | None,
                 arguments: dict[str, str]) -> str | None:
    """The tip :func:`load_urdf` picks without ``tip``, or ``None`` if it picks none."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return load_urdf(urdf, base=base, xacro_args=arguments or None).chain.tip
    except URDFError:
        return None


def _other_chain(path: str | os.PathLike[str], document: dict, urdf: str | os.PathLike[str],
                 exc: ChainSelectionError, command: str) -> InputError:
    """The error of a snapshot whose chain is not one of the URDF (another robot's snapshot)."""
    inputs = document["inputs"]
    where = f"{exc.element} '{exc.name}'" if exc.name is not None else exc.element
    return InputError(one_line(
        f"{path}: snapshot: records robot '{document.get('robot', '')}' (file {inputs['urdf']}, "
        f"chain {inputs['base']} -> {inputs['tip']}), not a chain of {urdf} ({where}: "
        f"{exc.problem}); give the snapshot of this URDF as against=, or write one: "
        f"{command}"))
