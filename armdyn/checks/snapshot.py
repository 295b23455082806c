"""Dynamics snapshots: record an arm's M, C, g, τ; later tell whether they changed, and why.

A snapshot (``<name>.dyn.json``, format ``armdyn.snapshot/1``) holds, at a fixed set of
states (:func:`armdyn.validate.sample_states` with seed 0: six hand-picked states and 20
random ones), the values of M, C, g and τ computed by armdyn *and* by Pinocchio, the
chain they came from (per joint: type, axis, origin; per body: links, mass, centre of mass,
inertia), the URDF's sha256 and the versions of the libraries.

:func:`check_snapshot` evaluates the arm as it is now at the recorded states and compares
both armdyn's and Pinocchio's values with the recorded ones, state by state, like
:mod:`armdyn.validate`: a state passes when ``max|now − recorded| <= atol + rtol ·
max|recorded|`` (defaults rtol 1e-9, atol 1e-10: the recorded values are exact doubles, so
only round-off of another machine's libm or of another backend has to fit in). The result
names the quantities and joints that changed and by how much, and what changed in the chain
per link (mass, centre of mass, inertia, geometry). Whether armdyn's values, Pinocchio's or
both changed tells a change of the URDF from a change of one library.

The check passes on the dynamics alone: a change of the URDF that does not change M, C, g, τ
at the recorded states (an inertia entry about an axis a planar arm never turns about, a
comment) is reported but passes.

A snapshot that cannot be read, is not valid JSON, does not have the documented content, has
been edited (its checksum covers the content) or comes from a newer format version is a
:class:`SnapshotError` (exit code 3), never a pass.

Commands: ``armdyn snapshot`` (:func:`add_arguments`, :func:`run`) and ``armdyn check``
(:func:`add_check_arguments`, :func:`run_check`; also :mod:`armdyn.snapshot_check`).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from armdyn import __version__
from armdyn._provenance import versions
from armdyn.chain import rpy
from armdyn.errors import InputError, SnapshotError

__all__ = [
    "DEFAULT_SAMPLES", "DEFAULT_SEED", "FORMAT_VERSION", "SCHEMA", "CheckResult", "ModelChange",
    "QuantityCheck", "SnapshotError", "check_snapshot", "check_urdf", "default_snapshot_path",
    "load_snapshot", "make_snapshot", "snapshot_text", "snapshot_urdf", "write_snapshot",
]

FORMAT_VERSION = 1
SCHEMA_PREFIX = "armdyn.snapshot/"
SCHEMA = f"{SCHEMA_PREFIX}{FORMAT_VERSION}"
CHECK_SCHEMA = "armdyn.check/1"
SUFFIX = ".dyn.json"
# 20 random states plus validate's six hand-picked ones: every entry of M, C, g, τ is
# exercised away from special poses, and a snapshot of a 7-DoF arm stays ~100 kB.
DEFAULT_SAMPLES = 20
DEFAULT_SEED = 0
QUANTITIES = ("M", "C", "g", "tau")
SOURCES = ("armdyn", "pinocchio")
SOURCE_LABELS = {"armdyn": "armdyn", "pinocchio": "Pinocchio"}
INERTIA_ENTRIES = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
                   ("izz", 2, 2))
REWRITE_HINT = ("rewrite it deliberately: armdyn snapshot URDF -o SNAPSHOT, or pytest "
                "--armdyn-update")


def default_snapshot_path(urdf: str | os.PathLike) -> Path:
    """``<name>.dyn.json`` next to the URDF (``arm.urdf``, ``arm.urdf.xacro``, ``arm.xacro``
    all give ``arm.dyn.json``)."""
    path = Path(urdf)
    name = path.name
    for suffix in (".xacro", ".urdf"):
        if name.endswith(suffix) and len(name) > len(suffix):
            name = name[:-len(suffix)]
    return path.with_name(name + SUFFIX)


# --------------------------------------------------------------------------- making


def _evaluate(arm, states: dict, dynamics, reference) -> dict:
    """M, C, g, τ of armdyn and of Pinocchio at the states: {source: {quantity: array}}."""
    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    ours = {"M": dynamics.M(q), "C": dynamics.C(q, dq), "g": dynamics.g(q),
            "tau": dynamics.tau(q, dq, ddq)}
    theirs = {name: [] for name in QUANTITIES}
    zero = np.zeros(arm.dof)
    for s in range(q.shape[0]):
        values = reference.evaluate(q[s], dq[s], ddq[s], zero)
        for name in QUANTITIES:
            theirs[name].append(values[name])
    return {"armdyn": {k: np.asarray(v, dtype=float) for k, v in ours.items()},
            "pinocchio": {k: np.array(v, dtype=float) for k, v in theirs.items()}}


def _chain_document(chain) -> dict:
    return {
        "root": chain.root, "base": chain.base, "tip": chain.tip,
        "base_rotation": chain.base_rotation.tolist(),
        "base_translation": chain.base_translation.tolist(),
        "gravity": np.asarray(chain.gravity, dtype=float).tolist(),
        "locked_joints": list(chain.locked_joints),
        "joints": [{"name": j.name, "type": j.type, "parent": j.parent, "child": j.child,
                    "origin_xyz": j.origin_translation.tolist(),
                    "origin_rotation": j.origin_rotation.tolist(), "axis": j.axis.tolist()}
                   for j in chain.joints],
        "bodies": [{"links": list(b.links), "mass": float(b.inertia.mass),
                    "com": b.inertia.com.tolist(), "inertia": b.inertia.inertia.tolist()}
                   for b in chain.bodies],
    }


def _checksum(document: dict) -> str:
    """sha256 of the content in canonical form (key order, whitespace and line ends free)."""
    content = {k: v for k, v in document.items() if k != "checksum"}
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def make_snapshot(arm, samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
                  xacro_args: dict | None = None, backend: str | None = None,
                  dynamics=None) -> dict:
    """The snapshot of an arm's dynamics, as the JSON document of ``armdyn.snapshot/1``.

    Args:
        arm: from :func:`armdyn.load_urdf`.
        samples, seed: the random states (plus six hand-picked ones), as in
            :func:`armdyn.validate.sample_states`.
        xacro_args: the arguments a ``.xacro`` input was expanded with (recorded, and used
            again by :func:`check_urdf`).
        backend: compiled backend of armdyn's values (``None``: the fastest available).
        dynamics: compiled model to record (default ``arm.dynamics(backend)``).
    """
    from armdyn.checks.validate import PinocchioReference, sample_states

    if samples < 0:
        raise InputError(f"samples must be >= 0, got {samples}")
    dynamics = dynamics if dynamics is not None else arm.dynamics(backend)
    states = sample_states(arm, samples, seed)
    values = _evaluate(arm, states, dynamics, PinocchioReference(arm))
    for source in SOURCES:
        for name in QUANTITIES:
            if not np.all(np.isfinite(values[source][name])):
                raise InputError(f"{arm.source}: {SOURCE_LABELS[source]}'s {name} is not finite "
                                 "at some state; no snapshot written")
    chain = arm.chain
    document = {
        "schema": SCHEMA,
        "format_version": FORMAT_VERSION,
        # The file's name only: the snapshot's bytes do not depend on where it was made.
        "inputs": {"urdf": Path(arm.source).name, "urdf_sha256": arm.urdf_sha256,
                   "base": chain.base, "tip": chain.tip,
                   "xacro_args": {str(k): str(v) for k, v in (xacro_args or {}).items()},
                   "samples": int(samples), "seed": int(seed)},
        "robot": chain.robot_name,
        "joint_names": list(arm.joint_names),
        "versions": versions(("xacro",) if arm.source.endswith(".xacro") else ()),
        "chain": _chain_document(chain),
        "states": {k: states[k].tolist() for k in ("q", "dq", "ddq")},
    }
    for source in SOURCES:
        document[source] = {name: values[source][name].tolist() for name in QUANTITIES}
    document["checksum"] = _checksum(document)
    return document


def snapshot_text(document: dict) -> str:
    """The snapshot as JSON text: one key per line, each row of numbers on one line (so that
    a change shows as a readable diff). Floats are written exactly (shortest round trip)."""

    def dump(value, indent: int) -> str:
        pad = " " * indent
        if isinstance(value, dict) and value:
            items = [f"{pad} {json.dumps(k)}: {dump(v, indent + 1)}" for k, v in value.items()]
            return "{\n" + ",\n".join(items) + "\n" + pad + "}"
        if isinstance(value, list) and any(isinstance(v, (list, dict)) for v in value):
            flat = json.dumps(value, allow_nan=False)
            if len(flat) + indent <= 96 and not any(isinstance(v, dict) for v in value):
                return flat
            items = [f"{pad} {dump(v, indent + 1)}" for v in value]
            return "[\n" + ",\n".join(items) + "\n" + pad + "]"
        return json.dumps(value, allow_nan=False)

    return dump(document, 0) + "\n"


def write_snapshot(document: dict, path: str | os.PathLike) -> Path:
    """Write a snapshot atomically (parallel writers never leave a half-written file)."""
    path = Path(path)
    text = snapshot_text(document)
    temporary = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        with os.fdopen(handle, "w", encoding="utf-8", newline="\n") as out:
            out.write(text)
        os.chmod(temporary, 0o644)  # mkstemp's 0600 is not what a file in a repository has
        os.replace(temporary, path)
    except OSError as exc:
        if temporary is not None and os.path.exists(temporary):
            os.unlink(temporary)
        raise SnapshotError(path, f"cannot be written ({exc.strerror})",
                            "give a writable path") from exc
    return path


def snapshot_urdf(urdf: str | os.PathLike, output: str | os.PathLike | None = None,
                  base: str | None = None, tip: str | None = None,
                  xacro_args: dict | None = None, samples: int = DEFAULT_SAMPLES,
                  seed: int = DEFAULT_SEED, backend: str | None = None) -> tuple[dict, Path]:
    """Load a URDF (or ``.xacro``), snapshot it, write the snapshot (default
    :func:`default_snapshot_path`); returns the document and the path written."""
    from armdyn.arm import load_urdf

    arm = load_urdf(urdf, base=base, tip=tip, xacro_args=xacro_args)
    document = make_snapshot(arm, samples=samples, seed=seed, xacro_args=xacro_args,
                             backend=backend)
    path = write_snapshot(document, output if output is not None else default_snapshot_path(urdf))
    return document, path


# --------------------------------------------------------------------------- loading


class _Reader:
    """Checks a snapshot document's content, with a :class:`SnapshotError` naming the key."""

    def __init__(self, path):
        self.path = path

    def fail(self, problem: str):
        raise SnapshotError(self.path, f"is corrupt: {problem}", REWRITE_HINT)

    def get(self, mapping: dict, key: str, kind, where: str = ""):
        name = f"{where}.{key}" if where else key
        if not isinstance(mapping, dict) or key not in mapping:
            self.fail(f"'{name}' is missing")
        value = mapping[key]
        if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
            kinds = kind if isinstance(kind, tuple) else (kind,)
            self.fail(f"'{name}' is not {' or '.join(k.__name__ for k in kinds)}")
        return value

    def array(self, mapping: dict, key: str, shape: tuple, where: str = "") -> np.ndarray:
        name = f"{where}.{key}" if where else key
        raw = self.get(mapping, key, (list, int, float), where)
        try:
            value = np.array(raw, dtype=float)
        except (TypeError, ValueError):
            self.fail(f"'{name}' is not an array of numbers")
        if value.shape != shape:
            self.fail(f"'{name}' has shape {value.shape}, expected {shape}")
        if not np.all(np.isfinite(value)):
            self.fail(f"'{name}' is not finite")
        return value

    def number(self, mapping: dict, key: str, where: str) -> float:
        return float(self.array(mapping, key, (), where))

    def names(self, mapping: dict, key: str, where: str = "") -> list:
        value = self.get(mapping, key, list, where)
        if not all(isinstance(v, str) for v in value):
            self.fail(f"'{f'{where}.{key}' if where else key}' is not a list of names")
        return value


