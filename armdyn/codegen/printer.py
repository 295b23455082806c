"""SymEngine expressions as C or Python (NumPy) expression text.

SymEngine's own printers round floats to 15 digits, which would cost the last bits of
accuracy against Pinocchio, so this small printer writes every constant with 17 significant
digits (``repr`` of a double: it reads back as the same double). A non-finite constant is
refused: neither C nor Python source has a literal for it.
"""

from __future__ import annotations

import math

from armdyn.errors import InputError


def number_text(expr) -> str:
    """A SymEngine number as a literal that reads back as the same double.

    For example ``2.0``, ``-0.5``, ``1.0000000000000002``, ``1e-300``.

    Raises:
        InputError: the number is infinite or NaN.
    """
    value = float(expr)
    if not math.isfinite(value):
        raise InputError(f"cannot write the constant {value!r} into generated code: every "
                         "number of the model (masses, inertias, origins, axes) must be finite")
    text = repr(value)
    if "e" not in text and "." not in text:
        text += ".0"
    return text


class Printer:
    """Prints SymEngine expressions; ``names`` maps symbols to the text that stands for them.

    Args:
        language: ``"c"`` (``pow``, ``cos``) or ``"python"`` (``**``, ``np.cos``).
        names: {symbol: text}; other symbols print as their names.
        function_prefix: when given, cos and sin print as ``<prefix>cos(...)`` (functions of
            the two-state C kernels).
    """

    def __init__(self, language: str, names: dict | None = None, function_prefix: str = ""):
        self.language = language
        self.names = names or {}
        # cos and sin as <prefix>cos: the two-state C kernels' own (of GCC vector types).
        self.function_prefix = function_prefix

    def __call__(self, expr) -> str:
        """``expr`` as an expression in the language, as text."""
        return self.print(expr, 0)

    # precedence: 0 top, 1 sum, 2 product, 3 atom/power operand
    def print(self, expr, parent: int) -> str:
        """``expr`` as text, parenthesised for an operand of precedence ``parent``."""
        kind = type(expr).__name__
        if expr.is_Symbol:
            return self.names.get(expr, expr.name)
        if expr.is_Number:
            text = number_text(expr)
            return f"({text})" if text.startswith("-") and parent > 0 else text
        if kind == "Add":
            terms = [self.print(a, 1) for a in expr.args]
            text = terms[0]
            for term in terms[1:]:
                text += f" - {term[1:]}" if term.startswith("-") else f" + {term}"
            return f"({text})" if parent > 1 else text
        if kind == "Mul":
            args = list(expr.args)
            sign = ""
            if args[0].is_Number and float(args[0]) == -1.0:
                sign, args = "-", args[1:]
            text = sign + "*".join(self.print(a, 2) for a in args)
            return f"({text})" if parent > 1 or (sign and parent > 0) else text
        if kind == "Pow":
            return self._power(*expr.args)
        if kind in ("cos", "sin", "tan"):
            if self.function_prefix:
                return f"{self.function_prefix}{kind}({self.print(expr.args[0], 0)})"
            prefix = "" if self.language == "c" else "np."
            return f"{prefix}{kind}({self.print(expr.args[0], 0)})"
        if kind == "sign":  # sign(0) = 0 (Coulomb friction at rest)
            inner = self.print(expr.args[0], 0)
            if self.function_prefix:
                return f"{self.function_prefix}sign({inner})"
            if self.language == "c":
                return f"((double)(({inner} > 0.0) - ({inner} < 0.0)))"
            return f"np.sign({inner})"
        raise NotImplementedError(f"cannot print {kind}: {expr}")

    def _power(self, base, exponent) -> str:
        # Small integer powers as products (exact and faster than pow), x⁻¹ as a division.
        if exponent.is_Integer and 1 <= int(exponent) <= 4:
            inner = self.print(base, 3)
            return "(" + "*".join([inner] * int(exponent)) + ")"
        if exponent.is_Integer and int(exponent) == -1:
            return f"(1.0/{self.print(base, 3)})"
        if self.function_prefix:
            return f"{self.function_prefix}pow({self.print(base, 0)}, {self.print(exponent, 0)})"
        if self.language == "c":
            return f"pow({self.print(base, 0)}, {self.print(exponent, 0)})"
        return f"({self.print(base, 3)}**{self.print(exponent, 3)})"
