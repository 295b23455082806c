"""∂τ/∂q, ∂τ/∂dq and M organised recursively over the chain (Carpentier and Mansard, 2018).

Every quantity is a spatial vector in one frame (the URDF root's, or the first body's: see
:func:`frame_kinematics`) about the first joint's origin: a motion m = (v, ω) (velocity of
the body point at the origin, angular velocity), a force f = (f, n) (force, moment about
the origin), a body's inertia Y = (m, h = m c, I_O = I_c + m (|c|² 1 − c cᵀ)) with
Y (v, ω) = (m v − h × ω, h × v + I_O ω). Motions cross as m₁ × m₂ = (ω₁ × v₂ + v₁ × ω₂,
ω₁ × ω₂), a motion acts on a force as m ×* f = (ω × f, ω × n + v × f).

A joint's column S_k (revolute (o_k × z_k, z_k), prismatic (z_k, 0)) moves with every joint
supporting it: ∂S_k/∂q_j = S_j × S_k (j an ancestor of k). From base to tip, with the
velocity v_k and the acceleration a_k of body k, λ(k) its parent body (k − 1 on a serial
chain; gravity as an upward acceleration −g0 of the base):

    v_k = v_λ(k) + S_k dq_k,    a_k = a_λ(k) + S_k ddq_k + Ṡ_k dq_k,
    Ṡ_k = v_λ(k) × S_k = ∂v_k/∂q_k (V_k),   ∂a/∂q_k: A_k = a_λ(k) × S_k + v_λ(k) × V_k,
    body force f_k = Y_k a_k + v_k ×* p_k with the momentum p_k = Y_k v_k, and the rate
    matrix B_k x = v_k ×* (Y_k x) − Y_k (v_k × x) + x ×* p_k = Ẏ_k x + x ×* p_k.

Ẏ_k, the rate of a moving body's inertia, is again an inertia (0, ḣ, İ_O), so the composite
rate matrix Bc_j of the bodies below j ({i ≥ j} on a serial chain) is kept as the sums of
Ẏ_i and of p_i. From tip to base, with their composite inertia Yc_j and force Fc_j,
τ_j = S_j · Fc_j and, for k in the subtree of j:

    ∂τ_j/∂q_k = S_j · (Bc_k V_k + Yc_k A_k + [k > j] S_k ×* Fc_k),
    ∂τ_j/∂dq_k = S_j · (Bc_k S_k + Yc_k 2 V_k),    M_jk = S_j · Yc_k S_k,

and for k supporting j: ∂τ_j/∂q_k = (Yc_j S_j) · A_k + (Bc_jᵀ S_j) · V_k, ∂τ_j/∂dq_k =
(Yc_j S_j) · 2 V_k + (Bc_jᵀ S_j) · S_k. O(n²) dot products of 6-vectors and O(n) products
with composite inertias, where forward mode over τ costs O(n²) rotations of its intermediate
values; the tests check every entry against Pinocchio. On a tree the other entries (joints
on different branches) are structural zeros.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armdyn.chain import Chain
from armdyn.symbolic.vectors import (
    ZERO,
    add,
    axis_rotation,
    constant,
    cross,
    dot,
    matmul,
    matrix,
    matvec,
    scale,
    sub,
    transpose,
    transpose_times,
    vector,
)

ZERO6 = ([ZERO] * 3, [ZERO] * 3)


def motion_cross(a, b):
    """The cross product a × b of two motions."""
    return add(cross(a[1], b[0]), cross(a[0], b[1])), cross(a[1], b[1])


def force_cross(m, f):
    """The motion m acting on the force f, m ×* f."""
    return cross(m[1], f[0]), add(cross(m[1], f[1]), cross(m[0], f[0]))


def inertia_times(inertia, m):
    """Y m: the momentum of a body of inertia ``(mass, h, I_O)`` moving with the motion m."""
    mass, h, second = inertia
    return (sub(scale(mass, m[0]), cross(h, m[1])),
            add(cross(h, m[0]), [dot(second[r], m[1]) for r in range(3)]))


def dot6(a, b):
    """The product a · b of a motion and a force (6-vectors as pairs of 3-vectors)."""
    return dot(a[0], b[0]) + dot(a[1], b[1])


def plus6(a, b):
    """The sum a + b of two 6-vectors."""
    return add(a[0], b[0]), add(a[1], b[1])


def times6(k, a):
    """The 6-vector a scaled by k."""
    return scale(k, a[0]), scale(k, a[1])


def flat(a) -> list:
    """A 6-vector as its six entries."""
    return list(a[0]) + list(a[1])


def unflat(values):
    """Six entries as a 6-vector."""
    return list(values[:3]), list(values[3:])


def inertia_rate(inertia, velocity, momentum, let_all):
    """Ẏ = v ×* Y − Y v× of a body moving with v = (v, ω), as an inertia (0, ḣ, İ_O).

    A rigid body's inertia stays of the form (m, h, I_O) as it moves, so its rate is one
    too: ḣ = m v + ω × h (the linear momentum) and, with A = [ω]× I_O,
    İ_O = A + Aᵀ + 2 (v·h) 1 − h vᵀ − v hᵀ.
    """
    _, h, second = inertia
    v, w = velocity
    turned = [[w[(r + 1) % 3] * second[(r + 2) % 3][k] - w[(r + 2) % 3] * second[(r + 1) % 3][k]
               for k in range(3)] for r in range(3)]
    twice = 2 * dot(v, h)
    upper = let_all([turned[r][k] + turned[k][r] - h[r] * v[k] - v[r] * h[k]
                     + (twice if r == k else ZERO) for r in range(3) for k in range(r, 3)])
    return ZERO, momentum[0], _symmetric(upper)


def _symmetric(upper):
    """A symmetric 3 × 3 matrix from its upper triangle (row by row)."""
    index = {(r, k): i for i, (r, k) in enumerate((r, k) for r in range(3) for k in range(r, 3))}
    return [[upper[index[(min(r, k), max(r, k))]] for k in range(3)] for r in range(3)]


def rate_times(rate, momentum, x):
    """B x = Ẏ x + x ×* p of a composite body with inertia rate Ẏ and momentum p."""
    return plus6(inertia_times(rate, x), force_cross(x, momentum))


def rate_transpose_times(rate, momentum, x):
    """Bᵀ x = Ẏ x − x ×* p (Ẏ is symmetric, (y ↦ y ×* p)ᵀ x = −x ×* p)."""
    return plus6(inertia_times(rate, x), times6(-1, force_cross(x, momentum)))


class FrameKinematics(NamedTuple):
    """The bodies' kinematics in one frame, positions from the first joint's origin.

    Axes z_k, joint origins o_k, centres of mass c_k, inertias R_k I_k R_kᵀ (about c_k), and
    gravity g0.
    """

    axes: list
    origins: list
    coms: list
    inertias: list
    gravity: list


# The frames the algorithm can work in: the URDF root's, or the first body's.
FRAMES = ("world", "first body")


# Entries of a rotation below this are round-off of an exact zero (cos(π/2) = 6.1e-17 for a
# URDF's rpy="1.5707963267948966"): written as 0, they fold away and keep frames sparse; the
# rotation changes by less than its own round-off.
ROUND_OFF = 1e-15


def rotation_matrix(values) -> list[list]:
    """A rotation's entries as constants, round-off of exact zeros and ±1 made exact."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError, RuntimeError):  # a parametric rotation keeps its symbols
        return matrix(values)
    snapped = np.where(np.abs(array) < ROUND_OFF, 0.0, array)
    snapped = np.where(np.abs(np.abs(snapped) - 1.0) < ROUND_OFF, np.sign(snapped), snapped)
    return matrix(snapped)


