"""Print a derived :class:`~armdyn.derive.Program` as straight-line C or Python.

SymEngine's own printers round floats to 15 digits, which would cost the last
bits of accuracy against Pinocchio, so this small printer writes every
constant with 17 significant digits (exact round trip of a double).

Each quantity (M, g, C, C·dq, τ) becomes its own function holding only the
definitions it needs, in program order.
"""

from __future__ import annotations

import symengine as se

from .derive import Derivation

# Kernel names and what each returns, in the order the C library exports them.
KERNELS = ("M", "g", "C", "Cdq", "tau")


def _number(expr) -> str:
    value = float(expr)
    text = repr(value)
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


class _Printer:
    def __init__(self, language: str):
        self.language = language

    def __call__(self, expr) -> str:
        return self.print(expr, 0)

    # precedence: 0 top, 1 sum, 2 product, 3 atom/power operand
    def print(self, expr, parent: int) -> str:
        kind = type(expr).__name__
        if expr.is_Symbol:
            return expr.name
        if expr.is_Number:
            text = _number(expr)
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
            text = "*".join(self.print(a, 2) for a in args)
            text = sign + text
            return f"({text})" if parent > 1 or (sign and parent > 0) else text
        if kind == "Pow":
            base, exponent = expr.args
            if exponent.is_Integer and 1 <= int(exponent) <= 4:
                inner = self.print(base, 3)
                text = "*".join([inner] * int(exponent))
                return f"({text})"
            if exponent.is_Integer and int(exponent) == -1:
                return f"(1.0/{self.print(base, 3)})"
            if self.language == "c":
                return f"pow({self.print(base, 0)}, {self.print(exponent, 0)})"
            return f"({self.print(base, 3)}**{self.print(exponent, 3)})"
        if kind in ("cos", "sin"):
            prefix = "" if self.language == "c" else "np."
            return f"{prefix}{kind}({self.print(expr.args[0], 0)})"
        raise NotImplementedError(f"cannot print {kind}: {expr}")


def outputs(derivation: Derivation) -> dict[str, list]:
    """The expressions each kernel returns, flattened row-major."""
    n = derivation.chain.dof
    return {
        "M": [derivation.M[i][j] for i in range(n) for j in range(n)],
        "g": list(derivation.g),
        "C": [derivation.C[i][j] for i in range(n) for j in range(n)],
        "Cdq": list(derivation.Cdq),
        "tau": list(derivation.tau),
    }


def needed_definitions(derivation: Derivation, expressions) -> list[tuple]:
    """The program's definitions that ``expressions`` depend on, in program order."""
    definitions = derivation.program.definitions
    index = {symbol: i for i, (symbol, _) in enumerate(definitions)}
    needed = set()
    stack = [s for e in expressions for s in se.sympify(e).free_symbols if s in index]
    while stack:
        symbol = stack.pop()
        if symbol in needed:
            continue
        needed.add(symbol)
        stack.extend(s for s in definitions[index[symbol]][1].free_symbols
                     if s in index and s not in needed)
    return [definitions[i] for i in sorted(index[s] for s in needed)]


def _inputs_used(derivation: Derivation, kernel: str) -> tuple[bool, bool]:
    return kernel in ("C", "Cdq", "tau"), kernel == "tau"


def python_source(derivation: Derivation) -> str:
    """A Python module with one function per kernel, vectorised over a batch axis.

    Each function takes q, dq, ddq as arrays of shape (n, N) and returns a list of
    arrays (or scalars broadcastable to N) in row-major output order.
    """
    printer = _Printer("python")
    lines = ["import numpy as np", ""]
    for kernel, exprs in outputs(derivation).items():
        lines.append(f"def {kernel}(q, dq, ddq):")
        lines.extend(_python_prologue(derivation))
        for symbol, expr in needed_definitions(derivation, exprs):
            lines.append(f"    {symbol.name} = {printer(expr)}")
        lines.append("    return [" + ", ".join(printer(se.sympify(e)) for e in exprs) + "]")
        lines.append("")
    return "\n".join(lines)


