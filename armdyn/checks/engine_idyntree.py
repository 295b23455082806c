"""iDynTree's model of an arm's chain, evaluated in armdyn's coordinates (``armdyn crosscheck``).

The only module of armdyn that imports iDynTree. iDynTree is always floating-base: its mass
matrix is (6 + n) × (6 + n) and its torques carry the base wrench. With the base at rest (zero
velocity and acceleration) and placed where armdyn's world frame puts it, the joint block of
the mass matrix, and the joint torques of the gravity, bias and inverse-dynamics terms, are
the fixed-base quantities. The model is loaded reduced to the chain's joints
(``loadReducedModelFromString``): every other joint is fixed at 0, as armdyn locks it.
iDynTree is given the model below the chain's base (:func:`~armdyn.checks.engines.engine_urdf`),
placed where the base is in armdyn's world. iDynTree merges links on fixed joints into their
parent and keeps them as frames: when the base link became such a frame, iDynTree's base link
is placed at the frame's inverse pose.
"""

from __future__ import annotations

from importlib.metadata import version

import numpy as np

from armdyn.checks.engines import base_pose, engine_urdf, missing_engine
from armdyn.errors import URDFStructureError

try:
    import idyntree.bindings as idyntree
except ImportError as exc:  # the optional extra armdyn[engines]
    raise missing_engine("iDynTree", exc) from exc

__all__ = ["IDynTreeEngine"]


class IDynTreeEngine:
    """iDynTree's ``KinDynComputations`` of the arm's chain, the base at rest.

    Raises:
        URDFStructureError: iDynTree refuses the file or lacks a chain joint.
    """

    name = "iDynTree"

    def __init__(self, arm):
        self.version = version("idyntree")
        loader = idyntree.ModelLoader()
        if not loader.loadReducedModelFromString(engine_urdf(arm, lock=False),
                                                 list(arm.joint_names)):
            raise URDFStructureError(arm.source, "robot", arm.chain.robot_name,
                                     "iDynTree refuses it (ModelLoader failed; iDynTree "
                                     "prints why on standard error)")
        # model() is a reference into the loader: keep the loader alive as long as the model.
        self.loader = loader
        self.model = loader.model()
        self.n = self.model.getNrOfDOFs()
        self.kin_dyn = idyntree.KinDynComputations()
        self.kin_dyn.loadRobotModel(self.model)
        self.kin_dyn.setFrameVelocityRepresentation(idyntree.MIXED_REPRESENTATION)
        self.world_base = self._place_base(arm)
        self.gravity = np.asarray(arm.chain.gravity, dtype=float)
        self.dof = np.array([self.model.getJoint(self.model.getJointIndex(name)).getDOFsOffset()
                             for name in arm.joint_names])
        if self.n != arm.dof:
            raise URDFStructureError(arm.source, "robot", arm.chain.robot_name,
                                     f"iDynTree's reduced model has {self.n} joints, armdyn's "
                                     f"chain {arm.dof}")

    def _place_base(self, arm) -> np.ndarray:
        """IDynTree's base link's pose in armdyn's world (the URDF's root link) frame.

        iDynTree loads the model below the chain's base (:func:`engine_urdf`), whose pose in
        the world is :func:`base_pose`.
        """
        model, base = self.model, arm.chain.base
        world_base = base_pose(arm)
        if model.isLinkNameUsed(base):
            self.kin_dyn.setFloatingBase(base)
            return world_base
        frame = model.getFrameIndex(base)
        link = model.getFrameLink(frame)
        self.kin_dyn.setFloatingBase(model.getLinkName(link))
        # link_H_base is the frame's pose in its link: the link in the base frame is its inverse.
        return world_base @ np.linalg.inv(
            model.getFrameTransform(frame).asHomogeneousTransform().toNumPy())

    def evaluate(self, q, dq, ddq) -> dict:
        """``{"M", "g", "C·dq", "tau"}`` at one state, the floating base at rest."""
        kin_dyn, model, dof = self.kin_dyn, self.model, self.dof
        s, v, a = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        s[dof], v[dof], a[dof] = q, dq, ddq
        kin_dyn.setRobotState(self.world_base, s, np.zeros(6), v, self.gravity)
        mass = idyntree.MatrixDynSize(6 + self.n, 6 + self.n)
        kin_dyn.getFreeFloatingMassMatrix(mass)
        M = mass.toNumPy()[6:, 6:][np.ix_(dof, dof)]
        gravity = idyntree.FreeFloatingGeneralizedTorques(model)
        kin_dyn.generalizedGravityForces(gravity)
        g = gravity.jointTorques().toNumPy()[dof]
        bias = idyntree.FreeFloatingGeneralizedTorques(model)
        kin_dyn.generalizedBiasForces(bias)
        torques = idyntree.FreeFloatingGeneralizedTorques(model)
        wrenches = idyntree.LinkWrenches(model)
        wrenches.zero()
        kin_dyn.inverseDynamics(np.zeros(6), a, wrenches, torques)
        return {"M": M, "g": g, "C·dq": bias.jointTorques().toNumPy()[dof] - g,
                "tau": torques.jointTorques().toNumPy()[dof]}
