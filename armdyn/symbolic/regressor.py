"""The equations of motion linear in the inertial parameters: τ = Y(q, dq, ddq) π.

Each moving body has ten inertial parameters about its joint frame's origin, in Pinocchio's
order (``Inertia.toDynamicParameters``):

    π_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz],

with I = I_c + m (|c|² 1 − c cᵀ) the rotational inertia about the frame's origin (I_c about
the centre of mass c). Newton-Euler about the origin, in the body's frame, is linear in them:

    f = m a + α × h + ω × (ω × h),    n = I α + ω × I ω + h × a     (h = m c),

with a the origin's acceleration (gravity as an upward acceleration −g0 of the base). So each
parameter's column of Y is the wrench its unit value needs, carried from the body to the base
(f ← R f, n ← R n + p × f) and projected on each joint's axis, built by construction rather
than by differentiating τ. Joint terms add a column per joint each: ddq_j (armature), dq_j
(viscous), sign(dq_j) (Coulomb, sign(0) = 0) and 1 (a torque offset).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import symengine as se

from armdyn.chain import Chain
from armdyn.description import (  # noqa: F401 - re-exported (moved to the shared stage)
    INERTIAL_ENTRIES,
    INERTIAL_FIELDS,
    REGRESSOR_COLUMNS,
    body_parameters,
    parameter_names,
    regressor_columns,
)
from armdyn.symbolic.kinematics import kinematics
from armdyn.symbolic.program import Program
from armdyn.symbolic.recursive import body_motions
from armdyn.symbolic.vectors import ZERO, add, cross, dot, matvec, vector


@dataclass
class RegressorProgram:
    """Y(q, dq, ddq) as a program, shaped for the code generators like the equations of motion.

    Attributes:
        chain, program, q, dq, ddq, cos_sin: as :class:`~armdyn.symbolic.EquationsOfMotion`.
        Y: n rows of ``width`` entries (program symbols or expressions).
        names: the columns' names (:func:`parameter_names`).
        kernels: ``{"Y": Y flattened row-major}``, what the code generators compile.
        parameters, parameter_names: empty (the geometry is the URDF's).
    """

    chain: Chain
    program: Program
    q: list
    dq: list
    ddq: list
    cos_sin: dict
    Y: list
    names: list
    kernels: dict = field(default_factory=dict)
    parameters: list = field(default_factory=list)
    parameter_names: tuple = ()


def derive_regressor(chain: Chain, joint_columns=(), keep=None) -> RegressorProgram:
    """Derive Y with ``Y @ π == τ`` (π: :func:`body_parameters` of each body, then joint terms).

    Args:
        chain: the serial chain.
        joint_columns: kinds of :data:`~armdyn.urdf.joint_terms.REGRESSOR_COLUMNS` to
            append, one column per joint each.
        keep: indices of the columns the kernel computes, in this order (None: all); the
            base parameters' regressor Y_b is Y's independent columns.
    """
    program = Program()
    kin = kinematics(chain, program, track=False)

    def let_all(values):
        return [program.let(v, track=False) for v in values]

    motions = body_motions(chain, kin, let_all)
    n = chain.dof
    Y = [[ZERO] * (10 * n) for _ in range(n)]
    for i, motion in enumerate(motions):
        for k, (force, moment) in enumerate(_unit_wrenches(motion, let_all)):
            _carry(chain, motions, i, 10 * i + k, force, moment, Y, program, let_all)
    rows = [list(row) for row in Y]
    for kind in regressor_columns(joint_columns):
        for j in range(n):
            for r in range(n):
                rows[r].append(_joint_entry(kind, kin, j) if r == j else ZERO)
    names = parameter_names(chain, joint_columns)
    if keep is not None:
        rows = [[row[c] for c in keep] for row in rows]
        names = [names[c] for c in keep]
    flat = [entry for row in rows for entry in row]
    return RegressorProgram(chain, program, kin.q, kin.dq, kin.ddq, kin.cos_sin, rows, names,
                            {"Y": flat})


def _joint_entry(kind: str, kin, j: int):
    if kind == "armature":
        return kin.ddq[j]
    if kind == "viscous":
        return kin.dq[j]
    if kind == "coulomb":
        return se.sign(kin.dq[j])
    return se.Integer(1)


def _unit_wrenches(motion, let_all):
    """The wrench (f, n) about the body's origin that each unit parameter needs."""
    omega, alpha, a = motion.omega, motion.alpha, motion.acceleration
    wrenches = [(a, [ZERO] * 3)]
    for k in range(3):
        e = [ZERO] * 3
        e[k] = se.Integer(1)
        wrenches.append((let_all(add(cross(alpha, e), cross(omega, cross(omega, e)))),
                         let_all(cross(e, a))))
    for r, c in INERTIAL_ENTRIES:
        basis = [[ZERO] * 3 for _ in range(3)]
        basis[r][c] = basis[c][r] = se.Integer(1)
        moment = add(matvec(basis, alpha), cross(omega, matvec(basis, omega)))
        wrenches.append(([ZERO] * 3, let_all(moment)))
    return wrenches


def _carry(chain, motions, i, column, force, moment, Y, program, let_all):
    """Project a wrench of body i on the joints supporting it, carrying it towards the base.

    Those are joint i, its parent's, and so on up to a joint on the base.
    """
    j = i
    while True:
        joint = chain.joints[j]
        axis = vector(joint.axis)
        Y[j][column] = program.let(dot(axis, moment if joint.is_revolute else force),
                                   track=False)
        parent = chain.parent(j)
        if parent < 0:
            break
        motion = motions[j]
        force = let_all(matvec(motion.rotation, force))
        moment = let_all(add(matvec(motion.rotation, moment), cross(motion.offset, force)))
        j = parent


__all__ = ["INERTIAL_FIELDS", "REGRESSOR_COLUMNS", "RegressorProgram", "body_parameters",
           "derive_regressor", "parameter_names"]
