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
derivatives) serves it unchanged; these functions map the states and results.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math

import numpy as np

from armdyn.chain import (
    FIXED_BASE,
    PLANAR_BASE,
    PRISMATIC,
    REVOLUTE,
    Body,
    Chain,
    Inertia,
    Joint,
)
from armdyn.errors import InputError, SingularMassMatrixError

__all__ = ["BASE_Q", "BASE_V", "FloatingDynamics", "PlanarDynamics", "QUATERNION_TOL",
           "floating_dynamics", "virtual_chain"]

# The base's entries of q and of v, in Pinocchio's order.
BASE_Q = ("x", "y", "z", "qx", "qy", "qz", "qw")
BASE_V = ("vx", "vy", "vz", "wx", "wy", "wz")
# A quaternion whose norm is further than this from 1 is refused (never normalised): unit
# quaternions from integrate() or a normalisation are within a few 1e-16.
QUATERNION_TOL = 1e-9
# The virtual joints' names (not URDF names: '#' is not in a URDF joint name armdyn loads).
_VIRTUAL = ("#base_x", "#base_y", "#base_z", "#base_rx", "#base_ry", "#base_rz")
_VIRTUAL_PLANAR = ("#base_x", "#base_y", "#base_rz")


def virtual_chain(chain: Chain) -> Chain:
    """The fixed-base chain whose model gives the floating one's (module docstring).

    A free flyer: six joints at the base (prismatic x, y, z, revolute x, y, z; bodies
    massless but the last, which carries ``chain.base_inertia``), the chain's joints below
    them, no gravity. A planar base: three (prismatic x, y, revolute z), with gravity (along
    z, it is the same in the base frame whatever θ).
    """
    identity, zero = np.eye(3), np.zeros(3)
    planar = chain.root_joint == PLANAR_BASE
    names = _VIRTUAL_PLANAR if planar else _VIRTUAL
    axes = [np.eye(3)[k] for k in ((0, 1, 2) if planar else (0, 1, 2, 0, 1, 2))]
    kinds = (PRISMATIC, PRISMATIC, REVOLUTE) if planar else (PRISMATIC,) * 3 + (REVOLUTE,) * 3
    last = len(names) - 1
    root = chain.root
    joints = tuple(Joint(name, kinds[k], root if k == 0 else f"{root}{names[k - 1]}",
                         root if k == last else f"{root}{name}", identity, zero, axes[k].copy())
                   for k, name in enumerate(names))
    bodies = tuple(Body((f"{root}{name}",), Inertia.zero()) for name in names[:last])
    bodies += (Body((root,), chain.base_inertia or Inertia.zero()),)
    parents = tuple(range(-1, last)) + tuple(last if p < 0 else p + last + 1
                                             for p in chain.parent_indices)
    serial = all(p == i - 1 for i, p in enumerate(parents))
    return dataclasses.replace(
        chain, joints=joints + chain.joints, bodies=bodies + chain.bodies,
        base_rotation=identity, base_translation=zero,
        gravity=np.array(chain.gravity, dtype=float) if planar else np.zeros(3), links=(),
        fixed_parts=(), parents=() if serial else parents, root_joint=FIXED_BASE,
        base_inertia=None)


