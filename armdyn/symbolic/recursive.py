"""The same Lagrangian equations of motion, organised for evaluation speed (method ``"fast"``).

:mod:`armdyn.symbolic.christoffel` sums C from Christoffel symbols of ∂M/∂q, an O(n³) sum of
large terms (≈ 15,000 operations for a 7-DoF arm after common-subexpression elimination).
The equations of motion are the same when written with the Jacobians' time derivatives
instead, which needs no ∂M/∂q at all:

* **C(q, dq)**, still the Christoffel matrix (Ṁ = C + Cᵀ, C_ij = Σ_k Γ_ijk dq_k), from the
  bodies' spatial velocities and composite bodies in the world frame: C = Σ_i J_iᵀ (B_i J_i +
  I_i J̇_i) with the spatial Jacobians J_i and B_i the Christoffel-consistent factorisation of
  a body's v ×* I v (Echeandía and Wensing, 2021; what Pinocchio's ``computeCoriolisMatrix``
  implements), summed from the tip so that each entry costs O(1): O(n²) instead of the O(n³)
  Jacobian sums (≈ 30,000 operations instead of 128,000 for a general 30-joint arm). The
  tests check it against the Christoffel C entry by entry.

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

* **g** = ∂V/∂q from the same composite bodies' masses and first moments, O(n) (the
  Christoffel method sums the Jacobian columns instead, O(n²)).

All are named symbols of a :class:`~armdyn.symbolic.program.Program` without derivative
tracking.
"""

from __future__ import annotations

from typing import Any, NamedTuple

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


class Composite(NamedTuple):
    """The composite body {i' ≥ i} about the world origin: its spatial inertia's entries.

    Attributes:
        mass: Σ m_i'; first: the first moment h = Σ m_i' c_i';
        second: I_O = Σ I_i' + m_i' (|c_i'|² 1 − c_i' c_i'ᵀ), the inertia about the origin
            (a full 3 × 3 list of lists, symmetric).
    """

    mass: Any  # a SymEngine expression
    first: list
    second: list

    def momentum(self, twist) -> tuple[list, list]:
        """(linear, angular about the origin) momentum of the composite moving with ``twist``.

        ``twist`` = (ω, v_O): angular velocity and velocity of the body point at the origin.
        """
        omega, velocity = twist
        linear = add(scale(self.mass, velocity), cross(omega, self.first))
        angular = add(cross(self.first, velocity), matvec(self.second, omega))
        return linear, angular


def joint_twists(chain: Chain, program: Program, kin: Kinematics) -> list:
    """Ψ_j = (z_j, o_j × z_j) of a revolute joint, (0, z_j) of a prismatic one.

    Each is the twist (ω, v_O) per unit joint rate in the world frame: the column of the
    spatial Jacobian of every body from joint j on.
    """
    let_all = _untracked(program)
    return [(kin.axes[j], let_all(cross(kin.origins[j], kin.axes[j]))) if revolute
            else ([ZERO] * 3, kin.axes[j]) for j, revolute in enumerate(_revolute(chain))]


def composites(chain: Chain, program: Program, kin: Kinematics) -> list[Composite]:
    """The :class:`Composite` of every body's subtree (sums from the leaves), named in ``program``.

    On a serial chain the subtree of body i is {i' ≥ i}: suffix sums from the tip.
    """
    let_all = _untracked(program)
    out: list[Any] = [None] * chain.dof  # each body's Composite, filled tip to base
    below: list[Any] = [None] * chain.dof  # the sum of each body's children's composites
    for i in range(chain.dof - 1, -1, -1):
        mass, first, second = below[i] or (ZERO, [ZERO] * 3, [[ZERO] * 3 for _ in range(3)])
        m_i = constant(chain.bodies[i].inertia.mass)
        c = kin.coms[i]
        mass = mass + m_i
        first = let_all(add(first, scale(m_i, c)))
        squared = dot(c, c)
        upper = [[program.let(second[r][k] + kin.world_inertia(i, r, k)
                              + m_i * ((squared if r == k else ZERO) - c[r] * c[k]),
                              track=False) if r <= k else None for k in range(3)]
                 for r in range(3)]
        second = [[upper[min(r, k)][max(r, k)] for k in range(3)] for r in range(3)]
        out[i] = Composite(mass, first, second)
        parent = chain.parent(i)
        if parent >= 0:
            below[parent] = out[i] if below[parent] is None else _sum_composites(
                below[parent], out[i], program)
    return out


