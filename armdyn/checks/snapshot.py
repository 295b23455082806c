"""The dynamics snapshot file ``armdyn.snapshot/2``: make, checksum, write, read.

A snapshot (``<name>.dyn.json``) holds, at a fixed set of states
(:func:`armdyn.checks.states.sample_states` with seed 0: six hand-picked states and 20 random
ones), the values of M, C, g and τ computed by armdyn *and* by Pinocchio, the chain they came
from in its JSON form (:func:`armdyn.chain.chain_to_dict`: per joint type, axis, origin,
limits; per body the merged mass properties and, link by link, the URDF joint above the link,
its origin and the link's own inertial), the URDF's sha256 and the versions of the libraries.
Version 1 files (the chain without the per-link records) are still read.
:mod:`armdyn.checks.regression` compares an arm with it.

A snapshot of a parametric model (``armdyn snapshot URDF --parameters NAMES|FILE``) records
in ``inputs.parameters`` the entries of ``p`` (``names``, ``nominal``) and, for a parameter
file, its name, the sha256 of its content and its expressions; armdyn's values are those of
the parametric model at the nominal values, which must reproduce the URDF's numbers (so the
snapshot is of the same dynamics as without parameters, and a reader that ignores the
optional block checks it correctly: the format version is unchanged).

A snapshot of a model with joint terms (``armdyn snapshot URDF --joint-terms KINDS``)
records in ``inputs.joint_terms`` ``{kind: values per joint}``; armdyn's and Pinocchio's
values include them (Pinocchio's ``model.armature``, friction added to its τ) and
:mod:`armdyn.checks.regression` checks the same kinds, their values taken again from the
URDF's ``<dynamics>`` and the joint-terms file (so a changed damping shows as a change of τ).

A snapshot that cannot be read, is not valid JSON, does not have the documented content, has
been edited (its checksum covers the content) or comes from a newer format version is a
:class:`SnapshotError` (exit code 3), never a pass.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from armdyn._files import atomic_write
from armdyn._provenance import versions
from armdyn._version import __version__
from armdyn.arm import Arm, JointTermsChoice, Model, Parameters, load_urdf
from armdyn.chain import Chain, chain_from_dict, chain_to_dict
from armdyn.checks.states import sample_states
from armdyn.description import JointTerms, ParameterMap
from armdyn.errors import InputError, ParameterWarning, SnapshotError, one_line
from armdyn.urdf.parameter_map import nominal_mismatch

__all__ = [
    "DEFAULT_SAMPLES", "DEFAULT_SEED", "FORMAT_VERSION", "Recorded", "SCHEMA",
    "SNAPSHOT_QUANTITIES", "SOURCES", "SOURCE_LABELS", "SUFFIX", "SnapshotError", "checksum",
    "check_nominal",
    "default_snapshot_path", "evaluate", "find_snapshot", "library_versions", "load_snapshot",
    "make_snapshot", "parameter_map_of", "parameter_record", "read_document", "snapshot_text",
    "snapshot_urdf", "write_snapshot",
]

# Version 2 added the links of each body one by one; version 1 files are still read.
FORMAT_VERSION = 2
SCHEMA_PREFIX = "armdyn.snapshot/"
SCHEMA = f"{SCHEMA_PREFIX}{FORMAT_VERSION}"
SUFFIX = ".dyn.json"
# 20 random states plus validate's six hand-picked ones: every entry of M, C, g, τ is
# exercised away from special poses, and a snapshot of a 7-DoF arm stays ~100 kB.
DEFAULT_SAMPLES = 20
DEFAULT_SEED = 0
SNAPSHOT_QUANTITIES = ("M", "C", "g", "tau")
SOURCES = ("armdyn", "pinocchio")
SOURCE_LABELS = {"armdyn": "armdyn", "pinocchio": "Pinocchio"}
# The call that writes a snapshot, in hints where the URDF is not known (check_urdf gives the
# concrete one, :func:`armdyn.checks.regression.rewrite_call`, or the caller's words for it).
SNAPSHOT_COMMAND = "armdyn.checks.snapshot_urdf(URDF, SNAPSHOT)"


def rewrite_hint(command: str | None = None) -> str:
    """How to rewrite a snapshot deliberately: ``command`` (default the generic call)."""
    return f"rewrite it deliberately: {command or SNAPSHOT_COMMAND}"


def default_snapshot_path(urdf: str | os.PathLike) -> Path:
    """The default snapshot path of a URDF or ``.xacro`` file.

    ``<name>.dyn.json`` next to a URDF, ``<name>.xacro.dyn.json`` next to a ``.xacro``
    (``arm.urdf.xacro`` and ``arm.xacro``), so that ``arm.urdf`` and ``arm.urdf.xacro`` in one
    folder have a snapshot each.
    """
    path = _legacy_snapshot_path(urdf)
    if Path(urdf).name.endswith(".xacro") and len(Path(urdf).name) > len(".xacro"):
        return path.with_name(path.name[:-len(SUFFIX)] + ".xacro" + SUFFIX)
    return path


def _legacy_snapshot_path(urdf: str | os.PathLike[str]) -> Path:
    """The default name before ``.xacro`` inputs had their own: ``<name>.dyn.json``."""
    path = Path(urdf)
    name = path.name
    for suffix in (".xacro", ".urdf"):
        if name.endswith(suffix) and len(name) > len(suffix):
            name = name[:-len(suffix)]
    return path.with_name(name + SUFFIX)


def find_snapshot(urdf: str | os.PathLike) -> Path:
    """The snapshot a URDF is checked against by default.

    That is :func:`default_snapshot_path`, or, when that does not exist, a ``.xacro``'s
    snapshot under the name used before (``<name>.dyn.json``) if it records this file.
    """
    path, legacy = default_snapshot_path(urdf), _legacy_snapshot_path(urdf)
    if path.exists() or legacy == path or not legacy.exists():
        return path
    try:
        recorded = json.loads(legacy.read_text(encoding="utf-8"))["inputs"]["urdf"]
    except (OSError, ValueError, KeyError, TypeError):
        return path
    return legacy if recorded == Path(urdf).name else path


def evaluate(arm: Arm, states: dict, dynamics: Model, reference: Any) -> dict:
    """M, C, g, τ of armdyn and of Pinocchio at the states: {source: {quantity: array}}.

    Args:
        arm: the arm; states: ``{"q", "dq", "ddq"}``; dynamics: its compiled model;
        reference: its :class:`armdyn.checks.reference.PinocchioReference`.
    """
    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    ours = {"M": dynamics.M(q), "C": dynamics.C(q, dq), "g": dynamics.g(q),
            "tau": dynamics.tau(q, dq, ddq)}
    theirs: dict[str, list] = {name: [] for name in SNAPSHOT_QUANTITIES}
    zero = np.zeros(arm.dof)
    for s in range(q.shape[0]):
        values = reference.evaluate(q[s], dq[s], ddq[s], zero)
        for name in SNAPSHOT_QUANTITIES:
            theirs[name].append(values[name])
    return {"armdyn": {k: np.asarray(v, dtype=float) for k, v in ours.items()},
            "pinocchio": {k: np.array(v, dtype=float) for k, v in theirs.items()}}


def library_versions(arm: Arm) -> dict:
    """The versions a snapshot records (xacro's too for a ``.xacro`` input)."""
    return versions(("xacro",) if arm.source.endswith(".xacro") else ())


def _chain_block(chain: Chain) -> dict:
    """The chain's JSON form without its source path.

    A snapshot does not depend on where it was made.
    """
    return {k: v for k, v in chain_to_dict(chain).items() if k != "source"}


def checksum(document: dict) -> str:
    """sha256 of the content in canonical form (key order, whitespace and line ends free)."""
    content = {k: v for k, v in document.items() if k != "checksum"}
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def parameter_record(chosen: ParameterMap) -> dict:
    """The ``inputs.parameters`` block of a parametric model's snapshot.

    The inputs' names and nominal values; for a parameter file also its name, the sha256 of
    its content and its expressions (enough to rebuild the model without the file).
    """
    record: dict[str, Any] = {"names": list(chosen.inputs),
                              "nominal": [float(v) for v in chosen.nominal]}
    if chosen.source:
        try:
            digest = hashlib.sha256(Path(chosen.source).read_bytes()).hexdigest()
        except OSError as exc:
            raise InputError(f"{chosen.source}: cannot read the parameter file "
                             f"({exc.strerror})") from None
        record.update(file=Path(chosen.source).name, file_sha256=digest,
                      expressions=dict(chosen.expressions))
    return record


def parameter_map_of(record: dict) -> ParameterMap:
    """The :class:`ParameterMap` a snapshot's ``inputs.parameters`` block records."""
    return ParameterMap(tuple(record["names"]), tuple(float(v) for v in record["nominal"]),
                        tuple(record.get("expressions", {}).items()), record.get("file", ""))


def check_nominal(arm: Arm, chosen: ParameterMap) -> None:
    """Refuse nominal values that do not reproduce the URDF's numbers (one line).

    Raises:
        InputError: a URDF number the nominal values set differs from the URDF's.
    """
    mismatch = nominal_mismatch(chosen, arm.parameter_space)
    if mismatch is not None:
        name, value, own = mismatch
        raise InputError(one_line(
            f"{chosen.source or arm.source}: {name} is {value:.10g} at the nominal values, "
            f"the URDF has {own:.10g}; a snapshot records the URDF's dynamics: give "
            "nominal values that reproduce the URDF's numbers"))


def make_snapshot(arm: Arm, samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
                  xacro_args: dict | None = None, backend: str | None = None,
                  dynamics: Model | None = None, parameters: Parameters = None,
                  joint_terms: JointTermsChoice = None) -> dict:
    """The snapshot of an arm's dynamics, the JSON document of ``armdyn.snapshot/2``.

    Args:
        arm: from :func:`armdyn.load_urdf`.
        samples, seed: the random states (plus six hand-picked ones), as in
            :func:`armdyn.checks.states.sample_states`.
        xacro_args: the arguments a ``.xacro`` input was expanded with (recorded, and used
            again by :func:`armdyn.checks.regression.check_urdf`).
        backend: compiled backend of armdyn's values (``None``: the fastest available).
        dynamics: compiled model to record (default ``arm.dynamics(backend)``).
        parameters: names or globs of URDF numbers, or a parameter file (as for
            :meth:`armdyn.Arm.dynamics`): armdyn's values are the parametric model's at the
            nominal values, which must reproduce the URDF's numbers; recorded in
            ``inputs.parameters`` (:func:`parameter_record`).
        joint_terms: armature and friction in the model (as :meth:`armdyn.Arm.dynamics`
            takes them), recorded in ``inputs.joint_terms``; not with ``parameters``.

    Raises:
        InputError: ``samples`` < 0, a value not finite, nominal values that do not
            reproduce the URDF (:func:`check_nominal`), a bad joint term, or joint terms
            with parameters.
    """
    from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

    if samples < 0:
        raise InputError(f"samples must be >= 0, got {samples}")
    with warnings.catch_warnings():  # nominal values not the URDF's: refused just below
        warnings.simplefilter("ignore", ParameterWarning)
        chosen = arm.parameter_map(parameters) if parameters else None
    terms = arm.joint_terms(joint_terms) or None
    if terms is not None and chosen is not None:
        raise InputError("snapshot: joint terms and parameters together are not recorded; "
                         "give one of them")
    if chosen is not None:
        check_nominal(arm, chosen)
    dynamics = dynamics if dynamics is not None else arm.dynamics(
        backend, parameters=chosen, joint_terms=terms)
    states = sample_states(arm, samples, seed)
    values = evaluate(arm, states, dynamics, PinocchioReference(arm, joint_terms=terms))
    for source in SOURCES:
        for name in SNAPSHOT_QUANTITIES:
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
                   # a tree's end links: loading with tips= gives the same joints again
                   **({"tips": list(chain.tips)} if chain.tips else {}),
                   "xacro_args": {str(k): str(v) for k, v in (xacro_args or {}).items()},
                   "samples": int(samples), "seed": int(seed),
                   **({"parameters": parameter_record(chosen)} if chosen is not None else {}),
                   **({"joint_terms": joint_terms_record(terms)} if terms else {}),
                   **({"allow_nonphysical": True}
                      if getattr(arm, "allow_nonphysical", False) else {})},
        "robot": chain.robot_name,
        "joint_names": list(arm.joint_names),
        "versions": library_versions(arm),
        "chain": _chain_block(chain),
        "states": {k: states[k].tolist() for k in ("q", "dq", "ddq")},
    }
    for source in SOURCES:
        document[source] = {name: values[source][name].tolist() for name in SNAPSHOT_QUANTITIES}
    document["checksum"] = checksum(document)
    return document


