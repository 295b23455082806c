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
  are suffix sums from tip to base. O(n) instead of O(n³).

Both are named symbols of a :class:`~armdyn.derive.Program` without derivative
tracking; M and g are the design document's eqs. 2 and 16 unchanged.
"""

from __future__ import annotations

import symengine as se

from .chain import Chain
from .derive import (
    Derivation,
    Program,
    _constant,
    _cross,
    _dot,
    _vector,
    gravity,
    kinematics,
    mass_matrix,
)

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


def derive_fast(chain: Chain) -> Derivation:
    """M, g (eqs. 2, 16), the Christoffel C and τ in their O(n²)/O(n) organisation."""
    n = chain.dof
    program = Program(n)
    kin = kinematics(chain, program, track=False)
    dq, ddq = kin.dq, kin.ddq

    def let_all(values):
        return [program.let(v, track=False) for v in values]

    M = mass_matrix(chain, program, kin, track=False)
    g = gravity(chain, program, kin)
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
    Cdq = [program.let(sum((C[i][j] * dq[j] for j in range(n)), ZERO), track=False)
           for i in range(n)]

    tau = _newton_euler(chain, program, kin, let_all, revolute)
    return Derivation(chain, program, kin.q, dq, ddq, M, C, g, Cdq, kin.cos_sin,
                      tau_direct=tau, method="fast")


def _skew(v):
    return [[ZERO, -v[2], v[1]], [v[2], ZERO, -v[0]], [-v[1], v[0], ZERO]]


def _newton_euler(chain, program, kin, let_all, revolute) -> list:
    """τ by d'Alembert's principle on the Jacobians, accelerations base to tip, sums tip to
    base (gravity enters as an upward acceleration −g0 of the base)."""
    n, dq, ddq = chain.dof, kin.dq, kin.ddq
    omega, alpha = [ZERO] * 3, [ZERO] * 3
    acceleration = [-x for x in _vector(chain.gravity)]  # of the point `previous`
    previous = _vector(chain.base_translation)
    forces, moments = [], []
    for i in range(n):
        position = kin.positions[i]
        lever = _sub(position, previous)
        # The body frame origin as a point of body i − 1 ...
        acceleration = let_all(_add(acceleration, _add(
            _cross(alpha, lever), _cross(omega, _cross(omega, lever)))))
        z = kin.axes[i]
        if revolute[i]:
            alpha = let_all(_add(alpha, _add(_scale(ddq[i], z), _cross(omega, _scale(dq[i], z)))))
            omega = let_all(_add(omega, _scale(dq[i], z)))
        else:
            # ... plus its slide along z_i (Coriolis 2 ω × ż q̇ and the slide's acceleration).
            acceleration = let_all(_add(acceleration, _add(
                _scale(2 * dq[i], _cross(omega, z)), _scale(ddq[i], z))))
        arm = _sub(kin.coms[i], position)
        com_acceleration = _add(acceleration, _add(_cross(alpha, arm),
                                                   _cross(omega, _cross(omega, arm))))
        force = let_all(_scale(_constant(chain.bodies[i].inertia.mass), com_acceleration))
        spin = _sym_matvec(kin, i, omega, suffix=False)
        moment = let_all(_add(_sym_matvec(kin, i, alpha, suffix=False), _cross(omega, spin)))
        # Moment about the world origin: c_i × f_i + n_i, so that sums need no lever per joint.
        forces.append(force)
        moments.append(let_all(_add(_cross(kin.coms[i], force), moment)))
        previous = position
    tau = [ZERO] * n
    total_force, total_moment = [ZERO] * 3, [ZERO] * 3
    for j in range(n - 1, -1, -1):
        total_force = let_all(_add(total_force, forces[j]))
        total_moment = let_all(_add(total_moment, moments[j]))
        z = kin.axes[j]
        if revolute[j]:
            tau[j] = program.let(_dot(z, _sub(total_moment, _cross(kin.origins[j], total_force))),
                                 track=False)
        else:
            tau[j] = program.let(_dot(z, total_force), track=False)
    return tau