def _sum_composites(a: Composite, b: Composite, program: Program) -> Composite:
    """The composite of two bodies' subtrees (siblings on a tree), named in ``program``."""
    let_all = _untracked(program)
    upper = [[program.let(a.second[r][k] + b.second[r][k], track=False) if r <= k else None
              for k in range(3)] for r in range(3)]
    return Composite(a.mass + b.mass, let_all(add(a.first, b.first)),
                     [[upper[min(r, k)][max(r, k)] for k in range(3)] for r in range(3)])


def mass_matrix(chain: Chain, program: Program, kin: Kinematics) -> list:
    """M regrouped by composite bodies, O(n²).

    M_ab = Σ_{i ≥ b} (m_i J_v_i[:, a]·J_v_i[:, b] + J_w_i[:, a]·I_i J_w_i[:, b]) for a ≤ b is
    the twist of joint a paired with the momentum that the twist of joint b gives the
    composite body {i ≥ b} (:class:`Composite`: suffix sums of mass, first moment and inertia;
    on a tree the subtree of b, and M_ab = 0 unless a supports b), so M costs O(n²)
    pairings of 3-vectors instead of O(n³) Jacobian products.
    """
    n, let_all = chain.dof, _untracked(program)
    twists = joint_twists(chain, program, kin)
    momenta = [tuple(let_all(part) for part in composite.momentum(twists[i]))
               for i, composite in enumerate(composites(chain, program, kin))]
    M = [[ZERO] * n for _ in range(n)]
    for b in range(n):
        linear, angular = momenta[b]
        for a in chain.supports(b):  # the other entries are a tree's structural zeros
            omega, velocity = twists[a]
            M[a][b] = M[b][a] = program.let(dot(omega, angular) + dot(velocity, linear),
                                            track=False)
    return M


# --------------------------------------------------------------------------- g


def gravity(chain: Chain, program: Program, kin: Kinematics) -> list:
    """The gravity torques g = ∂V/∂q from the composite bodies' masses and first moments, O(n).

    g_j = −Σ_{i ≥ j} m_i J_v_i[:, j]·g0 is −(z_j × (h − m o_j))·g0 for a revolute joint and
    −m z_j·g0 for a prismatic one, with m and h = Σ m_i c_i of the composite body {i ≥ j}:
    the same g as :func:`armdyn.symbolic.christoffel.gravity` without its n²/2 Jacobian columns.
    """
    g0 = vector(chain.gravity)
    out = []
    for j, (body, revolute) in enumerate(zip(composites(chain, program, kin), _revolute(chain))):
        z = kin.axes[j]
        if revolute:
            lever = [h - body.mass * o for h, o in zip(body.first, kin.origins[j])]
            out.append(program.let(-dot(cross(z, lever), g0), track=False))
        else:
            out.append(program.let(-body.mass * dot(z, g0), track=False))
    return out


# --------------------------------------------------------------------------- C


