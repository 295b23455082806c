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

from armdyn.symbolic.equations import EquationsOfMotion, tau_with_joint_terms
from armdyn.symbolic.rnea_derivatives import FRAMES, rnea_derivatives
from armdyn.symbolic.vectors import constant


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


def operation_count(program, exprs: list) -> int:
    """Arithmetic operations of ``exprs`` and their definitions, after CSE.

    After elimination of common subexpressions, counted by SymEngine's ``count_ops``: what a
    kernel of them evaluates.
    """
    definitions = program.dependencies(exprs)
    replacements, reduced = se.cse([e for _, e in definitions] + [se.sympify(e) for e in exprs])
    return (sum(se.count_ops(e) for _, e in replacements)
            + sum(se.count_ops(e) for e in reduced))


# A candidate whose operations before elimination exceed this many times the best count after
# elimination is not counted (eliminating common subexpressions of forward mode over a
# Christoffel τ of 160,000 operations takes 25 s; elimination never saves that much).
SKIP_FACTOR = 10


def cheapest(program, candidates: list) -> list:
    """The candidate (a list of blocks of expressions) with the fewest operations after CSE.

    Candidates are counted in order of their operations before elimination, and one with
    more than ``SKIP_FACTOR`` times the best count so far is not counted at all.
    """
    def unshared(blocks):
        exprs = sum(blocks, [])
        return (sum(se.count_ops(e) for _, e in program.dependencies(exprs))
                + sum(se.count_ops(se.sympify(e)) for e in exprs))

    sizes = [unshared(blocks) for blocks in candidates]
    best: list = []
    best_count: int | None = None
    for index in sorted(range(len(candidates)), key=sizes.__getitem__):
        if best_count is not None and sizes[index] > SKIP_FACTOR * best_count:
            break
        count = operation_count(program, sum(candidates[index], []))
        if best_count is None or count < best_count:
            best, best_count = candidates[index], count
    return best


def forward_mode_blocks(derivation: EquationsOfMotion, outputs: list, table: dict) -> list:
    """∂outputs/∂q and ∂outputs/∂dq by forward mode over the program, each flattened."""
    n, program = derivation.chain.dof, derivation.program
    return [jacobian(program, outputs, variable, n, table) for variable in ("q", "dq")]


def recursive_blocks(derivation: EquationsOfMotion, frame: str,
                     gravity_only: bool = False) -> list:
    """∂τ/∂q, ∂τ/∂dq, M and τ by :mod:`armdyn.symbolic.rnea_derivatives`, each flattened.

    With the joint terms: armature on M's diagonal, viscous friction on ∂τ/∂dq's (Coulomb
    friction fc sign(dq) has derivative zero wherever it is defined), all three in τ as in
    the derivation's (:func:`~armdyn.symbolic.equations.tau_with_joint_terms`). ``gravity_only``: at
    dq = ddq = 0, where the first block is ∂g/∂q. ``frame``: one of
    :data:`~armdyn.symbolic.rnea_derivatives.FRAMES`.
    """
    chain = derivation.model or derivation.chain
    program, n = derivation.program, chain.dof
    zeros = [se.Integer(0)] * n
    d_q, d_dq, M, tau = rnea_derivatives(chain, program, (derivation.cos_sin, derivation.q),
                                         *((zeros, zeros) if gravity_only
                                           else (derivation.dq, derivation.ddq)), frame)
    terms = derivation.joint_terms
    if terms is not None and not gravity_only:
        for j in range(n):
            if terms.armature is not None and terms.armature[j]:
                M[j][j] = program.let(M[j][j] + constant(terms.armature[j]), track=False)
            if terms.viscous is not None and terms.viscous[j]:
                d_dq[j][j] = program.let(d_dq[j][j] + constant(terms.viscous[j]), track=False)
        tau = tau_with_joint_terms(program, terms, tau, derivation.dq, derivation.ddq)
    return [[x for row in block for x in row] for block in (d_q, d_dq, M)] + [tau]


