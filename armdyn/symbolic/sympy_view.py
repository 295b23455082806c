"""The derived model as SymPy matrices in q1..qn, dq1..dqn, for inspection and LaTeX.

The derivation keeps every intermediate quantity as a named symbol; here the
program is expanded back into closed-form expressions (``cos(q1)`` for ``c1``),
entry by entry and only on request: for general 7-DoF arms the expanded C is
enormous, while M and g of small arms stay readable.
"""

from __future__ import annotations

import symengine as se
import sympy

from armdyn.compiled.c_source import needed_definitions
from armdyn.symbolic.christoffel import Derivation


class SymbolicModel:
    """M(q), C(q, dq), g(q) and τ as SymPy matrices (expanded lazily, then kept).

    Attributes:
        q, dq, ddq: SymPy symbols q1..qn, dq1..dqn, ddq1..ddqn.
    """

    def __init__(self, derivation: Derivation):
        self.derivation = derivation
        n = derivation.chain.dof
        self.q = sympy.symbols(f"q1:{n + 1}")
        self.dq = sympy.symbols(f"dq1:{n + 1}")
        self.ddq = sympy.symbols(f"ddq1:{n + 1}")
        self._expanded: dict = {}
        self._matrices: dict = {}
        for i, (c, s) in derivation.cos_sin.items():
            self._expanded[c] = se.cos(derivation.q[i])
            self._expanded[s] = se.sin(derivation.q[i])

    def expand(self, expr) -> sympy.Expr:
        """A program expression as a SymPy expression of q, dq, ddq."""
        expr = se.sympify(expr)
        for symbol, definition in needed_definitions(self.derivation, [expr]):
            if symbol not in self._expanded:
                self._expanded[symbol] = definition.xreplace(
                    {s: self._expanded[s] for s in definition.free_symbols
                     if s in self._expanded})
        inputs = {s: self._expanded[s] for s in expr.free_symbols if s in self._expanded}
        return sympy.sympify(expr.xreplace(inputs))

    def _matrix(self, name, rows):
        if name not in self._matrices:
            self._matrices[name] = sympy.Matrix([[self.expand(e) for e in row] for row in rows])
        return self._matrices[name]

    @property
    def M(self) -> sympy.Matrix:
        """Mass matrix, n × n."""
        return self._matrix("M", self.derivation.M)

    @property
    def C(self) -> sympy.Matrix:
        """Christoffel Coriolis matrix, n × n."""
        return self._matrix("C", self.derivation.C)

    @property
    def g(self) -> sympy.Matrix:
        """Gravity vector, n × 1."""
        return self._matrix("g", [[e] for e in self.derivation.g])

    @property
    def tau(self) -> sympy.Matrix:
        """τ = M ddq + C dq + g, n × 1."""
        ddq = sympy.Matrix(self.ddq)
        dq = sympy.Matrix(self.dq)
        return self.M * ddq + self.C * dq + self.g
