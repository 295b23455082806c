"""The same Lagrangian, organised for evaluation speed.

:func:`armdyn.derive.derive` follows the design document: C from Christoffel
symbols of ∂M/∂q, an O(n³) sum of large terms (≈ 15,000 operations for a 7-DoF
arm after common-subexpression elimination). The equations of motion are the
same when written with the Jacobians' time derivatives instead, which needs no
∂M/∂q at all:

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

* **M** is eq. 2 regrouped by body: the twist of joint a paired with the momentum the
  twist of joint b gives the composite body {i ≥ b} (suffix sums of mass, first moment
  and inertia), O(n²) pairings instead of O(n³) Jacobian products.

All are named symbols of a :class:`~armdyn.derive.Program` without derivative tracking;
g is the design document's eq. 16 unchanged.
"""

from __future__ import annotations

import symengine as se

from armdyn.chain import Chain
from armdyn.symbolic.christoffel import (
    Kinematics,
    _constant,
    _cross,
    _dot,
    _vector,
)
from armdyn.symbolic.program import Program

ZERO = se.Integer(0)


def _add(a, b):
    return [x + y for x, y in zip(a, b)]


def _sub(a, b):
    return [x - y for x, y in zip(a, b)]


def _scale(k, a):
    return [k * x for x in a]


def _sym_matvec(kin, i_or_suffix, v, suffix: bool):
    get = kin.inertia_below if suffix else kin.world_inertia
    return [sum((get(i_or_suffix, r, c) * v[c] for c in range(3)), ZERO) for r in range(3)]


def _let_all(program: Program):
    def let_all(values):
        return [program.let(v, track=False) for v in values]
    return let_all


def mass_matrix(chain: Chain, program: Program, kin: Kinematics) -> list:
    """M regrouped by composite bodies (see :func:`_mass_matrix_composite`)."""
    return _mass_matrix_composite(chain, program, kin, _let_all(program),
                                  [joint.is_revolute for joint in chain.joints])


def tau(chain: Chain, program: Program, kin: Kinematics) -> list:
    """τ by d'Alembert's principle, recursively in body frames."""
    return _newton_euler_local(chain, program, kin, _let_all(program),
                               [joint.is_revolute for joint in chain.joints])


