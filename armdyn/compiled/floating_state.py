"""The state maps and Lie-group operations of floating bases (no model object here).

A free flyer's q = [x, y, z, qx, qy, qz, qw, joints…] and v = [v, ω, dq] (Pinocchio's
``JointModelFreeFlyer``); a planar base's q = [x, y, cos θ, sin θ, joints…], v = [vx, vy, ω,
dq]. The dynamics are those of the *virtual chain* (:func:`virtual_chain`, the fixed-base chain
the model is derived on; :mod:`armdyn.compiled.floating` says why), at its configuration
:func:`free_flyer_configuration` / :func:`planar_configuration`, with gravity rotated into the
base frame (:func:`base_gravity`) and the base's velocity product (:func:`velocity_product`)
moved into its acceleration. :func:`integrate_base` / :func:`difference_base` (and the planar
ones) are Pinocchio's ``integrate`` and ``difference`` of the base's entries.

Each function takes one state or a leading batch axis unless it says otherwise.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from armdyn.chain import (
    FIXED_BASE,
    PLANAR_BASE,
    PRISMATIC,
    REVOLUTE,
    VIRTUAL_FREE_FLYER,
    VIRTUAL_PLANAR,
    Body,
    Chain,
    Inertia,
    Joint,
)
from armdyn.errors import InputError

__all__ = ["BASE_Q", "BASE_V", "PLANAR_BASE_V", "QUATERNION_TOL", "base_gravity",
           "coriolis_correction", "coordinates",
           "difference_base", "free_flyer_configuration", "integrate_base", "one_state",
           "one_free_flyer_state", "one_planar_state", "free_flyer_shift",
           "planar_configuration", "planar_coriolis_correction",
           "planar_difference_base", "planar_integrate_base", "planar_velocity_product",
           "planar_velocity_product_jacobian", "rotation_matrices", "skew", "velocity_product",
           "velocity_product_jacobian", "virtual_chain"]

# The base's entries of q and of v, in Pinocchio's order.
BASE_Q = ("x", "y", "z", "qx", "qy", "qz", "qw")
BASE_V = ("vx", "vy", "vz", "wx", "wy", "wz")
PLANAR_BASE_V = ("vx", "vy", "wz")
# A quaternion whose norm is further than this from 1 is refused (never normalised): unit
# quaternions from integrate() or a normalisation are within a few 1e-16.
QUATERNION_TOL = 1e-9
# The virtual joints' names (armdyn.chain: the C extension knows a free flyer's by them).
_VIRTUAL, _VIRTUAL_PLANAR = VIRTUAL_FREE_FLYER, VIRTUAL_PLANAR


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


def coordinates(root_joint: str, joint_names) -> list[str]:
    """The names of v's entries: the base's (:data:`BASE_V`, :data:`PLANAR_BASE_V`), joints'."""
    base = {FIXED_BASE: (), PLANAR_BASE: PLANAR_BASE_V}.get(root_joint, BASE_V)
    return [*base, *joint_names]


# --------------------------------------------------------------------------- free flyer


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
    out[..., :3, :3] = -skew(omega)
    out[..., :3, 3:] = skew(linear)
    wx, wy, wz = np.moveaxis(omega, -1, 0)
    out[..., 3, 4], out[..., 3, 5] = wz, wy
    out[..., 4, 3], out[..., 4, 5] = -wz, -wx
    out[..., 5, 3], out[..., 5, 4] = wy, wx
    return out


def skew(a: np.ndarray) -> np.ndarray:
    """[a]× of vectors (…, 3), (…, 3, 3)."""
    x, y, z = np.moveaxis(a, -1, 0)
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                     np.stack([-y, x, zero], -1)], -2)


def coriolis_correction(v: np.ndarray) -> np.ndarray:
    """Δ(v) (…, 6, 6): C = C_virtual + M[:, :6] Δ, with Δ v = −c(v)."""
    omega = v[..., 3:6]
    out = np.zeros(v.shape[:-1] + (6, 6))
    out[..., :3, :3] = skew(omega)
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


