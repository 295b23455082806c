"""What every engine adapter of ``armdyn crosscheck`` shares: the URDF text given to engines.

An engine adapter (:mod:`~armdyn.checks.engine_idyntree`, :mod:`~armdyn.checks.engine_mujoco`,
and Pinocchio through :mod:`~armdyn.checks.reference`) is a class built from an
:class:`~armdyn.arm.Arm` whose ``evaluate(q, dq, ddq)`` returns ``{"M", "g", "C·dq", "tau"}``
in armdyn's coordinates (mapped by joint name), with every joint off the chain locked at 0,
given the model below the chain's base (:func:`engine_urdf`).
An engine that refuses the file raises :class:`~armdyn.errors.URDFStructureError` naming the
link and the engine's reason.
"""

from __future__ import annotations

import re

import numpy as np
from lxml import etree

from armdyn.errors import MissingDependencyError

__all__ = ["ENGINES", "ENGINES_EXTRA", "QUANTITIES", "base_pose", "engine_urdf",
           "missing_engine", "refused_element"]

# The engines ``armdyn crosscheck`` knows, in the order they are reported.
ENGINES = ("pinocchio", "idyntree", "mujoco")
ENGINES_EXTRA = 'pip install "armdyn[engines]"'
# Compared at every state, and what each is in the engines.
QUANTITIES = ("M", "g", "C·dq", "tau")


def missing_engine(engine: str, exc: ImportError) -> MissingDependencyError:
    """The error of an engine that is not installed, naming the extra that installs it."""
    return MissingDependencyError(f"armdyn crosscheck: {engine} is not installed ({exc}): "
                                  f"{ENGINES_EXTRA}")


def engine_urdf(arm, lock: bool = True, extra=None) -> str:
    """The arm's URDF as text an engine can load exactly as armdyn reads it.

    The model below the chain's base: with a base below the URDF's root (``--base``), the
    links and joints above it and beside it are removed and the base link is the root, so an
    engine never sees what armdyn holds fixed there (a ``floating`` world joint, which
    iDynTree refuses); the engine's world frame is then the base link's (see
    :func:`base_pose`). ``<visual>`` and ``<collision>`` are removed (their ``package://``
    meshes would have to be found, and an engine could derive inertia from them). A
    ``floating`` or ``planar`` joint left (off the chain, not moving with it: armdyn locks
    it at its origin) becomes a fixed joint at its ``<origin>``; with ``lock``, so does every
    actuated joint off the chain, which is exactly the joint locked at 0 (a joint's motion at
    0 is the identity), as armdyn and Pinocchio's ``buildReducedModel`` lock it.

    Args:
        arm: the :class:`~armdyn.arm.Arm`.
        lock: turn the joints off the chain into fixed joints.
        extra: an element (lxml) appended to ``<robot>`` (MuJoCo's ``<mujoco>``), replacing
            any element of the same tag already there.
    """
    root = etree.fromstring(arm.urdf_bytes)
    for node in root.xpath("//visual|//collision"):
        node.getparent().remove(node)
    _cut_below(root, arm.chain.base)
    locked = set(arm.chain.locked_joints) if lock else set()
    for joint in root.findall("joint"):
        if joint.get("name") in locked or joint.get("type") in ("floating", "planar"):
            joint.set("type", "fixed")
            for child in joint.findall("mimic"):
                joint.remove(child)
    if extra is not None:
        for old in root.findall(extra.tag):
            root.remove(old)
        root.append(extra)
    return etree.tostring(root, encoding="unicode")


def base_pose(arm) -> np.ndarray:
    """The base link's pose in the URDF's root frame (armdyn's world), 4 × 4.

    The world frame of an engine given :func:`engine_urdf` is the base link's: gravity there
    is ``R.T @ arm.chain.gravity``.
    """
    pose = np.eye(4)
    pose[:3, :3] = arm.chain.base_rotation
    pose[:3, 3] = arm.chain.base_translation
    return pose


def _cut_below(root, base: str) -> None:
    """Keep ``base`` and the links below it as the whole ``<robot>``.

    Every other link is removed, with the joints to it (and to ``base``) and their
    transmissions.
    """
    joints = root.findall("joint")
    children = {}
    for joint in joints:
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(parent.get("link"), []).append(child.get("link"))
    kept = [base]
    for link in kept:
        kept.extend(children.get(link, []))
    kept = set(kept)
    removed_joints = set()
    for joint in joints:
        child = joint.find("child")
        if child is None or child.get("link") not in kept or child.get("link") == base:
            removed_joints.add(joint.get("name"))
            root.remove(joint)
    for link in root.findall("link"):
        if link.get("name") not in kept:
            root.remove(link)
    for transmission in root.findall("transmission"):
        names = {node.get("name") for node in transmission.findall("joint")}
        if names & removed_joints:
            root.remove(transmission)


def refused_element(message: str) -> str | None:
    """The element an engine's error names (MuJoCo: ``Element name 'forearm', id 5``)."""
    found = re.search(r"[Ee]lement name '([^']*)'", message)
    return found.group(1) if found else None