def coriolis(chain: Chain, program: Program, kin: Kinematics) -> list:
    """The Christoffel C through the Jacobians' time derivatives."""
    n = chain.dof
    dq = kin.dq
    let_all = _let_all(program)
    revolute = [joint.is_revolute for joint in chain.joints]

    # Velocities: ω_i of each body; ż_j = ω_{j-1} × z_j (z_j is fixed in body j − 1);
    # v_o_j, the velocity of joint origin o_j (a point of body j − 1), from that of the
    # previous body's frame origin p_{j-1}.
    omegas, axis_rates, origin_velocities = [], [], []
    omega, frame_velocity, previous = [ZERO] * 3, [ZERO] * 3, _vector(chain.base_translation)
    for j in range(n):
        origin_velocity = let_all(_add(frame_velocity,
                                       _cross(omega, _sub(kin.origins[j], previous))))
        origin_velocities.append(origin_velocity)
        axis_rates.append(let_all(_cross(omega, kin.axes[j])))
        if revolute[j]:
            omega = let_all(_add(omega, _scale(dq[j], kin.axes[j])))
            frame_velocity = origin_velocity
        else:  # p_j = o_j + z_j q_j slides along z_j and turns with body j − 1
            frame_velocity = let_all(_add(frame_velocity, _add(
                _cross(omega, _sub(kin.positions[j], previous)), _scale(dq[j], kin.axes[j]))))
        omegas.append(omega)
        previous = kin.positions[j]

    # Centre-of-mass velocities v_c_i = J_v_i dq.
    com_velocities = [let_all([sum((kin.linear[i][j][r] * dq[j] for j in range(i + 1)), ZERO)
                               for r in range(3)]) for i in range(n)]

    # J̇_v_i columns: revolute j: ż_j × (c_i − o_j) + z_j × (v_c_i − v_o_j); prismatic: ż_j.
    linear_rates = []
    for i in range(n):
        columns = []
        for j in range(i + 1):
            if revolute[j]:
                lever = _sub(kin.coms[i], kin.origins[j])
                columns.append(let_all(_add(_cross(axis_rates[j], lever),
                                            _cross(kin.axes[j],
                                                   _sub(com_velocities[i],
                                                        origin_velocities[j])))))
            else:
                columns.append(axis_rates[j])
        linear_rates.append(columns)

    # B(ω_i) summed over bodies i ≥ j (like the inertias): S_j = Σ_{i ≥ j} B(ω_i).
    def b_matrix(i):
        w = omegas[i]
        inertia_w = _sym_matvec(kin, i, w, suffix=False)
        out = []
        for r in range(3):
            row = []
            for c in range(3):
                wx_i = sum((_skew(w)[r][k] * kin.world_inertia(i, k, c) for k in range(3)), ZERO)
                i_wx = sum((kin.world_inertia(i, r, k) * _skew(w)[k][c] for k in range(3)), ZERO)
                row.append((wx_i - i_wx - _skew(inertia_w)[r][c]) / 2)
            out.append(row)
        return out

    suffix_b = [None] * n
    running = None
    for i in range(n - 1, -1, -1):
        current = b_matrix(i)
        running = [[program.let(current[r][c] + (running[r][c] if running else ZERO),
                                track=False) for c in range(3)] for r in range(3)]
        suffix_b[i] = running

    C = [[ZERO] * n for _ in range(n)]
    for a in range(n):
        for b in range(n):
            last = max(a, b)
            total = ZERO
            for i in range(last, n):
                mass = _constant(chain.bodies[i].inertia.mass)
                total += mass * _dot(kin.linear[i][a], linear_rates[i][b])
            if revolute[a]:
                za = kin.axes[a]
                rate_b = axis_rates[b] if revolute[b] else [ZERO] * 3
                inertia_rate = _sym_matvec(kin, last, rate_b, suffix=True)
                total += _dot(za, inertia_rate)
                if revolute[b]:
                    zb = kin.axes[b]
                    total += sum((za[r] * suffix_b[last][r][c] * zb[c]
                                  for r in range(3) for c in range(3)), ZERO)
            C[a][b] = program.let(total, track=False)
    return C


def _skew(v):
    return [[ZERO, -v[2], v[1]], [v[2], ZERO, -v[0]], [-v[1], v[0], ZERO]]


def _transpose_times(matrix, vector):
    return [sum((matrix[k][j] * vector[k] for k in range(3)), ZERO) for j in range(3)]


def _times(matrix, vector):
    return [sum((matrix[j][k] * vector[k] for k in range(3)), ZERO) for j in range(3)]


