"""The same Lagrangian equations of motion, organised for evaluation speed (method ``"fast"``).

:mod:`armdyn.symbolic.christoffel` sums C from Christoffel symbols of ∂M/∂q, an O(n³) sum of
large terms (≈ 15,000 operations for a 7-DoF arm after common-subexpression elimination).
The equations of motion are the same when written with the Jacobians' time derivatives
instead, which needs no ∂M/∂q at all:

* **C(q, dq)**, still the Christoffel matrix (Ṁ = C + Cᵀ, C_ij = Σ_k Γ_ijk dq_k):

      C = Σ_i m_i J_v_iᵀ J̇_v_i + J_w_iᵀ (I_i J̇_w_i + B(ω_i) J_w_i),
      B(ω) = ½ ([ω]× I − I [ω]× − [I ω]×),

  with I_i = R_i I_i R_iᵀ in the world frame and ω_i = J_w_i dq. The linear part is
  Christoffel because J_v_i is the Jacobian of a position; B is the
  Christoffel-consistent factorisation of the rotational term (Echeandía and
  Wensing, 2021; it is what Pinocchio's ``computeCoriolisMatrix`` implements).
  The tests check it against the Christoffel C entry by entry.

* **τ = M ddq + C dq + g** by d'Alembert's principle projected on the same
  Jacobians: τ_j = Σ_i J_v_i[:, j]·m_i (a_i − g0) + J_w_i[:, j]·(I_i α_i + ω_i × I_i ω_i),
  where a_i = J_v_i ddq + J̇_v_i dq and α_i = J_w_i ddq + J̇_w_i dq are the bodies'
  accelerations, computed recursively from base to tip, and the sums over i
  are suffix sums from tip to base. O(n) instead of O(n³). Every vector is kept
  in its own body's frame, where the inertia is constant and a joint's rotation is
  sparse (entries 0, ±1, cos q, sin q for axis-aligned joints): on UR5 this τ is
  ≈ 400 operations after elimination of common subexpressions, against ≈ 6,500 for
  M ddq + C dq + g from the Christoffel C.

* **M** = Σ_i m_i J_v_iᵀ J_v_i + J_w_iᵀ R_i I_i R_iᵀ J_w_i regrouped by body: the twist of
  joint a paired with the momentum the twist of joint b gives the composite body {i ≥ b}
  (suffix sums of mass, first moment and inertia), O(n²) pairings instead of O(n³)
  Jacobian products.

All are named symbols of a :class:`~armdyn.symbolic.program.Program` without derivative
tracking; g = ∂V/∂q is :func:`armdyn.symbolic.christoffel.gravity`, shared by both methods.
"""

from __future__ import annotations

from typing import NamedTuple

from armdyn.chain import Chain
from armdyn.symbolic.kinematics import Kinematics
from armdyn.symbolic.program import Program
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
    skew,
    sub,
    transpose_times,
    vector,
)


def _untracked(program: Program):
    """``let_all(values)``: each value named in ``program``, without derivatives."""
    def let_all(values):
        return [program.let(v, track=False) for v in values]
    return let_all


def _revolute(chain: Chain) -> list[bool]:
    return [joint.is_revolute for joint in chain.joints]


# --------------------------------------------------------------------------- M


