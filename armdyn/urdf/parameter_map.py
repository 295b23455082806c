"""What a parametric model's inputs ``p`` stand for: URDF parameters, or a parameter file.

A :class:`ParameterMap` has inputs (the entries of ``p``, with nominal values) and says which
URDF number each one sets. Chosen by name (``arm.dynamics(parameters=["*.mass"])``), every
input is one URDF parameter. From a TOML parameter file, inputs are the file's own symbols
and URDF numbers are expressions in them::

    [symbols]              # the inputs, with their nominal values
    m2 = 2.0
    b2 = 0.125
    c2 = 0.375
    l2 = 0.375

    [parameters]           # URDF parameter = expression in the symbols
    "link2.mass" = "m2"
    "link2.inertia.ixx" = "m2/12*(b2**2 + c2**2)"
    "joint3.origin.z" = "l2"

Expressions use numbers, the symbols, ``+ - * / **``, parentheses and ``sqrt``, ``sin``,
``cos``, ``tan``, ``pi``; anything else is refused with one line naming the file and key.
"""

from __future__ import annotations

import ast
import math
import re
import warnings
from pathlib import Path

from armdyn._toml import toml
from armdyn.description import CONSTANTS, FUNCTIONS, ParameterMap, ParameterSpace
from armdyn.errors import ArmdynWarning, InputError, ParameterWarning, one_line

__all__ = ["FUNCTIONS", "ParameterMap", "nominal_mismatch", "read_parameter_file"]

_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Constant, ast.Name, ast.Load, ast.Call,
            ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd)


def read_parameter_file(path, space: ParameterSpace) -> ParameterMap:
    """The :class:`ParameterMap` of a TOML parameter file (format in the module docstring).

    Raises:
        InputError: unreadable TOML, a table other than [symbols] and [parameters], a
            symbol without a finite number, an unknown URDF
            parameter (with the closest names), or an expression with a syntax error, an
            unknown symbol or a construct other than arithmetic (one line naming file and key).
    """
    path = Path(path)
    try:
        document = toml.loads(path.read_text())
    except (OSError, UnicodeDecodeError, toml.TOMLDecodeError) as exc:
        raise InputError(one_line(f"{path}: cannot read the parameter file ({exc})")) from None
    unknown = [key for key in document if key not in ("symbols", "parameters")]
    if unknown:
        raise InputError(one_line(f"{path}: unknown table or key '{unknown[0]}'; a parameter "
                                  "file has only [symbols] and [parameters]"))
    symbols = document.get("symbols", {})
    parameters = document.get("parameters", {})
    if not isinstance(symbols, dict) or not isinstance(parameters, dict) or not parameters:
        raise InputError(f"{path}: a parameter file has a [symbols] table (name = nominal "
                         "value) and a non-empty [parameters] table (URDF name = expression)")
    for name, value in symbols.items():
        if (not name.isidentifier() or name in FUNCTIONS or name in CONSTANTS
                or re.fullmatch(r"(q|dq|ddq|p)\d+", name)
                or isinstance(value, bool) or not isinstance(value, (int, float))
                or not math.isfinite(value)):
            raise InputError(one_line(f"{path}: symbols.{name} = {value!r}: give an identifier "
                                      "(not a function name, nor q1, dq1, ddq1, p1, ...: "
                                      "the model's own) and a finite number"))
    known = set(space.names)
    for name, text in parameters.items():
        if name not in known:
            raise InputError(space.unknown_message(name, space.names,
                                                   where=f"{path}: [parameters]"))
        _check_expression(path, name, text, symbols)
    _warn_unused(path, symbols, parameters)
    chosen = ParameterMap(tuple(symbols), tuple(float(v) for v in symbols.values()),
                          tuple((name, str(text)) for name, text in parameters.items()),
                          str(path))
    _warn_nominal(chosen, space)
    return chosen


def nominal_mismatch(chosen: ParameterMap, space: ParameterSpace):
    """The first URDF number the nominal values set to another value than the URDF's.

    Returns:
        ``(name, value at the nominal values, the URDF's value)``, or ``None`` when the nominal
        values reproduce every number (to a relative 1e-9, absolute 1e-12: a file's decimals).
    """
    values = chosen.urdf_values(chosen.nominal)
    for (name, value), own in zip(values.items(), space.values(list(values))):
        if not math.isclose(value, own, rel_tol=1e-9, abs_tol=1e-12):
            return name, value, float(own)
    return None


def _warn_nominal(chosen: ParameterMap, space: ParameterSpace) -> None:
    """A :class:`ParameterWarning` when the file's nominal values are not the URDF's model."""
    mismatch = nominal_mismatch(chosen, space)
    if mismatch is not None:
        name, value, own = mismatch
        warnings.warn(one_line(
            f"{chosen.source}: [parameters] {name} is {value:.10g} at the file's [symbols], the "
            f"URDF has {own:.10g}: the model without p (the nominal one) is not the URDF's; give "
            "[symbols] that reproduce the URDF's numbers, or pass p"), ParameterWarning,
            stacklevel=4)


def _warn_unused(path, symbols: dict, parameters: dict) -> None:
    """An :class:`ArmdynWarning` for symbols that no expression uses (a typo, usually)."""
    used = {node.id for text in parameters.values()
            for node in ast.walk(ast.parse(str(text), mode="eval")) if isinstance(node, ast.Name)}
    unused = [name for name in symbols if name not in used]
    if unused:
        warnings.warn(one_line(f"{path}: [symbols] {', '.join(unused)} not used by any "
                               "[parameters] expression; their entries of p change nothing"),
                      ArmdynWarning, stacklevel=3)


def _check_expression(path, key: str, text, symbols: dict) -> None:
    where = f"{path}: parameters.\"{key}\" = {text!r}"
    if not isinstance(text, (str, int, float)) or isinstance(text, bool):
        raise InputError(one_line(f"{where}: give an expression as a string, or a number"))
    try:
        tree = ast.parse(str(text), mode="eval")
    except SyntaxError as exc:
        raise InputError(one_line(f"{where}: syntax error ({exc.msg})")) from None
    for node in ast.walk(tree):
        if not isinstance(node, _ALLOWED):
            raise InputError(one_line(f"{where}: '{type(node).__name__}' is not allowed; use "
                                      "numbers, symbols, + - * / **, sqrt, sin, cos, tan, pi"))
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                               and node.func.id in FUNCTIONS and node.args
                                               and len(node.args) == 1 and not node.keywords):
            raise InputError(one_line(f"{where}: only sqrt, sin, cos, tan of one argument may "
                                      "be called"))
        if (isinstance(node, ast.Name) and node.id not in symbols and node.id not in FUNCTIONS
                and node.id not in CONSTANTS):
            raise InputError(one_line(f"{where}: unknown symbol '{node.id}'; the file's "
                                      f"[symbols] are {', '.join(symbols) or 'none'}"))
        if isinstance(node, ast.Constant) and not isinstance(node.value, (int, float)):
            raise InputError(one_line(f"{where}: {node.value!r} is not a number"))
