"""Kinetic and potential energy linear in the inertial parameters: T = y_T(q, dq) π, V = y_V(q) π.

π per body is that of :mod:`armdyn.symbolic.regressor` (about the joint frame's origin, in
Pinocchio's order [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]). With v the
velocity of the body's origin and ω its angular velocity, both in the body's frame, and
h = m c:

    T_i = ½ m vᵀv + hᵀ (v × ω) + ½ ωᵀ I ω,

so the coefficients are ½ vᵀv, v × ω, and ½ ω_x², ω_x ω_y, ½ ω_y², ω_x ω_z, ω_y ω_z, ½ ω_z².
The potential energy is V_i = −g0ᵀ (m p + R h), with p and R the body frame's position and
rotation in the world (the URDF root's frame), so V = 0 for mass at the root's origin, as
Pinocchio's ``computePotentialEnergy``. T = ½ dqᵀ M dq.
"""

from __future__ import annotations

import symengine as se

from armdyn.chain import Chain
from armdyn.symbolic.kinematics import kinematics
from armdyn.symbolic.program import Program
from armdyn.symbolic.recursive import body_motions
from armdyn.symbolic.regressor import RegressorProgram, parameter_names
from armdyn.symbolic.vectors import (
    ZERO,
    add,
    cross,
    dot,
    matmul,
    matrix,
    matvec,
    scale,
    transpose_times,
    vector,
)

HALF = se.Rational(1, 2)


def derive_energy_regressors(chain: Chain, split: bool = False) -> RegressorProgram:
    """y_T and y_V (10 n entries each) as one program: its kernel ``Y`` is [y_T, y_V].

    The kernel takes (q, dq, ddq) like the regressor's (ddq unused; y_V uses q only) and
    writes 20 n numbers: n rows of 20, read as the two rows (2, 10 n). With ``split``, the
    kernels are ``T`` (y_T, of q and dq) and ``V`` (y_V, of q alone) instead.
    """
    program = Program()
    kin = kinematics(chain, program, track=False)

    def let_all(values):
        return [program.let(v, track=False) for v in values]

    motions = body_motions(chain, kin, let_all)
    gravity = vector(chain.gravity)
    base = ([ZERO] * 3, vector(chain.base_translation), matrix(chain.base_rotation))
    frames: list[tuple] = []
    kinetic, potential = [], []
    for i, (joint, motion) in enumerate(zip(chain.joints, motions)):
        parent = chain.parent(i)
        velocity, position, rotation = frames[parent] if parent >= 0 else base
        # the origin's velocity, carried from the parent's origin (in the parent's frame)
        moved = add(velocity, cross(_parent_omega(chain, motions, i), motion.offset))
        if not joint.is_revolute:
            moved = add(moved, scale(kin.dq[i], matvec(matrix(joint.origin_rotation),
                                                        vector(joint.axis))))
        velocity = let_all(transpose_times(motion.rotation, moved))
        position = let_all(add(position, matvec(rotation, motion.offset)))
        rotation = [let_all(row) for row in matmul(rotation, motion.rotation)]
        frames.append((velocity, position, rotation))
        kinetic += _kinetic_row(velocity, motion.omega)
        potential += _potential_row(position, rotation, gravity)
    flat = [program.let(entry, track=False) for entry in kinetic + potential]
    rows = [flat[20 * r:20 * r + 20] for r in range(chain.dof)]
    width = 10 * chain.dof
    kernels = {"T": flat[:width], "V": flat[width:]} if split else {"Y": flat}
    return RegressorProgram(chain, program, kin.q, kin.dq, kin.ddq, kin.cos_sin, rows,
                            parameter_names(chain), kernels)


def _parent_omega(chain, motions, i):
    """ω of body i's parent in its own frame (zero for the base)."""
    parent = chain.parent(i)
    return motions[parent].omega if parent >= 0 else [ZERO] * 3


def _kinetic_row(v, w):
    return [HALF * dot(v, v), *cross(v, w), HALF * w[0] * w[0], w[0] * w[1], HALF * w[1] * w[1],
            w[0] * w[2], w[1] * w[2], HALF * w[2] * w[2]]


def _potential_row(p, R, gravity):
    return [-dot(gravity, p), *(-x for x in transpose_times(R, gravity)), *([ZERO] * 6)]


__all__ = ["derive_energy_regressors"]
