"""Motor currents to joint torques: τ = k i, one drive gain k per joint.

Arms without joint torque sensors log motor currents (``current.<joint>`` columns, A). The
torque a joint's drive exerts is its gain k (N·m/A for a revolute joint, N/A for a prismatic
one: the motor's torque constant times the gear ratio, on the link side) times the current.
The gains come as

* text: ``"shoulder=12.5,elbow=9.8"`` (the command line's ``--drive-gains``);
* a TOML file with a ``[drive_gains]`` table (the joint-terms file's ``format``, ``urdf``,
  ``[armature]`` and ``[offset]`` may be beside it; nothing else)::

      [drive_gains]  # N·m/A (revolute) or N/A (prismatic)
      "shoulder" = 12.5

* a dict ``{joint: gain}``.

Each gain is a finite number other than 0 (negative when the drive counts current the other
way). A gain for a joint the chain does not have, a joint with current but no gain, and gains
that no recording uses are refused in one line. Identifying the gains themselves from a
recording with a known payload hooks in here: :func:`with_drive_gains` is the one place τ is
made from currents, and the currents stay on the measurements (and on
:class:`~armdyn.identification.filtering.Prepared`, prepared like τ).
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path

from armdyn._toml import toml
from armdyn.errors import InputError, one_line
from armdyn.identification.data import Measurements

__all__ = ["drive_gains_of", "with_drive_gains"]

_FILE_KEYS = ("format", "urdf", "armature", "offset", "drive_gains")


def drive_gains_of(gains, joint_names) -> dict[str, float] | None:
    """``{joint: gain}`` (N·m/A or N/A) of text, a TOML file or a dict; None stays None.

    Args:
        gains: ``"joint=gain,..."``, a path to a TOML file (a ``str`` without ``=``, or a
            ``PathLike``), a dict, or None.
        joint_names: the chain's joints.

    Raises:
        InputError: text that is not ``joint=number`` pairs, an unreadable file or one with
            other keys, a joint not on the chain, a gain not a finite number other than 0.
    """
    if gains is None:
        return None
    if isinstance(gains, os.PathLike) or (isinstance(gains, str) and "=" not in gains):
        where, pairs = str(gains), _read_file(Path(gains))
    elif isinstance(gains, str):
        where, pairs = "drive gains", _parse_text(gains)
    elif isinstance(gains, dict):
        where, pairs = "drive gains", list(gains.items())
    else:
        raise InputError(f"drive gains of type {type(gains).__name__}; give 'joint=N·m/A,...', "
                         "a TOML file with a [drive_gains] table, or a dict {joint: gain}")
    found = {}
    for joint, value in pairs:
        joint = str(joint)
        if joint not in joint_names:
            raise InputError(one_line(f"{where}: joint '{joint}' is not a chain joint; give "
                                      f"gains of {', '.join(joint_names)}"))
        if joint in found:
            raise InputError(one_line(f"{where}: joint '{joint}' given twice; give each "
                                      "joint's gain once"))
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = math.nan
        if isinstance(value, bool) or not math.isfinite(number) or number == 0:
            raise InputError(one_line(f"{where}: joint '{joint}': gain {value!r}; give a finite "
                                      "number other than 0 (N·m/A, or N/A for a prismatic "
                                      "joint)"))
        found[joint] = number
    if not found:
        raise InputError(f"{where}: no drive gains; give 'joint=N·m/A' for each joint with "
                         "current columns")
    return found


def _parse_text(text: str) -> list:
    pairs = []
    for item in text.split(","):
        name, equals, value = item.partition("=")
        if not equals or not name.strip():
            raise InputError(one_line(f"drive gains: {item.strip()!r} is not joint=gain; give "
                                      "'joint=N·m/A,...' (or a TOML file)"))
        pairs.append((name.strip(), value.strip()))
    return pairs


def _read_file(path: Path) -> list:
    try:
        document = toml.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, toml.TOMLDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else exc
        raise InputError(one_line(f"{path}: cannot read the drive gains ({why}); give a TOML "
                                  "file with a [drive_gains] table, or 'joint=N·m/A,...'")) \
            from None
    unknown = [key for key in document if key not in _FILE_KEYS]
    if unknown:
        raise InputError(one_line(f"{path}: key '{unknown[0]}' not known; the drive gains file "
                                  "has a [drive_gains] table (and may be a joint-terms file)"))
    table = document.get("drive_gains")
    if not isinstance(table, dict):
        raise InputError(f"{path}: no [drive_gains] table; give one, a gain per joint "
                         "(\"joint\" = N·m/A)")
    return list(table.items())


def with_drive_gains(data: Measurements, gains: dict | None) -> Measurements:
    """The measurements with τ = gain × current where currents were recorded.

    Data with τ (or neither) come back unchanged; the currents stay in ``data.current``.

    Raises:
        InputError: currents recorded but no gains, or no gain for one of their joints.
    """
    if data.current is None:
        return data
    known = gains or {}
    missing = [joint for joint in data.joint_names if joint not in known]
    if missing:
        raise InputError(one_line(
            f"{data.source}: current.{missing[0]} recorded but no drive gain for "
            f"{', '.join(missing)}; give each joint's gain (τ = gain × current): "
            f"{', '.join(joint + '=N·m/A' for joint in missing[:2])}"
            f"{',...' if len(missing) > 2 else ''}"))
    scale = [known[joint] for joint in data.joint_names]
    return dataclasses.replace(data, tau=data.current * scale)