def frame_kinematics(chain: Chain, cos_sin: dict, q: list, let_all,
                     frame: str = "world") -> FrameKinematics:
    """The kinematics of every body in ``frame`` (one of :data:`FRAMES`).

    Every result of the algorithm is a scalar (a torque, or its derivative), the same in any
    frame all its vectors share. The first body's frame saves the first joint's rotation
    from every vector (gravity turns instead: a constant for a vertical first axis).
    """
    # The first body's frame needs every other body below it: a tree with several joints on
    # the base is written in the world frame.
    first_body = frame == FRAMES[1] and chain.children(-1) == [0]
    base_rotation = (matrix(np.eye(3)) if first_body else rotation_matrix(chain.base_rotation))
    # o_0, from which the other joints on the base are placed (no joints: none is)
    first_offset = vector(chain.joints[0].origin_translation) if chain.joints else [ZERO] * 3
    frames: list[tuple] = []
    axes, origins, coms, inertias = [], [], [], []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        parent = chain.parent(i)
        rotation, position = frames[parent] if parent >= 0 else (base_rotation, None)
        # The first body's frame is its joint's (turned by q_0); o_0 is the origin.
        joint_rotation = (rotation if first_body and i == 0
                          else matmul(rotation, rotation_matrix(joint.origin_rotation)))
        if i == 0:
            origin = [ZERO] * 3
        elif position is None:  # another joint on the base: from o_0
            origin = let_all(matvec(rotation, [t - t0 for t, t0 in zip(
                vector(joint.origin_translation), first_offset)]))
        else:
            origin = let_all(add(matvec(rotation, vector(joint.origin_translation)), position))
        axis = let_all(matvec(joint_rotation, vector(joint.axis)))
        if joint.is_revolute:
            turn = axis_rotation(joint.axis, *cos_sin[i])
            rotation = (joint_rotation if first_body and i == 0 else
                        [let_all(row) for row in matmul(joint_rotation, turn)])
            position = origin
        else:
            rotation = [let_all(row) for row in joint_rotation]
            position = let_all(add(origin, scale(q[i], axis)))
        frames.append((rotation, position))
        coms.append(let_all(add(position, matvec(rotation, vector(body.inertia.com)))))
        rotated = matmul(matmul(rotation, matrix(body.inertia.inertia)), transpose(rotation))
        inertias.append(_symmetric(let_all([rotated[r][k] for r in range(3)
                                            for k in range(r, 3)])))
        axes.append(axis)
        origins.append(origin)
    return FrameKinematics(axes, origins, coms, inertias, _gravity(chain, cos_sin, let_all,
                                                                   first_body))