def mass_matrix(chain: Chain, program: Program, kin: Kinematics) -> list:
    """M regrouped by composite bodies, O(n²).

    M_ab = Σ_{i ≥ b} (m_i J_v_i[:, a]·J_v_i[:, b] + J_w_i[:, a]·I_i J_w_i[:, b]) for a ≤ b is
    the twist of joint a paired with the momentum that the twist of joint b gives the
    composite body {i ≥ b}. Its mass m, first moment h = Σ m_i c_i and inertia about the
    world origin I_O = Σ I_i + m_i (|c_i|² 1 − c_i c_iᵀ) are suffix sums, so M costs O(n²)
    pairings of 3-vectors instead of O(n³) Jacobian products.
    """
    n, let_all, revolute = chain.dof, _untracked(program), _revolute(chain)
    mass, first, second = ZERO, [ZERO] * 3, [[ZERO] * 3 for _ in range(3)]
    momenta = [None] * n
    twists = []
    for j in range(n):
        z = kin.axes[j]
        twists.append((z, let_all(cross(kin.origins[j], z))) if revolute[j]
                      else ([ZERO] * 3, z))
    for i in range(n - 1, -1, -1):
        m_i = constant(chain.bodies[i].inertia.mass)
        c = kin.coms[i]
        mass = mass + m_i
        first = let_all(add(first, scale(m_i, c)))
        squared = dot(c, c)
        second = [[program.let(second[r][k] + kin.world_inertia(i, r, k)
                               + m_i * ((squared if r == k else ZERO) - c[r] * c[k]),
                               track=False) if r <= k else None for k in range(3)]
                  for r in range(3)]
        for r in range(3):
            for k in range(r):
                second[r][k] = second[k][r]
        omega, velocity = twists[i]
        # Momentum of the composite body {i' >= i} moving with the twist of joint i.
        linear = let_all(add(scale(mass, velocity), cross(omega, first)))
        angular = let_all(add(cross(first, velocity), [dot(second[r], omega) for r in range(3)]))
        momenta[i] = (linear, angular)
    M = [[ZERO] * n for _ in range(n)]
    for b in range(n):
        linear, angular = momenta[b]
        for a in range(b + 1):
            omega, velocity = twists[a]
            M[a][b] = M[b][a] = program.let(dot(omega, angular) + dot(velocity, linear),
                                            track=False)
    return M


# --------------------------------------------------------------------------- C


def coriolis(chain: Chain, program: Program, kin: Kinematics) -> list:
    """The Christoffel C = Σ_i m_i J_v_iᵀ J̇_v_i + J_w_iᵀ (I_i J̇_w_i + B(ω_i) J_w_i)."""
    let_all, revolute = _untracked(program), _revolute(chain)
    omegas, axis_rates, origin_velocities = _velocities(chain, kin, let_all, revolute)
    linear_rates = _linear_jacobian_rates(kin, axis_rates, origin_velocities, let_all, revolute)
    suffix_b = _rotational_coriolis_sums(program, kin, omegas)
    return _coriolis(chain, program, kin, linear_rates, axis_rates, suffix_b, revolute)


def _velocities(chain, kin, let_all, revolute):
    """ω_i of each body, ż_j, and v_o_j, the velocity of joint origin o_j.

    ż_j = ω_{j−1} × z_j (z_j is fixed in body j − 1); v_o_j (o_j is a point of body j − 1)
    comes from that of the previous body's frame origin p_{j−1}.
    """
    dq = kin.dq
    omegas, axis_rates, origin_velocities = [], [], []
    # The base does not move: its origin's position does not enter (ω = 0 there).
    omega, frame_velocity, previous = [ZERO] * 3, [ZERO] * 3, [ZERO] * 3
    for j in range(chain.dof):
        origin_velocity = let_all(add(frame_velocity, cross(omega, sub(kin.origins[j], previous))))
        origin_velocities.append(origin_velocity)
        axis_rates.append(let_all(cross(omega, kin.axes[j])))
        if revolute[j]:
            omega = let_all(add(omega, scale(dq[j], kin.axes[j])))
            frame_velocity = origin_velocity
        else:  # p_j = o_j + z_j q_j slides along z_j and turns with body j − 1
            frame_velocity = let_all(add(frame_velocity, add(
                cross(omega, sub(kin.positions[j], previous)), scale(dq[j], kin.axes[j]))))
        omegas.append(omega)
        previous = kin.positions[j]
    return omegas, axis_rates, origin_velocities


