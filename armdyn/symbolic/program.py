"""A straight-line symbolic program ``t_i = expr_i`` with forward-mode derivatives ∂/∂q.

Written out naively the equations of motion swell beyond reach (a general 7-DoF arm's
Christoffel C has ~10¹⁰ operations unshared). So every intermediate quantity — rotation
entries, joint origins, axes, centres of mass, Jacobian columns, entries of M — becomes a
named symbol defined once, and ∂/∂q is taken by the chain rule through those symbols: each
symbol carries its own derivatives, as symbols too. The engine is SymEngine.

This is the only module that reads ``definitions`` and ``derivatives``: code generators ask
for :meth:`Program.dependencies`, closed-form views for :meth:`Program.expand`.
"""

from __future__ import annotations

import symengine as se


class Program:
    """Straight-line symbolic code ``t_i = expr_i`` with forward-mode derivatives.

    ``let(expr)`` names an expression and records its derivatives ``∂/∂q_k``
    (by the chain rule through the symbols it uses); ``let(expr, track=False)``
    names one whose derivatives are never needed (a derivative itself).

    Attributes:
        definitions: ``(symbol, expr)`` in program order; each expr uses inputs and
            earlier symbols only.
        derivatives: ``{symbol: {k: ∂symbol/∂q_k}}`` for every tracked symbol (absent k: zero).
    """

    def __init__(self):
        self.definitions: list[tuple[se.Symbol, se.Basic]] = []
        self.derivatives: dict[se.Symbol, dict[int, se.Basic]] = {}
        self._count = 0
        self._index: dict[se.Symbol, int] = {}
        # symbol -> its closed form in the program's inputs (inputs with a value, e.g. cos q1)
        self._expanded: dict[se.Symbol, se.Basic] = {}

    def input(self, name: str, derivatives: dict[int, se.Basic] | None = None,
              value: se.Basic | None = None) -> se.Symbol:
        """An input symbol of the program.

        Args:
            name: the symbol's name (``q1``, ``c1``, ...).
            derivatives: ``{k: ∂input/∂q_k}``, for inputs that depend on q.
            value: the expression the input stands for (``cos(q1)`` for ``c1``), used by
                :meth:`expand`; None: the input stands for itself.
        """
        symbol = se.Symbol(name)
        if derivatives:
            self.derivatives[symbol] = derivatives
        if value is not None:
            self._expanded[symbol] = se.sympify(value)
        return symbol

    def let(self, expr, track: bool = True):
        """A symbol naming ``expr`` (numbers and symbols are returned as they are)."""
        expr = se.sympify(expr)
        if expr.is_Number or expr.is_Symbol:
            return expr
        symbol = se.Symbol(f"t{self._count}")
        self._count += 1
        self._index[symbol] = len(self.definitions)
        self.definitions.append((symbol, expr))
        if track:
            derivs = self.derivative(expr)
            if derivs:
                self.derivatives[symbol] = {k: self.let(d, track=False)
                                            for k, d in derivs.items()}
        return symbol

    def derivative(self, expr, table: dict | None = None) -> dict:
        """``{k: ∂expr/∂q_k}`` for an expression of tracked symbols (chain rule).

        ``table``: other derivatives to chain through instead of :attr:`derivatives`,
        ``{symbol: {key: ∂symbol/∂key}}`` (the result is then keyed the same way).
        """
        total: dict = {}
        for symbol in expr.free_symbols:
            inner = (self.derivatives if table is None else table).get(symbol)
            if not inner:
                continue
            outer = _without_sign_derivatives(expr.diff(symbol))
            for k, d in inner.items():
                total[k] = total.get(k, 0) + outer * d
        return {k: d for k, d in total.items() if d != 0}

    def d(self, symbol, k: int):
        """∂symbol/∂q_k (zero when the symbol does not depend on q_k)."""
        if not isinstance(symbol, se.Symbol):
            return se.Integer(0)
        return self.derivatives.get(symbol, {}).get(k, se.Integer(0))

    def dependencies(self, exprs) -> list[tuple[se.Symbol, se.Basic]]:
        """The definitions that ``exprs`` depend on, directly or not, in program order."""
        index = self._index
        needed = set()
        stack = [s for e in exprs for s in se.sympify(e).free_symbols if s in index]
        while stack:
            symbol = stack.pop()
            if symbol in needed:
                continue
            needed.add(symbol)
            stack.extend(s for s in self.definitions[index[symbol]][1].free_symbols
                         if s in index and s not in needed)
        return [self.definitions[i] for i in sorted(index[s] for s in needed)]

    def expand(self, expr) -> se.Basic:
        """``expr`` in closed form: every program symbol replaced by its definition.

        Inputs given a ``value`` are replaced by that value too (``c1`` by ``cos(q1)``). Expansions
        are kept, so expanding many entries of one program costs each definition once.
        """
        expr = se.sympify(expr)
        expanded = self._expanded
        for symbol, definition in self.dependencies([expr]):
            if symbol not in expanded:
                expanded[symbol] = definition.xreplace(
                    {s: expanded[s] for s in definition.free_symbols if s in expanded})
        return expr.xreplace({s: expanded[s] for s in expr.free_symbols if s in expanded})


def _without_sign_derivatives(expr):
    """``expr`` with ∂sign(x)/∂x = 0, its value wherever it is defined (x ≠ 0).

    sign enters through Coulomb friction fc·sign(dq) (:mod:`armdyn.urdf.joint_terms`);
    SymEngine leaves its derivative unevaluated.
    """
    stuck = [d for d in expr.atoms(se.Derivative) if isinstance(d.args[0], se.sign)]
    return expr.xreplace({d: se.Integer(0) for d in stuck}) if stuck else expr
