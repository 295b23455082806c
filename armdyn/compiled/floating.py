"""A floating base (Pinocchio's free flyer) on top of a fixed-base model of the same robot.

With a free-flyer root joint, q = [x, y, z, qx, qy, qz, qw, joints…] (nq = n + 7) and
v = [v, ω, dq] (nv = n + 6): the linear and angular velocity of the base in the base frame
(Pinocchio's ``JointModelFreeFlyer``). Everything is expressed in the base frame, where the
base pose drops out of the dynamics but for gravity (rotated into the base frame, g_B = Rᵀ g).

The model is derived on the *virtual chain* (:func:`virtual_chain`): the robot on six joints
at the base, prismatic along x, y, z then revolute about x, y, z (five massless bodies, the
base's mass on the sixth), with no gravity. At the virtual joints' zero position their rates
are exactly the free flyer's v (the frames coincide), so

* M(q) is the virtual chain's M at (0, joints): the kinetic energy is the same quadratic form;
* the base's spatial acceleration is the virtual chain's ddq plus the velocity product
  c(v) = Σ_j v_λ(j) × S_j dq_j of its joints, c = [v × ω, (ω_y ω_z, −ω_x ω_z, ω_x ω_y)]
  (Pinocchio's free flyer has none), and gravity is an upward acceleration −g_B of the base:
  τ(q, v, a) = τ_virtual(0, v, a − c(v) − [g_B; 0]), and forward dynamics the other way round;
* C(q, v) = C_virtual + M[:, :6] Δ(v): the Christoffel-consistent C (Pinocchio's
  ``computeCoriolisMatrix``, whose free-flyer Jacobian moves as v_B × J_B) differs from the
  virtual chain's only in the base columns' time derivative, Δ(v) v = −c(v).

The virtual chain is an ordinary fixed-base chain, so every stage (C extension, cache,
derivatives) serves it unchanged; this module's model object maps the states and results
(the state maps and Lie-group operations are in :mod:`armdyn.compiled.floating_state`, the
derivatives in :mod:`armdyn.compiled.floating_derivatives`).
"""

from __future__ import annotations

import contextlib

import numpy as np

from armdyn.chain import PLANAR_BASE, Chain, refuse_floating
from armdyn.compiled.floating_derivatives import FloatingDerivatives
from armdyn.compiled.floating_frames import FloatingFrames
from armdyn.compiled.floating_regressors import FloatingRegressor
from armdyn.compiled.floating_state import (
    BASE_Q,
    BASE_V,
    PLANAR_BASE_V,
    QUATERNION_TOL,
    coriolis_correction,
    difference_base,
    free_flyer_configuration,
    free_flyer_shift,
    integrate_base,
    one_free_flyer_state,
    one_planar_state,
    one_state,
    planar_configuration,
    planar_coriolis_correction,
    planar_difference_base,
    planar_integrate_base,
    planar_velocity_product,
    planar_velocity_product_jacobian,
    skew,
    velocity_product,
    velocity_product_jacobian,
    virtual_chain,
)
from armdyn.compiled.frame_floating import floating_with_wrenches
from armdyn.compiled.mapped_model import MappedModel, state_array
from armdyn.errors import InputError

__all__ = ["BASE_Q", "BASE_V", "QUATERNION_TOL", "FloatingDynamics", "FloatingInputs",
           "PlanarDynamics", "floating_dynamics", "virtual_chain"]

# The Δ(v) of the free flyer's C (a module name, so that a test can leave it out).
_coriolis_correction = coriolis_correction


# A fixed-base model's functions a floating one does not have (yet).
_NOT_OFFERED = ("to_jax", "to_torch", "to_casadi", "straight_line", "symbolic",
                "kinetic_energy_regressor", "potential_energy_regressor")


class _Refused(AttributeError):
    """A function not modelled for a floating base (an AttributeError: ``hasattr`` is False)."""


