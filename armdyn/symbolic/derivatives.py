"""Analytical derivatives of τ and g with respect to q and dq, by forward mode over the program.

τ(q, dq, ddq) and g(q) are straight-line programs (:class:`~armdyn.symbolic.program.Program`);
their Jacobians are too: every definition ``t = f(a, b, ...)`` the outputs depend on gets the
derivatives ``∂t/∂x_k = Σ_a ∂f/∂a · ∂a/∂x_k`` for each coordinate x_k of q and dq, as new
definitions of the same program, so common-subexpression elimination shares them with each
other. A continuous or revolute joint's inputs are ``c = cos q``, ``s = sin q`` with
``∂c/∂q = −s``, ``∂s/∂q = c``, so derivatives are with respect to the angle.

∂τ/∂ddq is M itself (τ is linear in ddq), and the derivatives of forward dynamics follow from
those of τ: ∂ddq/∂x = −M⁻¹ ∂τ/∂x at ddq = M⁻¹ (τ − C dq − g), and ∂ddq/∂τ = M⁻¹.
"""

from __future__ import annotations

import symengine as se

from armdyn.symbolic.equations import EquationsOfMotion


def seeds(derivation: EquationsOfMotion) -> dict:
    """``{input symbol: {(variable, k): ∂input/∂variable_k}}`` for the variables q and dq."""
    table = {}
    for i in range(derivation.chain.dof):
        if i in derivation.cos_sin:
            c_i, s_i = derivation.cos_sin[i]
            table[c_i] = {("q", i): -s_i}
            table[s_i] = {("q", i): c_i}
        else:
            table[derivation.q[i]] = {("q", i): se.Integer(1)}
        table[derivation.dq[i]] = {("dq", i): se.Integer(1)}
    return table


def forward_mode(program, exprs: list, table: dict) -> list[dict]:
    """``[{(variable, k): ∂expr/∂variable_k}]`` for each expression (absent keys: zero).

    Args:
        program: the program the expressions are written in; the derivatives of every
            definition they depend on are added to it (``track=False``).
        exprs: expressions of the program's symbols.
        table: derivatives already known, ``{symbol: {key: derivative}}`` (the inputs'
            :func:`seeds`); extended in place with those of the definitions, so later calls
            reuse them.
    """
    exprs = [se.sympify(e) for e in exprs]
    for symbol, definition in program.dependencies(exprs):
        if symbol not in table:
            table[symbol] = {key: program.let(d, track=False)
                             for key, d in program.derivative(definition, table).items()}
    return [program.derivative(expr, table) for expr in exprs]


def jacobian(program, exprs: list, variable: str, dof: int, table: dict) -> list:
    """The n × n Jacobian ``∂exprs_i/∂variable_k``, flattened row-major (entries may be 0)."""
    rows = forward_mode(program, exprs, table)
    zero = se.Integer(0)
    return [row.get((variable, k), zero) for row in rows for k in range(dof)]


def derivative_outputs(derivation: EquationsOfMotion) -> dict[str, list]:
    """The derivative kernels' outputs, flattened row-major, in the derivation's program.

    * ``"dtau"``: ∂τ/∂q, ∂τ/∂dq and M (= ∂τ/∂ddq), 3 n² entries, of inputs (q, dq, ddq);
    * ``"dg"``: ∂g/∂q, n² entries, of q;
    * ``"M"`` and ``"tau"``: M and τ as in the derivation (forward dynamics needs them).
    """
    n = derivation.chain.dof
    program = derivation.program
    table = seeds(derivation)
    tau = list(derivation.tau)
    M = [derivation.M[i][j] for i in range(n) for j in range(n)]
    return {
        "dtau": (jacobian(program, tau, "q", n, table) + jacobian(program, tau, "dq", n, table)
                 + M),
        "dg": jacobian(program, list(derivation.g), "q", n, table),
        "M": M,
        "tau": tau,
    }