def _read_document(document, path) -> dict:
    """Check a snapshot document; returns its content, numbers as arrays."""
    reader = _Reader(path)
    if not isinstance(document, dict):
        raise SnapshotError(path, "is not an armdyn snapshot (not a JSON object)",
                            "write one with: armdyn snapshot URDF -o SNAPSHOT")
    schema = document.get("schema")
    if not isinstance(schema, str) or not schema.startswith(SCHEMA_PREFIX):
        raise SnapshotError(path, f"is not an armdyn snapshot (schema {schema!r})",
                            f"a snapshot's schema is '{SCHEMA}'; write one with: armdyn snapshot "
                            "URDF -o SNAPSHOT")
    version = document.get("format_version")
    suffix = schema[len(SCHEMA_PREFIX):]
    versions = [int(suffix)] if suffix.isdigit() else []
    if isinstance(version, int) and not isinstance(version, bool):
        versions.append(version)
    # Newer first: a newer format may differ in anything, so it is not called corrupt.
    if versions and max(versions) > FORMAT_VERSION:
        raise SnapshotError(
            path, f"has format version {max(versions)}, newer than this armdyn {__version__} "
            f"reads (version {FORMAT_VERSION})", "upgrade armdyn (pip install -U armdyn), or "
            "rewrite the snapshot with this armdyn: armdyn snapshot URDF -o SNAPSHOT")
    if len(versions) != 2 or versions[0] != versions[1] or version < 1:
        reader.fail(f"format_version {version!r} does not match schema '{schema}'")
    checksum = reader.get(document, "checksum", str)
    try:
        expected = _checksum(document)
    except ValueError:  # NaN or infinity somewhere: never written by armdyn
        reader.fail("it holds a non-finite number")
    if checksum != expected:
        reader.fail("its checksum does not match its content (edited by hand, or damaged)")

    names = reader.names(document, "joint_names")
    n = len(names)
    if n == 0 or len(set(names)) != n:
        reader.fail("'joint_names' is empty or has duplicates")
    inputs = reader.get(document, "inputs", dict)
    for key in ("urdf", "urdf_sha256", "base", "tip"):
        reader.get(inputs, key, str, "inputs")
    xacro_args = reader.get(inputs, "xacro_args", dict, "inputs")
    if not all(isinstance(v, str) for v in xacro_args.values()):
        reader.fail("'inputs.xacro_args' has a value that is not a string")
    states = reader.get(document, "states", dict)
    q = reader.get(states, "q", list, "states")
    count = len(q)
    if count == 0:
        reader.fail("'states.q' is empty")
    state_arrays = {k: reader.array(states, k, (count, n), "states") for k in ("q", "dq", "ddq")}
    values = {}
    for source in SOURCES:
        block = reader.get(document, source, dict)
        values[source] = {name: reader.array(block, name, (count, n, n) if name in ("M", "C")
                                             else (count, n), source) for name in QUANTITIES}
    chain = reader.get(document, "chain", dict)
    for key in ("root", "base", "tip"):
        reader.get(chain, key, str, "chain")
    chain_arrays = {"base_rotation": reader.array(chain, "base_rotation", (3, 3), "chain"),
                    "base_translation": reader.array(chain, "base_translation", (3,), "chain"),
                    "gravity": reader.array(chain, "gravity", (3,), "chain")}
    reader.names(chain, "locked_joints", "chain")
    joints = reader.get(chain, "joints", list, "chain")
    bodies = reader.get(chain, "bodies", list, "chain")
    if len(joints) != n or len(bodies) != n:
        reader.fail(f"'chain' has {len(joints)} joints and {len(bodies)} bodies for {n} "
                    "joint names")
    joint_records, body_records = [], []
    for i, (joint, body) in enumerate(zip(joints, bodies)):
        where = f"chain.joints[{i}]"
        record = {key: reader.get(joint, key, str, where)
                  for key in ("name", "type", "parent", "child")}
        if record["name"] != names[i]:
            reader.fail(f"'{where}.name' is '{record['name']}', joint_names has '{names[i]}'")
        record["origin_xyz"] = reader.array(joint, "origin_xyz", (3,), where)
        record["origin_rotation"] = reader.array(joint, "origin_rotation", (3, 3), where)
        record["axis"] = reader.array(joint, "axis", (3,), where)
        joint_records.append(record)
        where = f"chain.bodies[{i}]"
        links = reader.names(body, "links", where)
        if not links:
            reader.fail(f"'{where}.links' is empty")
        body_records.append({"links": links, "mass": reader.number(body, "mass", where),
                             "com": reader.array(body, "com", (3,), where),
                             "inertia": reader.array(body, "inertia", (3, 3), where)})
    versions = reader.get(document, "versions", dict)
    return {"document": document, "joint_names": names, "inputs": inputs, "robot":
            document.get("robot", ""), "states": state_arrays, "values": values,
            "chain": {**{k: chain[k] for k in ("root", "base", "tip", "locked_joints")},
                      **chain_arrays, "joints": joint_records, "bodies": body_records},
            "versions": {str(k): str(v) for k, v in versions.items()}}


