"""MuJoCo's model of an arm's chain, evaluated in armdyn's coordinates (``armdyn crosscheck``).

The only module of armdyn that imports MuJoCo. What makes a naive comparison wrong, handled:

* the URDF's meshes (``package://``) are removed before MuJoCo loads the text, and its URDF
  compiler is told ``discardvisual="true"`` (no geometry), ``inertiafromgeom="false"`` (the
  ``<inertial>`` as written), ``fusestatic="false"`` (links on fixed joints stay bodies, so the
  error names them) and ``balanceinertia="false"``, ``boundmass="0"``, ``boundinertia="0"``
  (no silent repair of the inertias);
* joints off the chain become fixed joints (locked at 0, as armdyn locks them);
* armature, damping and friction loss (``mj_inverse`` adds the last two, ``mj_rne`` leaves out
  the first) are set to 0, and constraints (joint limits) are disabled, so ``qfrc_inverse`` is
  ``M ddq + C dq + g`` alone;
* gravity is armdyn's (and MuJoCo's default), (0, 0, −9.81) m/s² in the root link's frame;
  MuJoCo is given the model below the chain's base, whose frame is its world frame, so the
  gravity is rotated into the base link's frame;
* ``mj_forward`` overwrites ``qacc``: it is set after, just before ``mj_inverse``;
* ``mj_fullM`` takes ``(m, d, dst)`` from MuJoCo 4 on and ``(m, dst, qM)`` before;
* a continuous joint is one angle (a hinge), as in armdyn; coordinates are mapped by name.
"""

from __future__ import annotations

from importlib.metadata import version

import numpy as np

from armdyn.checks.engines import base_pose, engine_urdf, missing_engine, refused_element
from armdyn.errors import URDFStructureError

try:
    import mujoco
except ImportError as exc:  # the optional extra armdyn[engines]
    raise missing_engine("MuJoCo", exc) from exc

__all__ = ["COMPILER", "FIXES", "MujocoEngine", "fix_for"]

COMPILER = {"discardvisual": "true", "inertiafromgeom": "false", "fusestatic": "false",
            "balanceinertia": "false", "boundmass": "0", "boundinertia": "0"}
# MuJoCo's refusal (start of its message) -> (why, in words; the compiler option that would
# make it load the file, changing the model).
FIXES = {
    "inertia must satisfy A + B >= C": (
        "inertia breaks A + B ≥ C", {"balanceinertia": "true"}),
    "inertia must have positive eigenvalues": (
        "a principal moment is zero (a rod or a point mass; MuJoCo needs every principal "
        "moment > 0)", {"boundinertia": "1e-9"}),
    "mass and inertia of moving bodies must be larger than mjMINVAL": (
        "a moving body needs mass and inertia above mjMINVAL (1e-15), this one is massless",
        {"boundmass": "1e-6", "boundinertia": "1e-9"}),
}


def fix_for(message: str):
    """``(why, compiler options)`` of one of MuJoCo's refusals, or ``None`` when not known."""
    for start, fix in FIXES.items():
        if start in message:
            return fix
    return None


class MujocoEngine:
    """MuJoCo's model of the arm's chain.

    Args:
        arm: the :class:`~armdyn.arm.Arm`.
        compiler: options of MuJoCo's ``<compiler>`` over :data:`COMPILER` (a repair such as
            ``balanceinertia``, to measure what it changes).

    Raises:
        URDFStructureError: MuJoCo refuses the file (the message names the link and why).
    """

    name = "MuJoCo"

    def __init__(self, arm, compiler: dict | None = None):
        self.version = version("mujoco")
        extra = ("mujoco", {"compiler": {**COMPILER, **(compiler or {})}})
        self.warnings: list[str] = []
        previous = mujoco.get_mju_user_warning()
        # MuJoCo's compiler prints its warnings (joint limits it ignores, which the comparison
        # disables anyway): keep them on the engine instead.
        mujoco.set_mju_user_warning(lambda text: self.warnings.append(" ".join(text.split())))
        try:
            self.model = mujoco.MjModel.from_xml_string(engine_urdf(arm, extra=extra))
        except Exception as exc:  # MuJoCo's ValueError: its message names the element
            message = " ".join(str(exc).split())
            link = refused_element(message)
            known = fix_for(message)
            why = known[0] if known else message.removeprefix("Error: ")
            raise URDFStructureError(arm.source, "link" if link else "robot",
                                     link or arm.chain.robot_name, f"MuJoCo refuses it: {why}",
                                     message) from exc
        finally:
            mujoco.set_mju_user_warning(previous)
        model = self.model
        model.dof_damping[:] = 0.0
        model.dof_frictionloss[:] = 0.0
        model.dof_armature[:] = 0.0
        model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
        # MuJoCo's world is the base link's frame (the model below it): armdyn's gravity, in
        # the root link's frame, rotated into it (the default (0, 0, -9.81) when base = root).
        model.opt.gravity[:] = base_pose(arm)[:3, :3].T @ np.asarray(arm.chain.gravity, float)
        self.data = mujoco.MjData(model)
        self.qpos = [int(model.joint(name).qposadr[0]) for name in arm.joint_names]
        self.dof = np.array([int(model.joint(name).dofadr[0]) for name in arm.joint_names])

    def evaluate(self, q, dq, ddq) -> dict:
        """``{"M", "g", "C·dq", "tau"}`` at one state: mj_fullM, qfrc_bias, mj_inverse."""
        model, data, dof = self.model, self.data, self.dof
        data.qpos[:] = 0.0
        data.qvel[:] = 0.0
        data.qpos[self.qpos] = q
        mujoco.mj_forward(model, data)
        M = _full_mass_matrix(model, data)[np.ix_(dof, dof)]
        g = data.qfrc_bias[dof].copy()
        data.qvel[dof] = dq
        mujoco.mj_forward(model, data)
        bias = data.qfrc_bias[dof] - g
        data.qacc[:] = 0.0  # after mj_forward, which overwrites it
        data.qacc[dof] = ddq
        mujoco.mj_inverse(model, data)
        return {"M": M, "g": g, "C·dq": bias, "tau": data.qfrc_inverse[dof].copy()}


def _full_mass_matrix(model, data) -> np.ndarray:
    out = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, out)  # MuJoCo >= 4
    except TypeError:
        mujoco.mj_fullM(model, out, data.qM)  # MuJoCo 3
    return out