def _gravity(chain, cos_sin, let_all, first_body):
    """g0 in the root's frame, or in the first body's."""
    if not first_body:
        return vector(chain.gravity)
    first = chain.joints[0]
    base = matmul(rotation_matrix(chain.base_rotation), rotation_matrix(first.origin_rotation))
    if first.is_revolute:
        base = matmul(base, axis_rotation(first.axis, *cos_sin[0]))
    return let_all(transpose_times(base, vector(chain.gravity)))


def body_inertias(chain, kin: FrameKinematics, let_all):
    """Each body's spatial inertia (mass, h, I_O) about the origin."""
    inertias = []
    for i, body in enumerate(chain.bodies):
        mass = constant(body.inertia.mass)
        com = kin.coms[i]
        h = let_all(scale(mass, com))
        squared = dot(com, com)
        upper = [kin.inertias[i][r][k] + mass * ((squared if r == k else ZERO) - com[r] * com[k])
                 for r in range(3) for k in range(r, 3)]
        inertias.append((mass, h, _symmetric(let_all(upper))))
    return inertias


def joint_columns(chain, kin: FrameKinematics, let_all):
    """S_k of every joint."""
    columns = []
    for k, joint in enumerate(chain.joints):
        z = kin.axes[k]
        if joint.is_revolute:
            columns.append((let_all(cross(kin.origins[k], z)), z))
        else:
            columns.append((z, [ZERO] * 3))
    return columns


def forward_pass(chain, kin: FrameKinematics, let_all, columns, inertias, dq, ddq):
    """Base to tip: V_k, A_k, and each body's force f_k, inertia rate Ẏ_k and momentum p_k.

    Each body's velocity and acceleration follow from its parent body's.
    """
    base = (ZERO6, ([-x for x in kin.gravity], [ZERO] * 3))
    motions: list[tuple] = []
    rates, accelerations, forces, inertia_rates, momenta = [], [], [], [], []
    for k in range(chain.dof):
        parent = chain.parent(k)
        velocity, acceleration = motions[parent] if parent >= 0 else base
        column = columns[k]
        rate = let6(let_all, motion_cross(velocity, column))
        accelerations.append(let6(let_all, plus6(motion_cross(acceleration, column),
                                                 motion_cross(velocity, rate))))
        velocity = let6(let_all, plus6(velocity, times6(dq[k], column)))
        acceleration = let6(let_all, plus6(acceleration, plus6(times6(ddq[k], column),
                                                               times6(dq[k], rate))))
        motions.append((velocity, acceleration))
        inertia = inertias[k]
        momentum = let6(let_all, inertia_times(inertia, velocity))
        forces.append(let6(let_all, plus6(inertia_times(inertia, acceleration),
                                          force_cross(velocity, momentum))))
        inertia_rates.append(inertia_rate(inertia, velocity, momentum, let_all))
        momenta.append(momentum)
        rates.append(rate)
    return rates, accelerations, forces, inertia_rates, momenta