def substituted(program, exprs: list, values: dict) -> list:
    """``exprs`` with inputs replaced by ``values`` (``{symbol: value}``), through the program.

    Every definition the expressions depend on that uses a replaced symbol is defined again
    with the values (``track=False``); the others are shared as they are. With
    ``values = {ddq_i: 0}``, τ becomes the bias τ(q, dq, 0) without the work of M ddq.
    """
    mapping = dict(values)
    for symbol, definition in program.dependencies(exprs):
        free = definition.free_symbols
        if any(s in mapping for s in free):
            mapping[symbol] = program.let(
                definition.xreplace({s: mapping[s] for s in free if s in mapping}), track=False)
    return [e.xreplace({s: mapping[s] for s in e.free_symbols if s in mapping})
            for e in (se.sympify(e) for e in exprs)]


def derivative_outputs(derivation: EquationsOfMotion, fused: bool = False) -> dict[str, list]:
    """The derivative kernels' outputs, flattened row-major, in the derivation's program.

    * ``"dtauM"``: ∂τ/∂q, ∂τ/∂dq and ∂τ/∂ddq = M, 3 n² entries, of inputs (q, dq, ddq):
      ``tau_derivatives`` in one kernel;
    * ``"Mb"``: M and the bias τ(q, dq, 0), n² + n entries, of (q, dq): M for M⁻¹, and
      forward dynamics' M and right-hand side;
    * ``"dtau"``: ∂τ/∂q and ∂τ/∂dq, 2 n² entries, at the ddq that forward dynamics solved;
      or, ``fused`` (C: :func:`~armdyn.codegen.c_source.c_two_phase_kernel`), ``"MbD"``
      instead: M, the bias, then ∂τ/∂q and ∂τ/∂dq, one kernel whose derivatives reuse
      what M and the bias computed (velocities, rotations, composite bodies);
    * ``"dg"``: ∂g/∂q, n² entries, of q.

    Each is the cheapest (in operations after elimination of common subexpressions) of its
    candidates: forward mode over the derivation's τ or g (with the derivation's M), and the
    recursive algorithm of :mod:`armdyn.symbolic.rnea_derivatives` (whose composite bodies
    give M too, and a bias of its own) in each of its frames. Forward mode is cheaper where
    the body frames are sparse (axis-aligned joints, diagonal inertias), the recursive one on
    general arms and wherever M is wanted too. So M is the model's M to round-off, not to
    the last bit.
    """
    n = derivation.chain.dof
    program = derivation.program
    table = seeds(derivation)
    tau = list(derivation.tau)
    model_M = [derivation.M[i][j] for i in range(n) for j in range(n)]
    at_rest = {a: se.Integer(0) for a in derivation.ddq}
    bias = substituted(program, tau, at_rest)
    # each frame's M, ∂τ/∂q, ∂τ/∂dq, and its own bias (sharing its velocities and momenta)
    recursive = [(M, d_q, d_dq, substituted(program, tau_f, at_rest))
                 for d_q, d_dq, M, tau_f in (recursive_blocks(derivation, frame)
                                             for frame in FRAMES)]
    forward = forward_mode_blocks(derivation, tau, table)
    gravity = [[jacobian(program, list(derivation.g), "q", n, table)]]
    gravity += [recursive_blocks(derivation, frame, gravity_only=True)[:1] for frame in FRAMES]
    return {
        "dtauM": sum(cheapest(program, [forward + [model_M]]
                              + [[d_q, d_dq, M] for M, d_q, d_dq, _ in recursive]), []),
        "Mb": sum(cheapest(program, [[model_M, bias]]
                           + [[M, b] for M, _, _, own in recursive for b in (bias, own)]), []),
        **({"MbD": sum(cheapest(program, [[model_M, bias] + forward]
                                + [[M, own, d_q, d_dq] for M, d_q, d_dq, own in recursive]), [])}
           if fused else
           {"dtau": sum(cheapest(program, [forward] + [[d_q, d_dq]
                                                      for _, d_q, d_dq, _ in recursive]), [])}),
        "dg": cheapest(program, gravity)[0],
    }
