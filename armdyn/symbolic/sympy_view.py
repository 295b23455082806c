"""The derived model as SymPy matrices in q1..qn, dq1..dqn, for inspection and LaTeX.

The derivation keeps every intermediate quantity as a named symbol; here the program is
expanded back into closed-form expressions (``cos(q1)`` for ``c1``), entry by entry and only
on request: for general 7-DoF arms the expanded C is enormous, while M and g of small arms
stay readable. :func:`select_entries` turns ``armdyn derive``'s ``--quantity``/``--entry``
choices into the entries to expand.
"""

from __future__ import annotations

import sympy

from armdyn.errors import UsageError
from armdyn.symbolic.equations import EquationsOfMotion

QUANTITIES = ("M", "C", "g", "tau")
_VECTORS = ("g", "tau")


class SymbolicModel:
    """M(q), C(q, dq), g(q) and τ as SymPy matrices (expanded lazily, then kept).

    Attributes:
        derivation: the equations of motion it expands.
        q, dq, ddq: SymPy symbols q1..qn, dq1..dqn, ddq1..ddqn.
        parameters: a parametric model's parameters as real SymPy symbols named as in
            ``derivation.parameter_names`` (``m2``, ``link2.mass``); empty otherwise.
    """

    def __init__(self, derivation: EquationsOfMotion):
        self.derivation = derivation
        n = derivation.chain.dof
        self.q = sympy.symbols(f"q1:{n + 1}")
        self.dq = sympy.symbols(f"dq1:{n + 1}")
        self.ddq = sympy.symbols(f"ddq1:{n + 1}")
        self.parameters = tuple(sympy.Symbol(name, real=True)
                                for name in derivation.parameter_names)
        self._names = {sympy.Symbol(str(symbol)): named
                       for symbol, named in zip(derivation.parameters, self.parameters)}
        self._matrices: dict = {}

    def expand(self, expr) -> sympy.Expr:
        """A program expression as a SymPy expression of q, dq, ddq (and the parameters)."""
        expanded = sympy.sympify(self.derivation.program.expand(expr))
        return expanded.xreplace(self._names) if self._names else expanded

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

    def entry(self, quantity: str, index: tuple) -> sympy.Expr:
        """One entry, 0-based: ``entry("M", (0, 1))``, ``entry("g", (2,))``.

        Only that entry is expanded, except for τ (built from the whole M and C).
        """
        if quantity == "tau":
            return self.tau[index[0]]
        rows = {"M": self.derivation.M, "C": self.derivation.C,
                "g": [[e] for e in self.derivation.g]}[quantity]
        return self.expand(rows[index[0]][index[1] if len(index) > 1 else 0])


def select_entries(n: int, quantities=None, entries=None) -> list[tuple[str, tuple]]:
    """The (quantity, 0-based index) pairs ``armdyn derive`` prints.

    Args:
        n: degrees of freedom.
        quantities: names from :data:`QUANTITIES`; None or empty: M and g, or only those that
            the ``entries`` fit (``I,J`` a matrix, ``I`` a vector).
        entries: 1-based ``"I,J"`` or ``"I"`` texts; None or empty: every entry.

    Raises:
        UsageError: an entry outside 1..n, or of a shape no chosen quantity has.
    """
    entries = entries or []
    chosen = list(quantities or [])
    if not chosen:
        arity = {len(e.split(",")) for e in entries}
        chosen = [q for q, size in (("M", 2), ("g", 1)) if not arity or size in arity]
        if not chosen:
            raise UsageError(f"--entry {entries[0]!r}: give I for g or I,J for M (1-based)")
    selected = []
    for quantity in chosen:
        vector = quantity in _VECTORS
        if entries:
            indices = [_parse_entry(e, n, vector) for e in entries
                       if quantities or len(e.split(",")) == (1 if vector else 2)]
        else:
            indices = [(i,) for i in range(n)] if vector else [
                (i, j) for i in range(n) for j in range(n)]
        selected += [(quantity, index) for index in indices]
    return selected


def _parse_entry(text: str, size: int, vector: bool) -> tuple:
    try:
        parts = [int(p) for p in text.split(",")]
    except ValueError:
        raise UsageError(f"--entry {text!r}: give 1-based indices like 1,2") from None
    if vector and len(parts) == 2 and parts[1] == 1:
        parts = parts[:1]
    if len(parts) != (1 if vector else 2) or not all(1 <= p <= size for p in parts):
        shape = f"i in 1..{size}" if vector else f"i,j in 1..{size}"
        raise UsageError(f"--entry {text!r}: expected {shape}")
    return tuple(p - 1 for p in parts)
