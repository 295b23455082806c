"""The symbolic model: closed forms of the pendulum and the planar 2R arm (symbolically,
exact), and the SymPy view agreeing with the compiled functions.
"""

from __future__ import annotations

import numpy as np
import sympy

from conftest import arm_of, dynamics_of

# Round-off of the compiled model is ~1e-15 relative; identities hold to that.
EXACT_RTOL = 1e-12


def _rational(expr):
    """Floats to the rationals they print as, so exact comparison is meaningful."""
    return sympy.nsimplify(expr, rational=True)


def _same(expected, actual) -> bool:
    difference = sympy.simplify(sympy.expand_trig(_rational(expected) - _rational(actual)))
    return difference == 0


def test_pendulum_closed_form():
    """The pendulum's M = I + m l², C = 0 and g = m g0 l sin q exactly (urdf/pendulum.urdf)."""
    model = arm_of("pendulum").dynamics().symbolic
    (q,) = model.q
    mass, length, inertia = 2.0, 0.5, 0.01
    assert _same(inertia + mass * length**2, model.M[0, 0])
    assert model.C[0, 0] == 0
    assert _same(mass * 9.81 * length * sympy.sin(q), model.g[0])


def test_planar_2r_closed_form():
    """The planar 2R arm's M, Christoffel C and g equal the textbook closed form exactly."""
    model = arm_of("planar_2r").dynamics().symbolic
    q1, q2 = model.q
    dq1, dq2 = model.dq
    h = sympy.Rational(1, 8) * sympy.sin(q2)  # m2 l1 lc2 sin q2
    M = sympy.Matrix([[0.96875 + 0.25 * sympy.cos(q2), 0.09375 + 0.125 * sympy.cos(q2)],
                      [0.09375 + 0.125 * sympy.cos(q2), 0.09375]])
    C = sympy.Matrix([[-h * dq2, -h * (dq1 + dq2)], [h * dq1, 0]])
    g = sympy.Matrix([-9.81 * sympy.cos(q1) - 1.22625 * sympy.cos(q1 + q2),
                      -1.22625 * sympy.cos(q1 + q2)])
    for i in range(2):
        assert _same(g[i], model.g[i]), f"g[{i}]"
        for j in range(2):
            assert _same(M[i, j], model.M[i, j]), f"M[{i},{j}]"
            assert _same(C[i, j], model.C[i, j]), f"C[{i},{j}]"


def test_symbolic_tau_is_the_equation_of_motion():
    """symbolic.tau is M ddq + C dq + g in the documented symbols, and agrees numerically."""
    arm = arm_of("planar_2r")
    dynamics = arm.dynamics()
    model = dynamics.symbolic
    state = {**dict(zip(model.q, (0.3, -0.7))), **dict(zip(model.dq, (0.5, 1.5))),
             **dict(zip(model.ddq, (-1.0, 2.0)))}
    value = np.array(model.tau.subs(state).evalf(), dtype=float).ravel()
    np.testing.assert_allclose(value, dynamics.tau([0.3, -0.7], [0.5, 1.5], [-1.0, 2.0]),
                               rtol=EXACT_RTOL)


def test_symbolic_matches_compiled_on_the_design_arm():
    """The SymPy matrices and the compiled functions are the same model (design arm)."""
    dynamics = dynamics_of("design_arm")
    model = dynamics.symbolic
    q = np.array([0.1, -0.4, 0.8, 1.2, -0.3, 0.6])
    M = np.array(model.M.subs(dict(zip(model.q, q))).evalf(), dtype=float)
    np.testing.assert_allclose(M, dynamics.M(q), rtol=EXACT_RTOL, atol=1e-14)
    g = np.array(model.g.subs(dict(zip(model.q, q))).evalf(), dtype=float).ravel()
    np.testing.assert_allclose(g, dynamics.g(q), rtol=EXACT_RTOL, atol=1e-12)