def coriolis(chain: Chain, program: Program, kin: Kinematics) -> list:
    """The Christoffel C from the bodies' spatial velocities and composite bodies, O(n²).

    In the world frame at the origin, with Ψ_j the twist of joint j (:func:`joint_twists`),
    v_i = Σ_{j ≤ i} Ψ_j dq_j the spatial velocity of body i and Ψ̇_j = v_{j−1} × Ψ_j:

        C = Σ_i J_iᵀ (B_i J_i + I_i J̇_i),   B_i = ½ ((v_i ×*) I_i + (I_i v_i)×̄ − I_i (v_i ×))

    (Echeandía and Wensing, 2021: the Christoffel-consistent factorisation of a body's
    v ×* I v; Pinocchio's ``computeCoriolisMatrix``). A body's B has only two non-zero
    blocks, B_ωω = ½([ω]× I_c − I_c [ω]× − [I_c ω]×) − [c]× [p]× and B_vω = −[p]×, with I_c
    its inertia about its centre of mass c and p = m v_c its momentum. Summed from the tip
    (B̄_b, Ī_b of the composite body {i ≥ b}):

        C_ab = Ψ_a · (B̄_b Ψ_b + Ī_b Ψ̇_b)           for a ≤ b,
        C_ab = (B̄_aᵀ Ψ_a) · Ψ_b + (Ī_a Ψ_a) · Ψ̇_b    for a > b,

    O(1) per entry.
    """
    n, let_all = chain.dof, _untracked(program)
    twists = joint_twists(chain, program, kin)
    velocities = _spatial_velocities(chain, kin, twists, let_all)
    # Ψ̇_j = v_λ(j) × Ψ_j, λ(j) the parent body (the base does not move);
    # v × (s, t) = (ω × s, v_O × s + ω × t).
    rates = []
    for j, (s, t) in enumerate(twists):
        parent = chain.parent(j)
        if parent < 0:
            rates.append(([ZERO] * 3, [ZERO] * 3))
            continue
        omega, v_o = velocities[parent]
        rates.append((let_all(cross(omega, s)), let_all(add(cross(v_o, s), cross(omega, t)))))
    bodies = composites(chain, program, kin)
    sums = _coriolis_sums(chain, program, kin, velocities)
    C = [[ZERO] * n for _ in range(n)]
    for b in range(n):
        (s_b, t_b), (b_omega, momentum) = twists[b], sums[b]
        # B̄_b Ψ_b + Ī_b Ψ̇_b, whose pairing with Ψ_a gives column b above the diagonal.
        linear, angular = bodies[b].momentum(rates[b])
        top = let_all(add(matvec(b_omega, s_b), angular))
        bottom = let_all(add(cross(s_b, momentum), linear))
        supports = chain.supports(b)  # the other entries are a tree's structural zeros
        for a in supports:
            s_a, t_a = twists[a]
            C[a][b] = program.let(dot(s_a, top) + dot(t_a, bottom), track=False)
        if len(supports) == 1:
            continue
        # B̄_bᵀ Ψ_b (its linear part is zero) and Ī_b Ψ_b, which give row b left of it.
        back = let_all(add(transpose_times(b_omega, s_b), cross(momentum, t_b)))
        linear, angular = (let_all(part) for part in bodies[b].momentum(twists[b]))
        for a in supports[:-1]:
            (s_a, _), (rate_s, rate_t) = twists[a], rates[a]
            C[b][a] = program.let(dot(back, s_a) + dot(angular, rate_s) + dot(linear, rate_t),
                                  track=False)
    return C


def _spatial_velocities(chain, kin, twists, let_all) -> list:
    """(ω_i, v_O_i) = Σ_{j supports i} Ψ_j dq_j of every body.

    ω_i is its angular velocity, v_O_i the velocity of its point at the origin.
    """
    out: list[tuple[list, list]] = []
    for i, ((s, t), rate) in enumerate(zip(twists, kin.dq)):
        parent = chain.parent(i)
        omega, v_o = out[parent] if parent >= 0 else ([ZERO] * 3, [ZERO] * 3)
        out.append((let_all(add(omega, scale(rate, s))), let_all(add(v_o, scale(rate, t)))))
    return out


