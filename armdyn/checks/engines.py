"""What every engine adapter of ``armdyn crosscheck`` shares: the URDF text given to engines.

An engine adapter (:mod:`~armdyn.checks.engine_idyntree`, :mod:`~armdyn.checks.engine_mujoco`,
and Pinocchio through :mod:`~armdyn.checks.reference`) is a class built from an
:class:`~armdyn.arm.Arm` whose ``evaluate(q, dq, ddq)`` returns ``{"M", "g", "C·dq", "tau"}``
in armdyn's coordinates (mapped by joint name), with every joint off the chain locked at 0.
An engine that refuses the file raises :class:`~armdyn.errors.URDFStructureError` naming the
link and the engine's reason.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from armdyn.arm import Arm
from armdyn.errors import MissingDependencyError
from armdyn.urdf.text import engine_text

__all__ = ["ENGINES", "ENGINES_EXTRA", "CROSSCHECKED", "engine_urdf", "missing_engine",
           "refused_element"]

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

    ``<visual>`` and ``<collision>`` are removed (their ``package://`` meshes would have to be
    found, and an engine could derive inertia from them); with ``lock``, every actuated joint
    off the chain becomes a fixed joint at its ``<origin>``, which is exactly the joint locked
    at 0 (a joint's motion at 0 is the identity), as armdyn and Pinocchio's
    ``buildReducedModel`` lock it.

    Args:
        arm: the :class:`~armdyn.arm.Arm`.
        lock: turn the joints off the chain into fixed joints.
        extra: ``(tag, {child tag: attributes})`` appended to ``<robot>`` (MuJoCo's
            ``<mujoco><compiler .../></mujoco>``), replacing any element of the same tag.
    """
    locked = arm.chain.locked_joints if lock else ()
    return engine_text(arm.urdf_bytes, arm.source, locked, extra)


def refused_element(message: str) -> str | None:
    """The element an engine's error names (MuJoCo: ``Element name 'forearm', id 5``)."""
    found = re.search(r"[Ee]lement name '([^']*)'", message)
    return found.group(1) if found else None
