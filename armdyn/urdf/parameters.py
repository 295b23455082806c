"""Names for every number that enters a chain's dynamics, their URDF values, and selection.

A parameter is one URDF number, named after the element that holds it:

* ``<link>.mass``, ``<link>.com.{x,y,z}`` (the centre of mass in the link frame) and
  ``<link>.inertia.{ixx,ixy,ixz,iyy,iyz,izz}`` (the tensor as written, in the link's
  ``<inertial>`` frame), for every link that moves with the chain, merged links included;
* ``<joint>.origin.{x,y,z,roll,pitch,yaw}`` for the chain joints and the fixed (or locked)
  joints inside a moving body;
* ``<joint>.q`` for an actuated joint off the chain, locked at 0;
* ``gravity.{x,y,z}`` in the world frame (m/s²).

Joints above the first chain joint only place the base (their effect is the direction of
gravity, given by ``gravity.*``) and have no parameters.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from lxml import etree

from armdyn.chain import Chain
from armdyn.description import (
    INERTIA_FIELDS,
    INERTIA_INDEX,
    ORIGIN_FIELDS,
    LockedJoint,
    ParameterSpace,
)
from armdyn.urdf._xml import parse_xml

__all__ = ["ORIGIN_FIELDS", "INERTIA_FIELDS", "ParameterSpace", "parameter_space"]

def parameter_space(chain: Chain, urdf_bytes: bytes | None = None,
                    document: Any = None) -> ParameterSpace:
    """The parameters of a chain, read with its URDF's bytes for what the chain lacks.

    The chain's bodies must list their links (:attr:`armdyn.chain.Body.parts`, as a chain read
    from a URDF does); without the URDF, inertias are named in the link frame and locked joints
    have no ``q`` parameter. ``document``: the URDF already parsed
    (:func:`armdyn.urdf.build.chain_and_document`), read instead of parsing the bytes again.
    """
    root = document
    if root is None and urdf_bytes is not None:
        root = parse_xml(urdf_bytes, chain.source)
    inertial_rotations, locked, written_rpy = _from_xml(root, chain)
    nominal: dict = {}
    for body in chain.bodies:
        for part in body.parts:
            own = part.inertia
            nominal[f"{part.link}.mass"] = float(own.mass)
            for axis, value in zip("xyz", own.com):
                nominal[f"{part.link}.com.{axis}"] = float(value)
            rotation = inertial_rotations.get(part.link, np.eye(3))
            tensor = rotation.T @ own.inertia @ rotation
            for name, (r, c) in INERTIA_INDEX.items():
                nominal[f"{part.link}.inertia.{name}"] = float(tensor[r, c])
    for body in chain.bodies:
        for part in body.parts:
            angles = written_rpy.get(part.joint)
            pose = (*part.origin_translation,
                    *(angles if angles is not None else matrix_rpy(part.origin_rotation)))
            for name, value in zip(ORIGIN_FIELDS, pose):
                nominal[f"{part.joint}.origin.{name}"] = float(value)
            if part.joint in locked:
                nominal[f"{part.joint}.q"] = 0.0
    for axis, value in zip("xyz", chain.gravity):
        nominal[f"gravity.{axis}"] = float(value)
    return ParameterSpace(chain, nominal, inertial_rotations, locked)


def _from_xml(root, chain: Chain):
    """``({link: inertial rotation}, {joint: LockedJoint}, {joint: origin rpy})`` of the XML.

    The rpy are taken as written: recovering them from a rotation matrix loses digits near
    pitch ±π/2 (a common origin), where the angles are ill-conditioned.
    """
    rotations: dict[str, np.ndarray] = {}
    locked: dict[str, LockedJoint] = {}
    angles: dict[str, tuple[float, ...]] = {}
    if root is None:
        return rotations, locked, angles
    for joint in root.findall("joint"):
        origin = joint.find("origin")
        angles[joint.get("name")] = (tuple(float(v) for v in origin.get("rpy").split())
                                     if origin is not None and origin.get("rpy") else
                                     (0.0, 0.0, 0.0))
    for link in root.findall("link"):
        origin = link.find("inertial/origin")
        if origin is not None and origin.get("rpy"):
            roll, pitch, yaw = (float(v) for v in origin.get("rpy").split())
            rotations[link.get("name")] = rpy_matrix(roll, pitch, yaw)
    lockable = set(chain.locked_joints)
    for joint in root.findall("joint"):
        name = joint.get("name")
        if name in lockable and joint.get("type") in ("revolute", "continuous", "prismatic"):
            axis_node = joint.find("axis")
            axis = np.array([float(v) for v in axis_node.get("xyz").split()]
                            if axis_node is not None and axis_node.get("xyz") else [1.0, 0, 0])
            locked[name] = LockedJoint(joint.get("type"), axis / np.linalg.norm(axis))
    return rotations, locked, angles


def matrix_rpy(rotation) -> tuple[float, float, float]:
    """Roll, pitch, yaw of R = Rz(yaw) Ry(pitch) Rx(roll), well conditioned at any pitch."""
    pitch = math.atan2(-float(rotation[2, 0]), math.hypot(rotation[0, 0], rotation[1, 0]))
    if math.hypot(rotation[0, 0], rotation[1, 0]) < 1e-12:  # gimbal lock: put it all in yaw
        return 0.0, pitch, math.atan2(-rotation[0, 1], rotation[1, 1])
    return (math.atan2(rotation[2, 1], rotation[2, 2]), pitch,
            math.atan2(rotation[1, 0], rotation[0, 0]))


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention."""
    cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def sample_values(space: ParameterSpace, names, rng: np.random.Generator,
                  spread: float = 1.0) -> np.ndarray:
    """Random values of ``names`` around their nominal ones.

    Masses and each link's second moments of mass (about its principal axes) are scaled by
    factors in [0.5, 2], so that the inertia stays physical when all six of a link's inertia
    numbers are drawn (fewer are scaled alone: the caller checks the result with
    :meth:`ParameterSpace.non_physical`); lengths (centres of mass, joint origins, gravity) by
    factors in [0.5, 1.5], angles moved by up to ±0.3 rad, a locked joint's q drawn in [−1, 1].
    ``spread`` in (0, 1] narrows every range but q's towards the nominal value (factors
    1 + spread·(f − 1)).
    """
    def factor(low, high, size=None):
        return 1.0 + spread * (rng.uniform(low, high, size) - 1.0)

    names = list(names)
    values = dict(zip(names, space.values(names)))
    links = {name.split(".inertia.")[0] for name in names if ".inertia." in name}
    for link in sorted(links):
        tensor = np.zeros((3, 3))
        for field_name, (r, c) in INERTIA_INDEX.items():
            tensor[r, c] = tensor[c, r] = space.nominal[f"{link}.inertia.{field_name}"]
        moments, axes = np.linalg.eigh(tensor)
        # Principal moments (b + c, a + c, a + b) of second moments a, b, c >= 0.
        second = np.clip((moments.sum() - 2 * moments) / 2, 0.0, None)
        second = second * factor(0.5, 2.0, 3)
        scaled = axes @ np.diag(second.sum() - second) @ axes.T
        for field_name, (r, c) in INERTIA_INDEX.items():
            key = f"{link}.inertia.{field_name}"
            if key in values:
                values[key] = float(scaled[r, c])
    for name in names:
        tail = name.rsplit(".", 1)[-1]
        if name.endswith(".mass"):
            values[name] *= factor(0.5, 2.0)
        elif tail in ("roll", "pitch", "yaw"):
            values[name] += spread * rng.uniform(-0.3, 0.3)
        elif name.endswith(".q"):
            values[name] = rng.uniform(-1.0, 1.0)
        elif ".inertia." not in name:
            values[name] *= factor(0.5, 1.5)
    return np.array([values[name] for name in names])


