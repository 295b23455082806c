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
from collections.abc import Mapping

import numpy as np

from armdyn.arm import Arm
from armdyn.errors import MissingDependencyError
from armdyn.urdf.text import engine_text

__all__ = ["CROSSCHECKED", "ENGINES", "ENGINES_EXTRA", "base_pose", "engine_urdf",
           "missing_engine", "refused_element"]

# The engines ``armdyn crosscheck`` knows, in the order they are reported.
ENGINES = ("pinocchio", "idyntree", "mujoco")
ENGINES_EXTRA = 'pip install "armdyn[engines]"'
# Compared at every state, and what each is in the engines.
CROSSCHECKED = ("M", "g", "C·dq", "tau")


def missing_engine(engine: str, exc: ImportError) -> MissingDependencyError:
    """The error of an engine that is not installed, naming the extra that installs it."""
    return MissingDependencyError(f"armdyn crosscheck: {engine} is not installed ({exc}): "
                                  f"{ENGINES_EXTRA}")


def engine_urdf(arm: Arm, lock: bool = True,
                extra: tuple[str, Mapping[str, Mapping[str, str]]] | None = None) -> str:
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
        extra: ``(tag, {child tag: attributes})`` appended to ``<robot>`` (MuJoCo's
            ``<mujoco><compiler .../></mujoco>``), replacing any element of the same tag.
    """
    locked = arm.chain.locked_joints if lock else ()
    return engine_text(arm.urdf_bytes, arm.source, locked, extra, base=arm.chain.base)


def base_pose(arm: Arm) -> np.ndarray:
    """The base link's pose in the URDF's root frame (armdyn's world), 4 × 4.

    The world frame of an engine given :func:`engine_urdf` is the base link's: gravity there
    is ``R.T @ arm.chain.gravity``.
    """
    pose = np.eye(4)
    pose[:3, :3] = arm.chain.base_rotation
    pose[:3, 3] = arm.chain.base_translation
    return pose


def refused_element(message: str) -> str | None:
    """The element an engine's error names (MuJoCo: ``Element name 'forearm', id 5``)."""
    found = re.search(r"[Ee]lement name '([^']*)'", message)
    return found.group(1) if found else None
