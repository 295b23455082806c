"""∂τ/∂q, ∂τ/∂dq and M organised recursively over the chain (Carpentier and Mansard, 2018).

Every quantity is a spatial vector in the world frame about the first joint's origin
(:mod:`armdyn.symbolic.kinematics`): a motion m = (v, ω) (velocity of the body point at the
origin, angular velocity), a force f = (f, n) (force, moment about the origin), a body's
inertia Y = (m, h = m c, I_O = I_c + m (|c|² 1 − c cᵀ)) with Y (v, ω) = (m v − h × ω,
h × v + I_O ω). Motions cross as m₁ × m₂ = (ω₁ × v₂ + v₁ × ω₂, ω₁ × ω₂), a motion acts on a
force as m ×* f = (ω × f, ω × n + v × f).

A joint's column S_k (revolute (o_k × z_k, z_k), prismatic (z_k, 0)) moves with every joint
before it: ∂S_k/∂q_j = S_j × S_k (j ≤ k). From base to tip, with the velocity v_k and the
acceleration a_k of body k (gravity as an upward acceleration −g0 of the base):

    v_k = v_{k−1} + S_k dq_k,    a_k = a_{k−1} + S_k ddq_k + Ṡ_k dq_k,
    Ṡ_k = v_{k−1} × S_k = ∂v_k/∂q_k (V_k),   ∂a/∂q_k: A_k = a_{k−1} × S_k + v_{k−1} × V_k,
    body force f_k = Y_k a_k + v_k ×* Y_k v_k, and its rate matrix
    B_k x = v_k ×* (Y_k x) − Y_k (v_k × x) + x ×* (Y_k v_k).

From tip to base the composite inertia Yc_j, rate matrix Bc_j and force Fc_j of the bodies
{i ≥ j} give τ_j = S_j · Fc_j and, for k ≥ j (column k in the subtree of j):

    ∂τ_j/∂q_k = S_j · (Bc_k V_k + Yc_k A_k + [k > j] S_k ×* Fc_k),
    ∂τ_j/∂dq_k = S_j · (Bc_k S_k + Yc_k 2 V_k),    M_jk = S_j · Yc_k S_k,

and for k < j: ∂τ_j/∂q_k = (Yc_j S_j) · A_k + (Bc_jᵀ S_j) · V_k, ∂τ_j/∂dq_k =
(Yc_j S_j) · 2 V_k + (Bc_jᵀ S_j) · S_k. O(n²) dot products of 6-vectors and O(n) 6 × 6
products, where forward mode over τ costs O(n²) rotations of its intermediate values.
"""

from __future__ import annotations

from armdyn.symbolic.kinematics import Kinematics
from armdyn.symbolic.vectors import ZERO, add, constant, cross, dot, scale, sub, vector

ZERO6 = ([ZERO] * 3, [ZERO] * 3)


def motion_cross(a, b):
    """a × b of two motions."""
    return add(cross(a[1], b[0]), cross(a[0], b[1])), cross(a[1], b[1])


def force_cross(m, f):
    """m ×* f: the motion m acting on the force f."""
    return cross(m[1], f[0]), add(cross(m[1], f[1]), cross(m[0], f[0]))


def inertia_times(inertia, m):
    """Y m: the momentum of a body of inertia ``(mass, h, I_O)`` moving with the motion m."""
    mass, h, second = inertia
    return (sub(scale(mass, m[0]), cross(h, m[1])),
            add(cross(h, m[0]), [dot(second[r], m[1]) for r in range(3)]))


def dot6(a, b):
    """a · b of a motion and a force (or two 6-vectors as pairs of 3-vectors)."""
    return dot(a[0], b[0]) + dot(a[1], b[1])


def plus6(a, b):
    """a + b of two 6-vectors."""
    return add(a[0], b[0]), add(a[1], b[1])


def times6(k, a):
    """k a of a 6-vector."""
    return scale(k, a[0]), scale(k, a[1])


def flat(a) -> list:
    """A 6-vector as its six entries."""
    return list(a[0]) + list(a[1])


def unflat(values):
    """Six entries as a 6-vector."""
    return list(values[:3]), list(values[3:])


def _unit(c):
    values = [ZERO] * 6
    values[c] = constant(1.0)
    return unflat(values)


def inertia_rate(inertia, velocity, momentum, let_all):
    """Ẏ = v ×* Y − Y v× of a body moving with v, as an inertia (0, ḣ, İ_O).

    A rigid body's inertia stays of the form (m, h, I_O) as it moves, so its rate is one
    too, with ḣ = m v + ω × h, the linear momentum.
    """
    columns = [inertia_times(inertia, motion_cross(velocity, _unit(c)))[1] for c in (3, 4, 5)]
    moved = [force_cross(velocity, inertia_times(inertia, _unit(c)))[1] for c in (3, 4, 5)]
    upper = let_all([moved[k][r] - columns[k][r] for r in range(3) for k in range(r, 3)])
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


