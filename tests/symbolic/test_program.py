"""Program: named definitions, forward-mode derivatives, dependencies and expansion."""

from __future__ import annotations

import symengine as se

from armdyn.symbolic.program import Program


def _tiny():
    """c1, s1 standing for cos q1, sin q1; t0 = c1 s1, t1 = 2 t0 + x (x an untracked input),
    t2 = c1² unrelated to t1."""
    program = Program()
    q1 = se.Symbol("q1")
    s1 = se.Symbol("s1")
    c1 = program.input("c1", {0: -s1}, value=se.cos(q1))
    program.input("s1", {0: c1}, value=se.sin(q1))
    x = program.input("x")
    t0 = program.let(c1 * s1)
    t1 = program.let(2 * t0 + x)
    t2 = program.let(c1 * c1)
    return program, q1, (c1, s1, x), (t0, t1, t2)


def test_dependencies_are_the_closure_in_program_order():
    """dependencies() lists every definition an expression needs, directly or not, in order,
    and nothing else."""
    program, _, (c1, s1, x), (t0, t1, t2) = _tiny()
    assert [symbol for symbol, _ in program.dependencies([t1])] == [t0, t1]
    assert [symbol for symbol, _ in program.dependencies([t2 + t1])] == [t0, t1, t2]
    assert program.dependencies([c1 + x]) == []
    assert program.dependencies([se.Integer(3)]) == []


def test_expand_gives_closed_forms_in_q():
    """expand() replaces symbols by their definitions and inputs by the values they stand
    for; inputs without a value stay."""
    program, q1, (_, _, x), (t0, t1, _) = _tiny()
    expected = 2 * se.cos(q1) * se.sin(q1) + x
    assert se.expand(program.expand(t1) - expected) == 0
    assert se.expand(program.expand(t0 + 1) - (se.cos(q1) * se.sin(q1) + 1)) == 0


def test_derivatives_follow_the_chain_rule():
    """∂t0/∂q1 = c1² − s1² through the inputs' derivatives; the untracked input has none."""
    program, q1, (c1, s1, _), (t0, t1, _) = _tiny()
    d_t0 = program.expand(program.d(t0, 0))
    assert se.expand(d_t0 - (se.cos(q1) ** 2 - se.sin(q1) ** 2)) == 0
    assert se.expand(program.expand(program.d(t1, 0)) - 2 * d_t0) == 0
    assert program.d(t0, 1) == 0
    assert program.d(se.Integer(2), 0) == 0
