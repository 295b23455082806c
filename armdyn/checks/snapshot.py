"""The dynamics snapshot file ``armdyn.snapshot/3``: make, checksum, write, read.

A snapshot (``<name>.dyn.json``) holds, at a fixed set of states
(:func:`armdyn.checks.states.sample_states` with seed 0: six hand-picked states and 20 random
ones), the values of M, C, g and τ computed by armdyn *and* by Pinocchio, the chain they came
from in its JSON form (:func:`armdyn.chain_json.chain_to_dict`: per joint type, axis, origin,
limits; per body the merged mass properties and, link by link, the URDF joint above the link,
its origin and the link's own inertial), the URDF's sha256 and the versions of the libraries.
Version 1 files (the chain without the per-link records) are still read
(:mod:`armdyn.checks.snapshot_file`: the format, its checksum, reading a file back).
:mod:`armdyn.checks.regression` compares an arm with it.

A snapshot of a floating base (``load_urdf(..., root_joint="free-flyer")`` or ``"planar"``) is
format version 3: ``inputs.root_joint`` names the root joint, the chain records the base
body's mass properties, the states are Pinocchio's (q of nq entries with unit quaternions, dq
and ddq of nv), M, C, g, τ have nv rows and the frames' Jacobians (``frames=``) nv columns,
the base's first. A fixed base's snapshot is written as version 2, as before (older armdyn
reads it); a file without ``inputs.root_joint`` is of a fixed base.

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
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from armdyn._files import atomic_write
from armdyn._provenance import versions
from armdyn.arm import Arm, JointTermsChoice, Model, Parameters
from armdyn.chain import Chain, refuse_mimic
from armdyn.chain_json import chain_to_dict
from armdyn.checks.snapshot_file import (
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    FORMAT_VERSION,
    FRAME_QUANTITIES,
    SCHEMA,
    SCHEMA_PREFIX,
    SNAPSHOT_QUANTITIES,
    SOURCE_LABELS,
    SOURCES,
    SUFFIX,
    Recorded,
    checksum,
    format_version,
    load_snapshot,
    read_document,
)
from armdyn.checks.states import sample_states
from armdyn.checks.validate import checked_frame_names, frame_values
from armdyn.description import JointTerms, ParameterMap
from armdyn.errors import InputError, ParameterWarning, SnapshotError, one_line
from armdyn.loading import load_urdf
from armdyn.urdf.parameter_map import nominal_mismatch

__all__ = [
    "DEFAULT_SAMPLES", "DEFAULT_SEED", "FORMAT_VERSION", "FRAME_QUANTITIES", "Recorded", "SCHEMA",
    "SNAPSHOT_QUANTITIES", "SOURCES", "SOURCE_LABELS", "SUFFIX", "SnapshotError", "checksum",
    "check_nominal",
    "default_snapshot_path", "evaluate", "find_snapshot", "library_versions", "load_snapshot",
    "make_snapshot", "parameter_map_of", "parameter_record", "read_document", "snapshot_text",
    "snapshot_urdf", "write_snapshot",
]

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
    zero = np.zeros(arm.chain.nv)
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
                  joint_terms: JointTermsChoice = None,
                  frames: Sequence[str] | str | None = None) -> dict:
    """The snapshot of an arm's dynamics, the JSON document of ``armdyn.snapshot/3``.

    Written as version 2 for a fixed base (:func:`~armdyn.checks.snapshot_file.
    format_version`); a floating base's records its root joint (module docstring).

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
        frames: link names (a list, or one comma-separated str): per frame armdyn's and
            Pinocchio's placement, Jacobian (world axes) and drift at the states are
            recorded too (``inputs.frames``, ``<source>.frames.<frame>``;
            :func:`armdyn.checks.validate.frame_values`), and checked by ``check``; on a
            floating base the Jacobians have nv columns, the base's first (as Pinocchio's).

    Raises:
        FrameNotFoundError: an unknown frame (the message lists the closest).
        InputError: ``samples`` < 0, a value not finite, nominal values that do not
            reproduce the URDF (:func:`check_nominal`), a bad joint term, or joint terms
            with parameters; joint terms of a floating base (not recorded yet).
    """
    refuse_mimic(arm.chain, "snapshot")
    if arm.chain.floating and joint_terms:
        raise InputError(f"snapshot: joint terms of a floating base (root_joint="
                         f"'{arm.chain.root_joint}') are not recorded yet; leave them out, or "
                         "load the robot with root_joint='fixed'")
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
    frame_names = checked_frame_names(arm, frames)
    dynamics = dynamics if dynamics is not None else arm.dynamics(
        backend, parameters=chosen, joint_terms=terms)
    states = sample_states(arm, samples, seed)
    values = evaluate(arm, states, dynamics, PinocchioReference(arm, joint_terms=terms))
    framed = frame_values(arm, dynamics, frame_names, states) if frame_names else {}
    _check_finite(arm, values)
    chain = arm.chain
    version = format_version(chain)
    document = {
        "schema": f"{SCHEMA_PREFIX}{version}",
        "format_version": version,
        "inputs": _inputs_block(arm, xacro_args, samples, seed, chosen, terms, frame_names),
        "robot": chain.robot_name,
        "joint_names": list(arm.joint_names),
        "versions": library_versions(arm),
        "chain": _chain_block(chain),
        "states": {k: states[k].tolist() for k in ("q", "dq", "ddq")},
    }
    for source in SOURCES:
        document[source] = _values_block(values[source], framed.get(source), frame_names)
    document["checksum"] = checksum(document)
    return document


def _check_finite(arm: Arm, values: dict) -> None:
    """Refuse to record a quantity that is not finite at some state (InputError)."""
    for source in SOURCES:
        for name in SNAPSHOT_QUANTITIES:
            if not np.all(np.isfinite(values[source][name])):
                raise InputError(f"{arm.source}: {SOURCE_LABELS[source]}'s {name} is not finite "
                                 "at some state; no snapshot written")


def _inputs_block(arm: Arm, xacro_args: dict | None, samples: int, seed: int,
                  chosen: ParameterMap | None, terms: JointTerms | None,
                  frame_names: list[str]) -> dict:
    """The snapshot's ``inputs``: what it was made from, enough to make it again."""
    chain = arm.chain
    # The file's name only: the snapshot's bytes do not depend on where it was made.
    return {"urdf": Path(arm.source).name, "urdf_sha256": arm.urdf_sha256,
            "base": chain.base, "tip": chain.tip,
            # a tree's end links: loading with tips= gives the same joints again
            **({"tips": list(chain.tips)} if chain.tips else {}),
            # a floating base's (format version 3; absent: fixed)
            **({"root_joint": chain.root_joint} if chain.floating else {}),
            "xacro_args": {str(k): str(v) for k, v in (xacro_args or {}).items()},
            "samples": int(samples), "seed": int(seed),
            **({"parameters": parameter_record(chosen)} if chosen is not None else {}),
            **({"joint_terms": joint_terms_record(terms)} if terms else {}),
            **({"frames": frame_names} if frame_names else {}),
            **({"allow_nonphysical": True}
               if getattr(arm, "allow_nonphysical", False) else {})}