def let6(let_all, a):
    """A 6-vector with each entry named."""
    return unflat(let_all(flat(a)))


def rnea_derivatives(chain, program, inputs: tuple[dict, list], dq, ddq,
                     frame: str = "world") -> tuple:
    """(∂τ/∂q, ∂τ/∂dq, M, τ) of the rigid bodies: n × n (rows of program symbols), and n.

    τ_j = S_j · Fc_j, the inverse dynamics of the same recursion (program symbols too).

    ``inputs``: the program's (cos_sin, q) of the joints (:class:`EquationsOfMotion`'s);
    ``dq``, ``ddq``: the velocities and accelerations (zeros give ∂g/∂q as the first matrix);
    ``frame``: where the vectors are written (:data:`FRAMES`), which changes only the cost.
    """
    n = chain.dof

    def let_all(values):
        return [program.let(v, track=False) for v in values]

    kin = frame_kinematics(chain, *inputs, let_all, frame)

    def let(value):
        return program.let(value, track=False)

    columns = joint_columns(chain, kin, let_all)
    inertias = body_inertias(chain, kin, let_all)
    rates, a_rates, forces, inertia_rates, momenta = forward_pass(chain, kin, let_all, columns,
                                                                  inertias, dq, ddq)
    dq_rates = [times6(2, r) for r in rates]
    d_q, d_dq, M = ([[ZERO] * n for _ in range(n)] for _ in range(3))
    tau = [ZERO] * n
    below: list[list] = [[] for _ in range(n)]  # each body's children's composites
    df_q, df_dq, df_a = [None] * n, [None] * n, [None] * n
    for j in range(n - 1, -1, -1):
        parts = (inertias[j], inertia_rates[j], momenta[j], forces[j])
        composite = parts
        if below[j]:
            children = below[j][0]
            for other in below[j][1:]:
                children = _sum_composite(children, other, let_all)
            composite = _sum_composite(children, parts, let_all)
        if chain.parent(j) >= 0:
            below[chain.parent(j)].append(composite)
        inertia, rate, momentum, total = composite
        column = columns[j]
        tau[j] = let(dot6(column, total))
        df_a[j] = let6(let_all, inertia_times(inertia, column))
        df_dq[j] = let6(let_all, plus6(rate_times(rate, momentum, column),
                                       inertia_times(inertia, dq_rates[j])))
        df_q[j] = let6(let_all, plus6(rate_times(rate, momentum, rates[j]),
                                      inertia_times(inertia, a_rates[j])))
        # Columns k in the subtree of j, then the joints supporting j: the other entries are
        # a tree's structural zeros.
        for k in chain.subtree(j):
            M[j][k] = M[k][j] = let(dot6(column, df_a[k]))
            d_dq[j][k] = let(dot6(column, df_dq[k]))
            d_q[j][k] = let(dot6(column, df_q[k]))
        df_q[j] = let6(let_all, plus6(df_q[j], force_cross(column, total)))
        row_b = let6(let_all, rate_transpose_times(rate, momentum, column))
        for k in chain.supports(j)[:-1]:
            d_q[j][k] = let(dot6(df_a[j], a_rates[k]) + dot6(row_b, rates[k]))
            d_dq[j][k] = let(dot6(df_a[j], dq_rates[k]) + dot6(row_b, columns[k]))
    return d_q, d_dq, M, tau


def _sum_inertia(a, b, let_all):
    upper = let_all([a[2][r][k] + b[2][r][k] for r in range(3) for k in range(r, 3)])
    return a[0] + b[0], let_all(add(a[1], b[1])), _symmetric(upper)


def _sum_composite(a, b, let_all):
    """(Y, Ẏ, p, f) of the bodies of a plus those of b."""
    return (_sum_inertia(a[0], b[0], let_all), _sum_inertia(a[1], b[1], let_all),
            let6(let_all, plus6(a[2], b[2])), let6(let_all, plus6(a[3], b[3])))