def load_snapshot(path: str | os.PathLike) -> dict:
    """Read and check a snapshot file; returns its JSON document.

    Raises:
        SnapshotError: the file cannot be read, is not JSON, not a snapshot, is corrupt or
            edited (checksum), or has a newer format version than this armdyn reads.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise SnapshotError(path, "does not exist",
                            "write it first: armdyn snapshot URDF -o SNAPSHOT (or pytest "
                            "--armdyn-update)") from exc
    except OSError as exc:
        raise SnapshotError(path, f"cannot be read ({exc.strerror})",
                            "give the path of a readable snapshot") from exc
    except UnicodeDecodeError as exc:
        raise SnapshotError(path, "is corrupt: not UTF-8 text", REWRITE_HINT) from exc
    try:
        document = json.loads(text)
    except ValueError as exc:
        line = f" at line {exc.lineno}" if hasattr(exc, "lineno") else ""
        raise SnapshotError(path, f"is corrupt: not valid JSON{line} "
                            f"({getattr(exc, 'msg', exc)})", REWRITE_HINT) from exc
    _read_document(document, path)
    return document


# --------------------------------------------------------------------------- checking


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


@dataclass
class CheckResult:
    """The arm now against a snapshot; ``passed`` when the dynamics are unchanged.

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
        xacro_args: the arguments the ``.xacro`` input was expanded with (for the hint on how
            to rewrite the snapshot).
    """

    source: str
    snapshot: str
    robot: str
    joint_names: list
    recorded_joint_names: list
    urdf_sha256: str
    recorded_urdf_sha256: str
    states: int
    rtol: float
    atol: float
    quantities: list
    changes: list
    structure: str | None = None
    versions: dict = field(default_factory=dict)
    recorded_versions: dict = field(default_factory=dict)
    xacro_args: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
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
            options = "".join(f" --xacro-arg {k}:={v}" for k, v in self.xacro_args.items())
            lines.append("  if the change is intended, rewrite the snapshot: armdyn snapshot "
                         f"{self.source}{options} -o {self.snapshot} (or pytest "
                         "--armdyn-update)")
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The check as JSON, schema ``armdyn.check/1``."""

        def finite(value):
            return value if not isinstance(value, float) or math.isfinite(value) else str(value)

        return {
            "schema": CHECK_SCHEMA, "passed": self.passed, "urdf": self.source,
            "snapshot": self.snapshot, "robot": self.robot,
            "joint_names": list(self.joint_names),
            "recorded_joint_names": list(self.recorded_joint_names),
            "urdf_sha256": self.urdf_sha256, "recorded_urdf_sha256": self.recorded_urdf_sha256,
            "states": self.states, "rtol": self.rtol, "atol": self.atol,
            "structure": self.structure, "cause": self.cause(),
            "quantities": [{k: finite(v) if not isinstance(v, tuple) else list(v)
                            for k, v in asdict(q).items()} for q in self.quantities],
            "changes": [{**asdict(c), "text": str(c)} for c in self.changes],
            "versions": dict(self.versions), "recorded_versions": dict(self.recorded_versions),
        }

    def to_junit(self) -> str:
        """JUnit XML: a testcase for the chain and one per quantity and library."""
        suite = f"armdyn.check.{self.robot}"
        changes = "\n".join(str(c) for c in self.changes)
        cases = [("chain (joints of the snapshot)", self.structure)]
        cases += [(f"{q.quantity} ({SOURCE_LABELS[q.source]}) vs {self.snapshot}",
                   None if q.passed else q.summary()) for q in self.quantities]
        failures = sum(1 for _, failure in cases if failure is not None)
        lines = ['<?xml version="1.0" encoding="UTF-8"?>',
                 f'<testsuites tests="{len(cases)}" failures="{failures}">',
                 (f'  <testsuite name={quoteattr(suite)} tests="{len(cases)}" '
                  f'failures="{failures}" errors="0">')]
        for name, failure in cases:
            lines.append(f'    <testcase classname={quoteattr(suite)} name={quoteattr(name)}>')
            if failure is not None:
                body = failure + ("\n" + changes if changes else "")
                lines.append(f'      <failure message={quoteattr(failure)}>{escape(body)}'
                             '</failure>')
            lines.append('    </testcase>')
        lines.append(f'    <system-out>{escape(self.message())}</system-out>')
        lines += ['  </testsuite>', '</testsuites>', '']
        return "\n".join(lines)