def integrate_base(base_q: np.ndarray, base_v: np.ndarray) -> np.ndarray:
    """M exp6(v) of base poses (…, 7) and body twists (…, 6): the SE(3) exponential."""
    position, quaternion = base_q[..., :3], base_q[..., 3:]
    linear, omega = base_v[..., :3], base_v[..., 3:]
    theta = np.linalg.norm(omega, axis=-1)
    a, b = _v_matrix_coefficients(theta)
    K = skew(omega)
    V = np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)
    step = np.einsum("...ij,...j->...i", V, linear)
    R = rotation_matrices(quaternion)
    moved = position + np.einsum("...ij,...j->...i", R, step)
    turned = _quaternion_product(quaternion, _exp3_quaternion(omega))
    # Pinocchio's choice of sign: the hemisphere of q0 (a turn by more than π flips it), then
    # its first-order normalisation.
    turned = np.where(np.sum(turned * quaternion, axis=-1, keepdims=True) < 0, -turned, turned)
    turned *= (3 - np.sum(turned * turned, axis=-1, keepdims=True)) / 2
    return np.concatenate([moved, turned], axis=-1)


def difference_base(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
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
    K = skew(omega)
    V_inverse = np.eye(3) - 0.5 * K + coefficient[..., None, None] * (K @ K)
    linear = np.einsum("...ij,...j->...i", V_inverse, translation)
    return np.concatenate([linear, omega], axis=-1)



def base_gravity(quaternions: np.ndarray, gravity: np.ndarray) -> np.ndarray:
    """g_B = Rᵀ g: the world's gravity (3,) in the frames of base orientations (…, 4), (…, 3)."""
    return np.einsum("...ji,j->...i", rotation_matrices(quaternions), gravity)


def free_flyer_configuration(q: np.ndarray, gravity: np.ndarray,
                             dof: int) -> tuple[np.ndarray, np.ndarray]:
    """(virtual chain's q (N, n + 6), g_B (N, 3)) of free-flyer configurations q (N, nq).

    The virtual joints are at 0 (their frames are the base's), the joints are q[:, 7:].

    Raises:
        InputError: a base quaternion's norm is further than :data:`QUATERNION_TOL` from 1
            (it is never normalised).
    """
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
    virtual = np.zeros((q.shape[0], dof + 6))
    virtual[:, 6:] = q[:, 7:]
    return virtual, base_gravity(quaternion, gravity)


def one_state(q, others, nq: int, nv: int) -> bool:
    """Whether q (nq,) and the velocity-like ``others`` (nv,) are one state's float64 arrays.

    The fast paths' precondition: anything else takes the checked path.
    """
    if type(q) is not np.ndarray or q.dtype != np.float64 or q.shape != (nq,):
        return False
    return all(type(other) is np.ndarray and other.dtype == np.float64
               and other.shape == (nv,) for other in others)


def one_free_flyer_state(q: np.ndarray, gravity: list[float]):
    """(virtual chain's q (n + 6,), g_B as three floats) of one checked-shape q, or None.

    The fast path's map (Python floats: NumPy's per-call overhead on 3-vectors costs more
    than the kernel): None when the quaternion is not of unit length or the base's position
    is not finite (NaN fails too), for the checked path to say so. The joints' entries are
    left to the kernels' own check.
    """
    px, py, pz, x, y, z, w = q[:7].tolist()
    if not (abs(math.sqrt(x * x + y * y + z * z + w * w) - 1) <= QUATERNION_TOL
            and math.isfinite(px + py + pz)):
        return None
    tx, ty, tz = 2 * x, 2 * y, 2 * z
    twx, twy, twz, txx, txy, txz = tx * w, ty * w, tz * w, tx * x, ty * x, tz * x
    tyy, tyz, tzz = ty * y, tz * y, tz * z
    g0, g1, g2 = gravity
    rotated = (g0 * (1 - (tyy + tzz)) + g1 * (txy + twz) + g2 * (txz - twy),
               g0 * (txy - twz) + g1 * (1 - (txx + tzz)) + g2 * (tyz + twx),
               g0 * (txz + twy) + g1 * (tyz - twx) + g2 * (1 - (txx + tyy)))
    virtual = np.zeros(q.shape[0] - 1)
    virtual[6:] = q[7:]
    return virtual, rotated


def free_flyer_shift(v, gravity) -> list[float]:
    """c(v) + [g_B; 0] of one state's v (its first six entries) as six floats."""
    vx, vy, vz, wx, wy, wz = v[:6].tolist()
    return [vy * wz - vz * wy + gravity[0], vz * wx - vx * wz + gravity[1],
            vx * wy - vy * wx + gravity[2], wy * wz, -wx * wz, wx * wy]


# --------------------------------------------------------------------------- planar base


def planar_configuration(q: np.ndarray, dof: int) -> np.ndarray:
    """The virtual chain's q (N, n + 3) of planar-base configurations q (N, nq).

    Raises:
        InputError: a (cos θ, sin θ) is not of unit length (within :data:`QUATERNION_TOL`).
    """
    angle = q[:, 2:4]
    norms = np.linalg.norm(angle, axis=1)
    bad = np.flatnonzero(~(np.abs(norms - 1) <= QUATERNION_TOL))
    if bad.size:
        s = int(bad[0])
        where = f" (state {s})" if q.shape[0] > 1 else ""
        raise InputError(f"q{where}: the base's q[2:4] = [cos θ, sin θ] = "
                         f"{angle[s].tolist()} has norm {float(norms[s])!r}, not 1 (within "
                         f"{QUATERNION_TOL:g}); give a unit (cos θ, sin θ)")
    virtual = np.zeros((q.shape[0], dof + 3))
    virtual[:, 3:] = q[:, 4:]
    return virtual


def one_planar_state(q: np.ndarray):
    """The virtual chain's q (n + 3,) of one checked-shape planar q, or None (not unit)."""
    px, py, c, s = q[:4].tolist()
    if not (abs(math.sqrt(c * c + s * s) - 1) <= QUATERNION_TOL and math.isfinite(px + py)):
        return None
    virtual = np.zeros(q.shape[0] - 1)
    virtual[3:] = q[4:]
    return virtual


def planar_velocity_product(v: np.ndarray) -> np.ndarray:
    """c(v) = [ω vy, −ω vx, 0] of planar base velocities (N, 3), (N, 3)."""
    vx, vy, w = v[:, 0], v[:, 1], v[:, 2]
    return np.stack([w * vy, -w * vx, np.zeros_like(w)], axis=1)


def planar_velocity_product_jacobian(base_v: np.ndarray) -> np.ndarray:
    """∂c/∂v of :func:`planar_velocity_product`, (…, 3, 3)."""
    out = np.zeros(base_v.shape[:-1] + (3, 3))
    vx, vy, w = np.moveaxis(base_v, -1, 0)
    out[..., 0, 1], out[..., 0, 2] = w, vy
    out[..., 1, 0], out[..., 1, 2] = -w, -vx
    return out


def planar_coriolis_correction(base_v: np.ndarray) -> np.ndarray:
    """Δ(v) (…, 3, 3) of a planar base: C = C_virtual + M[:, :3] Δ."""
    out = np.zeros(base_v.shape[:-1] + (3, 3))
    out[..., 1, 0] = base_v[..., 2]
    out[..., 0, 1] = -base_v[..., 2]
    return out


def planar_integrate_base(base_q: np.ndarray, base_v: np.ndarray) -> np.ndarray:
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


def planar_difference_base(q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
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

