"""The snapshot file ``armdyn.snapshot/3``: its schema and constants, checksum, and reading.

A file read back is checked in full (:func:`load_snapshot`, :func:`read_document`): valid
JSON, the documented content, the checksum over it, a format version this armdyn reads. Any
failure is a :class:`~armdyn.errors.SnapshotError` (exit code 3), never a pass. Making and
writing snapshots is :mod:`armdyn.checks.snapshot`'s.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from armdyn._version import __version__
from armdyn.chain import FIXED_BASE, ROOT_JOINTS, Chain
from armdyn.chain_json import chain_from_dict
from armdyn.errors import SnapshotError

__all__ = ["DEFAULT_SAMPLES", "DEFAULT_SEED", "FIXED_BASE_VERSION", "FORMAT_VERSION",
           "FRAME_QUANTITIES", "Recorded", "SCHEMA", "SCHEMA_PREFIX", "SNAPSHOT_COMMAND",
           "SNAPSHOT_QUANTITIES", "SOURCES", "SOURCE_LABELS", "SUFFIX", "checksum",
           "format_version", "load_snapshot", "read_document", "rewrite_hint"]

# Version 2 added the links of each body one by one; version 3 a floating base
# (``inputs.root_joint``; q of nq, v and the quantities of nv entries, which a version 2 reader
# would call corrupt). A fixed base's snapshot is still written as version 2 (the same bytes
# as before, readable by older armdyn: :func:`format_version`); versions 1 and 2 read as fixed.
FORMAT_VERSION = 3
FIXED_BASE_VERSION = 2
SCHEMA_PREFIX = "armdyn.snapshot/"
SCHEMA = f"{SCHEMA_PREFIX}{FORMAT_VERSION}"
SUFFIX = ".dyn.json"
# 20 random states plus validate's six hand-picked ones: every entry of M, C, g, τ is
# exercised away from special poses, and a snapshot of a 7-DoF arm stays ~100 kB.
DEFAULT_SAMPLES = 20
DEFAULT_SEED = 0
SNAPSHOT_QUANTITIES = ("M", "C", "g", "tau")
# What a snapshot taken with frames records per frame (``<source>.frames.<frame>``), and the
# shape of one state's value for nv velocity coordinates (n joints on a fixed base, the base's
# and the joints' on a floating one, format version 3): placement, Jacobian (world axes) with
# a column per coordinate, drift J̇ dq.
FRAME_QUANTITIES = {"placement": lambda nv: (4, 4), "jacobian": lambda nv: (6, nv),
                    "drift": lambda nv: (6,)}
SOURCES = ("armdyn", "pinocchio")
SOURCE_LABELS = {"armdyn": "armdyn", "pinocchio": "Pinocchio"}
# The call that writes a snapshot, in hints where the URDF is not known (check_urdf gives the
# concrete one, :func:`armdyn.checks.regression.rewrite_call`, or the caller's words for it).
SNAPSHOT_COMMAND = "armdyn.checks.snapshot_urdf(URDF, SNAPSHOT)"


def format_version(chain: Chain) -> int:
    """The format version a snapshot of ``chain`` is written in: 3 floating, 2 fixed."""
    return FORMAT_VERSION if chain.floating else FIXED_BASE_VERSION


def rewrite_hint(command: str | None = None) -> str:
    """How to rewrite a snapshot deliberately: ``command`` (default the generic call)."""
    return f"rewrite it deliberately: {command or SNAPSHOT_COMMAND}"


def checksum(document: dict) -> str:
    """sha256 of the content in canonical form (key order, whitespace and line ends free)."""
    content = {k: v for k, v in document.items() if k != "checksum"}
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


class _Reader:
    """Checks a snapshot document's content, with a :class:`SnapshotError` naming the key."""

    def __init__(self, path: str | os.PathLike[str], command: str | None = None) -> None:
        self.path = path
        self.command = command

    def fail(self, problem: str) -> NoReturn:
        raise SnapshotError(self.path, f"is corrupt: {problem}", rewrite_hint(self.command))

    def get(self, mapping: dict, key: str, kind: type | tuple[type, ...], where: str = "") -> Any:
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


@dataclass(frozen=True)
class Recorded:
    """A snapshot's checked content, numbers as arrays.

    Attributes:
        document: the JSON document; joint_names: its coordinates; inputs: its ``inputs``
            block; robot: the robot's name.
        states: ``{"q", "dq", "ddq"}`` arrays; values: ``{source: {quantity: array}}``.
        chain: the recorded :class:`armdyn.chain.Chain`; versions: library versions.
        frames: ``{source: {frame: {quantity: array}}}`` of a snapshot taken with frames
            (``inputs.frames``; quantities :data:`FRAME_QUANTITIES`), else empty.
        root_joint: ``inputs.root_joint`` (``"fixed"`` when absent, as in versions 1, 2).
    """

    document: dict
    joint_names: list
    inputs: dict
    robot: str
    states: dict
    values: dict
    chain: Chain
    versions: dict
    frames: dict = field(default_factory=dict)
    root_joint: str = FIXED_BASE