def _pair(old, new, unit: str = "") -> str:
    """``old -> new unit`` with enough digits that the two differ on the page."""
    old, new = np.atleast_1d(np.asarray(old, dtype=float)), np.atleast_1d(
        np.asarray(new, dtype=float))

    def text(values, digits):
        parts = [f"{v:.{digits}g}" for v in values]
        return parts[0] if len(parts) == 1 else "(" + ", ".join(parts) + ")"

    for digits in (6, 10, 17):
        if text(old, digits) != text(new, digits):
            break
    return f"{text(old, digits)} -> {text(new, digits)}" + (f" {unit}" if unit else "")


def _chain_changes(chain, recorded: dict, rtol: float, atol: float) -> list:
    """Per link and joint, what differs between the chain now and the recorded one."""

    def differs(new, old) -> bool:
        return not np.allclose(np.asarray(new, dtype=float), np.asarray(old, dtype=float),
                               rtol=rtol, atol=atol)

    changes = []
    for key in ("base", "tip"):
        if getattr(chain, key) != recorded[key]:
            changes.append(ModelChange("chain", None, None,
                                       f"{key} link '{recorded[key]}' -> '{getattr(chain, key)}'"))
    if differs(chain.base_translation, recorded["base_translation"]) or differs(
            chain.base_rotation, recorded["base_rotation"]):
        changes.append(ModelChange("geometry", chain.base, None, "placement of the base link "
                                   "in the root's frame: xyz " + _pair(
                                       recorded["base_translation"], chain.base_translation, "m")))
    if differs(chain.gravity, recorded["gravity"]):
        changes.append(ModelChange("chain", None, None, "gravity " + _pair(
            recorded["gravity"], chain.gravity, "m/s^2")))
    old_locked, new_locked = set(recorded["locked_joints"]), set(chain.locked_joints)
    if old_locked != new_locked:
        parts = [f"+{name}" for name in sorted(new_locked - old_locked)]
        parts += [f"-{name}" for name in sorted(old_locked - new_locked)]
        changes.append(ModelChange("chain", None, None, "joints locked off the chain: "
                                   + ", ".join(parts)))
    recorded_joints = {j["name"]: (j, b) for j, b in zip(recorded["joints"], recorded["bodies"])}
    for joint, body in zip(chain.joints, chain.bodies):
        if joint.name not in recorded_joints:
            continue
        old_joint, old_body = recorded_joints[joint.name]
        if joint.type != old_joint["type"]:
            changes.append(ModelChange("joint", None, joint.name,
                                       f"type '{old_joint['type']}' -> '{joint.type}'"))
        if (joint.parent, joint.child) != (old_joint["parent"], old_joint["child"]):
            changes.append(ModelChange("joint", None, joint.name, f"links {old_joint['parent']} "
                                       f"-> {old_joint['child']} became {joint.parent} -> "
                                       f"{joint.child}"))
        if differs(joint.axis, old_joint["axis"]):
            changes.append(ModelChange("joint", None, joint.name,
                                       "axis " + _pair(old_joint["axis"], joint.axis)))
        if differs(joint.origin_translation, old_joint["origin_xyz"]):
            changes.append(ModelChange("geometry", joint.parent, joint.name,
                                       f"joint '{joint.name}' origin xyz " + _pair(
                                           old_joint["origin_xyz"], joint.origin_translation,
                                           "m")))
        if differs(joint.origin_rotation, old_joint["origin_rotation"]):
            changes.append(ModelChange("geometry", joint.parent, joint.name,
                                       f"joint '{joint.name}' origin rpy " + _pair(
                                           np.array(rpy(old_joint["origin_rotation"])),
                                           np.array(rpy(joint.origin_rotation)), "rad")))
        link = body.links[0]
        merged = f" (body with {', '.join(body.links[1:])})" if len(body.links) > 1 else ""
        if list(body.links) != list(old_body["links"]):
            changes.append(ModelChange("body", link, joint.name, "links merged into it: "
                                       f"{', '.join(old_body['links'])} -> "
                                       f"{', '.join(body.links)}"))
        inertia = body.inertia
        if differs(inertia.mass, old_body["mass"]):
            changes.append(ModelChange("mass", link, joint.name,
                                       _pair(old_body["mass"], inertia.mass, "kg") + merged))
        if differs(inertia.com, old_body["com"]):
            changes.append(ModelChange("centre of mass", link, joint.name, _pair(
                old_body["com"], inertia.com, f"m in the frame of joint '{joint.name}'") + merged))
        if differs(inertia.inertia, old_body["inertia"]):
            entries = [f"{name} " + _pair(old_body["inertia"][i, j], inertia.inertia[i, j])
                       for name, i, j in INERTIA_ENTRIES
                       if differs(inertia.inertia[i, j], old_body["inertia"][i, j])]
            changes.append(ModelChange("inertia", link, joint.name, ", ".join(entries)
                                       + " kg*m^2 (about the CoM, in the joint's frame)"
                                       + merged))
    return changes