def _linear_jacobian_rates(kin, axis_rates, origin_velocities, let_all, revolute):
    """Columns j ≤ i of J̇_v_i.

    They are ż_j × (c_i − o_j) + z_j × (v_c_i − v_o_j) for a revolute joint, ż_j for a
    prismatic one, with the centre-of-mass velocity v_c_i = J_v_i dq.
    """
    n, dq = len(kin.coms), kin.dq
    com_velocities = [let_all([sum((kin.linear[i][j][r] * dq[j] for j in range(i + 1)), ZERO)
                               for r in range(3)]) for i in range(n)]
    linear_rates = []
    for i in range(n):
        columns = []
        for j in range(i + 1):
            if revolute[j]:
                lever = sub(kin.coms[i], kin.origins[j])
                relative = sub(com_velocities[i], origin_velocities[j])
                columns.append(let_all(add(cross(axis_rates[j], lever),
                                           cross(kin.axes[j], relative))))
            else:
                columns.append(axis_rates[j])
        linear_rates.append(columns)
    return linear_rates


def _b_matrix(kin, i, w):
    """B(ω_i) = ½ ([ω]× I − I [ω]× − [I ω]×) with I = R_i I_i R_iᵀ."""
    inertia_w = [sum((kin.world_inertia(i, r, c) * w[c] for c in range(3)), ZERO)
                 for r in range(3)]
    w_skew, iw_skew = skew(w), skew(inertia_w)
    out = []
    for r in range(3):
        row = []
        for c in range(3):
            wx_i = sum((w_skew[r][k] * kin.world_inertia(i, k, c) for k in range(3)), ZERO)
            i_wx = sum((kin.world_inertia(i, r, k) * w_skew[k][c] for k in range(3)), ZERO)
            row.append((wx_i - i_wx - iw_skew[r][c]) / 2)
        out.append(row)
    return out


def _rotational_coriolis_sums(program, kin, omegas):
    """S_j = Σ_{i ≥ j} B(ω_i), summed over bodies like the inertias."""
    n = len(omegas)
    suffix_b = [None] * n
    running = None
    for i in range(n - 1, -1, -1):
        current = _b_matrix(kin, i, omegas[i])
        running = [[program.let(current[r][c] + (running[r][c] if running else ZERO),
                                track=False) for c in range(3)] for r in range(3)]
        suffix_b[i] = running
    return suffix_b


def _coriolis(chain, program, kin, linear_rates, axis_rates, suffix_b, revolute):
    """C_ab = Σ_{i ≥ max(a,b)} m_i J_v_i[:, a]·J̇_v_i[:, b] + z_a·(Σ I_i) ż_b + z_a·S z_b."""
    n = chain.dof
    C = [[ZERO] * n for _ in range(n)]
    for a in range(n):
        for b in range(n):
            last = max(a, b)
            total = ZERO
            for i in range(last, n):
                mass = constant(chain.bodies[i].inertia.mass)
                total += mass * dot(kin.linear[i][a], linear_rates[i][b])
            if revolute[a]:
                za = kin.axes[a]
                rate_b = axis_rates[b] if revolute[b] else [ZERO] * 3
                inertia_rate = [sum((kin.inertia_below(last, r, c) * rate_b[c]
                                     for c in range(3)), ZERO) for r in range(3)]
                total += dot(za, inertia_rate)
                if revolute[b]:
                    zb = kin.axes[b]
                    total += sum((za[r] * suffix_b[last][r][c] * zb[c]
                                  for r in range(3) for c in range(3)), ZERO)
            C[a][b] = program.let(total, track=False)
    return C


# --------------------------------------------------------------------------- τ


def tau(chain: Chain, program: Program, kin: Kinematics) -> list:
    """τ by d'Alembert's principle with every vector in its own body's frame.

    There inertias are constant and joint rotations are sparse: accelerations and body wrenches
    go base to tip, then their totals tip to base, projected on each joint's axis.
    """
    let_all, revolute = _untracked(program), _revolute(chain)
    rotations, offsets, forces, moments = _body_wrenches(chain, kin, let_all, revolute)
    n = chain.dof
    torques = [ZERO] * n
    total_force, total_moment = [ZERO] * 3, [ZERO] * 3
    for j in range(n - 1, -1, -1):
        if j < n - 1:
            # The child's totals in this body's frame, moments about this body's origin.
            child_force = let_all(matvec(rotations[j + 1], total_force))
            child_moment = add(matvec(rotations[j + 1], total_moment),
                               cross(offsets[j + 1], child_force))
            total_force = let_all(add(forces[j], child_force))
            total_moment = let_all(add(moments[j], child_moment))
        else:
            total_force, total_moment = forces[j], moments[j]
        axis = vector(chain.joints[j].axis)
        torques[j] = program.let(dot(axis, total_moment if revolute[j] else total_force),
                                 track=False)
    return torques


