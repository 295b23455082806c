"""The derived model as SymPy matrices in q1..qn, dq1..dqn, for inspection and LaTeX.

The derivation keeps every intermediate quantity as a named symbol; here the
program is expanded back into closed-form expressions (``cos(q1)`` for ``c1``),
entry by entry and only on request: for general 7-DoF arms the expanded C is
enormous, while M and g of small arms stay readable.
"""

from __future__ import annotations

import sympy

from armdyn.symbolic.equations import EquationsOfMotion


class SymbolicModel:
    """M(q), C(q, dq), g(q) and τ as SymPy matrices (expanded lazily, then kept).

    Attributes:
        q, dq, ddq: SymPy symbols q1..qn, dq1..dqn, ddq1..ddqn.
    """

    def __init__(self, derivation: EquationsOfMotion):
        self.derivation = derivation
        n = derivation.chain.dof
        self.q = sympy.symbols(f"q1:{n + 1}")
        self.dq = sympy.symbols(f"dq1:{n + 1}")
        self.ddq = sympy.symbols(f"ddq1:{n + 1}")
        self._matrices: dict = {}

    def expand(self, expr) -> sympy.Expr:
        """A program expression as a SymPy expression of q, dq, ddq."""
        return sympy.sympify(self.derivation.program.expand(expr))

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
