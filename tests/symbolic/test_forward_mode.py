"""Forward-mode derivatives of a program with respect to q and dq (symbolic/derivatives.py)."""

from __future__ import annotations

import symengine as se

from armdyn.symbolic.derivatives import forward_mode
from armdyn.symbolic.program import Program


def test_forward_mode_is_the_derivative_of_the_closed_form():
    """Through c = cos q, s = sin q and a velocity v, the derivatives of a program's output
    are those of its closed form, with respect to the angle and to the velocity."""
    program = Program()
    q, v = se.Symbol("q1"), se.Symbol("dq1")
    c = program.input("c1", value=se.cos(q))
    s = program.input("s1", value=se.sin(q))
    t0 = program.let(c * s * v)
    t1 = program.let(t0 * t0 + 3 * c)
    table = {c: {("q", 0): -s}, s: {("q", 0): c}, v: {("dq", 0): se.Integer(1)}}
    (row,) = forward_mode(program, [t1 + v], table)
    closed = program.expand(t1 + v)
    for key, variable in ((("q", 0), q), (("dq", 0), v)):
        assert se.expand(program.expand(row[key]) - closed.diff(variable)) == 0


def test_unrelated_outputs_have_no_derivatives():
    """An output that uses no seeded input gets no entries (zero derivatives are left out)."""
    program = Program()
    x = program.input("x")
    t0 = program.let(x * x)
    assert forward_mode(program, [t0], {}) == [{}]
