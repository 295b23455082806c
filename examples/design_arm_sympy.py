"""A hand-derived model of the arm of the design, written the way the design document does it.

Independent of armdyn's own derivation: SymPy and NumPy only, with the parameters read from
``urdf/design_arm.toml`` (the file ``urdf/design_arm.urdf`` is generated from).

* centres of mass by forward kinematics: cm_i = R_1 T(pos_2) R_2 ... T(pos_i) R_i lc_i, with
  R_j the rotation of joint j about its axis (z, y, y, z, x, z);
* linear Jacobians by differentiation, Jv_i = ∂cm_i/∂q; angular Jacobians
  Jω_i = (u_1 ... u_i 0 ... 0), u_j the world axis of joint j;
* M = Σ m_i Jv_iᵀ Jv_i + Jω_iᵀ R_i I_i R_iᵀ Jω_i, I_i the cuboid's inertia about its centre of
  mass in link i's frame, m/12 · diag(b² + c², a² + c², a² + b²);
* C_ij = Σ_k c_ijk dq_k with the Christoffel symbols c_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j −
  ∂M_jk/∂q_i); ∂M/∂q_k is differentiated term by term (the product rule through Jv, Jω and R,
  the same as ``M.diff(q_k)`` but seconds instead of a minute);
* g_i = −Σ_k (column i of Jv_k)ᵀ m_k g0, g0 = (0, 0, −9.81) m/s²;

then lambdified. Check it against Pinocchio with::

    armdyn compare urdf/design_arm.urdf --model examples/design_arm_sympy.py:MODEL
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import sympy as sp

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

PARAMETERS = Path(__file__).resolve().parents[1] / "urdf" / "design_arm.toml"
G0 = sp.Matrix([0, 0, -9.81])
UNIT = {"x": sp.Matrix([1, 0, 0]), "y": sp.Matrix([0, 1, 0]), "z": sp.Matrix([0, 0, 1])}


def rotation(axis: str, angle) -> sp.Matrix:
    """The rotation by ``angle`` about the x, y or z axis (SymPy's rot_axis* are transposed)."""
    return {"x": sp.rot_axis1, "y": sp.rot_axis2, "z": sp.rot_axis3}[axis](angle).T


def exact(values) -> sp.Matrix:
    """A column of the TOML's numbers as exact rationals (they are binary fractions)."""
    return sp.Matrix([sp.nsimplify(x) for x in values])


def cuboid_inertia(mass: float, size) -> sp.Matrix:
    """A uniform cuboid's inertia about its centre: m/12 · diag(b² + c², a² + c², a² + b²)."""
    a, b, c = exact(size)
    return sp.diag(b**2 + c**2, a**2 + c**2, a**2 + b**2) * sp.nsimplify(mass) / 12


def derive(links):
    """M(q), [∂M/∂q_k], g(q) as SymPy matrices, and the symbols q."""
    n = len(links)
    q = sp.symbols(f"q1:{n + 1}")
    M, g = sp.zeros(n, n), sp.zeros(n, 1)
    dM = [sp.zeros(n, n) for _ in q]
    R, origin, axes = sp.eye(3), sp.zeros(3, 1), []
    for i, link in enumerate(links):
        origin = origin + R * exact(link["pos"])       # joint i
        axes.append(R * UNIT[link["axis"]])            # u_i in the world frame
        R = R * rotation(link["axis"], q[i])           # link i's frame
        Jv = (origin + R * exact(link["lc"])).jacobian(q)
        Jw = sp.Matrix.hstack(*axes, sp.zeros(3, n - i - 1))
        mass, inertia = sp.nsimplify(link["mass"]), cuboid_inertia(link["mass"], link["size"])
        world = R * inertia * R.T
        M += mass * Jv.T * Jv + Jw.T * world * Jw     # M = Σ m Jvᵀ Jv + Jωᵀ R I Rᵀ Jω
        g += -Jv.T * mass * G0                         # g = ∂V/∂q = Σ −Jvᵀ m g₀
        for k in range(n):
            dJv, dJw, dR = Jv.diff(q[k]), Jw.diff(q[k]), R.diff(q[k])
            half = mass * dJv.T * Jv + dJw.T * world * Jw
            dM[k] += half + half.T + Jw.T * (dR * inertia * R.T + R * inertia * dR.T) * Jw
    return M, dM, g, q


def build() -> dict:
    """The lambdified M, C, g and τ = M ddq + C dq + g of the design arm."""
    links = tomllib.loads(PARAMETERS.read_text())["links"]
    M, dM, g, q = derive(links)
    mass_matrix = sp.lambdify([q], M, cse=True)
    derivatives = sp.lambdify([q], dM, cse=True)
    gravity = sp.lambdify([q], g, cse=True)

    def coriolis(q, dq):
        d = np.asarray(derivatives(q))                 # d[k, i, j] = ∂M_ij/∂q_k
        christoffel = 0.5 * (np.einsum("kij->ijk", d) + np.einsum("jik->ijk", d)
                             - np.einsum("ijk->ijk", d))   # Christoffel symbols c_ijk
        return christoffel @ dq                        # C_ij = Σ_k c_ijk dq_k

    def inverse_dynamics(q, dq, ddq):
        return mass_matrix(q) @ ddq + coriolis(q, dq) @ dq + np.ravel(gravity(q))

    return {"M": mass_matrix, "C": coriolis, "g": gravity, "tau": inverse_dynamics}


MODEL = build()