def body_inertias(chain, kin: Kinematics, let_all):
    """Each body's spatial inertia (mass, h, I_O) in the world frame about the origin."""
    inertias = []
    for i, body in enumerate(chain.bodies):
        mass = constant(body.inertia.mass)
        com = kin.coms[i]
        h = let_all(scale(mass, com))
        squared = dot(com, com)
        upper = {(r, k): kin.world_inertia(i, r, k) + mass * ((squared if r == k else ZERO)
                                                             - com[r] * com[k])
                 for r in range(3) for k in range(r, 3)}
        inertias.append((mass, h, _symmetric(let_all(list(upper.values())))))
    return inertias


def joint_columns(chain, kin: Kinematics, let_all):
    """S_k of every joint in the world frame."""
    columns = []
    for k, joint in enumerate(chain.joints):
        z = kin.axes[k]
        if joint.is_revolute:
            columns.append((let_all(cross(kin.origins[k], z)), z))
        else:
            columns.append((z, [ZERO] * 3))
    return columns


def forward_pass(chain, kin: Kinematics, let_all, columns, inertias, dq, ddq):
    """Base to tip: V_k, A_k, and each body's force f_k, inertia rate Ẏ_k and momentum p_k."""
    velocity = ZERO6
    acceleration = ([-x for x in vector(chain.gravity)], [ZERO] * 3)
    rates, accelerations, forces, inertia_rates, momenta = [], [], [], [], []
    for k in range(chain.dof):
        column = columns[k]
        rate = let6(let_all, motion_cross(velocity, column))
        accelerations.append(let6(let_all, plus6(motion_cross(acceleration, column),
                                                 motion_cross(velocity, rate))))
        velocity = let6(let_all, plus6(velocity, times6(dq[k], column)))
        acceleration = let6(let_all, plus6(acceleration, plus6(times6(ddq[k], column),
                                                               times6(dq[k], rate))))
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


def rnea_derivatives(chain, program, kin: Kinematics, dq=None, ddq=None) -> tuple:
    """(∂τ/∂q, ∂τ/∂dq, M) of the rigid bodies, each n × n (rows of program symbols).

    ``dq``, ``ddq``: the velocities and accelerations (default the kinematics' symbols; zeros
    give ∂g/∂q as the first matrix).
    """
    n = chain.dof
    dq = kin.dq if dq is None else dq
    ddq = kin.ddq if ddq is None else ddq

    def let_all(values):
        return [program.let(v, track=False) for v in values]

    def let(value):
        return program.let(value, track=False)

    columns = joint_columns(chain, kin, let_all)
    inertias = body_inertias(chain, kin, let_all)
    rates, a_rates, forces, inertia_rates, momenta = forward_pass(chain, kin, let_all, columns,
                                                                  inertias, dq, ddq)
    dq_rates = [times6(2, r) for r in rates]
    d_q, d_dq, M = ([[ZERO] * n for _ in range(n)] for _ in range(3))
    composite = None
    df_q, df_dq, df_a = [None] * n, [None] * n, [None] * n
    for j in range(n - 1, -1, -1):
        parts = (inertias[j], inertia_rates[j], momenta[j], forces[j])
        composite = parts if composite is None else _sum_composite(composite, parts, let_all)
        inertia, rate, momentum, total = composite
        column = columns[j]
        df_a[j] = let6(let_all, inertia_times(inertia, column))
        df_dq[j] = let6(let_all, plus6(rate_times(rate, momentum, column),
                                       inertia_times(inertia, dq_rates[j])))
        df_q[j] = let6(let_all, plus6(rate_times(rate, momentum, rates[j]),
                                      inertia_times(inertia, a_rates[j])))
        for k in range(j, n):
            M[j][k] = M[k][j] = let(dot6(column, df_a[k]))
            d_dq[j][k] = let(dot6(column, df_dq[k]))
            d_q[j][k] = let(dot6(column, df_q[k]))
        df_q[j] = let6(let_all, plus6(df_q[j], force_cross(column, total)))
        row_b = let6(let_all, rate_transpose_times(rate, momentum, column))
        for k in range(j):
            d_q[j][k] = let(dot6(df_a[j], a_rates[k]) + dot6(row_b, rates[k]))
            d_dq[j][k] = let(dot6(df_a[j], dq_rates[k]) + dot6(row_b, columns[k]))
    return d_q, d_dq, M


def _sum_inertia(a, b, let_all):
    upper = let_all([a[2][r][k] + b[2][r][k] for r in range(3) for k in range(r, 3)])
    return a[0] + b[0], let_all(add(a[1], b[1])), _symmetric(upper)


def _sum_composite(a, b, let_all):
    """(Y, Ẏ, p, f) of the bodies of a plus those of b."""
    return (_sum_inertia(a[0], b[0], let_all), _sum_inertia(a[1], b[1], let_all),
            let6(let_all, plus6(a[2], b[2])), let6(let_all, plus6(a[3], b[3])))