def rotation_matrices(quaternions: np.ndarray) -> np.ndarray:
    """R of quaternions (…, 4) as [qx, qy, qz, qw] (Eigen's formula, as Pinocchio), (…, 3, 3)."""
    x, y, z, w = np.moveaxis(quaternions, -1, 0)
    tx, ty, tz = 2 * x, 2 * y, 2 * z
    twx, twy, twz = tx * w, ty * w, tz * w
    txx, txy, txz = tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    rows = [[1 - (tyy + tzz), txy - twz, txz + twy],
            [txy + twz, 1 - (txx + tzz), tyz - twx],
            [txz - twy, tyz + twx, 1 - (txx + tyy)]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def velocity_product(v: np.ndarray) -> np.ndarray:
    """c(v) = [v × ω, (ω_y ω_z, −ω_x ω_z, ω_x ω_y)] of base velocities (…, 6), (…, 6)."""
    linear, omega = v[..., :3], v[..., 3:6]
    wx, wy, wz = np.moveaxis(omega, -1, 0)
    return np.concatenate([np.cross(linear, omega),
                           np.stack([wy * wz, -wx * wz, wx * wy], axis=-1)], axis=-1)


def velocity_product_jacobian(v: np.ndarray) -> np.ndarray:
    """∂c/∂v of :func:`velocity_product`, (…, 6, 6)."""
    linear, omega = v[..., :3], v[..., 3:6]
    out = np.zeros(v.shape[:-1] + (6, 6))
    out[..., :3, :3] = -_skew(omega)
    out[..., :3, 3:] = _skew(linear)
    wx, wy, wz = np.moveaxis(omega, -1, 0)
    out[..., 3, 4], out[..., 3, 5] = wz, wy
    out[..., 4, 3], out[..., 4, 5] = -wz, -wx
    out[..., 5, 3], out[..., 5, 4] = wy, wx
    return out


def _skew(a: np.ndarray) -> np.ndarray:
    x, y, z = np.moveaxis(a, -1, 0)
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                     np.stack([-y, x, zero], -1)], -2)


def _coriolis_correction(v: np.ndarray) -> np.ndarray:
    """Δ(v) (…, 6, 6): C = C_virtual + M[:, :6] Δ, with Δ v = −c(v)."""
    omega = v[..., 3:6]
    out = np.zeros(v.shape[:-1] + (6, 6))
    out[..., :3, :3] = _skew(omega)
    out[..., 3:, 3] = np.cross(omega, [1.0, 0.0, 0.0])
    out[..., 3:, 4] = np.cross(omega, [0.0, 1.0, 0.0])
    out[..., 5, 4] -= omega[..., 0]
    return out


# --------------------------------------------------------------------------- Lie group