def _python_prologue(derivation: Derivation) -> list[str]:
    lines = []
    for i in range(derivation.chain.dof):
        if i in derivation.cos_sin:
            lines.append(f"    c{i + 1} = np.cos(q[{i}]); s{i + 1} = np.sin(q[{i}])")
        lines.append(f"    q{i + 1} = q[{i}]; dq{i + 1} = dq[{i}]; ddq{i + 1} = ddq[{i}]")
    return lines


def c_source(derivation: Derivation, header_comment: str = "") -> str:
    """C99 source: ``static void armdyn_<kernel>(const double *q, const double *dq,
    const double *ddq, double *out)`` for each kernel, plus forward dynamics by Cholesky."""
    printer = _Printer("c")
    n = derivation.chain.dof
    lines = []
    if header_comment:
        lines += ["/*", *(f" * {line}".rstrip() for line in header_comment.splitlines()), " */"]
    lines += ["#include <math.h>", ""]
    for kernel, exprs in outputs(derivation).items():
        lines.append(f"static void armdyn_{kernel}(const double *q, const double *dq, "
                     "const double *ddq, double *out) {")
        lines.append("    (void)q; (void)dq; (void)ddq;")
        for i in range(n):
            if i in derivation.cos_sin:
                lines.append(f"    const double c{i + 1} = cos(q[{i}]), s{i + 1} = sin(q[{i}]);")
            else:
                lines.append(f"    const double q{i + 1} = q[{i}];")
            lines.append(f"    const double dq{i + 1} = dq[{i}], ddq{i + 1} = ddq[{i}];")
            lines.append(f"    (void)dq{i + 1}; (void)ddq{i + 1};")
        for symbol, expr in needed_definitions(derivation, exprs):
            lines.append(f"    const double {symbol.name} = {printer(expr)};")
        for k, expr in enumerate(exprs):
            lines.append(f"    out[{k}] = {printer(se.sympify(expr))};")
        lines.append("}")
        lines.append("")
    lines.append(_C_FORWARD_DYNAMICS.replace("@N@", str(n)))
    return "\n".join(lines)


# Forward dynamics: ddq = M⁻¹ (tau − C dq − g), by Cholesky of the symmetric
# positive-definite M. Returns 0, or 1 when M is not positive definite.
_C_FORWARD_DYNAMICS = """\
static int armdyn_ddq(const double *q, const double *dq, const double *tau, double *out) {
    enum { n = @N@ };
    double m[n * n], rhs[n];
    armdyn_M(q, dq, 0, m);
    armdyn_Cdq(q, dq, 0, rhs);
    double g[n];
    armdyn_g(q, dq, 0, g);
    for (int i = 0; i < n; ++i) rhs[i] = tau[i] - rhs[i] - g[i];
    /* In-place Cholesky M = L L^T (lower triangle). */
    for (int j = 0; j < n; ++j) {
        double d = m[j * n + j];
        for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
        if (!(d > 0.0)) return 1;
        d = sqrt(d);
        m[j * n + j] = d;
        for (int i = j + 1; i < n; ++i) {
            double s = m[i * n + j];
            for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
            m[i * n + j] = s / d;
        }
    }
    for (int i = 0; i < n; ++i) {          /* L y = rhs */
        double s = rhs[i];
        for (int k = 0; k < i; ++k) s -= m[i * n + k] * rhs[k];
        rhs[i] = s / m[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {     /* L^T x = y */
        double s = rhs[i];
        for (int k = i + 1; k < n; ++k) s -= m[k * n + i] * rhs[k];
        rhs[i] = s / m[i * n + i];
    }
    for (int i = 0; i < n; ++i) out[i] = rhs[i];
    return 0;
}
"""
