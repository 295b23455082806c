"""Frame kinematics as symbols (armdyn.symbolic.frames): the planar 2R arm's closed forms, exact."""

from __future__ import annotations

import sympy

from armdyn.chain import link_frames
from armdyn.symbolic.frames import centre_of_mass, frame_expressions
from conftest import arm_of


def _closed(program, exprs):
    """The expressions in closed form as SymPy, floats as the rationals they print as."""
    return [sympy.nsimplify(sympy.sympify(program.expand(e)), rational=True) for e in exprs]


def _same(expected, actual) -> bool:
    return all(sympy.simplify(sympy.expand_trig(e - a)) == 0 for e, a in zip(expected, actual))


def _link2():
    chain = arm_of("planar_2r").chain
    frame = next(f for f in link_frames(chain) if f.name == "link2")
    exprs = frame_expressions(chain, frame)
    q1, q2 = (sympy.Symbol(str(s)) for s in exprs.q)
    dq1, dq2 = (sympy.Symbol(str(s)) for s in exprs.dq)
    ddq1, ddq2 = (sympy.Symbol(str(s)) for s in exprs.ddq)
    return chain, exprs, (q1, q2, dq1, dq2, ddq1, ddq2)


def test_planar_2r_placement_and_jacobian():
    """link2 (joint 2, 1 m along link1, both axes y) sits at (cos q1, 0, −sin q1) turned by
    q1 + q2 about y; its Jacobian's first column is y × p, the second [0; y]."""
    _, exprs, (q1, q2, *_) = _link2()
    c, s = sympy.cos(q1 + q2), sympy.sin(q1 + q2)
    expected = [c, 0, s, sympy.cos(q1), 0, 1, 0, 0, -s, 0, c, -sympy.sin(q1), 0, 0, 0, 1]
    assert _same(expected, _closed(exprs.program, [v for row in exprs.placement for v in row]))
    J = exprs.jacobian["local_world_aligned"]
    column1 = [-sympy.sin(q1), 0, -sympy.cos(q1), 0, 1, 0]
    column2 = [0, 0, 0, 0, 1, 0]
    assert _same(column1 + column2, _closed(exprs.program, [J[r][0] for r in range(6)]
                                            + [J[r][1] for r in range(6)]))


def test_planar_2r_classical_acceleration_is_the_second_derivative():
    """The classical acceleration in world axes is p̈ of p = (cos q1, 0, −sin q1), and the
    angular one ddq1 + ddq2 about y."""
    _, exprs, (q1, _, dq1, _, ddq1, ddq2) = _link2()
    expected = [-sympy.sin(q1) * ddq1 - sympy.cos(q1) * dq1**2, 0,
                -sympy.cos(q1) * ddq1 + sympy.sin(q1) * dq1**2, 0, ddq1 + ddq2, 0]
    assert _same(expected, _closed(exprs.program, exprs.classical["local_world_aligned"]))


def test_planar_2r_centre_of_mass():
    """Masses m1 at 0.5 m on link1 and m2 at 0.25 m past joint 2: c = Σ m c / Σ m."""
    chain = arm_of("planar_2r").chain
    model = centre_of_mass(chain)
    q1, q2 = (sympy.Symbol(str(s)) for s in model.q)
    m1, m2 = (sympy.nsimplify(b.inertia.mass, rational=True) for b in chain.bodies)
    x = (m1 * sympy.Rational(1, 2) * sympy.cos(q1)
         + m2 * (sympy.cos(q1) + sympy.Rational(1, 4) * sympy.cos(q1 + q2))) / (m1 + m2)
    z = -(m1 * sympy.Rational(1, 2) * sympy.sin(q1)
          + m2 * (sympy.sin(q1) + sympy.Rational(1, 4) * sympy.sin(q1 + q2))) / (m1 + m2)
    assert _same([x, 0, z], _closed(model.program, model.com))
