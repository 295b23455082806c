"""Pinocchio's model of an arm's chain, evaluated in armdyn's coordinates.

The only module of armdyn that imports Pinocchio at module level. Pinocchio is built from the
same URDF bytes and reduced to the chosen chain (``buildReducedModel``: every actuated joint
off the chain locked at 0, as armdyn does). Coordinates are mapped by joint name, never by
position; a continuous joint's angle θ is (cos θ, sin θ) in Pinocchio's q.
"""

from __future__ import annotations

import math

import numpy as np
from lxml import etree

from armdyn.errors import MissingDependencyError, PinocchioMismatchError, URDFStructureError

try:
    import pinocchio as pin
except ImportError as exc:  # a core dependency: only a broken installation lacks it
    raise MissingDependencyError("armdyn's checks need Pinocchio: pip install pin") from exc

__all__ = ["PinocchioReference", "joint_id"]


def joint_id(model, name: str, source: str) -> int:
    """The index of a URDF joint in Pinocchio's model, by name, never the root joint 0.

    The root joint 0 is "universe", which getJointId also answers for a URDF joint of that
    name.

    Raises:
        URDFStructureError: the joint is not in the model (``source`` names the file).
    """
    for index in range(1, model.njoints):
        if model.names[index] == name:
            return index
    raise URDFStructureError(source, "joint", name, "is not in Pinocchio's model of the file",
                             "a URDF both armdyn and Pinocchio read the same way")


