"""Euler-Lagrange equations of motion of a chain, derived symbolically.

The method of the design document (shared/seed/dynamics-report.md, eqs. 2-16):

* centres of mass ``c_i(q)`` by forward kinematics (eqs. 3-8);
* ``J_v_i = ∂c_i/∂q`` (eq. 9), 3 × n, and ``J_w_i`` = world axes of the revolute
  joints ``1..i`` as columns, zero for later and prismatic joints (eq. 11; 3 × n);
* ``M = Σ m_i J_v_iᵀ J_v_i + J_w_iᵀ R_i I_i R_iᵀ J_w_i`` (eq. 2);
* Christoffel symbols ``c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`` and
  ``C_ij = Σ_k c_ijk dq_k`` (eqs. 13-14, whose typos are corrected here);
* ``g_i = −Σ_k (J_v_k column i)ᵀ m_k g0`` with ``g0 = (0, 0, −9.81)`` (eq. 16);
* ``τ = M ddq + C dq + g``.

Written out naively the expressions swell beyond reach (a general 7-DoF arm's
C has ~10¹⁰ operations unshared). So every intermediate quantity — rotation
entries, joint origins, axes, centres of mass, Jacobian columns, entries of M —
becomes a named symbol defined once in a straight-line :class:`Program`, and
∂/∂q is taken by the chain rule through those symbols (forward mode): each
symbol carries its own derivatives, as symbols too. ``J_v_i = ∂c_i/∂q`` are the
derivatives of the centre-of-mass symbols; ``∂M/∂q_k`` follows by the product
rule through the Jacobians, never by differentiating a fully built M. The
engine is SymEngine; :class:`armdyn.symbolic.SymbolicModel` expands the program into SymPy
matrices on request.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import symengine as se

from armdyn.chain import Chain
from armdyn.symbolic.program import Program


def _constant(value: float):
    """A float as a SymEngine number; exact zeros and ones stay exact so they fold away."""
    value = float(value)
    if value == 0.0:
        return se.Integer(0)
    if value == 1.0:
        return se.Integer(1)
    if value == -1.0:
        return se.Integer(-1)
    return se.RealDouble(value)


def _matrix(values) -> list[list]:
    return [[_constant(v) for v in row] for row in np.asarray(values, dtype=float)]


def _vector(values) -> list:
    return [_constant(v) for v in np.asarray(values, dtype=float)]


def _matmul(a, b):
    return [[sum((a[i][k] * b[k][j] for k in range(3)), se.Integer(0)) for j in range(3)]
            for i in range(3)]


def _matvec(a, v):
    return [sum((a[i][k] * v[k] for k in range(3)), se.Integer(0)) for i in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return sum((x * y for x, y in zip(a, b)), se.Integer(0))


def _axis_rotation(axis: np.ndarray, c, s):
    """Rodrigues: rotation by the angle with cosine c, sine s about a unit axis."""
    x, y, z = (float(v) for v in axis)
    k = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            outer = (x, y, z)[i] * (x, y, z)[j]
            row.append(_constant((1.0 if i == j else 0.0) - outer) * c
                       + _constant(k[i][j]) * s + _constant(outer))
        out.append(row)
    return out


@dataclass
class Kinematics:
    """World-frame kinematics of every body as program symbols (eqs. 3-11).

    Attributes:
        q, dq, ddq: input symbols; cos_sin: {i: (cos q_i, sin q_i) symbols} of revolute joints.
        axes[i]: world axis z_i of joint i; origins[i]: world position o_i of joint i;
        positions[i]: origin p_i of body i's frame (o_i, or o_i + z_i q_i for prismatic);
        coms[i]: centre of mass c_i; world_inertias[i][a][b] (a <= b): R_i I_i R_iᵀ;
        linear[i][j], angular[i][j]: column j of J_v_i and J_w_i;
        inertia_below(j, a, b): entry (a, b) of Σ_{i ≥ j} R_i I_i R_iᵀ.
    """

    q: list
    dq: list
    ddq: list
    cos_sin: dict
    axes: list
    origins: list
    positions: list
    coms: list
    world_inertias: list
    linear: list
    angular: list
    suffix_inertias: list

    def inertia_below(self, j, a, b):
        return self.suffix_inertias[j][min(a, b)][max(a, b)]

    def world_inertia(self, i, a, b):
        return self.world_inertias[i][min(a, b)][max(a, b)]


def kinematics(chain: Chain, program: Program, track: bool = True) -> Kinematics:
    """Forward kinematics (eqs. 3-8) and Jacobians (eqs. 9, 11) as named symbols.

    With ``track`` every symbol carries its derivatives ∂/∂q (needed for C by Christoffel
    symbols); without, the program is plain straight-line code.
    """
    n = chain.dof
    q, dq, ddq, cos_sin = [], [], [], {}
    for i, joint in enumerate(chain.joints):
        q_i = se.Symbol(f"q{i + 1}")
        if joint.is_revolute:
            # cos q_i and sin q_i are inputs of the program, computed once per call.
            s_i = se.Symbol(f"s{i + 1}")
            c_i = program.input(f"c{i + 1}", {i: -s_i}, value=se.cos(q_i))
            program.input(f"s{i + 1}", {i: c_i}, value=se.sin(q_i))
            cos_sin[i] = (c_i, s_i)
        else:
            program.input(f"q{i + 1}", {i: se.Integer(1)})
        q.append(q_i)
        dq.append(se.Symbol(f"dq{i + 1}"))
        ddq.append(se.Symbol(f"ddq{i + 1}"))

    def let_all(values):
        return [program.let(v, track=track) for v in values]

    # Forward kinematics (eqs. 3-8): world rotation R and origin p of each body frame.
    rotation = _matrix(chain.base_rotation)
    position = _vector(chain.base_translation)
    axes, origins, positions, coms, world_inertias = [], [], [], [], []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        joint_rotation = _matmul(rotation, _matrix(joint.origin_rotation))
        origin = let_all(v + p for v, p in zip(_matvec(rotation, _vector(joint.origin_translation)),
                                               position))
        # The world axis does not depend on q_i: R(q_i) leaves its own axis unchanged.
        axis = let_all(_matvec(joint_rotation, _vector(joint.axis)))
        if joint.is_revolute:
            c_i, s_i = cos_sin[i]
            rotation = [let_all(row) for row in
                        _matmul(joint_rotation, _axis_rotation(joint.axis, c_i, s_i))]
            position = origin
        else:
            rotation = [let_all(row) for row in joint_rotation]
            position = let_all(o + a * q[i] for o, a in zip(origin, axis))
        com = let_all(p + v for p, v in zip(position, _matvec(rotation, _vector(body.inertia.com))))
        inertia = _matrix(body.inertia.inertia)
        rotated = _matmul(_matmul(rotation, inertia), [list(r) for r in zip(*rotation)])
        world_inertias.append([[program.let(rotated[a][b], track=track) if a <= b else None
                                for b in range(3)] for a in range(3)])
        axes.append(axis)
        origins.append(origin)
        positions.append(position)
        coms.append(com)

    # Σ_{i ≥ j} R_i I_i R_iᵀ: the rotational term of eq. 2 summed over bodies is linear in the
    # inertias, and J_w_i columns a, b are the same axes for every body i ≥ max(a, b).
    suffix = [None] * n
    running = None
    for i in range(n - 1, -1, -1):
        running = [[None if a > b else (world_inertias[i][a][b] if running is None
                                        else program.let(running[a][b] + world_inertias[i][a][b],
                                                         track=track))
                    for b in range(3)] for a in range(3)]
        suffix[i] = running

    # Jacobians (eqs. 9, 11). J_v_i column j = ∂c_i/∂q_j, written in its closed form
    # z_j × (c_i − o_j) (revolute) or z_j (prismatic) so that M needs first derivatives only.
    zero = se.Integer(0)
    linear, angular = [], []
    for i in range(n):
        columns_v, columns_w = [], []
        for j in range(n):
            joint = chain.joints[j]
            if j > i:
                columns_v.append([zero] * 3)
                columns_w.append([zero] * 3)
            elif joint.is_revolute:
                lever = [c - o for c, o in zip(coms[i], origins[j])]
                columns_v.append(let_all(_cross(axes[j], lever)))
                columns_w.append(axes[j])
            else:
                columns_v.append(axes[j])
                columns_w.append([zero] * 3)
        linear.append(columns_v)
        angular.append(columns_w)
    return Kinematics(q, dq, ddq, cos_sin, axes, origins, positions, coms, world_inertias,
                      linear, angular, suffix)


def coriolis(program: Program, M: list, dq: list) -> list:
    """C_ij = Σ_k c_ijk dq_k with the Christoffel symbols
    c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) of a tracked M."""
    n, zero = len(M), se.Integer(0)

    def dM(i, j, k):
        return program.d(M[i][j], k)

    C = [[zero] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            total = zero
            for k in range(n):
                c_ijk = (dM(i, j, k) + dM(i, k, j) - dM(j, k, i)) / 2
                total += c_ijk * dq[k]
            C[i][j] = program.let(total, track=False)
    return C


def mass_matrix(chain: Chain, program: Program, kin: Kinematics, track: bool) -> list:
    """M = Σ m_i J_v_iᵀ J_v_i + J_w_iᵀ R_i I_i R_iᵀ J_w_i (eq. 2), as program symbols."""
    n, zero = chain.dof, se.Integer(0)
    M = [[zero] * n for _ in range(n)]
    for a in range(n):
        for b in range(a, n):
            last = max(a, b)
            total = zero
            for i in range(last, n):
                mass = _constant(chain.bodies[i].inertia.mass)
                total += mass * _dot(kin.linear[i][a], kin.linear[i][b])
            wa, wb = kin.angular[last][a], kin.angular[last][b]
            total += sum((wa[r] * kin.inertia_below(last, r, c) * wb[c]
                          for r in range(3) for c in range(3)), zero)
            M[a][b] = M[b][a] = program.let(total, track=track)
    return M


def gravity(chain: Chain, program: Program, kin: Kinematics) -> list:
    """g_i = −Σ_k (column i of J_v_k)ᵀ m_k g0 (eq. 16)."""
    g0 = _vector(chain.gravity)
    return [program.let(-sum((_constant(chain.bodies[k].inertia.mass) * _dot(kin.linear[k][i], g0)
                              for k in range(chain.dof)), se.Integer(0)), track=False)
            for i in range(chain.dof)]
