"""Loading an arm: a URDF (file, open file or text) read into a chain, through the chain cache.

:func:`load_urdf` and :func:`load_urdf_string` (re-exported as ``armdyn.load_urdf`` …) check
their arguments, read the bytes and build the :class:`~armdyn.arm.Arm`; the chain comes from
the import or, for bytes read before, from the parsed-chain cache (JSON, with its checksum and
the first load's warnings).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

from armdyn import errors
from armdyn._files import atomic_write, cache_dir, cache_writable
from armdyn._version import __version__
from armdyn.arm import Arm
from armdyn.chain import ROOT_JOINTS as CHAIN_ROOT_JOINTS
from armdyn.chain import Chain
from armdyn.chain_json import chain_from_dict, chain_to_dict
from armdyn.errors import ArmdynWarning, InputError, URDFError, one_line
from armdyn.urdf import blame_argument, chain_and_document, read_urdf_bytes
from armdyn.urdf.build import check_root_joint
from armdyn.urdf.checks import allowing_nonphysical
from armdyn.urdf.joint_terms_file import read_joint_terms_file

__all__ = ["CHAIN_FORMAT", "ROOT_JOINTS", "load_urdf", "load_urdf_string"]

# The ``root_joint`` names load_urdf takes: how the base link is attached to the world, held
# still, or floating as Pinocchio's JointModelFreeFlyer / JointModelPlanar.
ROOT_JOINTS = tuple(CHAIN_ROOT_JOINTS)

# Bump when the chain's JSON form or the URDF import changes, so cached chains are re-read.
CHAIN_FORMAT = 6  # 4: trees (parents, tips; whole tree by default); 5: root_joint; 6: mimic


def load_urdf(path: str | os.PathLike | IO, base: str | None = None, tip: str | None = None,
              xacro_args: dict[str, str] | None = None,
              joint_terms_file: str | os.PathLike[str] | None = None,
              tips: Sequence[str] | None = None, *,
              root_joint: str = "fixed", allow_nonphysical: bool = False,
              mimic: bool = False) -> Arm:
    """Load the robot of a URDF (or ``.xacro``) file below ``base`` (default: root).

    Args:
        path: the URDF or ``.xacro`` file, or an open file object (text or binary) of a URDF.
            URDF text itself goes to :func:`load_urdf_string`.
        base: link whose frame is fixed; default the URDF's root link.
        tip: last link of one chain, every actuated joint off it locked at 0; default: every
            actuated joint below ``base`` (the whole kinematic tree).
        tips: end links of several chains, their union modelled (the rest locked at 0); not
            together with ``tip``.
        xacro_args: ``{name: value}`` arguments of a ``.xacro`` file.
        joint_terms_file: a joint-terms file (TOML, :mod:`armdyn.urdf.joint_terms_file`) with
            the armature URDF has no tag for, as ``armdyn identify`` writes beside its URDF.
        root_joint: ``"fixed"`` (default: the base does not move) or ``"free-flyer"``: the
            URDF's root link floats, with Pinocchio's conventions (``JointModelFreeFlyer``):
            q = [x, y, z, qx, qy, qz, qw, joints…] (nq = n + 7), v = [linear, angular
            velocity of the base in the base frame, dq] (nv = n + 6), M of nv × nv, τ and
            ddq of nv entries (the base's wrench and acceleration first); ``"planar"``: it
            moves in the x-y plane (``JointModelPlanar``: q = [x, y, cos θ, sin θ, …],
            v = [vx, vy, ω, …]).
        allow_nonphysical: model a link whose mass is negative or whose inertia is not
            positive semi-definite or breaks the triangle inequality, with the numbers as
            given (a :class:`~armdyn.errors.NonPhysicalWarning` per link), as Pinocchio
            does; by default such a link is refused where the chain moves.
        mimic: model the joints with a ``<mimic>`` as Pinocchio's ``buildModelFromUrdf(...,
            mimic=True)``: each follows its leader (multiplier · q_leader + offset) and has
            no coordinate of its own (``arm.joint_names`` leaves it out; M, C, g, τ, ddq are
            in the remaining coordinates). Default: every joint independent, as
            Pinocchio's default.

    Raises:
        armdyn.errors.URDFError: for any URDF that would not give a correct model.
        armdyn.errors.InputError: ``path`` is URDF text, not a path; a bad joint-terms file;
            an unknown ``root_joint``, or a floating base with a ``base`` not the root link.
    """
    check_root_joint(root_joint)
    if joint_terms_file is not None:
        arm = load_urdf(path, base, tip, xacro_args, tips=tips, root_joint=root_joint,
                        allow_nonphysical=allow_nonphysical, mimic=mimic)
        arm.file_joint_terms = read_joint_terms_file(joint_terms_file, arm.chain)
        return arm
    if hasattr(path, "read"):
        return load_urdf_string(path.read(), base, tip, source=str(getattr(path, "name",
                                                                           "<file>")),
                                tips=tips, root_joint=root_joint,
                                allow_nonphysical=allow_nonphysical, mimic=mimic)
    if not isinstance(path, (str, bytes, bytearray, os.PathLike)):
        raise InputError(one_line(f"load_urdf: got {type(path).__name__} ({path!r:.40}); give "
                                  "the path (str or os.PathLike) of a URDF or .xacro file, or "
                                  "an open file (URDF text: armdyn.load_urdf_string)"))
    _refuse_text(path)
    data = read_urdf_bytes(path, xacro_args)
    source = str(Path(path))
    try:
        return Arm(*_chain(data, base, tip, source, tips, allow_nonphysical, root_joint,
                           mimic), allow_nonphysical=allow_nonphysical)
    except URDFError as exc:
        blamed = blame_argument(exc, xacro_args) if source.endswith(".xacro") else None
        if blamed is None:
            raise
        raise blamed from exc


def load_urdf_string(text: str | bytes, base: str | None = None, tip: str | None = None,
                     source: str = "<string>", tips: Sequence[str] | None = None, *,
                     root_joint: str = "fixed", allow_nonphysical: bool = False,
                     mimic: bool = False) -> Arm:
    """Load the robot of a URDF given as text or bytes (not a path), below ``base``.

    The arguments and errors are those of :func:`armdyn.urdf.chain_from_string`; ``source``
    names the URDF in messages and reports (default ``"<string>"``); ``root_joint``,
    ``allow_nonphysical`` and ``mimic`` are those of :func:`load_urdf`.
    """
    check_root_joint(root_joint)
    if not isinstance(text, (str, bytes, bytearray, memoryview)):
        raise InputError(one_line(f"load_urdf_string: got {type(text).__name__} "
                                  f"({text!r:.40}); give the URDF as str or bytes (a path: "
                                  "armdyn.load_urdf)"))
    data = text.encode() if isinstance(text, str) else bytes(text)
    return Arm(*_chain(data, base, tip, source, tips, allow_nonphysical, root_joint, mimic),
               allow_nonphysical=allow_nonphysical)


def _refuse_text(path: object) -> None:
    """An :class:`InputError` for URDF text (or bytes) given where a path is expected."""
    if isinstance(path, (bytes, bytearray)):
        text = path.decode(errors="replace")
    elif isinstance(path, str) and path.lstrip().startswith("<"):
        text = path
    else:
        return
    start = one_line(" ".join(text.split())[:40])
    raise InputError(f"load_urdf: got URDF text ('{start}...'), not a path; pass text or "
                     "bytes to armdyn.load_urdf_string(text)")


def _chain(data: bytes, base: str | None, tip: str | None, source: str,
           tips: Sequence[str] | None = None, allow_nonphysical: bool = False,
           root_joint: str = "fixed", mimic: bool = False) -> tuple[Chain, bytes, None, Any]:
    """An Arm's arguments: the chain, the bytes, no joint-terms file, the document if parsed.

    The chain comes from the model cache when these bytes were read before (then the document
    is None: parsed on first use); else from the import, whose parse travels with it.

    Parsing needs yourdfpy, whose import (of trimesh) alone takes about 0.5 s; a cached
    load reads the chain back from JSON instead (checked against its checksum). Warnings of
    the first load are replayed.
    """
    root = cache_dir()
    # deferred: importlib.metadata costs ~20 ms at start-up, needed only on a chain-cache load
    from importlib.metadata import PackageNotFoundError, version

    try:
        parser = version("yourdfpy")
    except PackageNotFoundError:  # pragma: no cover - a declared dependency
        parser = "?"
    tips = [tips] if isinstance(tips, str) else (None if tips is None else list(tips))
    key = hashlib.sha256(json.dumps([hashlib.sha256(data).hexdigest(), base, tip, __version__,
                                     parser, CHAIN_FORMAT]
                                    + ([tips] if tips is not None else [])
                                    + (["allow_nonphysical"] if allow_nonphysical else [])
                                    + ([root_joint] if root_joint != "fixed" else [])
                                    + (["mimic"] if mimic else [])
                                    ).encode()).hexdigest()
    entry = root / "chains" / f"{key}.json" if root is not None else None
    if entry is not None and entry.exists():
        try:
            stored = json.loads(entry.read_text())
            body = json.dumps(stored["chain"], sort_keys=True)
            if stored["checksum"] != hashlib.sha256(body.encode()).hexdigest():
                raise ValueError("checksum mismatch")
            chain = dataclasses.replace(chain_from_dict(stored["chain"]), source=source)
            kinds = stored.get("categories") or ["ArmdynWarning"] * len(stored["warnings"])
            for message, kind in zip(stored["warnings"], kinds):
                warnings.warn(message.replace(stored["source"], source), _warning_class(kind),
                              stacklevel=3)
            return chain, data, None, None
        except Exception:  # a corrupt or edited entry: parse again, and overwrite it below
            pass
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with allowing_nonphysical(allow_nonphysical):
            chain, parsed = chain_and_document(data, base=base, tip=tip, source=source,
                                               tips=tips, root_joint=root_joint,
                                               mimic=mimic)
    for warning in caught:
        warnings.warn_explicit(warning.message, warning.category, warning.filename,
                               warning.lineno)
    if entry is not None and cache_writable(entry.parent):
        document = chain_to_dict(chain)
        ours = [w for w in caught if issubclass(w.category, ArmdynWarning)]
        stored = {"source": source, "warnings": [str(w.message) for w in ours],
                  "categories": [w.category.__name__ for w in ours], "chain": document,
                  "checksum": hashlib.sha256(
                      json.dumps(document, sort_keys=True).encode()).hexdigest()}
        atomic_write(entry, json.dumps(stored))
    return chain, data, None, parsed


def _warning_class(name: str) -> type[Warning]:
    """The armdyn warning class of that name (a cached chain's warnings are replayed as such)."""
    kind = getattr(errors, name, None)
    return kind if isinstance(kind, type) and issubclass(kind, ArmdynWarning) else ArmdynWarning