class PinocchioReference:
    """Pinocchio's model of the arm's chain, evaluated in armdyn's coordinates.

    Args:
        arm: the arm (its URDF bytes and chain).
        gravity: world gravity to set in Pinocchio's model (default: Pinocchio's own, which
            must equal the chain's).
        locked: ``{joint: q}`` positions of locked off-chain joints (default all 0).

    Raises:
        URDFStructureError: Pinocchio refuses the URDF, or lacks one of the chain's joints.
        PinocchioMismatchError: Pinocchio's gravity or number of coordinates differs.
    """

    def __init__(self, arm, gravity=None, locked: dict | None = None):
        self.pin = pin
        try:
            # lxml decodes whatever encoding the file declares; Pinocchio takes text.
            text = etree.tostring(etree.fromstring(arm.urdf_bytes), encoding="unicode")
            full = pin.buildModelFromXML(text)
        except Exception as exc:  # Pinocchio refuses what armdyn accepted: say so plainly
            raise URDFStructureError(arm.source, "robot", arm.chain.robot_name,
                                     f"Pinocchio could not build the model ({exc})",
                                     "a URDF both armdyn and Pinocchio accept") from exc
        lock = [joint_id(full, name, arm.source) for name in arm.chain.locked_joints]
        for name in arm.joint_names:
            joint_id(full, name, arm.source)
        reference = pin.neutral(full)
        for name, value in (locked or {}).items():
            locked_joint = full.joints[joint_id(full, name, arm.source)]
            start = locked_joint.idx_q
            if locked_joint.nq == 2:  # continuous: (cos q, sin q)
                reference[start:start + 2] = (math.cos(value), math.sin(value))
            else:
                reference[start] = value
        self.model = pin.buildReducedModel(full, lock, reference) if lock else full
        if gravity is not None:
            self.model.gravity.linear = np.asarray(gravity, dtype=float)
        self.data = self.model.createData()
        own = np.asarray(self.model.gravity.linear)
        if gravity is None and not np.array_equal(own, arm.chain.gravity):
            raise PinocchioMismatchError(f"Pinocchio's gravity {own} differs from armdyn's "
                                         f"{arm.chain.gravity}")
        self.q_index, self.v_index, self.continuous = [], [], []
        for joint in arm.chain.joints:
            model_joint = self.model.joints[joint_id(self.model, joint.name, arm.source)]
            self.q_index.append(model_joint.idx_q)
            self.v_index.append(model_joint.idx_v)
            self.continuous.append(model_joint.nq == 2)
        self.v_index = np.array(self.v_index)
        if self.model.nv != arm.dof:
            raise PinocchioMismatchError(f"{arm.source}: the reduced Pinocchio model has nv = "
                                         f"{self.model.nv}, armdyn's chain {arm.dof} joints")

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's q of armdyn's coordinates (continuous joints as cos, sin)."""
        out = pin.neutral(self.model)
        for i, angle in enumerate(q):
            start = self.q_index[i]
            if self.continuous[i]:
                out[start:start + 2] = (math.cos(angle), math.sin(angle))
            else:
                out[start] = angle
        return out

    def tangent(self, v: np.ndarray) -> np.ndarray:
        """Pinocchio's velocity (or acceleration, torque) vector of armdyn's."""
        out = np.zeros(self.model.nv)
        out[self.v_index] = v
        return out

    def evaluate(self, q, dq, ddq, tau) -> dict:
        """Reference values of every quantity at one state (armdyn's coordinate order).

        Returns:
            ``{"M", "C", "C·dq", "g", "tau", "ddq"}``: crba (upper triangle symmetrised),
            computeCoriolisMatrix, rnea(q, dq, 0) - g, computeGeneralizedGravity,
            rnea(q, dq, ddq), aba(q, dq, tau).
        """
        model, data = self.model, self.data
        qp, vp = self.configuration(q), self.tangent(dq)
        index = np.ix_(self.v_index, self.v_index)
        upper = np.triu(pin.crba(model, data, qp))
        M = (upper + np.triu(upper, 1).T)[index]
        C = pin.computeCoriolisMatrix(model, data, qp, vp)[index].copy()
        g = pin.computeGeneralizedGravity(model, data, qp)[self.v_index].copy()
        bias = pin.rnea(model, data, qp, vp, np.zeros(model.nv))[self.v_index] - g
        tau_ref = pin.rnea(model, data, qp, vp, self.tangent(ddq))[self.v_index].copy()
        ddq_ref = pin.aba(model, data, qp, vp, self.tangent(tau))[self.v_index].copy()
        return {"M": M, "C": C, "C·dq": bias, "g": g, "tau": tau_ref, "ddq": ddq_ref}

    def derivatives(self, q, dq, ddq, tau) -> dict:
        """Pinocchio's analytical derivatives at one state, in armdyn's coordinates.

        Pinocchio differentiates in its tangent space, which for a continuous joint is the
        angle, as armdyn does.

        Returns:
            ``{"tau_derivatives": (∂τ/∂q, ∂τ/∂dq, M), "ddq_derivatives": (∂ddq/∂q, ∂ddq/∂dq,
            M⁻¹), "g_derivative": ∂g/∂q, "Minv": M⁻¹}``: computeRNEADerivatives(q, dq, ddq),
            computeABADerivatives(q, dq, tau) and computeGeneralizedGravityDerivatives(q)
            (M and M⁻¹ from their upper triangles, symmetrised).
        """
        model, data = self.model, self.data
        qp, vp = self.configuration(q), self.tangent(dq)
        index = np.ix_(self.v_index, self.v_index)

        def symmetric(upper):
            upper = np.triu(upper)
            return (upper + np.triu(upper, 1).T)[index]

        # Each result is a view of ``data``, which the next call overwrites: copied at once.
        rnea = [x.copy() for x in pin.computeRNEADerivatives(model, data, qp, vp,
                                                              self.tangent(ddq))]
        aba = [x.copy() for x in pin.computeABADerivatives(model, data, qp, vp,
                                                            self.tangent(tau))]
        gravity = pin.computeGeneralizedGravityDerivatives(model, data, qp).copy()
        Minv = symmetric(aba[2])
        return {"tau_derivatives": (rnea[0][index], rnea[1][index], symmetric(rnea[2])),
                "ddq_derivatives": (aba[0][index], aba[1][index], Minv),
                "g_derivative": gravity[index], "Minv": Minv}