class FloatingInputs:
    """The input checks of a floating base's functions: lengths nq vs nv, batches, ``out``."""

    dof: int
    nq: int
    nv: int

    def _array(self, value, name: str, size: int) -> np.ndarray:
        return state_array(value, name, size, self._length_message)

    def _length_message(self, name: str, shape: tuple, size: int) -> str:
        n, joints = self.dof, "…" if self.dof else ""
        got = shape[-1] if shape else None
        if name == "q":
            why = (f"q is [x, y, z, qx, qy, qz, qw, {joints}] (nq = n + 7 = {self.nq} for "
                   f"{n} joints)")
            if got == self.nv:
                why = f"q has 7 entries more than v: {why}; this looks like a v"
        else:
            why = (f"{name} is [vx, vy, vz, wx, wy, wz, {joints}] (nv = n + 6 = {self.nv} for "
                   f"{n} joints: the base's linear and angular velocity in its own frame)")
            if got == self.nq:
                why = f"{name} has one entry fewer than q: {why}; this looks like a q"
        return f"{name} has shape {shape}; expected ({size},) or (N, {size}): {why}"

    def _states(self, named: list[tuple[str, object]]) -> tuple[list[np.ndarray], tuple]:
        """The inputs as 2-D arrays (N, size) broadcast to one batch, and the batch shape."""
        arrays = [self._array(value, name, self.nq if name == "q" else self.nv)
                  for name, value in named]
        try:
            batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
        except ValueError:
            shapes = ", ".join(f"{name} {a.shape}" for (name, _), a in zip(named, arrays))
            raise InputError(f"the inputs' batch shapes differ ({shapes}); give them the same "
                             "number of states, or one state for all") from None
        flat = [np.ascontiguousarray(np.broadcast_to(a, batch + a.shape[-1:])
                                     ).reshape(-1, a.shape[-1]) for a in arrays]
        for (name, _), array in zip(named, flat):
            finite = np.isfinite(array)
            if not finite.all():  # (the entry is looked for only then)
                s, k = np.argwhere(~finite)[0]
                state = f" (state {s})" if array.shape[0] > 1 else ""
                raise InputError(f"{name}: {array[s, k]} at entry {k}{state}; give finite "
                                 "values")
        return flat, batch

    @staticmethod
    def _shaped(result: np.ndarray, batch: tuple, out):
        result = result.reshape(batch + result.shape[1:])
        if out is None:
            return result
        if not isinstance(out, np.ndarray) or out.shape != result.shape or \
                out.dtype != np.float64:
            raise InputError(f"out: give a float64 array of shape {result.shape}")
        out[...] = result
        return out