def _compare(quantity, source, current, recorded, names, rtol, atol) -> QuantityCheck:
    count = recorded.shape[0]
    difference = np.abs(current - recorded)
    difference = np.where(np.isnan(difference), np.inf, difference)  # NaN never passes
    error = difference.reshape(count, -1).max(axis=1)
    scale = np.abs(recorded).reshape(count, -1).max(axis=1)
    bound = atol + rtol * scale
    floor = atol / rtol if rtol > 0 else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(error == 0, 0.0, error / np.maximum(scale, floor))
        margin = np.where(error == 0, 0.0, error / bound)
    worst = int(np.argmax(margin))
    entry = np.unravel_index(int(np.argmax(difference[worst])), recorded.shape[1:])
    over = difference > bound.reshape((count,) + (1,) * (recorded.ndim - 1))
    involved = set()
    for axis in range(1, recorded.ndim):
        other = tuple(a for a in range(recorded.ndim) if a != axis)
        involved |= set(np.flatnonzero(over.any(axis=other)).tolist())
    return QuantityCheck(
        quantity=quantity, source=source, passed=bool(np.all(margin <= 1.0)),
        max_abs_error=float(error.max()), max_rel_error=float(relative.max()),
        worst_state=worst, worst_entry=tuple(names[i] for i in entry),
        recorded=float(recorded[(worst,) + entry]), current=float(current[(worst,) + entry]),
        joints=tuple(names[i] for i in sorted(involved)),
        failed_states=int(np.count_nonzero(margin > 1.0)), states=count)