def urdf_with_values(urdf_bytes: bytes, values: dict, source: str = "<string>") -> bytes:
    """The URDF with ``values`` (``{name: value}`` of link and joint parameters) written in.

    ``gravity.*`` and ``<joint>.q`` are not URDF numbers and are left out (a reference
    model takes them separately).
    """
    root = parse_xml(urdf_bytes, source)
    links = {node.get("name"): node for node in root.findall("link")}
    joints = {node.get("name"): node for node in root.findall("joint")}
    for name, value in values.items():
        owner, _, rest = name.partition(".")
        if owner == "gravity" or rest == "q":
            continue
        if owner in joints and rest.startswith("origin."):
            _set_number(_child(joints[owner], "origin"), rest.split(".")[1], value)
            continue
        inertial = _child(links[owner], "inertial")
        if rest == "mass":
            _child(inertial, "mass").set("value", repr(float(value)))
        elif rest.startswith("com."):
            _set_number(_child(inertial, "origin"), rest.split(".")[1], value)
        else:
            inertia = _child(inertial, "inertia")
            for key in INERTIA_FIELDS:
                inertia.set(key, inertia.get(key, "0"))
            inertia.set(rest.split(".")[1], repr(float(value)))
    return etree.tostring(root, xml_declaration=True, encoding="utf-8")


def _child(node, tag: str):
    found = node.find(tag)
    if found is None:
        found = node.makeelement(tag, {})
        node.insert(0, found) if tag == "origin" else node.append(found)
        if tag == "mass":
            found.set("value", "0")
    return found


def _set_number(origin, field_name: str, value: float) -> None:
    """Set x, y, z (attribute xyz) or roll, pitch, yaw (rpy) of an ``<origin>``."""
    attribute, index = (("xyz", "xyz".index(field_name)) if field_name in "xyz" else
                        ("rpy", ("roll", "pitch", "yaw").index(field_name)))
    numbers = (origin.get(attribute) or "0 0 0").split()
    numbers[index] = repr(float(value))
    origin.set(attribute, " ".join(numbers))
