"""The URDF of an arm holding a payload: a link on a fixed joint at a frame, as text.

:meth:`armdyn.arm.Arm.with_payload` reads the result like any URDF (the payload is merged into
the frame's body as every fixed link is).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from armdyn.errors import FrameNotFoundError, InputError, one_line

__all__ = ["payload_urdf"]

# The inertia's attributes and their entries of the (3, 3) tensor, in URDF's order.
_MOMENTS = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
            ("izz", 2, 2))


def payload_urdf(data: bytes, source: str, frames: Sequence[str], joint_names: Sequence[str],
                 frame: str, mass: float, com: Sequence[float] = (0.0, 0.0, 0.0),
                 inertia: Any = None, name: str | None = None) -> tuple[bytes, str]:
    """The URDF bytes with a payload link fixed at ``frame``, and the payload link's name.

    Args:
        data: the URDF as read; source: its name in messages.
        frames: the arm's frames (every link); joint_names: its joints.
        frame, mass, com, inertia, name: as for :meth:`armdyn.arm.Arm.with_payload`.

    Raises:
        FrameNotFoundError: an unknown frame; InputError: a bad mass, com, inertia or a
            name the URDF already has.
    """
    if not isinstance(frame, str) or frame not in frames:
        raise FrameNotFoundError(frame, list(frames))
    link = f"{frame}_payload" if name is None else name
    joint = f"{link}_joint"
    if not isinstance(link, str) or not link.strip() or link in frames or (
            joint in joint_names):
        raise InputError(one_line(f"with_payload: name={link!r}: the URDF has that link "
                                  "(or its joint); give another name"))
    mass_value, centre, tensor = _checked(mass, com, inertia)
    number = repr
    xyz = " ".join(number(float(x)) for x in centre)
    moments = " ".join(f'{key}="{number(float(tensor[i, j]))}"' for key, i, j in _MOMENTS)
    text = (f'  <link name="{link}">\n    <inertial>\n      <origin xyz="{xyz}" rpy="0 0 0"/>'
            f'\n      <mass value="{number(mass_value)}"/>\n      <inertia {moments}/>\n'
            f'    </inertial>\n  </link>\n  <joint name="{joint}" type="fixed">\n'
            f'    <parent link="{frame}"/>\n    <child link="{link}"/>\n'
            '    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n')
    end = data.rfind(b"</robot>")
    if end < 0:  # pragma: no cover - every URDF read has its </robot>
        raise InputError(f"{source}: no </robot> to add the payload before")
    return data[:end] + text.encode() + data[end:], link


def _checked(mass: float, com: Sequence[float],
             inertia: Any) -> tuple[float, np.ndarray, np.ndarray]:
    """The payload's mass (kg), centre of mass (3,) and inertia (3, 3), checked."""
    try:
        mass_value = float(mass)
        centre = np.asarray(com, dtype=float)
        tensor = (np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float))
    except (TypeError, ValueError) as exc:
        raise InputError(one_line(f"with_payload: {exc}; give numbers (mass kg, com m, "
                                  "inertia kg·m²)")) from None
    if not (math.isfinite(mass_value) and mass_value > 0):
        raise InputError(f"with_payload: mass={mass!r}: give a finite mass > 0 kg")
    if centre.shape != (3,) or not np.all(np.isfinite(centre)):
        raise InputError(one_line(f"with_payload: com={com!r:.60}: give (x, y, z), finite, "
                                  "m in the frame's axes"))
    if tensor.shape == (3,):
        tensor = np.diag(tensor)
    if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)) or not np.array_equal(
            tensor, tensor.T) or np.linalg.eigvalsh(tensor).min() < -1e-12 * max(
            1.0, float(np.abs(tensor).max())):
        raise InputError(one_line(f"with_payload: inertia={inertia!r:.80}: give a finite "
                                  "symmetric positive semi-definite (3, 3) about the "
                                  "centre of mass, or (ixx, iyy, izz), kg·m²"))
    return mass_value, centre, tensor