def _newton_euler_local(chain, program, kin, let_all, revolute) -> list:
    """The same d'Alembert τ with every vector in its own body's frame, where inertias are
    constant and joint rotations are sparse (axis-aligned joints give entries 0, ±1, c, s):
    accelerations base to tip, forces and moments tip to base (gravity as an upward
    acceleration −g0 of the base)."""
    from armdyn.symbolic.christoffel import _axis_rotation, _matmul, _matrix

    n, dq, ddq = chain.dof, kin.dq, kin.ddq
    omega, alpha = [ZERO] * 3, [ZERO] * 3
    # The base frame's acceleration, in the base frame: −R_baseᵀ g0.
    acceleration = [-x for x in _transpose_times(_matrix(chain.base_rotation),
                                                 _vector(chain.gravity))]
    rotations, offsets, forces, moments = [], [], [], []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        axis = _vector(joint.axis)
        origin_rotation = _matrix(joint.origin_rotation)
        offset = _vector(joint.origin_translation)  # child origin in the parent frame
        if revolute[i]:
            c_i, s_i = kin.cos_sin[i]
            rotation = [let_all(row) for row in
                        _matmul(origin_rotation, _axis_rotation(joint.axis, c_i, s_i))]
        else:
            rotation = origin_rotation
            slide = _times(origin_rotation, axis)  # the axis in the parent frame
            offset = let_all(_add(offset, _scale(kin.q[i], slide)))
        # Acceleration of the child origin as a point of the parent body, parent frame.
        moved = _add(acceleration, _add(_cross(alpha, offset), _cross(omega, _cross(omega,
                                                                                    offset))))
        if not revolute[i]:
            moved = _add(moved, _add(_scale(2 * dq[i], _cross(omega, slide)),
                                     _scale(ddq[i], slide)))
        acceleration = let_all(_transpose_times(rotation, moved))
        omega_in = let_all(_transpose_times(rotation, omega))
        alpha_in = _transpose_times(rotation, alpha)
        if revolute[i]:
            omega = let_all(_add(omega_in, _scale(dq[i], axis)))
            alpha = let_all(_add(alpha_in, _add(_scale(ddq[i], axis),
                                                _cross(omega_in, _scale(dq[i], axis)))))
        else:
            omega, alpha = omega_in, let_all(alpha_in)
        com = _vector(body.inertia.com)
        inertia = _matrix(body.inertia.inertia)
        com_acceleration = _add(acceleration, _add(_cross(alpha, com),
                                                   _cross(omega, _cross(omega, com))))
        force = let_all(_scale(_constant(body.inertia.mass), com_acceleration))
        moment = let_all(_add(_add(_times(inertia, alpha),
                                   _cross(omega, _times(inertia, omega))), _cross(com, force)))
        rotations.append(rotation)
        offsets.append(offset)
        forces.append(force)
        moments.append(moment)
    tau = [ZERO] * n
    total_force, total_moment = [ZERO] * 3, [ZERO] * 3
    for j in range(n - 1, -1, -1):
        if j < n - 1:
            # The child's totals in this body's frame, moments about this body's origin.
            child_force = let_all(_times(rotations[j + 1], total_force))
            child_moment = _add(_times(rotations[j + 1], total_moment),
                                _cross(offsets[j + 1], child_force))
            total_force = let_all(_add(forces[j], child_force))
            total_moment = let_all(_add(moments[j], child_moment))
        else:
            total_force, total_moment = forces[j], moments[j]
        axis = _vector(chain.joints[j].axis)
        tau[j] = program.let(_dot(axis, total_moment if revolute[j] else total_force),
                             track=False)
    return tau


def _mass_matrix_composite(chain, program, kin, let_all, revolute) -> list:
    """Eq. 2 regrouped by body: M_ab = Σ_{i ≥ b} (m_i J_v_i[:, a]·J_v_i[:, b] + J_w_i[:, a]·
    I_i J_w_i[:, b]) for a ≤ b is the twist of joint a paired with the momentum that the twist
    of joint b gives the composite body {i ≥ b}. Its mass m, first moment h = Σ m_i c_i and
    inertia about the world origin I_O = Σ I_i + m_i (|c_i|² 1 − c_i c_iᵀ) are suffix sums,
    so M costs O(n²) pairings of 3-vectors instead of O(n³) Jacobian products."""
    n = chain.dof
    mass, first, second = ZERO, [ZERO] * 3, [[ZERO] * 3 for _ in range(3)]
    momenta = [None] * n
    twists = []
    for j in range(n):
        z = kin.axes[j]
        twists.append((z, let_all(_cross(kin.origins[j], z))) if revolute[j]
                      else ([ZERO] * 3, z))
    for i in range(n - 1, -1, -1):
        m_i = _constant(chain.bodies[i].inertia.mass)
        c = kin.coms[i]
        mass = mass + m_i
        first = let_all(_add(first, _scale(m_i, c)))
        squared = _dot(c, c)
        second = [[program.let(second[r][k] + kin.world_inertia(i, r, k)
                               + m_i * ((squared if r == k else ZERO) - c[r] * c[k]),
                               track=False) if r <= k else None for k in range(3)]
                  for r in range(3)]
        for r in range(3):
            for k in range(r):
                second[r][k] = second[k][r]
        omega, velocity = twists[i]
        # Momentum of the composite body {i' >= i} moving with the twist of joint i.
        linear = let_all(_add(_scale(mass, velocity), _cross(omega, first)))
        angular = let_all(_add(_cross(first, velocity),
                               [_dot(second[r], omega) for r in range(3)]))
        momenta[i] = (linear, angular)
    M = [[ZERO] * n for _ in range(n)]
    for b in range(n):
        linear, angular = momenta[b]
        for a in range(b + 1):
            omega, velocity = twists[a]
            M[a][b] = M[b][a] = program.let(_dot(omega, angular) + _dot(velocity, linear),
                                            track=False)
    return M