def _values_block(values: dict, framed: dict | None, frame_names: list[str]) -> dict[str, Any]:
    """One source's values (armdyn's or Pinocchio's) as JSON lists, with its frames'."""
    block: dict[str, Any] = {name: values[name].tolist() for name in SNAPSHOT_QUANTITIES}
    if frame_names and framed is not None:
        block["frames"] = {frame: {quantity: framed[frame][quantity].tolist()
                                   for quantity in FRAME_QUANTITIES}
                           for frame in frame_names}
    return block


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
                  joint_terms_file: str | os.PathLike[str] | None = None,
                  tips: list[str] | None = None, *, root_joint: str = "fixed",
                  allow_nonphysical: bool = False,
                  frames: Sequence[str] | str | None = None) -> tuple[dict, Path]:
    """Load a URDF (or ``.xacro``), snapshot it and write the snapshot.

    The snapshot is written to ``output``, default :func:`default_snapshot_path`; returns the
    document and the path written. ``parameters``, ``joint_terms``, ``frames``: see
    :func:`make_snapshot`; ``joint_terms_file``, ``tips``, ``root_joint``,
    ``allow_nonphysical``: as for :func:`armdyn.load_urdf`.
    """
    arm = load_urdf(urdf, base=base, tip=tip, xacro_args=xacro_args,
                    joint_terms_file=joint_terms_file, tips=tips, root_joint=root_joint,
                    allow_nonphysical=allow_nonphysical)
    document = make_snapshot(arm, samples=samples, seed=seed, xacro_args=xacro_args,
                             backend=backend, parameters=parameters, joint_terms=joint_terms,
                             frames=frames)
    path = write_snapshot(document, output if output is not None else default_snapshot_path(urdf))
    return document, path