def check_snapshot(arm, snapshot, rtol: float | None = None, atol: float | None = None,
                   backend: str | None = None, dynamics=None,
                   snapshot_path: str | None = None) -> CheckResult:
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

    Raises:
        SnapshotError: the snapshot is unusable (see :func:`load_snapshot`).
    """
    from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL, PinocchioReference

    rtol = DEFAULT_RTOL if rtol is None else rtol
    atol = DEFAULT_ATOL if atol is None else atol
    if not (rtol >= 0 and atol >= 0):
        raise InputError(f"tolerances must be >= 0, got rtol={rtol}, atol={atol}")
    if isinstance(snapshot, (str, os.PathLike)):
        snapshot_path = snapshot_path or str(snapshot)
        snapshot = load_snapshot(snapshot)
    name = snapshot_path or "<snapshot>"
    recorded = _read_document(snapshot, name)
    names = list(arm.joint_names)
    states = recorded["states"]
    result = CheckResult(
        source=arm.source, snapshot=name, robot=arm.chain.robot_name, joint_names=names,
        recorded_joint_names=recorded["joint_names"], urdf_sha256=arm.urdf_sha256,
        recorded_urdf_sha256=recorded["inputs"]["urdf_sha256"],
        states=int(states["q"].shape[0]), rtol=rtol, atol=atol, quantities=[],
        changes=_chain_changes(arm.chain, recorded["chain"], rtol, atol),
        versions=versions(("xacro",) if arm.source.endswith(".xacro") else ()), recorded_versions=recorded["versions"],
        xacro_args=dict(recorded["inputs"]["xacro_args"]))
    if names != recorded["joint_names"]:
        result.structure = ("the chain's joints changed: recorded "
                            f"{', '.join(recorded['joint_names'])}; now {', '.join(names)} "
                            "(values cannot be compared)")
        return result
    dynamics = dynamics if dynamics is not None else arm.dynamics(backend)
    values = _evaluate(arm, states, dynamics, PinocchioReference(arm))
    result.quantities = [
        _compare(quantity, source, values[source][quantity], recorded["values"][source][quantity],
                 names, rtol, atol)
        for quantity in QUANTITIES for source in SOURCES]
    return result


def check_urdf(urdf: str | os.PathLike, against: str | os.PathLike | None = None,
               base: str | None = None, tip: str | None = None, xacro_args: dict | None = None,
               rtol: float | None = None, atol: float | None = None,
               backend: str | None = None) -> CheckResult:
    """Load a URDF (or ``.xacro``) and check it against a snapshot (default
    :func:`default_snapshot_path`). ``base``, ``tip`` default to the snapshot's; ``xacro_args``
    are merged over the recorded ones."""
    from armdyn.arm import load_urdf

    path = Path(against) if against is not None else default_snapshot_path(urdf)
    document = load_snapshot(path)
    inputs = document["inputs"]
    arguments = {**inputs["xacro_args"], **{str(k): str(v) for k, v in (xacro_args or {}).items()}}
    arm = load_urdf(urdf, base=base if base is not None else inputs["base"],
                    tip=tip if tip is not None else inputs["tip"],
                    xacro_args=arguments or None)
    result = check_snapshot(arm, document, rtol=rtol, atol=atol, backend=backend,
                            snapshot_path=str(path))
    result.xacro_args = arguments
    return result
