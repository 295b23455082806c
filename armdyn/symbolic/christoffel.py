"""Mass matrix from the link Jacobians, Coriolis matrix from Christoffel symbols, gravity.

The Euler-Lagrange method, on the kinematics of :mod:`armdyn.symbolic.kinematics`:

* mass matrix ``M = Σ_i m_i J_v_iᵀ J_v_i + J_w_iᵀ R_i I_i R_iᵀ J_w_i``;
* Christoffel symbols of the first kind
  ``c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)`` and ``C_ij = Σ_k c_ijk dq_k``;
* gravity ``g = ∂V/∂q`` for ``V = −Σ_k m_k g0·c_k``, i.e.
  ``g_i = −Σ_k (column i of J_v_k)·m_k g0`` (g0 is the chain's gravity, (0, 0, −9.81) m/s²
  in the world frame); shared by both methods.

∂M/∂q_k comes from the program's forward-mode derivatives: by the product rule through the
Jacobian symbols, never by differentiating a fully built M.
"""

from __future__ import annotations

import symengine as se

from armdyn.chain import Chain
from armdyn.symbolic.kinematics import Kinematics
from armdyn.symbolic.program import Program
from armdyn.symbolic.vectors import ZERO, constant, dot, vector


def mass_matrix(chain: Chain, program: Program, kin: Kinematics, track: bool) -> list:
    """M = Σ m_i J_v_iᵀ J_v_i + J_w_iᵀ R_i I_i R_iᵀ J_w_i, as program symbols.

    Entry (a, b), a ≤ b, has contributions from the bodies below b only, and only when joint a
    supports body b (else it is a structural zero of a tree); their rotational terms share
    the same two axes, so they use the sums of the world inertias below b.
    """
    n = chain.dof
    M = [[ZERO] * n for _ in range(n)]
    for a in range(n):
        for b in range(a, n):
            if not chain.supported(a, b):
                continue
            last = b
            total = ZERO
            for i in chain.subtree(b):
                mass = constant(chain.bodies[i].inertia.mass)
                total += mass * dot(kin.linear[i][a], kin.linear[i][b])
            wa, wb = kin.angular[last][a], kin.angular[last][b]
            total += sum((wa[r] * kin.inertia_below(last, r, c) * wb[c]
                          for r in range(3) for c in range(3)), ZERO)
            M[a][b] = M[b][a] = program.let(total, track=track)
    return M


def coriolis(program: Program, M: list, dq: list) -> list:
    """C_ij = Σ_k c_ijk dq_k with the Christoffel symbols of an M built with ``track=True``.

    The Christoffel symbols are c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i).
    """
    n = len(M)

    def dM(i, j, k):
        return program.d(M[i][j], k)

    C = [[ZERO] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            total = ZERO
            for k in range(n):
                c_ijk = (dM(i, j, k) + dM(i, k, j) - dM(j, k, i)) / 2
                total += c_ijk * dq[k]
            C[i][j] = program.let(total, track=False)
    return C


def gravity(chain: Chain, program: Program, kin: Kinematics) -> list:
    """g_i = ∂V/∂q_i = −Σ_k (column i of J_v_k)·m_k g0 (the bodies k below joint i)."""
    g0 = vector(chain.gravity)
    return [program.let(-sum((constant(chain.bodies[k].inertia.mass) * dot(kin.linear[k][i], g0)
                              for k in chain.subtree(i)), se.Integer(0)), track=False)
            for i in range(chain.dof)]
