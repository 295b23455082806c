"""Mimic joints (``load_urdf(..., mimic=True)``) on top of the model of the same robot's joints.

A mimic joint's position is ``multiplier · q_leader + offset``: it has no coordinate of its own.
With G and b of :meth:`~armdyn.chain.Chain.mimic_map` (every joint's position is G q + b, its
velocity G v, its acceleration G a), the robot is its independent-joint model
(:meth:`~armdyn.chain.Chain.independent`: every joint a coordinate) restricted to those
motions, and by virtual work (forces map back by Gᵀ):

* M(q) = Gᵀ M_J(G q + b) G, g(q) = Gᵀ g_J, τ(q, v, a) = Gᵀ τ_J(G q + b, G v, G a);
* C(q, v) = Gᵀ C_J(G q + b, G v) G: G is constant, so this is the Christoffel matrix of the
  reduced M itself (Γ_ijk = Σ G_ai G_bj G_ck Γ^J_abc), Ṁ = C + Cᵀ;
* ddq = M⁻¹ (τ − Gᵀ nle_J), M of the reduced coordinates (positive definite when the
  independent-joint model's is, since G has full column rank);
* every Jacobian J_J G: the leader's column gains ``multiplier ×`` the mimic joint's column.

This is Pinocchio's ``buildModelFromUrdf(..., mimic=True)`` (``JointModelMimic``): its rnea,
nonLinearEffects and frame Jacobians agree with it to rounding (its crba does not always:
:meth:`armdyn.checks.reference.PinocchioReference.M`). Pinocchio 4.1's aba, its
derivatives and ``computeMinverse`` refuse a mimic model, so the derivatives are not offered
here (nothing to check them against), nor external wrenches, task-space inertia and static
torques (not written for mimic joints yet); and its ``computeCoriolisMatrix`` of a mimic model is
not the Christoffel matrix (C v differs from nle − g, by 1e-2 on Panda's fingers), so armdyn's
C is checked against Gᵀ C G of Pinocchio's independent-joint model instead
(:mod:`armdyn.checks.reference`).

A floating base keeps its entries of q and v in front, mapped as they are.
"""

from __future__ import annotations

import numpy as np

from armdyn.chain import ROOT_JOINTS, Chain
from armdyn.compiled.mapped_model import MappedModel, state_array
from armdyn.errors import InputError, SingularMassMatrixError

__all__ = ["MimicDynamics"]

# What Pinocchio 4.1 cannot compute for a mimic model: not offered (nothing to check against).
_NOT_OFFERED = ("tau_derivatives", "ddq_derivatives", "g_derivative", "Minv", "regressor",
                "energy_kernels", "regressor_kernels", "to_jax", "to_torch", "to_casadi",
                "straight_line", "symbolic", "static_torque", "task_inertia")


class _Refused(AttributeError):
    """A model function not offered with mimic joints (an AttributeError: ``hasattr`` is False)."""