class FloatingDynamics(FloatingInputs, FloatingDerivatives, FloatingFrames, FloatingRegressor,
                       MappedModel):
    """M, C, g, τ, forward dynamics (derivatives, regressor) of a robot on a free-flyer base.

    Pinocchio's conventions exactly: q = [x, y, z, qx, qy, qz, qw, joints…] (nq = n + 7: the
    base's position in the world, its orientation as a unit quaternion, then the joints in
    rad or m); v = [vx, vy, vz, wx, wy, wz, dq…] (nv = n + 6: the base's linear and angular
    velocity in the base frame); ddq the same for accelerations (the time derivative of v);
    τ = [force, moment on the base in the base frame, joint torques]; M is nv × nv. Every
    function takes one state or a batch (a leading axis of N states). A quaternion further
    than :data:`QUATERNION_TOL` from unit length is refused, never normalised.

    Attributes:
        chain: the floating chain; model: the fixed-base model of its virtual chain
            (:func:`virtual_chain`) the functions map onto.
        joint_names, dof: the actuated joints; nq, nv: the lengths of q and of v.
        coordinates: the names of v's entries (``vx`` … ``wz``, then the joints).
    """

    # Entries of the base in q and in v; the names of the base's entries of v.
    _KQ, _KV = 7, 6
    _BASE_V: tuple[str, ...] = BASE_V

    def __init__(self, chain: Chain, model) -> None:
        super().__init__(chain, model)
        self.coordinates = [*self._BASE_V, *self.joint_names]
        self._gravity = np.asarray(chain.gravity, dtype=float)
        self._gravity_list = [float(x) for x in self._gravity]
        self._bind_c_entries()

    def __getattr__(self, name: str):
        if name in _NOT_OFFERED:  # a fixed base's functions not modelled here: say so
            try:
                refuse_floating(self.chain, name)
            except InputError as refused:
                raise _Refused(str(refused)) from None
        raise AttributeError(name)

    def __reduce__(self):
        """Pickle (and deep-copy) as the chain and the virtual chain's model, bound again."""
        return floating_dynamics, (self.chain, self.model)

    def _bind_c_entries(self) -> None:
        """M, g, nle, C, τ and ddq as the C extension's free-flyer entries, where it has them.

        Each computes one state of float64 arrays (q of nq, the others of nv, no ``out``) in
        one C call, mapping the state as the methods below do (``bind_free_flyer`` in
        ``wrapper.c``); every other call, and every state it does not take (a quaternion to
        refuse, a non-finite entry, M not positive definite), goes to the method, so results
        and errors are the method's.
        """
        entry = getattr(self.model, "kernel_entry", None)
        bind = entry("bind_free_flyer") if entry is not None else None
        if bind is None:  # another backend, or a planar base
            return
        for name in ("M", "g", "nle", "C", "tau", "ddq"):
            method = getattr(type(self), name).__get__(self)
            function = bind(name, method, tuple(self._gravity_list), QUATERNION_TOL)
            if function is not None:
                setattr(self, name, function)

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self.chain.robot_name!r}, {self.chain.root_joint}, "
                f"nq={self.nq}, "
                f"nv={self.nv}, backend={self.backend!r})")

    # -- the state maps (armdyn.compiled.floating_state) ----------------------------------

    def _configuration(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(virtual q (N, n + 6), gravity in the base frame (N, 3)) of checked q (N, nq)."""
        return free_flyer_configuration(q, self._gravity, self.dof)

    def _base_acceleration(self, gravity: np.ndarray, v: np.ndarray) -> np.ndarray:
        """c(v) + [g_B; 0]: what the virtual chain's ddq lacks of the free flyer's a."""
        out = velocity_product(v[:, :6])
        out[:, :3] += gravity
        return out

    def _base_q_derivative(self, M: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """∂τ/∂q of the base's tangent: translations 0, rotations −M[:, :3] [g_B]×."""
        out = np.zeros(M.shape[:-1] + (6,))
        out[:, :, 3:6] = -M[:, :, :3] @ skew(gravity)
        return out

    @staticmethod
    def _velocity_product_jacobian(base_v: np.ndarray) -> np.ndarray:
        return velocity_product_jacobian(base_v)

    @staticmethod
    def _coriolis_correction(base_v: np.ndarray) -> np.ndarray:
        return _coriolis_correction(base_v)

    @staticmethod
    def _integrate_base(base_q: np.ndarray, base_v: np.ndarray) -> np.ndarray:
        return integrate_base(base_q, base_v)

    @staticmethod
    def _difference_base(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        return difference_base(q0, q1)

    # -- the fast path: one state as float64 arrays of the right shapes, no out ------------
    # Python floats for the base's few numbers (NumPy's per-call overhead on 3- and 6-vectors
    # costs more than the kernel); anything else, or a quaternion to refuse, takes the
    # checked path above.

    def _fast_base(self, q, *others):
        """(virtual q, g_B as floats) of one state, or None: take the checked path."""
        if not one_state(q, others, self.nq, self.nv):
            return None
        return one_free_flyer_state(q, self._gravity_list)

    @staticmethod
    def _fast_shift(v, gravity) -> list:
        """c(v) + [g_B; 0] as six floats."""
        return free_flyer_shift(v, gravity)

    # -- the dynamics ------------------------------------------------------------------------

    def M(self, q, out=None):
        """Mass matrix, shape (nv, nv) or (N, nv, nv) (the base's rows and columns first)."""
        fast = self._fast_base(q) if out is None else None
        if fast is not None:
            with contextlib.suppress(InputError):  # a non-finite joint: said below
                return self.model.M(fast[0])
        (q,), batch = self._states([("q", q)])
        virtual, _ = self._configuration(q)
        return self._shaped(self.model.M(virtual), batch, out)

    def g(self, q, out=None):
        """Generalised gravity, shape (nv,) or (N, nv): −M[:, :3] Rᵀ g (the base's first)."""
        fast = self._fast_base(q) if out is None else None
        if fast is not None:
            virtual, gravity = fast
            zero = np.zeros(self.nv)
            acceleration = zero.copy()
            acceleration[:self._KV] = self._fast_shift(zero, gravity)
            with contextlib.suppress(InputError):
                return self.model.tau(virtual, zero, -acceleration)
        (q,), batch = self._states([("q", q)])
        virtual, gravity = self._configuration(q)
        zero = np.zeros((q.shape[0], self.nv))
        full = zero.copy()
        full[:, :self._KV] = -self._base_acceleration(gravity, zero)
        return self._shaped(self.model.tau(virtual, zero, full), batch, out)

    def nle(self, q, v, out=None):
        """Nonlinear effects C(q, v) v + g(q) (Pinocchio's ``nonLinearEffects``), (nv,)."""
        fast = self._fast_base(q, v) if out is None else None
        if fast is not None:
            acceleration = np.zeros(self.nv)
            acceleration[:self._KV] = self._fast_shift(v, fast[1])
            with contextlib.suppress(InputError):
                return self.model.tau(fast[0], v, -acceleration)
        (q, v), batch = self._states([("q", q), ("v", v)])
        virtual, gravity = self._configuration(q)
        ddq = -self._base_acceleration(gravity, v)
        full = np.zeros_like(v)
        full[:, :self._KV] = ddq
        return self._shaped(self.model.tau(virtual, v, full), batch, out)

    def C(self, q, v, out=None):
        """Christoffel-consistent Coriolis matrix (``computeCoriolisMatrix``), (nv, nv).

        C(q, v) v = nle(q, v) − g(q); Ṁ = C + Cᵀ.
        """
        (q, v), batch = self._states([("q", q), ("v", v)])
        virtual, _ = self._configuration(q)
        M = self.model.M(virtual)
        C = self.model.C(virtual, v)
        k = self._KV
        C[:, :, :k] += M[:, :, :k] @ self._coriolis_correction(v[:, :k])
        return self._shaped(C, batch, out)

    def tau(self, q, v, ddq, out=None, *, wrenches=None, wrench_reference="local"):
        """Inverse dynamics τ = M ddq + C v + g, shape (nv,) or (N, nv) (Pinocchio's ``rnea``).

        ``wrenches``, ``wrench_reference``: external wrenches on frames, τ − Σ J(frame)ᵀ w
        (:meth:`armdyn.compiled.dynamics.Dynamics.tau`; J with the base's columns).
        """
        if wrenches is not None:
            return floating_with_wrenches(self, ("q", "v", "ddq"), (q, v, ddq), wrenches,
                                          wrench_reference, out, self.tau, -1.0)
        fast = self._fast_base(q, v, ddq) if out is None else None
        if fast is not None:
            shifted = ddq.copy()
            shifted[:self._KV] -= self._fast_shift(v, fast[1])
            with contextlib.suppress(InputError):
                return self.model.tau(fast[0], v, shifted)
        (q, v, ddq), batch = self._states([("q", q), ("v", v), ("ddq", ddq)])
        virtual, gravity = self._configuration(q)
        shifted = ddq.copy()
        shifted[:, :self._KV] -= self._base_acceleration(gravity, v)
        return self._shaped(self.model.tau(virtual, v, shifted), batch, out)

    def ddq(self, q, v, tau, out=None, *, wrenches=None, wrench_reference="local"):
        """Forward dynamics M⁻¹ (τ − C v − g), shape (nv,) or (N, nv) (Pinocchio's ``aba``).

        ``wrenches``: as for :meth:`tau`; then M⁻¹ (τ + Σ Jᵀ w − C v − g).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        if wrenches is not None:
            return floating_with_wrenches(self, ("q", "v", "tau"), (q, v, tau), wrenches,
                                          wrench_reference, out, None, 1.0)
        fast = self._fast_base(q, v, tau) if out is None else None
        if fast is not None:
            with contextlib.suppress(InputError):
                ddq = self.model.ddq(fast[0], v, tau)
                ddq[:self._KV] += self._fast_shift(v, fast[1])
                return ddq
        (q, v, tau), batch = self._states([("q", q), ("v", v), ("tau", tau)])
        virtual, gravity = self._configuration(q)
        ddq = self.model.ddq(virtual, v, tau)
        ddq[:, :self._KV] += self._base_acceleration(gravity, v)
        return self._shaped(ddq, batch, out)

    # -- the configuration space (Pinocchio's neutral, integrate, difference) -----------------

    def neutral(self) -> np.ndarray:
        """The origin of q: the base at the world's origin, identity orientation, joints at 0."""
        q = np.zeros(self.nq)
        q[6] = 1.0
        return q

    def integrate(self, q, v):
        """The configuration q ⊕ v (Pinocchio's ``integrate``): the base moved by exp6(v)."""
        (q, v), batch = self._states([("q", q), ("v", v)])
        self._configuration(q)
        kq, kv = self._KQ, self._KV
        out = np.concatenate([self._integrate_base(q[:, :kq], v[:, :kv]),
                              q[:, kq:] + v[:, kv:]], axis=1)
        return out.reshape(batch + (self.nq,))

    def difference(self, q0, q1):
        """The v with integrate(q0, v) = q1 (Pinocchio's ``difference``: log6(M0⁻¹ M1)), (nv,)."""
        (q0, q1), batch = self._states([("q", q0), ("q", q1)])
        self._configuration(q0)
        self._configuration(q1)
        kq = self._KQ
        out = np.concatenate([self._difference_base(q0[:, :kq], q1[:, :kq]),
                              q1[:, kq:] - q0[:, kq:]], axis=1)
        return out.reshape(batch + (self.nv,))


class PlanarDynamics(FloatingDynamics):
    """The same functions for a base moving in the world's x-y plane (``root_joint="planar"``).

    Pinocchio's ``JointModelPlanar``: q = [x, y, cos θ, sin θ, joints…] (nq = n + 4), v =
    [vx, vy, ω, dq…] (nv = n + 3), the base's velocity in its own frame; (cos θ, sin θ) not of
    unit length is refused. The virtual chain (prismatic x, y, revolute z) keeps gravity,
    which must be along z (then it is the same in the base frame whatever θ); its joints'
    velocity product is c(v) = [ω vy, −ω vx, 0], Pinocchio's planar joint has none.
    """

    _KQ, _KV = 4, 3
    _BASE_V = PLANAR_BASE_V

    def _length_message(self, name: str, shape: tuple, size: int) -> str:
        got = shape[-1] if shape else None
        if name == "q":
            why = f"q is [x, y, cos θ, sin θ, …] (nq = n + 4 = {self.nq} for {self.dof} joints)"
            if got == self.nv:
                why = f"q has one entry more than v: {why}; this looks like a v"
        else:
            why = f"{name} is [vx, vy, ω, …] (nv = n + 3 = {self.nv} for {self.dof} joints)"
            if got == self.nq:
                why = f"{name} has one entry fewer than q: {why}; this looks like a q"
        return f"{name} has shape {shape}; expected ({size},) or (N, {size}): {why}"

    def _configuration(self, q):
        return planar_configuration(q, self.dof), None

    def _base_acceleration(self, gravity, v):
        return planar_velocity_product(v)

    def _base_q_derivative(self, M, gravity):
        return np.zeros(M.shape[:-1] + (3,))

    @staticmethod
    def _velocity_product_jacobian(base_v):
        return planar_velocity_product_jacobian(base_v)

    @staticmethod
    def _coriolis_correction(base_v):
        return planar_coriolis_correction(base_v)

    @staticmethod
    def _integrate_base(base_q, base_v):
        return planar_integrate_base(base_q, base_v)

    @staticmethod
    def _difference_base(q0, q1):
        return planar_difference_base(q0, q1)

    def _fast_base(self, q, *others):
        if not one_state(q, others, self.nq, self.nv):
            return None
        virtual = one_planar_state(q)
        return None if virtual is None else (virtual, None)

    @staticmethod
    def _fast_shift(v, gravity) -> list:
        vx, vy, w = v[:3].tolist()
        return [w * vy, -w * vx, 0.0]

    def neutral(self) -> np.ndarray:
        """The origin of q: the base at the world's origin, θ = 0, joints at 0."""
        q = np.zeros(self.nq)
        q[2] = 1.0
        return q


def floating_dynamics(chain: Chain, model) -> FloatingDynamics:
    """The model of a floating chain (free flyer or planar) on its virtual chain's ``model``."""
    return (PlanarDynamics if chain.root_joint == PLANAR_BASE else FloatingDynamics)(chain, model)

