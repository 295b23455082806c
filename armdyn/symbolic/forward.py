"""Forward dynamics ddq = M⁻¹ (τ − C dq − g) by the articulated-body algorithm, O(n).

Featherstone's three passes, every spatial quantity in its own body's frame at the body's
origin (as τ in :mod:`armdyn.symbolic.recursive`), motion vectors (ω, v) and force vectors
(n, f) as pairs of 3-vectors, a 6 × 6 inertia as its blocks (A, B, C) with
n = A ω + B v, f = Bᵀ ω + C v (A, C symmetric):

1. base to tip: the velocity v_i = X_i v_λ(i) + S_i dq_i (λ(i) the parent body, i − 1 on a
   serial chain), its bias acceleration c_i = v_i × S_i dq_i and bias force
   p_i = v_i ×* I_i v_i;
2. tip to base: U_i = I^A_i S_i, D_i = S_iᵀ U_i, u_i = τ_i − S_iᵀ p^A_i, and the parent
   receives X_iᵀ (I^A_i − U_i U_iᵀ / D_i) X_i and X_iᵀ (p^A_i + I^a_i c_i + U_i u_i / D_i);
3. base to tip: a'_i = X_i a_λ(i) + c_i, ddq_i = (u_i − U_iᵀ a'_i) / D_i,
   a_i = a'_i + S_i ddq_i, with gravity as an upward acceleration −g0 of the base.

On a tree each body's articulated inertia collects all its children's, and the pivots are
those of the branch-induced sparse factorisation of M (Featherstone's LTL): no fill-in.

The pivots D_i are those of a factorisation M = Lᵀ D L (L unit triangular): all positive
exactly when M is positive definite. Joint armature adds to D_i, friction subtracts from u_i.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import symengine as se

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
    transpose,
    transpose_times,
    vector,
)


class Forward(NamedTuple):
    """The articulated-body forward dynamics as program expressions.

    Attributes:
        ddq: n joint accelerations, functions of q, dq and of the ``ddq`` input symbols, which
            stand for τ here (the kernel's third argument).
        pivots: n pivots D_i (positive exactly when M is positive definite).
    """

    ddq: list
    pivots: list


class _Joint(NamedTuple):
    rotation: list   # R: child frame → parent frame
    offset: list     # the child origin in the parent frame
    motion: tuple    # S_i: (angular, linear) in the child frame


def forward_dynamics(chain: Chain, program: Program, kin: Kinematics,
                     joint_terms=None) -> Forward | None:
    """ddq(q, dq, τ) by the articulated-body algorithm (τ: the ``kin.ddq`` symbols).

    None when a pivot D_i is zero whatever the state (M singular everywhere, e.g. a last body
    that is a point mass on its joint's axis): forward dynamics is then left to a solve on M,
    which reports the singular M at run time.
    """
    let_all = _let_all(program)
    joints = _joints(chain, kin, let_all)
    biases, forces = _velocity_pass(chain, kin, joints, let_all)
    projections = _articulated_pass(chain, kin, joints, biases, forces, joint_terms, program)
    if projections is None:
        return None
    return _acceleration_pass(chain, kin, joints, biases, projections, program)


def _let_all(program: Program):
    def let_all(values):
        return [program.let(v, track=False) for v in values]
    return let_all


def _joints(chain, kin, let_all) -> list[_Joint]:
    out = []
    for i, joint in enumerate(chain.joints):
        axis = vector(joint.axis)
        origin_rotation = matrix(joint.origin_rotation)
        offset = vector(joint.origin_translation)
        if joint.is_revolute:
            c_i, s_i = kin.cos_sin[i]
            rotation = [let_all(row) for row in
                        matmul(origin_rotation, axis_rotation(joint.axis, c_i, s_i))]
            motion = (axis, [ZERO] * 3)
        else:
            rotation = origin_rotation
            offset = let_all(add(offset, scale(kin.q[i], matvec(origin_rotation, axis))))
            motion = ([ZERO] * 3, axis)
        out.append(_Joint(rotation, offset, motion))
    return out


def _to_child(joint: _Joint, motion) -> tuple[list, list]:
    """X_i m: a motion vector of the parent's frame in the child's."""
    omega, v = motion
    return (transpose_times(joint.rotation, omega),
            transpose_times(joint.rotation, add(v, cross(omega, joint.offset))))


def _cross_motion(a, b) -> tuple[list, list]:
    """The cross product a × b of motion vectors."""
    return cross(a[0], b[0]), add(cross(a[0], b[1]), cross(a[1], b[0]))


def _rigid_inertia(body) -> tuple[list, list, list]:
    """(A, B, C) of a body about its frame's origin: I_c − m[c]×², m[c]×, m 1."""
    m = constant(body.inertia.mass)
    c, inertia = vector(body.inertia.com), matrix(body.inertia.inertia)
    cx = skew(c)
    squared = matmul(cx, cx)
    first = [[m * x for x in row] for row in cx]
    return ([[inertia[r][k] - m * squared[r][k] for k in range(3)] for r in range(3)], first,
            [[m if r == k else ZERO for k in range(3)] for r in range(3)])


def _apply(inertia, motion) -> tuple[list, list]:
    """I m: (A ω + B v, Bᵀ ω + C v)."""
    a, b, c = inertia
    omega, v = motion
    return (add(matvec(a, omega), matvec(b, v)), add(transpose_times(b, omega), matvec(c, v)))


def _velocity_pass(chain, kin, joints, let_all):
    """Base to tip: c_i = v_i × S_i dq_i and p_i = v_i ×* I_i v_i of every body."""
    biases, forces, velocities = [], [], []
    for i, (joint, body) in enumerate(zip(joints, chain.bodies)):
        parent = chain.parent(i)
        velocity = velocities[parent] if parent >= 0 else ([ZERO] * 3, [ZERO] * 3)
        rate = (scale(kin.dq[i], joint.motion[0]), scale(kin.dq[i], joint.motion[1]))
        moved = _to_child(joint, velocity)
        velocity = (let_all(add(moved[0], rate[0])), let_all(add(moved[1], rate[1])))
        velocities.append(velocity)
        biases.append(tuple(let_all(part) for part in _cross_motion(velocity, rate)))
        n, f = _apply(_rigid_inertia(body), velocity)
        omega, v = velocity
        forces.append((let_all(add(cross(omega, n), cross(v, f))), let_all(cross(omega, f))))
    return biases, forces


class _Projection(NamedTuple):
    force: tuple   # U_i = I^A_i S_i
    inverse: object  # 1 / D_i
    pivot: object  # D_i
    torque: object  # u_i = τ_i − S_iᵀ p^A_i (− friction)


def _articulated_pass(chain, kin, joints, biases, forces, joint_terms,
                      program) -> list[_Projection] | None:
    """Tip to base: U_i, D_i, u_i of every joint, the articulated inertias summed into parents.

    None when a pivot is exactly zero.
    """
    def let(e):
        return program.let(e, track=False)

    n = chain.dof
    inertias = [_rigid_inertia(body) for body in chain.bodies]
    bias_forces = [tuple(part) for part in forces]
    out: list[Any] = [None] * n  # each joint's _Projection, filled tip to base
    for i in range(n - 1, -1, -1):
        joint, inertia = joints[i], inertias[i]
        u_force = tuple(program.let(x, track=False) for x in
                        sum(_apply(inertia, joint.motion), []))
        u_force = (list(u_force[:3]), list(u_force[3:]))
        pivot = dot(joint.motion[0], u_force[0]) + dot(joint.motion[1], u_force[1])
        torque = kin.ddq[i] - dot(joint.motion[0], bias_forces[i][0]) \
            - dot(joint.motion[1], bias_forces[i][1])
        pivot, torque = _joint_terms(joint_terms, i, kin, pivot, torque)
        pivot, torque = let(pivot), let(torque)
        if pivot == 0:
            return None
        inverse = let(1 / pivot)
        out[i] = _Projection(u_force, inverse, pivot, torque)
        parent = chain.parent(i)
        if parent < 0:
            continue
        articulated = _minus_outer(inertia, u_force, inverse, let)
        pushed = _apply(articulated, biases[i])
        weight = let(torque * inverse)
        parent_force = tuple([let(p + q + weight * u) for p, q, u in zip(bias, push, uf)]
                             for bias, push, uf in zip(bias_forces[i], pushed, u_force))
        bias_forces[parent] = _add_force(bias_forces[parent],
                                         _force_to_parent(joint, parent_force), let)
        inertias[parent] = _add_inertia(inertias[parent], _inertia_to_parent(joint, articulated,
                                                                             let), let)
    return out


def _joint_terms(terms, i, kin, pivot, torque):
    """D_i + Ia_i and u_i − fv_i dq_i − fc_i sign(dq_i)."""
    if not terms:
        return pivot, torque
    if terms.armature is not None and terms.armature[i]:
        pivot = pivot + constant(terms.armature[i])
    if terms.viscous is not None and terms.viscous[i]:
        torque = torque - constant(terms.viscous[i]) * kin.dq[i]
    if terms.coulomb is not None and terms.coulomb[i]:
        torque = torque - constant(terms.coulomb[i]) * se.sign(kin.dq[i])
    return pivot, torque


def _minus_outer(inertia, u_force, inverse, let):
    """I^A − U Uᵀ / D, as blocks (named)."""
    a, b, c = inertia
    top, bottom = u_force
    scaled_top, scaled_bottom = scale(inverse, top), scale(inverse, bottom)
    return (_symmetric(lambda r, k: a[r][k] - scaled_top[r] * top[k], let),
            [[let(b[r][k] - scaled_top[r] * bottom[k]) for k in range(3)] for r in range(3)],
            _symmetric(lambda r, k: c[r][k] - scaled_bottom[r] * bottom[k], let))


def _symmetric(entry, let) -> list:
    """A symmetric 3 × 3 from ``entry(r, k)`` of its upper triangle, each entry named once."""
    upper = {(r, k): let(entry(r, k)) for r in range(3) for k in range(r, 3)}
    return [[upper[min(r, k), max(r, k)] for k in range(3)] for r in range(3)]


def _inertia_to_parent(joint, inertia, let):
    """Xᵀ I X in the parent's frame: (A' + [r]B'ᵀ − B_p[r], B_p = B' + [r]C', C')."""
    a, b, c = inertia
    rotation, offset = joint.rotation, joint.offset

    def rotate(block):
        return matmul(matmul(rotation, block), transpose(rotation))

    a1 = _symmetric(lambda r, k, m=rotate(a): m[r][k], let)
    b1 = [[let(x) for x in row] for row in rotate(b)]
    c1 = _symmetric(lambda r, k, m=rotate(c): m[r][k], let)
    rx = skew(offset)
    b2 = [[let(x) for x in row] for row in
          [add(b1[r], [dot(rx[r], [c1[j][k] for j in range(3)]) for k in range(3)])
           for r in range(3)]]
    rb = matmul(rx, transpose(b1))
    br = matmul(b2, rx)
    a2 = _symmetric(lambda r, k: a1[r][k] + rb[r][k] - br[r][k], let)
    return a2, b2, c1


def _force_to_parent(joint, force):
    """Xᵀ f: a force of the child's frame in the parent's (moment about the parent's origin)."""
    n, f = force
    moved = matvec(joint.rotation, f)
    return add(matvec(joint.rotation, n), cross(joint.offset, moved)), moved


def _add_force(a, b, let):
    return tuple([let(x + y) for x, y in zip(p, q)] for p, q in zip(a, b))


def _add_inertia(a, b, let):
    return tuple([[let(x + y) for x, y in zip(ra, rb)] for ra, rb in zip(p, q)]
                 for p, q in zip(a, b))


def _acceleration_pass(chain, kin, joints, biases, projections, program) -> Forward:
    """Base to tip: a'_i = X_i a_λ(i) + c_i, ddq_i = (u_i − U_iᵀ a'_i) / D_i."""
    def let(e):
        return program.let(e, track=False)

    base = ([ZERO] * 3, [-x for x in transpose_times(matrix(chain.base_rotation),
                                                     vector(chain.gravity))])
    ddq: list[Any] = []
    accelerations: list[tuple[list, list]] = []
    for i, joint in enumerate(joints):
        parent = chain.parent(i)
        moved = _to_child(joint, accelerations[parent] if parent >= 0 else base)
        bias = biases[i]
        prime = ([let(x + y) for x, y in zip(moved[0], bias[0])],
                 [let(x + y) for x, y in zip(moved[1], bias[1])])
        p = projections[i]
        ddq_i = let((p.torque - dot(p.force[0], prime[0]) - dot(p.force[1], prime[1]))
                    * p.inverse)
        ddq.append(ddq_i)
        accelerations.append((add(prime[0], scale(ddq_i, joint.motion[0])),
                              add(prime[1], scale(ddq_i, joint.motion[1]))))
    return Forward(ddq, [p.pivot for p in projections])