def _check_version(document: Any, path: str | os.PathLike[str], reader: _Reader) -> None:
    """The schema and format version: an armdyn snapshot this armdyn reads."""
    command = reader.command or SNAPSHOT_COMMAND
    if not isinstance(document, dict):
        raise SnapshotError(path, "is not an armdyn snapshot (not a JSON object)",
                            f"write one with: {command}")
    schema = document.get("schema")
    if not isinstance(schema, str) or not schema.startswith(SCHEMA_PREFIX):
        raise SnapshotError(path, f"is not an armdyn snapshot (schema {schema!r})",
                            f"a snapshot's schema is '{SCHEMA}'; write one with: {command}")
    version = document.get("format_version")
    suffix = schema[len(SCHEMA_PREFIX):]
    found = [int(suffix)] if suffix.isdigit() else []
    if isinstance(version, int) and not isinstance(version, bool):
        found.append(version)
    # Newer first: a newer format may differ in anything, so it is not called corrupt.
    if found and max(found) > FORMAT_VERSION:
        raise SnapshotError(
            path, f"has format version {max(found)}, newer than this armdyn {__version__} "
            f"reads (version {FORMAT_VERSION})", "upgrade armdyn (pip install -U armdyn), or "
            f"rewrite the snapshot with this armdyn: {command}")
    if len(found) != 2 or found[0] != found[1] or not isinstance(version, int) or version < 1:
        reader.fail(f"format_version {version!r} does not match schema '{schema}'")
    recorded = reader.get(document, "checksum", str)
    try:
        expected = checksum(document)
    except ValueError:  # NaN or infinity somewhere: never written by armdyn
        reader.fail("it holds a non-finite number")
    if recorded != expected:
        reader.fail("its checksum does not match its content (edited by hand, or damaged)")


def _read_inputs(document: dict, reader: _Reader) -> dict:
    inputs = reader.get(document, "inputs", dict)
    for key in ("urdf", "urdf_sha256", "base", "tip"):
        reader.get(inputs, key, str, "inputs")
    xacro_args = reader.get(inputs, "xacro_args", dict, "inputs")
    if not all(isinstance(v, str) for v in xacro_args.values()):
        reader.fail("'inputs.xacro_args' has a value that is not a string")
    if "tips" in inputs:  # optional: a tree's end links
        reader.names(inputs, "tips", "inputs")
    if "parameters" in inputs:  # optional: a parametric model's snapshot
        _read_parameters(reader, reader.get(inputs, "parameters", dict, "inputs"))
    if "frames" in inputs:  # optional: a snapshot taken with frames
        frames = reader.names(inputs, "frames", "inputs")
        if not frames or len(set(frames)) != len(frames):
            reader.fail("'inputs.frames' is empty or has duplicates")
    if "root_joint" in inputs:  # optional: a floating base (format version 3)
        root = reader.get(inputs, "root_joint", str, "inputs")
        if root not in ROOT_JOINTS or root == FIXED_BASE:
            reader.fail(f"'inputs.root_joint' is {root!r}, not one of "
                        f"{', '.join(r for r in ROOT_JOINTS if r != FIXED_BASE)} (it is absent "
                        "for a fixed base)")
        if document["format_version"] < 3:
            reader.fail(f"'inputs.root_joint' in format version {document['format_version']} "
                        "(a floating base is recorded from version 3 on)")
    if "allow_nonphysical" in inputs and inputs["allow_nonphysical"] is not True:
        reader.fail("'inputs.allow_nonphysical' is not true (it is absent when not allowed)")
    if "joint_terms" in inputs:  # optional: a model with joint terms
        record = reader.get(inputs, "joint_terms", dict, "inputs")
        for kind in record:
            if kind not in ("armature", "viscous", "coulomb"):
                reader.fail(f"'inputs.joint_terms' has the unknown kind {kind!r}")
            if not isinstance(record[kind], list) or not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                    for v in record[kind]):
                reader.fail(f"'inputs.joint_terms.{kind}' is not a list of finite numbers")
    return inputs