def _body_wrenches(chain, kin, let_all, revolute):
    """Base to tip: each body's rotation, joint offset, and the force and moment its motion needs.

    In each body's frame: the rotation from the parent's frame, the joint offset, and the force
    m a_c and moment I α + ω × I ω + c × m a_c (about the body's origin) its motion needs;
    gravity enters as an upward acceleration −g0 of the base.
    """
    rotations, offsets, forces, moments = [], [], [], []
    for body, motion in zip(chain.bodies, body_motions(chain, kin, let_all)):
        omega, alpha, acceleration = motion.omega, motion.alpha, motion.acceleration
        com, inertia = vector(body.inertia.com), matrix(body.inertia.inertia)
        com_acceleration = add(acceleration, add(cross(alpha, com),
                                                 cross(omega, cross(omega, com))))
        force = let_all(scale(constant(body.inertia.mass), com_acceleration))
        moment = let_all(add(add(matvec(inertia, alpha), cross(omega, matvec(inertia, omega))),
                             cross(com, force)))
        rotations.append(motion.rotation)
        offsets.append(motion.offset)
        forces.append(force)
        moments.append(moment)
    return rotations, offsets, forces, moments


class BodyMotion(NamedTuple):
    """One body's motion in its own frame (see :func:`body_motions`)."""

    rotation: list
    offset: list
    omega: list
    alpha: list
    acceleration: list


def body_motions(chain: Chain, kin: Kinematics, let_all) -> list[BodyMotion]:
    """Base to tip: each body's frame, velocity and acceleration, in the body's own frame.

    Each :class:`BodyMotion` has the rotation from the parent's frame, the joint offset (the
    body's origin in the parent's frame), the angular velocity ω and acceleration α, and the
    acceleration of the body's origin with gravity entering as an upward acceleration −g0 of
    the base. ``let_all(values)`` names each value in the program.
    """
    dq, ddq, revolute = kin.dq, kin.ddq, _revolute(chain)
    omega, alpha = [ZERO] * 3, [ZERO] * 3
    acceleration = [-x for x in transpose_times(matrix(chain.base_rotation),
                                                vector(chain.gravity))]
    motions = []
    for i, joint in enumerate(chain.joints):
        axis = vector(joint.axis)
        origin_rotation = matrix(joint.origin_rotation)
        offset = vector(joint.origin_translation)  # child origin in the parent frame
        if revolute[i]:
            c_i, s_i = kin.cos_sin[i]
            rotation = [let_all(row) for row in
                        matmul(origin_rotation, axis_rotation(joint.axis, c_i, s_i))]
        else:
            rotation = origin_rotation
            slide = matvec(origin_rotation, axis)  # the axis in the parent frame
            offset = let_all(add(offset, scale(kin.q[i], slide)))
        # Acceleration of the child origin as a point of the parent body, parent frame.
        moved = add(acceleration, add(cross(alpha, offset), cross(omega, cross(omega, offset))))
        if not revolute[i]:
            moved = add(moved, add(scale(2 * dq[i], cross(omega, slide)), scale(ddq[i], slide)))
        acceleration = let_all(transpose_times(rotation, moved))
        omega_in = let_all(transpose_times(rotation, omega))
        alpha_in = transpose_times(rotation, alpha)
        if revolute[i]:
            omega = let_all(add(omega_in, scale(dq[i], axis)))
            alpha = let_all(add(alpha_in, add(scale(ddq[i], axis),
                                              cross(omega_in, scale(dq[i], axis)))))
        else:
            omega, alpha = omega_in, let_all(alpha_in)
        motions.append(BodyMotion(rotation, offset, omega, alpha, acceleration))
    return motions
