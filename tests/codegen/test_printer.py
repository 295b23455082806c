"""The expression printer: constants that read back exactly, signs, powers, refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
import symengine as se

from armdyn.codegen.printer import Printer, number_text
from armdyn.errors import ArmdynError

# Doubles whose shortest exact form needs all 17 significant digits, or an exponent.
HARD_DOUBLES = (0.1, 1 / 3, 2 / 3, math.pi, 1.0000000000000002, 0.30000000000000004,
                5e-324, 1.7976931348623157e308, 2.2250738585072014e-308, 123456789.12345679,
                -9.81, 1e22, 2.0)


@pytest.mark.parametrize("value", HARD_DOUBLES)
def test_constants_round_trip_exactly(value):
    """Every constant is written so that C and Python read back the very same double."""
    text = Printer("c")(se.RealDouble(value))
    assert float(text.strip("()")) == value
    assert eval(Printer("python")(se.RealDouble(value))) == value  # noqa: S307


def test_integers_print_as_doubles():
    """Integer constants carry a decimal point (C must not do integer division)."""
    assert number_text(se.Integer(2)) == "2.0"
    assert Printer("c")(se.Symbol("x") / 2) in ("0.5*x", "x*0.5")


def test_negative_terms_and_factors():
    """Negative terms, factors and constants keep their meaning wherever they stand."""
    x, y = se.symbols("x y")
    values = {"x": 2.0, "y": 5.0}
    for expr, expected in ((x - y, -3.0), (-x, -2.0), (se.RealDouble(-2.5) * x * y, -25.0),
                           (x * (y - 3), 4.0), (-(x - y) * y, 15.0), (x - se.RealDouble(-0.5), 2.5),
                           (x * y ** -1, 0.4), (-x / (-y - 1), 1 / 3)):
        text = Printer("c")(expr)
        assert eval(text, values) == pytest.approx(expected, rel=1e-15), text  # noqa: S307
    assert Printer("c")(-x) == "-x"


@pytest.mark.parametrize("exponent", [2, 3, 4, -1, 5, -2, se.Rational(1, 2), se.Rational(-3, 2)])
def test_powers(exponent):
    """Small integer powers are products, x⁻¹ a division, others pow() in C and ** in
    Python; all give the same value."""
    x = se.Symbol("x")
    expr = x ** exponent
    expected = 1.7 ** float(exponent)
    c_text = Printer("c")(expr)
    python_text = Printer("python")(expr)
    assert eval(python_text, {"x": 1.7, "np": np}) == pytest.approx(expected, rel=1e-15)  # noqa: S307
    assert eval(c_text, {"x": 1.7, "pow": pow}) == pytest.approx(expected, rel=1e-15)  # noqa: S307
    if exponent in (2, 3, 4):
        assert "pow" not in c_text and "*" in c_text
    elif exponent == -1:
        assert c_text == "(1.0/x)"
    else:
        assert c_text.startswith("pow(") and "**" in python_text


def test_trigonometric_functions():
    """cos and sin are C's, and NumPy's in Python."""
    q = se.Symbol("q1")
    assert Printer("c")(se.cos(q)) == "cos(q1)"
    assert Printer("python")(se.sin(q)) == "np.sin(q1)"


def test_names_replace_symbols():
    """Symbols print as the text the caller maps them to (workspace slots)."""
    x = se.Symbol("t7")
    assert Printer("c", {x: "w[3]"})(2 * x) in ("2.0*w[3]", "w[3]*2.0")


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_non_finite_constants_are_refused(value):
    """inf and nan have no literal in C or Python: an ArmdynError, never `inf` in the code."""
    with pytest.raises(ArmdynError, match="finite"):
        Printer("c")(se.RealDouble(value) * se.Symbol("x"))
    with pytest.raises(ArmdynError, match="finite"):
        number_text(se.RealDouble(value))