def _read_parameters(reader: _Reader, record: dict) -> None:
    """The ``inputs.parameters`` block: names, as many nominal values, expressions of str."""
    where = "inputs.parameters"
    names = reader.names(record, "names", where)
    if not names:
        reader.fail(f"'{where}.names' is empty")
    reader.array(record, "nominal", (len(names),), where)
    if "file" in record:
        reader.get(record, "file", str, where)
        reader.get(record, "file_sha256", str, where)
        expressions = reader.get(record, "expressions", dict, where)
        if not expressions or not all(isinstance(v, str) for v in expressions.values()):
            reader.fail(f"'{where}.expressions' is empty or has a value that is not a string")


def _read_values(document: dict, reader: _Reader, n: int,
                 root_joint: str) -> tuple[dict, dict]:
    """The states and the recorded values of both libraries, as arrays.

    q has nq entries, dq, ddq and the quantities nv (n of each for a fixed base).
    """
    states = reader.get(document, "states", dict)
    count = len(reader.get(states, "q", list, "states"))
    if count == 0:
        reader.fail("'states.q' is empty")
    extra_q, extra_v = ROOT_JOINTS[root_joint]
    nq, nv = n + extra_q, n + extra_v
    arrays = {k: reader.array(states, k, (count, nq if k == "q" else nv), "states")
              for k in ("q", "dq", "ddq")}
    values = {}
    for source in SOURCES:
        block = reader.get(document, source, dict)
        values[source] = {name: reader.array(block, name, (count, nv, nv) if name in ("M", "C")
                                             else (count, nv), source)
                          for name in SNAPSHOT_QUANTITIES}
    return arrays, values


def _read_frames(document: dict, reader: _Reader, inputs: dict, count: int, nv: int) -> dict:
    """``{source: {frame: {quantity: array}}}`` of the frames ``inputs.frames`` names.

    ``nv``: the velocity coordinates (a floating base's six or three first).
    """
    frames = inputs.get("frames", [])
    values: dict = {}
    for source in SOURCES if frames else ():
        block = reader.get(reader.get(document, source, dict), "frames", dict, source)
        values[source] = {}
        for frame in frames:
            where = f"{source}.frames"
            record = reader.get(block, frame, dict, where)
            values[source][frame] = {
                quantity: reader.array(record, quantity, (count, *shape(nv)), f"{where}.{frame}")
                for quantity, shape in FRAME_QUANTITIES.items()}
    return values


LIMITS = ("lower", "upper", "effort", "velocity")


def _read_joint(reader: _Reader, joint: Any, where: str, version: int) -> dict:
    """One joint of the chain block, in the chain's JSON form.

    Version 1 names its translation ``origin_xyz`` and has no limits.
    """
    record = {key: reader.get(joint, key, str, where) for key in ("name", "type", "parent",
                                                                  "child")}
    translation = "origin_xyz" if version == 1 else "origin_translation"
    record.update(origin_translation=reader.array(joint, translation, (3,), where),
                  origin_rotation=reader.array(joint, "origin_rotation", (3, 3), where),
                  axis=reader.array(joint, "axis", (3,), where))
    for key in LIMITS if version > 1 else ():
        record[key] = None if joint.get(key) is None else reader.number(joint, key, where)
    return record


def _read_inertia(reader: _Reader, mapping: Any, where: str) -> dict:
    return {"mass": reader.number(mapping, "mass", where),
            "com": reader.array(mapping, "com", (3,), where),
            "inertia": reader.array(mapping, "inertia", (3, 3), where)}


def _read_part(reader: _Reader, part: Any, where: str) -> dict:
    record = {key: reader.get(part, key, str, where) for key in ("link", "joint", "parent")}
    return {**record, "origin_rotation": reader.array(part, "origin_rotation", (3, 3), where),
            "origin_translation": reader.array(part, "origin_translation", (3,), where),
            "inertia": _read_inertia(reader, reader.get(part, "inertia", dict, where),
                                     f"{where}.inertia")}


def _read_body(reader: _Reader, body: Any, where: str, version: int) -> dict:
    """One body of the chain block, in the chain's JSON form.

    Version 1 has the mass properties flat in the body and no per-link parts.
    """
    links = reader.names(body, "links", where)
    if not links:
        reader.fail(f"'{where}.links' is empty")
    if version == 1:
        return {"links": links, "inertia": _read_inertia(reader, body, where), "parts": []}
    parts = reader.get(body, "parts", list, where)
    return {"links": links, "inertia": _read_inertia(
        reader, reader.get(body, "inertia", dict, where), f"{where}.inertia"),
        "parts": [_read_part(reader, part, f"{where}.parts[{i}]")
                  for i, part in enumerate(parts)]}