def joint_terms_record(terms: JointTerms) -> dict:
    """The ``inputs.joint_terms`` block: ``{kind: [value per chain joint]}``."""
    return {kind: [float(v) for v in getattr(terms, kind)] for kind in terms.kinds}


def snapshot_text(document: dict) -> str:
    """The snapshot as JSON text: one key per line, each row of numbers on one line.

    That way a change shows as a readable diff. Floats are written exactly (shortest round
    trip).
    """

    def dump(value: Any, indent: int) -> str:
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
    """Write a snapshot atomically (parallel writers never leave a half-written file).

    Raises:
        SnapshotError: the path cannot be written.
    """
    path = Path(path)
    try:
        atomic_write(path, snapshot_text(document), must_succeed=True)
    except OSError as exc:
        raise SnapshotError(path, f"cannot be written ({exc.strerror})",
                            "give a writable path") from exc
    return path


def snapshot_urdf(urdf: str | os.PathLike, output: str | os.PathLike | None = None,
                  base: str | None = None, tip: str | None = None,
                  xacro_args: dict | None = None, samples: int = DEFAULT_SAMPLES,
                  seed: int = DEFAULT_SEED, backend: str | None = None,
                  parameters: Parameters = None, joint_terms: JointTermsChoice = None,
                  joint_terms_file: str | os.PathLike[str] | None = None, *,
                  root_joint: str = "fixed",
                  allow_nonphysical: bool = False) -> tuple[dict, Path]:
    """Load a URDF (or ``.xacro``), snapshot it and write the snapshot.

    The snapshot is written to ``output``, default :func:`default_snapshot_path`; returns the
    document and the path written. ``parameters``, ``joint_terms``: see
    :func:`make_snapshot`; ``joint_terms_file``, ``root_joint``, ``allow_nonphysical``: as for
    :func:`armdyn.load_urdf`.
    """
    arm = load_urdf(urdf, base=base, tip=tip, xacro_args=xacro_args,
                    joint_terms_file=joint_terms_file, root_joint=root_joint,
                    allow_nonphysical=allow_nonphysical)
    document = make_snapshot(arm, samples=samples, seed=seed, xacro_args=xacro_args,
                             backend=backend, parameters=parameters, joint_terms=joint_terms)
    path = write_snapshot(document, output if output is not None else default_snapshot_path(urdf))
    return document, path