def _coriolis_sums(chain, program, kin, velocities) -> list:
    """(B̄_ωω, p̄) of every composite body: sums over its subtree of B_ωω and of the momenta m v_c.

    B_ωω = ½([ω]× I_c + ([ω]× I_c)ᵀ − [I_c ω]×) + (c·p) 1 − p cᵀ for each body (I_c
    symmetric makes the first part the symmetric part of [ω]× I_c).
    """
    let_all = _untracked(program)
    sums: list[Any] = [None] * chain.dof  # each body's (B̄_ωω, p̄), filled tip to base
    below: list[Any] = [None] * chain.dof  # the sums of each body's children's subtrees
    for i in range(chain.dof - 1, -1, -1):
        total, momentum = below[i] or (None, [ZERO] * 3)
        omega, v_o = velocities[i]
        c = kin.coms[i]
        inertia = [[kin.world_inertia(i, r, k) for k in range(3)] for r in range(3)]
        p = let_all(scale(constant(chain.bodies[i].inertia.mass), add(v_o, cross(omega, c))))
        turned = [let_all(row) for row in matmul(skew(omega), inertia)]
        spin = skew(matvec(inertia, omega))
        along = dot(c, p)
        body = [[(turned[r][k] + turned[k][r] - spin[r][k]) / 2
                 + (along if r == k else ZERO) - p[r] * c[k] for k in range(3)] for r in range(3)]
        total = [[program.let(body[r][k] + (total[r][k] if total else ZERO), track=False)
                  for k in range(3)] for r in range(3)]
        momentum = let_all(add(momentum, p))
        sums[i] = (total, momentum)
        parent = chain.parent(i)
        if parent >= 0:
            if below[parent] is None:
                below[parent] = sums[i]
            else:
                other, other_momentum = below[parent]
                below[parent] = ([[program.let(other[r][k] + total[r][k], track=False)
                                   for k in range(3)] for r in range(3)],
                                 let_all(add(other_momentum, momentum)))
    return sums


# --------------------------------------------------------------------------- τ


def tau(chain: Chain, program: Program, kin: Kinematics) -> list:
    """τ by d'Alembert's principle with every vector in its own body's frame.

    There inertias are constant and joint rotations are sparse: accelerations and body wrenches
    go base to tip, then their totals tip to base (each body's into its parent's), projected
    on each joint's axis.
    """
    let_all, revolute = _untracked(program), _revolute(chain)
    rotations, offsets, forces, moments = _body_wrenches(chain, kin, let_all, revolute)
    n = chain.dof
    torques = [ZERO] * n
    # Per body, its children's totals in its frame, moments about its origin.
    from_children: list[list] = [[] for _ in range(n)]
    for j in range(n - 1, -1, -1):
        if from_children[j]:
            force, moment = forces[j], moments[j]
            for child_force, child_moment in from_children[j]:
                force, moment = add(force, child_force), add(moment, child_moment)
            total_force, total_moment = let_all(force), let_all(moment)
        else:
            total_force, total_moment = forces[j], moments[j]
        axis = vector(chain.joints[j].axis)
        torques[j] = program.let(dot(axis, total_moment if revolute[j] else total_force),
                                 track=False)
        parent = chain.parent(j)
        if parent >= 0:
            child_force = let_all(matvec(rotations[j], total_force))
            child_moment = add(matvec(rotations[j], total_moment),
                               cross(offsets[j], child_force))
            from_children[parent].append((child_force, child_moment))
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

    Each body's motion follows from its parent body's (:meth:`Chain.parent`). Each
    :class:`BodyMotion` has the rotation from the parent's frame, the joint offset (the
    body's origin in the parent's frame), the angular velocity ω and acceleration α, and the
    acceleration of the body's origin with gravity entering as an upward acceleration −g0 of
    the base. ``let_all(values)`` names each value in the program.
    """
    dq, ddq, revolute = kin.dq, kin.ddq, _revolute(chain)
    base_acceleration = [-x for x in transpose_times(matrix(chain.base_rotation),
                                                     vector(chain.gravity))]
    motions: list[BodyMotion] = []
    for i, joint in enumerate(chain.joints):
        parent = chain.parent(i)
        if parent < 0:
            omega, alpha, acceleration = [ZERO] * 3, [ZERO] * 3, base_acceleration
        else:
            omega, alpha = motions[parent].omega, motions[parent].alpha
            acceleration = motions[parent].acceleration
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
