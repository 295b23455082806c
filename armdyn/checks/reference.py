"""Pinocchio's model of an arm's chain, evaluated in armdyn's coordinates.

The only module of armdyn that imports Pinocchio at module level. Pinocchio is built from the
same URDF bytes and reduced to the chosen chain (``buildReducedModel``: every actuated joint
off the chain locked at 0, as armdyn does). Coordinates are mapped by joint name, never by
position; a continuous joint's angle θ is (cos θ, sin θ) in Pinocchio's q.
"""

from __future__ import annotations

import math

import numpy as np

from armdyn.errors import (
    InputError,
    MissingDependencyError,
    PinocchioMismatchError,
    URDFStructureError,
)
from armdyn.urdf.text import urdf_text

try:
    import pinocchio as pin
except ImportError as exc:  # a core dependency: only a broken installation lacks it
    raise MissingDependencyError("armdyn's checks need Pinocchio: pip install pin") from exc

__all__ = ["PinocchioReference", "frame_id", "frames_at", "joint_id", "root_frame_reference"]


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

    Built from the arm's URDF bytes and reduced to its chain (``buildReducedModel``: every
    actuated joint off the chain, gripper fingers say, locked at 0, as armdyn does). The
    methods take and return armdyn's coordinates, one state at a time: q, dq, ddq, tau as
    1-D arrays in ``arm.joint_names`` order (rad or m), mapped to Pinocchio's by joint name,
    never by position. :meth:`to_q` and :meth:`to_v` do the mapping for calls of Pinocchio's
    own functions on :attr:`model` and :attr:`data`: a continuous joint's angle θ is
    (cos θ, sin θ) in Pinocchio's q, so padding q with zeros would be wrong.

    The whole arm is translated so that its first moving joint sits at the world's origin
    (its placement keeps its rotation). The dynamics of a fixed-base arm under uniform gravity
    do not change with that translation, and Pinocchio's ``computeCoriolisMatrix``, which works
    with world-frame placements, would otherwise lose precision on an arm far from its URDF's
    root (about 1e-11 relative at 10 km, 1e-6 at 1000 km).

    Args:
        arm: the arm (its URDF bytes and chain).
        gravity: world gravity to set in Pinocchio's model (default: Pinocchio's own, which
            must equal the chain's).
        locked: ``{joint: q}`` positions of locked off-chain joints (default all 0).
        joint_terms: armature, viscous and Coulomb friction
            (:class:`~armdyn.urdf.joint_terms.JointTerms`; None: rigid bodies only). The
            armature is Pinocchio's own ``model.armature`` (in crba, rnea, aba and their
            derivatives); friction, which Pinocchio's algorithms leave out, is added to τ as
            fv dq + fc sign(dq) (sign(0) = 0) and taken from it before ``aba``, and
            ∂τ/∂dq, ∂ddq/∂dq get diag(fv) and −M⁻¹ diag(fv).

    Attributes:
        model, data: Pinocchio's reduced model and its data.
        pin: the ``pinocchio`` module.
        v_index: Pinocchio's velocity index of each of armdyn's coordinates.

    Raises:
        URDFStructureError: Pinocchio refuses the URDF, or lacks one of the chain's joints.
        PinocchioMismatchError: Pinocchio's gravity or number of coordinates differs.
    """

    def __init__(self, arm, gravity=None, locked: dict | None = None, joint_terms=None):
        self.pin = pin
        self.mimic = arm.chain.mimic
        if self.mimic and joint_terms is not None:
            raise InputError("validate: joint terms with mimic joints are not compared with "
                             "Pinocchio; load the arm with mimic=False for them")
        self.model = _chain_model(arm, gravity, locked, mimic=self.mimic)
        if self.mimic:  # mimic=True (JointModelMimic): module docstring
            self._independent = PinocchioReference(_Independent(arm), gravity, locked)
            kq, kv = arm.chain.nq - arm.dof, arm.chain.nv - arm.dof
            joints_G, joints_b = arm.chain.mimic_map()
            self._G = np.zeros((kv + len(joints_b), arm.chain.nv))
            self._G[:kv, :kv] = np.eye(kv)
            self._G[kv:, kv:] = joints_G
            self._b, self._joints_G, self._kq = joints_b, joints_G, kq
        # A floating base: Pinocchio's root joint is joint 1, its q and v first, as armdyn's.
        self.floating = arm.chain.floating
        base_q, base_v = arm.chain.nq - arm.dof, arm.chain.nv - arm.dof
        self.q_index: list[int] = list(range(base_q))
        v_index = list(range(base_v))
        self.continuous: list[bool] = [False] * base_q
        for name in arm.joint_names:  # the coordinates: mimic joints have none
            model_joint = self.model.joints[joint_id(self.model, name, arm.source)]
            self.q_index.append(model_joint.idx_q)
            v_index.append(model_joint.idx_v)
            self.continuous.append(model_joint.nq == 2)
        self.v_index = np.array(v_index)
        self._square = np.ix_(self.v_index, self.v_index)
        n = arm.chain.nv
        terms = joint_terms
        if terms is not None and terms.armature is not None:
            self.model.armature[self.v_index] = terms.armature
        self.data = self.model.createData()
        self._viscous = np.array(getattr(terms, "viscous", None) or np.zeros(n), dtype=float)
        self._coulomb = np.array(getattr(terms, "coulomb", None) or np.zeros(n), dtype=float)

    def to_q(self, q) -> np.ndarray:
        """Pinocchio's configuration of armdyn's q (continuous joints as cos θ, sin θ)."""
        out = pin.neutral(self.model)
        for i, angle in enumerate(np.asarray(q, dtype=float)):
            start = self.q_index[i]
            if self.continuous[i]:
                out[start:start + 2] = (math.cos(angle), math.sin(angle))
            else:
                out[start] = angle
        return out

    def to_v(self, v) -> np.ndarray:
        """Pinocchio's velocity (or acceleration, torque) vector of armdyn's dq (ddq, tau)."""
        out = np.zeros(self.model.nv)
        out[self.v_index] = v
        return out

    def M(self, q) -> np.ndarray:
        """Mass matrix: ``crba`` (its upper triangle, symmetrised).

        With mimic joints, column i is ``rnea(q, 0, e_i) − rnea(q, 0, 0)`` of the mimic model
        (Pinocchio's own identity): Pinocchio 4.1's ``crba`` of a mimic model adds to what
        ``data.M`` held (a second call on the same data differs by 5e-2 on a random tree),
        and even on fresh data misses terms on some trees (by 0.16 on one, against its own
        ``rnea``, which agrees with armdyn's τ to rounding).
        """
        if self.mimic:
            qp, zero = self.to_q(q), np.zeros(self.model.nv)
            rest = pin.rnea(self.model, self.data, qp, zero, zero).copy()
            columns = [pin.rnea(self.model, self.data, qp, zero, unit) - rest
                       for unit in np.eye(self.model.nv)]
            return np.array(columns).T[self._square]
        upper = np.triu(pin.crba(self.model, self.data, self.to_q(q)))
        return (upper + np.triu(upper, 1).T)[self._square]

    def C(self, q, dq) -> np.ndarray:
        """Christoffel Coriolis matrix: ``computeCoriolisMatrix``.

        With mimic joints, Gᵀ C G of the independent joints' model at (G q + b, G dq): Pinocchio
        4.1's ``computeCoriolisMatrix`` of a mimic model is not the Christoffel matrix (its
        C dq differs from ``nonLinearEffects`` − g, by 1e-2 on Panda's fingers).
        """
        if self.mimic:
            q = np.asarray(q, dtype=float)
            full_q = np.concatenate([q[:self._kq], self._joints_G @ q[self._kq:] + self._b])
            full = self._independent.C(full_q, self._G @ np.asarray(dq, dtype=float))
            return self._G.T @ full @ self._G
        return pin.computeCoriolisMatrix(self.model, self.data, self.to_q(q),
                                         self.to_v(dq))[self._square]

    def g(self, q) -> np.ndarray:
        """Generalised gravity: ``computeGeneralizedGravity``."""
        return pin.computeGeneralizedGravity(self.model, self.data, self.to_q(q))[self.v_index]

    def friction(self, dq) -> np.ndarray:
        """The friction torque fv dq + fc sign(dq) of the joint terms (0 without friction)."""
        dq = np.asarray(dq, dtype=float)
        return self._viscous * dq + self._coulomb * np.sign(dq)

    def tau(self, q, dq, ddq) -> np.ndarray:
        """Inverse dynamics: ``rnea`` (+ friction)."""
        return pin.rnea(self.model, self.data, self.to_q(q), self.to_v(dq),
                        self.to_v(ddq))[self.v_index] + self.friction(dq)

    def ddq(self, q, dq, tau) -> np.ndarray:
        """Forward dynamics: ``aba`` (of τ − friction).

        With mimic joints, which Pinocchio 4.1's ``aba`` refuses: M⁻¹ (τ − nle), M of
        :meth:`M` and ``nonLinearEffects`` of the mimic model.
        """
        if self.mimic:
            bias = pin.nonLinearEffects(self.model, self.data, self.to_q(q),
                                        self.to_v(dq))[self.v_index]
            return np.linalg.solve(self.M(q), np.asarray(tau, dtype=float) - bias)
        return pin.aba(self.model, self.data, self.to_q(q), self.to_v(dq),
                       self.to_v(np.asarray(tau, dtype=float) - self.friction(dq)))[self.v_index]

    def evaluate(self, q, dq, ddq, tau=None) -> dict:
        """Reference values of every quantity at one state (armdyn's coordinate order).

        Args:
            q, dq, ddq: the state.
            tau: the torque of forward dynamics (default: :meth:`tau` of this state, so
                that ``ddq`` comes back).

        Returns:
            ``{"M", "C", "C·dq", "g", "tau", "ddq"}``: crba (upper triangle symmetrised),
            computeCoriolisMatrix, rnea(q, dq, 0) - g, computeGeneralizedGravity,
            rnea(q, dq, ddq), aba(q, dq, tau).
        """
        g = self.g(q)
        torque = self.tau(q, dq, ddq)
        bias = self.tau(q, dq, np.zeros(len(dq))) - self.friction(dq)
        return {"M": self.M(q), "C": self.C(q, dq), "C·dq": bias - g,
                "g": g, "tau": torque, "ddq": self.ddq(q, dq, torque if tau is None else tau)}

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
        qp, vp = self.to_q(q), self.to_v(dq)
        index = self._square

        def symmetric(upper):
            upper = np.triu(upper)
            return (upper + np.triu(upper, 1).T)[index]

        # Each result is a view of ``data``, which the next call overwrites: copied at once.
        rnea = [x.copy() for x in pin.computeRNEADerivatives(model, data, qp, vp,
                                                              self.to_v(ddq))]
        rigid_tau = np.asarray(tau, dtype=float) - self.friction(dq)
        aba = [x.copy() for x in pin.computeABADerivatives(model, data, qp, vp,
                                                            self.to_v(rigid_tau))]
        gravity = pin.computeGeneralizedGravityDerivatives(model, data, qp).copy()
        Minv = symmetric(aba[2])
        # Friction: d(fv dq + fc sign dq)/d dq = diag(fv) (sign's derivative is 0 off dq = 0).
        tau_dq = rnea[1][index] + np.diag(self._viscous)
        ddq_dq = aba[1][index] - Minv * self._viscous
        return {"tau_derivatives": (rnea[0][index], tau_dq, symmetric(rnea[2])),
                "ddq_derivatives": (aba[0][index], ddq_dq, Minv),
                "g_derivative": gravity[index], "Minv": Minv}


def frame_id(model, name: str) -> int:
    """The index of a URDF link's BODY frame in Pinocchio's model.

    A joint's frame may share the link's name; :func:`_unique_frame_names` then renamed the
    link's frame ``<name>#BODY``.

    Raises:
        KeyError: no BODY frame of that link.
    """
    for index, frame in enumerate(model.frames):
        if frame.type == pin.FrameType.BODY and frame.name in (name, f"{name}#BODY"):
            return index
    raise KeyError(name)


def frames_at(ref: PinocchioReference, q, dq, ddq) -> np.ndarray:
    """Pinocchio's ``ref.data`` with every frame quantity at one state of armdyn's.

    Placements, velocities and accelerations (``forwardKinematics`` with q, v, a and
    ``updateFramePlacements``), the joint Jacobians and their time variation: what
    ``getFrameJacobian``, ``getFrameVelocity``, ``getFrameAcceleration``,
    ``getFrameClassicalAcceleration`` and ``getFrameJacobianTimeVariation`` read. Shared by
    the frame tests and ``benchmarks/frames_timing.py``.

    Returns:
        Pinocchio's configuration of ``q`` (for ``centerOfMass`` and the like).
    """
    model, data = ref.model, ref.data
    qp, vp = ref.to_q(q), ref.to_v(dq)
    pin.forwardKinematics(model, data, qp, vp, ref.to_v(ddq))
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, qp)
    pin.computeJointJacobiansTimeVariation(model, data, qp, vp)
    return qp


def root_frame_reference(arm) -> PinocchioReference:
    """Pinocchio's chain with its first joint back at its place in the root frame.

    :class:`PinocchioReference` measures from the first joint's origin, as armdyn's model does
    (the dynamics do not depend on it); frame placements and world-frame Jacobians do, so
    comparing those needs the model of this function.
    """
    from armdyn.symbolic.frames import first_origin  # imports SymEngine (~65 ms)

    ref = PinocchioReference(arm)
    model = ref.model
    first = joint_id(model, arm.joint_names[0], arm.source)
    if model.parents[first] == 0:  # every joint on the world back by the same shift
        shift = first_origin(arm.chain) - np.array(model.jointPlacements[first].translation)
        for index in range(1, model.njoints):
            if model.parents[index] == 0:
                placement = model.jointPlacements[index]
                model.jointPlacements[index] = pin.SE3(placement.rotation,
                                                       placement.translation + shift)
    ref.data = model.createData()
    return ref


def _unique_frame_names(model) -> None:
    """Give the frames that share a name (a link named like a joint) names of their own.

    ``buildReducedModel`` looks frames up by name alone and refuses a name that several
    frames have ("Several frames match the filter"): ANYmal and Unitree name links after
    their joints. A joint's frame keeps its name (joints are mapped by name, through
    ``model.names``); each other frame of a shared name gets ``<name>#<type>`` (``LF_HAA#BODY``),
    and a number after that if still taken. Only frame names change, never the dynamics.
    """
    counts: dict[str, int] = {}
    for frame in model.frames:
        counts[frame.name] = counts.get(frame.name, 0) + 1
    taken = set(counts)
    for index in range(len(model.frames)):
        frame = model.frames[index]
        if counts[frame.name] < 2 or frame.type == pin.FrameType.JOINT:
            continue
        name = f"{frame.name}#{frame.type.name}"
        number = 1
        while name in taken:
            number += 1
            name = f"{frame.name}#{frame.type.name}{number}"
        taken.add(name)
        model.frames[index].name = name


class _Independent:
    """An arm as loaded with ``mimic=False``: the same URDF, every joint a coordinate."""

    def __init__(self, arm) -> None:
        self.chain = arm.chain.independent()
        self.urdf_bytes, self.source, self.urdf_document = (arm.urdf_bytes, arm.source,
                                                            arm.urdf_document)
        self.joint_names, self.dof = self.chain.joint_names, self.chain.dof


def _chain_model(arm, gravity=None, locked: dict | None = None, mimic: bool = False):
    """Pinocchio's model of the arm's chain, its first moving joint moved to the origin.

    Args:
        arm: the arm.
        mimic: Pinocchio's ``mimic=True`` (``JointModelMimic`` for each ``<mimic>``).
        gravity: world gravity to set (default: Pinocchio's own, which must equal the chain's).
        locked: ``{joint: q}`` positions of locked off-chain joints (default all 0).

    Raises:
        URDFStructureError, PinocchioMismatchError: as :class:`PinocchioReference`.
    """
    try:
        text = urdf_text(arm.urdf_bytes, arm.source, arm.urdf_document)
        root = {"free-flyer": pin.JointModelFreeFlyer, "planar": pin.JointModelPlanar}.get(
            arm.chain.root_joint)
        full = (pin.buildModelFromXML(text, root(), mimic=mimic) if root
                else pin.buildModelFromXML(text, mimic=mimic))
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
    if lock:
        _unique_frame_names(full)
        model = pin.buildReducedModel(full, lock, reference)
    else:
        model = full
    if gravity is not None:
        model.gravity.linear = np.asarray(gravity, dtype=float)
    own = np.asarray(model.gravity.linear)
    if gravity is None and not np.array_equal(own, arm.chain.gravity):
        raise PinocchioMismatchError(f"Pinocchio's gravity {own} differs from armdyn's "
                                     f"{arm.chain.gravity}")
    if model.nv != arm.chain.nv:
        raise PinocchioMismatchError(f"{arm.source}: the reduced Pinocchio model has nv = "
                                     f"{model.nv}, armdyn's chain nv = {arm.chain.nv}")
    first = joint_id(model, arm.joint_names[0], arm.source) if arm.dof else 0
    if first and model.parents[first] == 0:  # the chain hangs from the world: translate it
        shift = np.array(model.jointPlacements[first].translation)
        for index in range(1, model.njoints):  # a tree's other joints on the world with it
            if model.parents[index] == 0:
                placement = model.jointPlacements[index]
                model.jointPlacements[index] = pin.SE3(placement.rotation,
                                                       placement.translation - shift)
    return model