# --------------------------------------------------------------------------- reading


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
    """

    document: dict
    joint_names: list
    inputs: dict
    robot: str
    states: dict
    values: dict
    chain: Chain
    versions: dict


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


def _read_values(document: dict, reader: _Reader, n: int) -> tuple[dict, dict]:
    """The states and the recorded values of both libraries, as arrays."""
    states = reader.get(document, "states", dict)
    count = len(reader.get(states, "q", list, "states"))
    if count == 0:
        reader.fail("'states.q' is empty")
    arrays = {k: reader.array(states, k, (count, n), "states") for k in ("q", "dq", "ddq")}
    values = {}
    for source in SOURCES:
        block = reader.get(document, source, dict)
        values[source] = {name: reader.array(block, name, (count, n, n) if name in ("M", "C")
                                             else (count, n), source)
                          for name in SNAPSHOT_QUANTITIES}
    return arrays, values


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


def _read_chain(document: dict, reader: _Reader, names: list, version: int) -> Chain:
    """The recorded chain, checked key by key, then built by :func:`chain_from_dict`."""
    block = reader.get(document, "chain", dict)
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
        "tips": [str(t) for t in block.get("tips", [])]})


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
    states, values = _read_values(document, reader, len(names))
    chain = _read_chain(document, reader, names, document["format_version"])
    recorded_versions = reader.get(document, "versions", dict)
    return Recorded(document=document, joint_names=names, inputs=inputs,
                    robot=str(document.get("robot", "")), states=states, values=values,
                    chain=chain,
                    versions={str(k): str(v) for k, v in recorded_versions.items()})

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


