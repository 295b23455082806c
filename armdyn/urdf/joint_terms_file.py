"""The joint-terms file: what URDF has no tag for, beside an (identified) URDF.

A small TOML file, written by :func:`armdyn.identification.write_back.write_identified` next to the
URDF it writes, read by ``armdyn.load_urdf(urdf, joint_terms_file=path)``; a model asked for
armature (``arm.dynamics(joint_terms="armature,viscous,coulomb")``) then takes it from here,
as viscous and Coulomb friction come from the URDF's ``<dynamics damping friction>``::

    format = "armdyn.joint_terms/2"
    urdf = "identified.urdf"          # the URDF it was written with (for people; not checked)

    [armature]                        # kg·m² (revolute) or kg (prismatic), per chain joint
    "shoulder_pan_joint" = 0.0213

    [offset]                          # N·m or N: the torque sensor's bias (optional)
    "shoulder_pan_joint" = -0.13

    [drive_gains]                     # N·m/A or N/A: τ = gain × motor current (optional)
    "shoulder_pan_joint" = 0.77

The offset and the drive gains are the measurement's, not the arm's: no model takes them (a
torque offset is what the sensor adds to the joint's torque; a drive gain converts a motor
current to it). An identification loaded with the file starts from them (its prior).
Chain joints left out have armature and offset 0; a drive gain left out is not known. Format
``armdyn.joint_terms/1`` (armature only) is read too. Anything else (another table or key, a
joint not on the chain, a value that is not a finite number, an armature < 0, a drive gain
of 0, another format) is refused in one line naming the file, the key and the value.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from armdyn._toml import toml
from armdyn.chain import Chain
from armdyn.errors import InputError, one_line

__all__ = ["FORMATS", "JOINT_TERMS_FORMAT", "TABLES", "joint_terms_file_text",
           "read_joint_terms_file"]

JOINT_TERMS_FORMAT = "armdyn.joint_terms/2"
FORMATS = ("armdyn.joint_terms/1", JOINT_TERMS_FORMAT)
# The tables: their unit and what they are, as the file's comments say.
TABLES = {
    "armature": "kg·m² (revolute) or kg (prismatic): reflected rotor inertia",
    "offset": "N·m or N: the torque sensor's bias (measured = joint torque + offset); "
              "the measurement's, in no model",
    "drive_gains": "N·m/A or N/A: joint torque = gain × motor current; the measurement's, "
                  "in no model",
}
_KEYS = ("format", "urdf", *TABLES)


def joint_terms_file_text(armature: dict[str, float], urdf_name: str, *,
                          offset: dict[str, float] | None = None,
                          drive_gains: dict[str, float] | None = None) -> str:
    """The file's text for ``{joint: value}`` tables (chain order), beside ``urdf_name``.

    Args:
        armature: per joint, kg·m² or kg.
        urdf_name: the URDF written with it.
        offset: the torque sensor's bias per joint, N·m or N (None: no table).
        drive_gains: per joint, N·m/A or N/A (None: no table).
    """
    lines = ["# What URDF has no tag for: each joint's armature (reflected rotor inertia), and",
             "# the measurement's torque offset and drive gains where they were identified.",
             "# Read with armdyn.load_urdf(urdf, joint_terms_file=<this file>).",
             f"format = {json.dumps(JOINT_TERMS_FORMAT)}",
             f"urdf = {json.dumps(urdf_name)}"]
    for name, table in (("armature", armature), ("offset", offset),
                        ("drive_gains", drive_gains)):
        if table is None:
            continue
        lines += ["", f"[{name}]  # {TABLES[name]}"]
        lines += [f"{json.dumps(joint)} = {float(value)!r}" for joint, value in table.items()]
    return "\n".join(lines) + "\n"


def read_joint_terms_file(path, chain: Chain) -> dict[str, tuple[float, ...]]:
    """The tables of a joint-terms file, each as values in chain-joint order.

    ``{"armature": values}``, and ``"offset"`` and ``"drive_gains"`` where the file has them
    (a gain left out: NaN, not known).

    Raises:
        InputError: an unreadable file, another format, an unknown key or joint, or a value
            that is not a finite number (an armature < 0, a drive gain 0): one line naming
            the file, the key, the value.
    """
    path = Path(path)
    try:
        document = toml.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, toml.TOMLDecodeError) as exc:
        raise InputError(one_line(f"{path}: cannot read the joint-terms file ({exc}); give the "
                                  "TOML file armdyn wrote beside an identified URDF")) from None
    unknown = [key for key in document if key not in _KEYS]
    if unknown:
        raise InputError(one_line(f"{path}: unknown key {unknown[0]!r}; a joint-terms file has "
                                  f"{', '.join(_KEYS)}"))
    if document.get("format") not in FORMATS:
        raise InputError(one_line(f"{path}: format = {document.get('format')!r}; this armdyn "
                                  f"reads format = {' or '.join(repr(f) for f in FORMATS)}"))
    if document["format"] == FORMATS[0] and set(document) - {"format", "urdf", "armature"}:
        extra = sorted(set(document) - {"format", "urdf", "armature"})[0]
        raise InputError(one_line(f"{path}: [{extra}] in format {FORMATS[0]!r}, which has "
                                  f"[armature] only; write format = {JOINT_TERMS_FORMAT!r}"))
    found = {"armature": _table(path, document, "armature", chain, 0.0)}
    for name in ("offset", "drive_gains"):
        if name in document:
            found[name] = _table(path, document, name, chain,
                                 0.0 if name == "offset" else math.nan)
    return found


def _table(path: Path, document: dict, name: str, chain: Chain, missing: float):
    """One table's values in chain-joint order (joints left out: ``missing``)."""
    table = document.get(name, {})
    if not isinstance(table, dict):
        raise InputError(one_line(f"{path}: {name} = {table!r}: give a table "
                                  f"[{name}] of joint = value"))
    names = chain.joint_names
    valid = {"armature": ("a finite number >= 0 (kg·m² or kg)", lambda v: v >= 0),
             "offset": ("a finite number (N·m or N)", lambda v: True),
             "drive_gains": ("a finite number other than 0 (N·m/A or N/A)",
                             lambda v: v != 0)}[name]
    for joint, value in table.items():
        if joint not in names:
            raise InputError(one_line(f"{path}: {name}.{joint} = {value!r}: {joint!r} is not "
                                      f"a joint of the chain; its joints are {', '.join(names)}"))
        if (isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value) or not valid[1](value)):
            raise InputError(one_line(f"{path}: {name}.{joint} = {value!r}: give {valid[0]}"))
    return tuple(float(table.get(joint, missing)) for joint in names)
