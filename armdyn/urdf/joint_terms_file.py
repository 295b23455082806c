"""The joint-terms file: the armature URDF has no tag for, beside an (identified) URDF.

A small TOML file, written by :func:`armdyn.identification.write_back.write_identified` next to the
URDF it writes, read by ``armdyn.load_urdf(urdf, joint_terms_file=path)``; a model asked for
armature (``arm.dynamics(joint_terms="armature,viscous,coulomb")``) then takes it from here,
as viscous and Coulomb friction come from the URDF's ``<dynamics damping friction>``::

    format = "armdyn.joint_terms/1"
    urdf = "identified.urdf"          # the URDF it was written with (for people; not checked)

    [armature]                        # kg·m² (revolute) or kg (prismatic), per chain joint
    "shoulder_pan_joint" = 0.0213

Chain joints left out have armature 0. Anything else (another table or key, a joint not on the
chain, a value that is not a finite number ≥ 0, another format) is refused in one line naming
the file, the key and the value.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import tomllib

from armdyn.chain import Chain
from armdyn.errors import InputError, one_line

__all__ = ["JOINT_TERMS_FORMAT", "joint_terms_file_text", "read_joint_terms_file"]

JOINT_TERMS_FORMAT = "armdyn.joint_terms/1"
_KEYS = ("format", "urdf", "armature")


def joint_terms_file_text(armature: dict[str, float], urdf_name: str) -> str:
    """The file's text for ``{joint: armature}`` (chain order), written beside ``urdf_name``."""
    lines = ["# Armature (reflected rotor inertia) of each joint, which URDF has no tag for.",
             "# Read with armdyn.load_urdf(urdf, joint_terms_file=<this file>).",
             f"format = {json.dumps(JOINT_TERMS_FORMAT)}",
             f"urdf = {json.dumps(urdf_name)}", "",
             "[armature]  # kg·m² (revolute) or kg (prismatic)"]
    lines += [f"{json.dumps(joint)} = {float(value)!r}" for joint, value in armature.items()]
    return "\n".join(lines) + "\n"


def read_joint_terms_file(path, chain: Chain) -> dict[str, tuple[float, ...]]:
    """``{"armature": values in chain-joint order}`` of a joint-terms file.

    Raises:
        InputError: an unreadable file, another format, an unknown key or joint, or a value
            that is not a finite number ≥ 0 (one line naming the file, the key, the value).
    """
    path = Path(path)
    try:
        document = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(one_line(f"{path}: cannot read the joint-terms file ({exc}); give the "
                                  "TOML file armdyn wrote beside an identified URDF")) from None
    unknown = [key for key in document if key not in _KEYS]
    if unknown:
        raise InputError(one_line(f"{path}: unknown key {unknown[0]!r}; a joint-terms file has "
                                  f"{', '.join(_KEYS)}"))
    if document.get("format") != JOINT_TERMS_FORMAT:
        raise InputError(one_line(f"{path}: format = {document.get('format')!r}; this armdyn "
                                  f"reads format = {JOINT_TERMS_FORMAT!r}"))
    table = document.get("armature", {})
    if not isinstance(table, dict):
        raise InputError(one_line(f"{path}: armature = {table!r}: give a table "
                                  "[armature] of joint = value"))
    names = chain.joint_names
    for joint, value in table.items():
        if joint not in names:
            raise InputError(one_line(f"{path}: armature.{joint} = {value!r}: {joint!r} is not "
                                      f"a joint of the chain; its joints are {', '.join(names)}"))
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value) or value < 0):
            raise InputError(one_line(f"{path}: armature.{joint} = {value!r}: give a finite "
                                      "number >= 0 (kg·m² or kg)"))
    return {"armature": tuple(float(table.get(name, 0.0)) for name in names)}