def _quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The product a ⊗ b of quaternions [x, y, z, w]."""
    av, aw, bv, bw = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv),
                           aw * bw - np.sum(av * bv, axis=-1, keepdims=True)], axis=-1)


def _exp3_quaternion(omega: np.ndarray) -> np.ndarray:
    """The unit quaternion of the rotation exp([ω]×)."""
    theta = np.linalg.norm(omega, axis=-1, keepdims=True)
    half = theta / 2
    small = theta < 1e-6
    # sin(θ/2)/θ, with its series near 0
    ratio = np.where(small, 0.5 - theta**2 / 48, np.sin(half) / np.where(small, 1.0, theta))
    return np.concatenate([ratio * omega, np.cos(half)], axis=-1)


def _v_matrix_coefficients(theta: np.ndarray):
    """(1 − cos θ)/θ² and (θ − sin θ)/θ³, with their series near 0."""
    small = theta < 1e-4
    t = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta**2 / 24, (1 - np.cos(t)) / t**2)
    b = np.where(small, 1 / 6 - theta**2 / 120, (t - np.sin(t)) / t**3)
    return a, b


def _integrate_base(base_q: np.ndarray, base_v: np.ndarray) -> np.ndarray:
    """M exp6(v) of base poses (…, 7) and body twists (…, 6): the SE(3) exponential."""
    position, quaternion = base_q[..., :3], base_q[..., 3:]
    linear, omega = base_v[..., :3], base_v[..., 3:]
    theta = np.linalg.norm(omega, axis=-1)
    a, b = _v_matrix_coefficients(theta)
    skew = _skew(omega)
    V = (np.eye(3) + a[..., None, None] * skew + b[..., None, None] * (skew @ skew))
    step = np.einsum("...ij,...j->...i", V, linear)
    R = rotation_matrices(quaternion)
    moved = position + np.einsum("...ij,...j->...i", R, step)
    turned = _quaternion_product(quaternion, _exp3_quaternion(omega))
    # Pinocchio's choice of sign: the hemisphere of q0 (a turn by more than π flips it), then
    # its first-order normalisation.
    turned = np.where(np.sum(turned * quaternion, axis=-1, keepdims=True) < 0, -turned, turned)
    turned *= (3 - np.sum(turned * turned, axis=-1, keepdims=True)) / 2
    return np.concatenate([moved, turned], axis=-1)


def _difference_base(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    """log6(M0⁻¹ M1) of base poses (…, 7): the body twist from q0 to q1 in unit time."""
    conjugate = q0[..., 3:] * np.array([-1.0, -1.0, -1.0, 1.0])
    relative = _quaternion_product(conjugate, q1[..., 3:])
    relative = np.where(relative[..., 3:] < 0, -relative, relative)  # the shorter rotation
    vector, w = relative[..., :3], relative[..., 3]
    sine = np.linalg.norm(vector, axis=-1)
    theta = 2 * np.arctan2(sine, w)
    small = sine < 1e-8
    scale = np.where(small, 2 / np.where(w == 0, 1.0, w), theta / np.where(small, 1.0, sine))
    omega = scale[..., None] * vector
    R0 = rotation_matrices(q0[..., 3:])
    translation = np.einsum("...ji,...j->...i", R0, q1[..., :3] - q0[..., :3])
    # V⁻¹ = 1 − ½[ω]× + (1/θ²)(1 − θ sin θ / (2 (1 − cos θ))) [ω]×²
    tiny = theta < 1e-4
    t = np.where(tiny, 1.0, theta)
    coefficient = np.where(tiny, 1 / 12 + theta**2 / 720,
                           (1 - t * np.sin(t) / (2 * (1 - np.cos(t)))) / t**2)
    skew = _skew(omega)
    V_inverse = np.eye(3) - 0.5 * skew + coefficient[..., None, None] * (skew @ skew)
    linear = np.einsum("...ij,...j->...i", V_inverse, translation)
    return np.concatenate([linear, omega], axis=-1)


# --------------------------------------------------------------------------- the model


class FloatingDynamics:
    """M, C, g, τ, forward dynamics (and derivatives) of a robot on a free-flyer base.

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
        self.chain = chain
        self.model = model
        self.joint_names = chain.joint_names
        self.dof = chain.dof
        self.nq, self.nv = chain.nq, chain.nv
        self.coordinates = [*self._BASE_V, *self.joint_names]
        self.backend = model.backend
        self.method = model.method
        self.joint_terms = model.joint_terms
        self._gravity = np.asarray(chain.gravity, dtype=float)
        self._gravity_list = [float(x) for x in self._gravity]

    @property
    def timings(self) -> dict:
        """Seconds spent deriving, generating and compiling the virtual chain's model."""
        return self.model.timings

    @property
    def from_cache(self) -> bool:
        """Whether the compiled model came from the disk cache."""
        return self.model.from_cache

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self.chain.robot_name!r}, {self.chain.root_joint}, "
                f"nq={self.nq}, "
                f"nv={self.nv}, backend={self.backend!r})")

    # -- inputs ------------------------------------------------------------------------------

    def _array(self, value, name: str, size: int) -> np.ndarray:
        if value is None:
            raise InputError(f"{name} is None; give an array of numbers of shape ({size},) or "
                             f"(N, {size})")
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name} is not an array of numbers ({exc})") from None
        if array.ndim == 0 and name != "q":
            return np.full(size, float(array))
        if array.ndim in (1, 2) and array.shape[-1] == size:
            return array
        raise InputError(self._length_message(name, array.shape, size))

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
        if not all(np.all(np.isfinite(a)) for a in flat):
            bad = next(name for (name, _), a in zip(named, flat) if not np.all(np.isfinite(a)))
            raise InputError(f"{bad} is not finite")
        return flat, batch

    def _configuration(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(virtual q (N, n + 6), gravity in the base frame (N, 3)) of checked q (N, nq)."""
        quaternion = q[:, 3:7]
        norms = np.linalg.norm(quaternion, axis=1)
        bad = np.flatnonzero(np.abs(norms - 1) > QUATERNION_TOL)
        if bad.size:
            s = int(bad[0])
            where = f" (state {s})" if q.shape[0] > 1 else ""
            norm = float(norms[s])
            raise InputError(f"q{where}: the base quaternion q[3:7] = [qx, qy, qz, qw] = "
                             f"{quaternion[s].tolist()} has norm {norm!r}, not 1 (within "
                             f"{QUATERNION_TOL:g}); give a unit quaternion (armdyn never "
                             "normalises it for you)")
        virtual = np.zeros((q.shape[0], self.dof + 6))
        virtual[:, 6:] = q[:, 7:]
        gravity = np.einsum("sji,j->si", rotation_matrices(quaternion), self._gravity)
        return virtual, gravity

    def _base_acceleration(self, gravity: np.ndarray, v: np.ndarray) -> np.ndarray:
        """c(v) + [g_B; 0]: what the virtual chain's ddq lacks of the free flyer's a."""
        out = velocity_product(v[:, :6])
        out[:, :3] += gravity
        return out

    def _base_q_derivative(self, M: np.ndarray, gravity: np.ndarray) -> np.ndarray:
        """∂τ/∂q of the base's tangent: translations 0, rotations −M[:, :3] [g_B]×."""
        out = np.zeros(M.shape[:-1] + (6,))
        out[:, :, 3:6] = -M[:, :, :3] @ _skew(gravity)
        return out

    @staticmethod
    def _velocity_product_jacobian(base_v: np.ndarray) -> np.ndarray:
        return velocity_product_jacobian(base_v)

    @staticmethod
    def _coriolis_correction(base_v: np.ndarray) -> np.ndarray:
        return _coriolis_correction(base_v)

    @staticmethod
    def _integrate_base(base_q: np.ndarray, base_v: np.ndarray) -> np.ndarray:
        return _integrate_base(base_q, base_v)

    @staticmethod
    def _difference_base(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        return _difference_base(q0, q1)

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

    # -- the fast path: one state as float64 arrays of the right shapes, no out ------------
    # Python floats for the base's few numbers (NumPy's per-call overhead on 3- and 6-vectors
    # costs more than the kernel); anything else, or a quaternion to refuse, takes the
    # checked path above.

    def _fast_base(self, q, *others):
        """(virtual q, g_B as floats) of one state, or None: take the checked path."""
        if not _one_state(q, others, self.nq, self.nv):
            return None
        px, py, pz, x, y, z, w = q[:7].tolist()
        # (written so that NaN fails too; the joints' entries the kernels check)
        if not (abs(math.sqrt(x * x + y * y + z * z + w * w) - 1) <= QUATERNION_TOL
                and math.isfinite(px + py + pz)):
            return None
        tx, ty, tz = 2 * x, 2 * y, 2 * z
        twx, twy, twz, txx, txy, txz = tx * w, ty * w, tz * w, tx * x, ty * x, tz * x
        tyy, tyz, tzz = ty * y, tz * y, tz * z
        g0, g1, g2 = self._gravity_list
        gravity = (g0 * (1 - (tyy + tzz)) + g1 * (txy + twz) + g2 * (txz - twy),
                   g0 * (txy - twz) + g1 * (1 - (txx + tzz)) + g2 * (tyz + twx),
                   g0 * (txz + twy) + g1 * (tyz - twx) + g2 * (1 - (txx + tyy)))
        virtual = np.zeros(self.dof + 6)
        virtual[6:] = q[7:]
        return virtual, gravity

    @staticmethod
    def _fast_shift(v, gravity) -> list:
        """c(v) + [g_B; 0] as six floats."""
        vx, vy, vz, wx, wy, wz = v[:6].tolist()
        return [vy * wz - vz * wy + gravity[0], vz * wx - vx * wz + gravity[1],
                vx * wy - vy * wx + gravity[2], wy * wz, -wx * wz, wx * wy]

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

    def tau(self, q, v, ddq, out=None):
        """Inverse dynamics τ = M ddq + C v + g, shape (nv,) or (N, nv) (Pinocchio's ``rnea``)."""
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

    def ddq(self, q, v, tau, out=None):
        """Forward dynamics M⁻¹ (τ − C v − g), shape (nv,) or (N, nv) (Pinocchio's ``aba``).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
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

    # -- derivatives (Pinocchio's, in the tangent space) --------------------------------------

    def tau_derivatives(self, q, v, ddq):
        """(∂τ/∂q, ∂τ/∂v, M), each (nv, nv) or (N, nv, nv), as ``computeRNEADerivatives``.

        ∂/∂q is in the tangent space: column k is the derivative along integrate(q, ε e_k)
        (the base's columns: a translation or rotation in the base frame).
        """
        (q, v, ddq), batch = self._states([("q", q), ("v", v), ("ddq", ddq)])
        return tuple(x.reshape(batch + x.shape[1:]) for x in self._tau_derivatives(q, v, ddq))

    def _tau_derivatives(self, q, v, ddq):
        virtual, gravity = self._configuration(q)
        k = self._KV
        shifted = ddq.copy()
        shifted[:, :k] -= self._base_acceleration(gravity, v)
        d_q, d_v, M = (np.array(x) for x in self.model.tau_derivatives(virtual, v, shifted))
        # The base's pose enters only through gravity in the base frame (a free flyer:
        # g_B = Rᵀ g, R exp(δ) giving g_B + [g_B]× δ, and τ takes −g_B as the base's
        # acceleration, ∂τ/∂ddq = M); the virtual joints' own columns do not apply.
        d_q[:, :, :k] = self._base_q_derivative(M, gravity)
        d_v[:, :, :k] -= M[:, :, :k] @ self._velocity_product_jacobian(v[:, :k])
        return d_q, d_v, M

    def ddq_derivatives(self, q, v, tau):
        """(∂ddq/∂q, ∂ddq/∂v, M⁻¹), each (nv, nv) or (N, nv, nv), as ``computeABADerivatives``.

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        (q, v, tau), batch = self._states([("q", q), ("v", v), ("tau", tau)])
        virtual, gravity = self._configuration(q)
        ddq = self.model.ddq(virtual, v, tau)
        ddq[:, :self._KV] += self._base_acceleration(gravity, v)
        d_q, d_v, M = self._tau_derivatives(q, v, ddq)
        Minv = _inverse(M)
        return tuple(x.reshape(batch + x.shape[1:]) for x in (-Minv @ d_q, -Minv @ d_v, Minv))

    def g_derivative(self, q):
        """∂g/∂q in the tangent space, (nv, nv) or (N, nv, nv) (as Pinocchio's)."""
        (q,), batch = self._states([("q", q)])
        zero = np.zeros((q.shape[0], self.nv))
        d_q = self._tau_derivatives(q, zero, zero)[0]
        return d_q.reshape(batch + d_q.shape[1:])

    def Minv(self, q):
        """M(q)⁻¹, (nv, nv) or (N, nv, nv).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        (q,), batch = self._states([("q", q)])
        inverse = _inverse(self.model.M(self._configuration(q)[0]))
        return inverse.reshape(batch + inverse.shape[1:])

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
    _BASE_V = ("vx", "vy", "wz")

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
        angle = q[:, 2:4]
        norms = np.linalg.norm(angle, axis=1)
        bad = np.flatnonzero(~(np.abs(norms - 1) <= QUATERNION_TOL))
        if bad.size:
            s = int(bad[0])
            where = f" (state {s})" if q.shape[0] > 1 else ""
            raise InputError(f"q{where}: the base's q[2:4] = [cos θ, sin θ] = "
                             f"{angle[s].tolist()} has norm {float(norms[s])!r}, not 1 (within "
                             f"{QUATERNION_TOL:g}); give a unit (cos θ, sin θ)")
        virtual = np.zeros((q.shape[0], self.dof + 3))
        virtual[:, 3:] = q[:, 4:]
        return virtual, None

    def _base_acceleration(self, gravity, v):
        vx, vy, w = v[:, 0], v[:, 1], v[:, 2]
        return np.stack([w * vy, -w * vx, np.zeros_like(w)], axis=1)

    def _base_q_derivative(self, M, gravity):
        return np.zeros(M.shape[:-1] + (3,))

    @staticmethod
    def _velocity_product_jacobian(base_v):
        out = np.zeros(base_v.shape[:-1] + (3, 3))
        vx, vy, w = np.moveaxis(base_v, -1, 0)
        out[..., 0, 1], out[..., 0, 2] = w, vy
        out[..., 1, 0], out[..., 1, 2] = -w, -vx
        return out

    @staticmethod
    def _coriolis_correction(base_v):
        out = np.zeros(base_v.shape[:-1] + (3, 3))
        out[..., 1, 0] = base_v[..., 2]
        out[..., 0, 1] = -base_v[..., 2]
        return out

    @staticmethod
    def _integrate_base(base_q, base_v):
        """The SE(2) exponential: p + R(θ) V(ω) v, θ + ω (as Pinocchio's, normalised)."""
        c, s = base_q[:, 2], base_q[:, 3]
        vx, vy, w = base_v[:, 0], base_v[:, 1], base_v[:, 2]
        small = np.abs(w) < 1e-6
        t = np.where(small, 1.0, w)
        a = np.where(small, 1 - w**2 / 6, np.sin(t) / t)          # sin ω / ω
        b = np.where(small, w / 2 - w**3 / 24, (1 - np.cos(t)) / t)  # (1 − cos ω) / ω
        lx, ly = a * vx - b * vy, b * vx + a * vy
        cw, sw = np.cos(w), np.sin(w)
        c1, s1 = c * cw - s * sw, s * cw + c * sw
        scale = (3 - (c1 * c1 + s1 * s1)) / 2
        return np.stack([base_q[:, 0] + c * lx - s * ly, base_q[:, 1] + s * lx + c * ly,
                         c1 * scale, s1 * scale], axis=1)

    @staticmethod
    def _difference_base(q0, q1):
        """The SE(2) logarithm of M0⁻¹ M1."""
        c0, s0, c1, s1 = q0[:, 2], q0[:, 3], q1[:, 2], q1[:, 3]
        w = np.arctan2(c0 * s1 - s0 * c1, c0 * c1 + s0 * s1)
        dx, dy = q1[:, 0] - q0[:, 0], q1[:, 1] - q0[:, 1]
        px, py = c0 * dx + s0 * dy, -s0 * dx + c0 * dy
        small = np.abs(w) < 1e-6
        t = np.where(small, 1.0, w)
        a = np.where(small, 1 - w**2 / 6, np.sin(t) / t)
        b = np.where(small, w / 2 - w**3 / 24, (1 - np.cos(t)) / t)
        det = a * a + b * b  # V = [[a, −b], [b, a]]
        return np.stack([(a * px + b * py) / det, (-b * px + a * py) / det, w], axis=1)

    def _fast_base(self, q, *others):
        if not _one_state(q, others, self.nq, self.nv):
            return None
        px, py, c, s = q[:4].tolist()
        if not (abs(math.sqrt(c * c + s * s) - 1) <= QUATERNION_TOL and math.isfinite(px + py)):
            return None
        virtual = np.zeros(self.dof + 3)
        virtual[3:] = q[4:]
        return virtual, None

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


def _inverse(M: np.ndarray) -> np.ndarray:
    """M⁻¹ of positive definite matrices (…, n, n) by Cholesky, or SingularMassMatrixError."""
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise SingularMassMatrixError("M(q) is not positive definite: forward dynamics "
                                      "undefined (is a body massless?)") from None
    eye = np.broadcast_to(np.eye(M.shape[-1]), M.shape)
    inverse_L = np.linalg.solve(L, eye)
    return np.swapaxes(inverse_L, -1, -2) @ inverse_L


def _one_state(q, others, nq: int, nv: int) -> bool:
    """Whether q (nq,) and the velocity-like ``others`` (nv,) are one state's float64 arrays.

    The fast paths' precondition: anything else takes the checked path.
    """
    if type(q) is not np.ndarray or q.dtype != np.float64 or q.shape != (nq,):
        return False
    return all(type(other) is np.ndarray and other.dtype == np.float64
               and other.shape == (nv,) for other in others)