def _read_chain(document: dict, reader: _Reader, names: list, version: int,
                root_joint: str) -> Chain:
    """The recorded chain, checked key by key, then built by :func:`chain_from_dict`.

    A floating base's chain has the root joint of ``inputs.root_joint`` and the base body's
    mass properties (``chain.base_inertia``).
    """
    block = reader.get(document, "chain", dict)
    if block.get("root_joint", FIXED_BASE) != root_joint:
        reader.fail(f"'chain.root_joint' is {block.get('root_joint', FIXED_BASE)!r}, "
                    f"'inputs.root_joint' {root_joint!r}")
    floating = {}
    if root_joint != FIXED_BASE:
        floating = {"root_joint": root_joint, "base_inertia": _read_inertia(
            reader, reader.get(block, "base_inertia", dict, "chain"), "chain.base_inertia")}
    ends = {key: reader.get(block, key, str, "chain") for key in ("root", "base", "tip")}
    locked = reader.names(block, "locked_joints", "chain")
    joints = reader.get(block, "joints", list, "chain")
    bodies = reader.get(block, "bodies", list, "chain")
    if len(joints) != len(names) or len(bodies) != len(names):
        reader.fail(f"'chain' has {len(joints)} joints and {len(bodies)} bodies for "
                    f"{len(names)} joint names")
    records = [_read_joint(reader, joint, f"chain.joints[{i}]", version)
               for i, joint in enumerate(joints)]
    for i, record in enumerate(records):
        if record["name"] != names[i]:
            reader.fail(f"'chain.joints[{i}].name' is '{record['name']}', joint_names has "
                        f"'{names[i]}'")
    return chain_from_dict({
        "source": reader.path, "robot_name": str(document.get("robot", "")), **ends,
        "joints": records, "bodies": [_read_body(reader, body, f"chain.bodies[{i}]", version)
                                      for i, body in enumerate(bodies)],
        "base_rotation": reader.array(block, "base_rotation", (3, 3), "chain"),
        "base_translation": reader.array(block, "base_translation", (3,), "chain"),
        "locked_joints": locked, "gravity": reader.array(block, "gravity", (3,), "chain"),
        # a tree's (absent: a serial chain)
        "parents": [int(p) for p in block.get("parents", [])],
        "tips": [str(t) for t in block.get("tips", [])], **floating})


def read_document(document: Any, path: str | os.PathLike[str],
                  command: str | None = None) -> Recorded:
    """Check a snapshot document; returns its content, numbers as arrays.

    ``command`` (how to rewrite it, as for :func:`load_snapshot`) goes in the hints.

    Raises:
        SnapshotError: not a snapshot, corrupt, edited, or of a newer format version.
    """
    reader = _Reader(path, command)
    _check_version(document, path, reader)
    names = reader.names(document, "joint_names")
    if not names or len(set(names)) != len(names):
        reader.fail("'joint_names' is empty or has duplicates")
    inputs = _read_inputs(document, reader)
    root_joint = inputs.get("root_joint", FIXED_BASE)
    states, values = _read_values(document, reader, len(names), root_joint)
    frames = _read_frames(document, reader, inputs, states["q"].shape[0],
                          states["dq"].shape[1])
    chain = _read_chain(document, reader, names, document["format_version"], root_joint)
    recorded_versions = reader.get(document, "versions", dict)
    return Recorded(document=document, joint_names=names, inputs=inputs,
                    robot=str(document.get("robot", "")), states=states, values=values,
                    chain=chain,
                    versions={str(k): str(v) for k, v in recorded_versions.items()},
                    frames=frames, root_joint=root_joint)

def load_snapshot(path: str | os.PathLike, command: str | None = None) -> dict:
    """Read and check a snapshot file; returns its JSON document.

    ``command``: how to (re)write it, for the hints (default the generic call
    ``armdyn.checks.snapshot_urdf(URDF, SNAPSHOT)``; the command line gives its command).

    Raises:
        SnapshotError: the file cannot be read, is not JSON, not a snapshot, is corrupt or
            edited (checksum), or has a newer format version than this armdyn reads.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise SnapshotError(path, "does not exist",
                            f"write it first: {command or SNAPSHOT_COMMAND}") from exc
    except OSError as exc:
        raise SnapshotError(path, f"cannot be read ({exc.strerror})",
                            "give the path of a readable snapshot") from exc
    except UnicodeDecodeError as exc:
        raise SnapshotError(path, "is corrupt: not UTF-8 text",
                            rewrite_hint(command)) from exc
    try:
        document = json.loads(text)
    except ValueError as exc:
        line = f" at line {exc.lineno}" if hasattr(exc, "lineno") else ""
        raise SnapshotError(path, f"is corrupt: not valid JSON{line} "
                            f"({getattr(exc, 'msg', exc)})", rewrite_hint(command)) from exc
    read_document(document, path, command)
    return document