class MimicDynamics(MappedModel):
    """M, C, g, τ and forward dynamics of a robot with mimic joints, in its coordinates.

    q, v, a, τ have an entry per coordinate (``joint_names``: the joints that mimic none, in
    chain order, after a floating base's entries); every function takes one state or a batch
    (a leading axis of N states), as :class:`armdyn.Dynamics`.

    Attributes:
        chain: the chain with mimic joints; model: the compiled model of its independent joints
            (:meth:`~armdyn.chain.Chain.independent`), fixed-base or floating.
        joint_names, dof: the coordinates; nq, nv: the lengths of q and v.
        G: shape (nv of the model, nv): the model's velocities of ours; b: shape (nq of the
            model,): the offsets of its positions (the mimic joints').
    """

    def __init__(self, chain: Chain, model) -> None:
        super().__init__(chain, model)
        kq, kv = ROOT_JOINTS[chain.root_joint]
        self._kq, self._kv = kq, kv
        joints_G, joints_b = chain.mimic_map()
        self._joints_G = joints_G
        self.G = np.zeros((kv + len(chain.joints), self.nv))
        self.G[:kv, :kv] = np.eye(kv)
        self.G[kv:, kv:] = joints_G
        self.b = np.concatenate([np.zeros(kq), joints_b])
        self.coordinates = [*getattr(model, "coordinates", [])[:kv], *self.joint_names]

    def __repr__(self) -> str:
        mimic = len(self.chain.joints) - self.dof
        return (f"MimicDynamics({self.chain.robot_name!r}, {self.dof} coordinates, {mimic} "
                f"mimic joints, nq={self.nq}, nv={self.nv}, backend={self.backend!r})")

    def __getattr__(self, name: str):
        if name in _NOT_OFFERED:
            raise _Refused(f"{name}: not offered with mimic joints (Pinocchio 4.1 has none of "
                           "a mimic model to check it against); load the robot with "
                           "mimic=False (every joint independent) for it")
        raise AttributeError(name)

    # -- inputs ------------------------------------------------------------------------------

    def _array(self, value, name: str, size: int) -> np.ndarray:
        return state_array(value, name, size, self._length_message)

    def _length_message(self, name: str, shape: tuple, size: int) -> str:
        joints = len(self.chain.joints)
        hint = ""
        if shape and shape[-1] == joints + (self.nq - self.dof if name == "q" else
                                            self.nv - self.dof):
            hint = (f"; this has an entry for every joint, but the {joints - self.dof} mimic "
                    "joints have none (they follow their leaders)")
        return (f"{name} has shape {shape}; expected ({size},) or (N, {size}): one entry per "
                f"coordinate {self.coordinates[:4]}{'…' if size > 4 else ''}{hint}")

    def _position(self, q) -> np.ndarray:
        """The model's q of ours (a floating base's entries as they are)."""
        q = self._array(q, "q", self.nq)
        kq = self._kq
        joints = q[..., kq:] @ self._joints_G.T + self.b[kq:]
        return np.concatenate([q[..., :kq], joints], axis=-1)

    def _velocity(self, v, name: str) -> np.ndarray:
        return self._array(v, name, self.nv) @ self.G.T

    @staticmethod
    def _out(result: np.ndarray, out):
        if out is None:
            return result
        out[...] = result
        return out

    # -- dynamics ----------------------------------------------------------------------------

    def M(self, q, out=None):
        """Mass matrix Gᵀ M G, shape (nv, nv) or (N, nv, nv)."""
        return self._out(self.G.T @ self.model.M(self._position(q)) @ self.G, out)

    def C(self, q, v, out=None):
        """Christoffel Coriolis matrix, Gᵀ C_J(G q + b, G v) G, shape (nv, nv) or (N, nv, nv)."""
        full = self.model.C(self._position(q), self._velocity(v, "dq"))
        return self._out(self.G.T @ full @ self.G, out)

    def g(self, q, out=None):
        """Generalised gravity Gᵀ g, shape (nv,) or (N, nv)."""
        return self._out(self.model.g(self._position(q)) @ self.G, out)

    def nle(self, q, v, out=None):
        """Coriolis, centrifugal and gravity torques Gᵀ (C v + g) = τ(q, v, 0)."""
        return self.tau(q, v, np.zeros(self.nv), out)

    @staticmethod
    def _refuse_wrenches(wrenches) -> None:
        if wrenches is not None:
            raise InputError("wrenches=: external wrenches are not modelled with mimic joints "
                             "yet; load the robot with mimic=False for them")

    def tau(self, q, v, ddq, out=None, *, wrenches=None, wrench_reference="local"):
        """Inverse dynamics Gᵀ τ(G q + b, G v, G a), shape (nv,) or (N, nv)."""
        self._refuse_wrenches(wrenches)
        full = self.model.tau(self._position(q), self._velocity(v, "dq"),
                              self._velocity(ddq, "ddq"))
        return self._out(full @ self.G, out)

    def ddq(self, q, v, tau, out=None, *, wrenches=None, wrench_reference="local"):
        """Forward dynamics M⁻¹ (τ − nle) in the coordinates, shape (nv,) or (N, nv).

        Raises:
            SingularMassMatrixError: M is singular at a state.
            InputError: ``wrenches`` given (not modelled with mimic joints yet).
        """
        self._refuse_wrenches(wrenches)
        tau = self._array(tau, "tau", self.nv)
        M = self.M(q)
        rhs = tau - self.nle(q, v)
        if M.ndim == 3 and rhs.ndim == 1:  # a batch of q with one tau: every state gets it
            rhs = np.broadcast_to(rhs, M.shape[:2])
        try:
            result = np.linalg.solve(M, rhs[..., None])[..., 0]
        except np.linalg.LinAlgError as exc:
            raise SingularMassMatrixError(f"the mass matrix of the coordinates is singular "
                                          f"({exc}); forward dynamics is undefined") from None
        return self._out(result, out)

    # -- frames (a fixed base: the independent joints' frame functions at G q + b) -----------

    def _frames_model(self):
        if self._kq:
            raise InputError("frames: not modelled for a floating base with mimic joints yet "
                             f"(root_joint='{self.chain.root_joint}'); load the robot with "
                             "root_joint='fixed' (the default) or mimic=False for them")
        return self.model

    @property
    def frames(self) -> list[str]:
        """Every link of the URDF, in the file's order."""
        return self._frames_model().frames

    def placement(self, q, frame, out=None):
        """The frame's placement (4 × 4) at q (:func:`armdyn.compiled.frames.placement`)."""
        return self._frames_model().placement(self._position(q), frame, out)

    def jacobian(self, q, frame, reference="local_world_aligned", out=None):
        """The frame's Jacobian J G, shape (6, nv): a leader's column gains its mimics'."""
        full = self._frames_model().jacobian(self._position(q), frame, reference)
        return self._out(full @ self.G, out)

    def velocity(self, q, dq, frame, reference="local_world_aligned", out=None):
        """The frame's spatial velocity J G dq."""
        return self._frames_model().velocity(self._position(q), self._velocity(dq, "dq"),
                                             frame, reference, out)

    def acceleration(self, q, dq, ddq, frame, reference="local_world_aligned", classical=True,
                     out=None):
        """The frame's acceleration at (G q + b, G dq, G ddq): G is constant, no extra term."""
        return self._frames_model().acceleration(
            self._position(q), self._velocity(dq, "dq"), self._velocity(ddq, "ddq"), frame,
            reference, classical, out)

    def jacobian_dot(self, q, dq, frame, reference="local_world_aligned", out=None):
        """J̇ G of the frame, shape (6, nv)."""
        full = self._frames_model().jacobian_dot(self._position(q), self._velocity(dq, "dq"),
                                                 frame, reference)
        return self._out(full @ self.G, out)

    def com(self, q, out=None):
        """The centre of mass of the moving bodies in the world frame, m."""
        return self._frames_model().com(self._position(q), out)

    def com_jacobian(self, q, out=None):
        """The Jacobian of the centre of mass, shape (3, nv)."""
        return self._out(self._frames_model().com_jacobian(self._position(q)) @ self.G, out)
