"""Parametric symbolic models: the 2R arm's and the pendulum's M, C, g in their textbook
symbols, exactly (SymPy ``simplify(difference) == 0``)."""

from __future__ import annotations

import sympy

from conftest import REPO, arm_of


def _zero(expr) -> bool:
    return sympy.simplify(sympy.nsimplify(sympy.expand_trig(expr), rational=True)) == 0


def test_planar_2r_parametric_closed_form():
    """M(l1, lc1, lc2, m1, m2, I1, I2) and g of the textbook planar 2R arm."""
    dyn = arm_of("planar_2r").dynamics(parameters=str(REPO / "tests/data/planar_2r.params.toml"))
    model = dyn.symbolic
    l1, lc1, lc2, m1, m2, I1, I2 = model.parameters
    q1, q2 = model.q
    dq1, dq2 = model.dq
    c2, g0 = sympy.cos(q2), sympy.Rational(981, 100)
    M = sympy.Matrix([
        [I1 + I2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2),
         I2 + m2 * (lc2**2 + l1 * lc2 * c2)],
        [I2 + m2 * (lc2**2 + l1 * lc2 * c2), I2 + m2 * lc2**2]])
    g = sympy.Matrix([-g0 * ((m1 * lc1 + m2 * l1) * sympy.cos(q1) + m2 * lc2 * sympy.cos(q1 + q2)),
                      -g0 * m2 * lc2 * sympy.cos(q1 + q2)])
    h = m2 * l1 * lc2 * sympy.sin(q2)
    C = sympy.Matrix([[-h * dq2, -h * (dq1 + dq2)], [h * dq1, 0]])
    for i in range(2):
        assert _zero(g[i] - model.g[i]), f"g[{i}]"
        for j in range(2):
            assert _zero(M[i, j] - model.M[i, j]), f"M[{i},{j}]"
            assert _zero(C[i, j] - model.C[i, j]), f"C[{i},{j}]"
    # The check can fail: a wrong inertia term is seen.
    assert not _zero(M[0, 0] + I1 - model.M[0, 0])


def test_pendulum_parametric_closed_form(tmp_path):
    """M = I + m l², C = 0, g = m g0 l sin q, in the file's symbols m, l, I."""
    path = tmp_path / "pendulum.toml"
    path.write_text('[symbols]\nm = 2.0\nl = 0.5\nI = 0.01\n\n[parameters]\n'
                    '"link1.mass" = "m"\n"link1.com.z" = "-l"\n"link1.inertia.iyy" = "I"\n')
    model = arm_of("pendulum").dynamics(parameters=str(path)).symbolic
    m, length, inertia = model.parameters
    (q,) = model.q
    assert _zero(model.M[0, 0] - (inertia + m * length**2))
    assert model.C[0, 0] == 0
    assert _zero(model.g[0] - m * sympy.Rational(981, 100) * length * sympy.sin(q))
