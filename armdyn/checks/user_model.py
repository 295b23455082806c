"""``compare``: a model of your own (hand-derived, SymPy, a paper's) against Pinocchio.

Each function of the model takes one state, as people write them: ``M(q)``, ``C(q, dq)``,
``g(q)``, ``tau(q, dq, ddq)``, ``ddq(q, dq, tau)``, with 1-D float arrays in ``arm.joint_names``
order, and returns an array-like (a list, a NumPy array or matrix, a SymPy matrix). Only the
quantities given are compared, with validate's states, reference and rule
(:mod:`armdyn.checks.validate`). A function that raises, returns the wrong shape or non-finite
numbers fails its quantity with the state where it happened; the others are still compared.
On a floating base (``root_joint="free-flyer"`` or ``"planar"``) the functions take
Pinocchio's states, q of nq (a unit quaternion) and v, a, τ of nv, and return nv entries (M,
C: nv × nv), the base's first.

C is compared entry by entry with the Christoffel C (Pinocchio's ``computeCoriolisMatrix``),
and C·dq with ``rnea(q, dq, 0) − g``. Only C·dq is unique: when the entries differ but C·dq
matches, C passes as a different valid factorisation, and the report says whether Ṁ − 2C is
skew-symmetric, i.e. whether C + Cᵀ = Ṁ, with Ṁ = C* + C*ᵀ of Pinocchio's Christoffel C*
(exact for a Christoffel C, so no finite differences).
"""

from __future__ import annotations

import traceback
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from armdyn.arm import Arm
from armdyn.checks.comparison import compare_states
from armdyn.checks.validate import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    REFERENCES,
    QuantityResult,
    ValidationReport,
    check_samples,
    check_tolerances,
    make_report,
    quantity_result,
    reference_values,
    refuse_massless_joints,
)
from armdyn.compiled.dynamics import QUANTITIES, Quantity
from armdyn.compiled.floating_state import coordinates
from armdyn.errors import InputError, one_line

__all__ = ["MODEL_QUANTITIES", "compare"]

# The functions a model may provide, in the report's order.
MODEL_QUANTITIES = tuple(quantity.name for quantity in QUANTITIES)


# A function of the user's model: arrays (n,) in, an array out (or anything array-like).
Function = Callable[..., Any]


def compare(arm: Arm, *, M: Function | None = None, C: Function | None = None,
            g: Function | None = None, tau: Function | None = None, ddq: Function | None = None,
            samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
            rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, model: str = "your model",
            xacro_args: dict | None = None) -> ValidationReport:
    """Compare the functions of your own model with Pinocchio at validate's states.

    ``compare(arm, tau=my_tau)`` alone checks inverse dynamics only.

    Args:
        arm: from :func:`armdyn.load_urdf` (its joint order is the model's).
        M, C, g, tau, ddq: functions of one state: ``M(q)``, ``C(q, dq)``, ``g(q)``,
            ``tau(q, dq, ddq)``, ``ddq(q, dq, tau)``; any of them, at least one. ``ddq`` is
            given the torque Pinocchio's ``rnea`` says the state's ddq needs. On a floating
            base, of Pinocchio's q (nq) and v (nv), results of nv entries.
        samples, seed: the random states (plus six hand-picked ones), as for ``validate``.
        rtol, atol: a state passes when ``err <= atol + rtol * max|ref|``.
        model: the model's name in the report.
        xacro_args: the arguments a ``.xacro`` input was expanded with (recorded).

    Returns:
        A :class:`~armdyn.checks.validate.ValidationReport` with a row per quantity given
        (and C·dq with C); a function that failed at a state has its ``problem``.

    Raises:
        InputError: no function, something given that is not callable, negative samples or
            tolerances.
        URDFInertiaError: ``ddq`` given and a joint moves no mass (M singular).
    """
    given = {name: function for name, function in zip(MODEL_QUANTITIES, (M, C, g, tau, ddq))
             if function is not None}
    if not given:
        raise InputError("compare: give at least one of M, C, g, tau, ddq (functions of one "
                         "state)")
    for name, function in given.items():
        if not callable(function):
            raise InputError(f"compare: {name} is a {type(function).__name__}, not a function "
                             f"of one state, {_signature(name)}")
    check_samples(samples)
    check_tolerances(rtol, atol)
    if "ddq" in given:
        refuse_massless_joints(arm)
    states, refs = reference_values(arm, samples, seed)
    results = []
    for quantity in QUANTITIES:
        if quantity.name in given:
            results += _results(quantity, given[quantity.name], arm, states, refs, rtol, atol)
    return make_report(arm, results, states, samples, seed, rtol, atol, xacro_args, model)


def _results(quantity: Quantity, function: Function, arm: Arm, states: dict, refs: dict,
             rtol: float, atol: float) -> list[QuantityResult]:
    """The rows of one quantity: its comparison, or the problem that stopped it."""
    values, problem = _evaluate(quantity, function, states, arm)
    names = ["C", "C·dq"] if quantity.name == "C" else [quantity.name]
    if problem is not None:
        state, text = problem
        return [QuantityResult(name=name, reference=REFERENCES[name], max_abs_error=np.inf,
                               max_rel_error=np.inf, worst_sample=state, worst_entry=(),
                               rtol=rtol, atol=atol, passed=False, problem=text)
                for name in names]
    assert values is not None  # _evaluate gives values or a problem
    rows = _rows(arm)
    result = quantity_result(quantity.name, values, refs, rtol, atol, rows)
    if quantity.name != "C":
        return [result]
    product = np.einsum("sij,sj->si", values, states["dq"])
    bias = quantity_result("C·dq", product, refs, rtol, atol, rows)
    if not result.passed and bias.passed:
        result = replace(result, passed=True,
                         note=_other_factorisation(result, values, refs["C"], rtol, atol, arm))
    return [result, bias]


def _rows(arm: Arm) -> list[str]:
    """The names of the results' rows: the joints (a floating base's v entries first)."""
    return coordinates(arm.chain.root_joint, arm.joint_names)


def _other_factorisation(result: QuantityResult, C: np.ndarray, christoffel: np.ndarray,
                         rtol: float, atol: float, arm: Arm) -> str:
    """The note of a C whose entries differ from the Christoffel C but whose C·dq matches."""
    symmetric = compare_states(C + np.swapaxes(C, 1, 2),
                               christoffel + np.swapaxes(christoffel, 1, 2), rtol, atol,
                               _rows(arm))
    if symmetric.passed:
        skew = "Ṁ − 2C is skew-symmetric at every state (C + Cᵀ = Ṁ)"
    else:
        skew = (f"Ṁ − 2C is not skew-symmetric (C + Cᵀ differs from Ṁ by "
                f"{symmetric.max_abs:.3g} at state {symmetric.worst_state})")
    return (f"not the Christoffel C entry by entry (off by {result.max_abs_error:.3g} at state "
            f"{result.worst_sample}, entry {result.entry}), but C·dq matches: a different "
            f"valid factorisation of the Coriolis and centrifugal terms; {skew}, with Ṁ = C* + "
            "C*ᵀ of Pinocchio's Christoffel C*")


def _evaluate(quantity: Quantity, function: Function, states: dict, arm: Arm
              ) -> tuple[np.ndarray | None, tuple[int, str] | None]:
    """The function's values at every state, or ``(None, (state, problem))`` at the first bad one.

    Each call gets copies of the state's arrays, so a function that changes its arguments
    changes nothing else.
    """
    shape = quantity.shape(arm.chain.nv)
    inputs = [states[name] for name in quantity.inputs]
    out = np.empty((states["q"].shape[0],) + shape)
    for s in range(out.shape[0]):
        try:
            value = function(*(array[s].copy() for array in inputs))
        except Exception as exc:  # the user's code: reported with the state, never re-raised
            return None, (s, _at_state(quantity, s, states, f"raised {_described(exc)}"))
        try:
            out[s] = _as_array(value, shape, arm)
        except ValueError as exc:
            return None, (s, _at_state(quantity, s, states, str(exc)))
        if not np.all(np.isfinite(out[s])):
            return None, (s, _at_state(quantity, s, states, "returned non-finite numbers "
                                       f"{_numbers(out[s])}"))
    return out, None


def _as_array(value: Any, shape: tuple, arm: Arm) -> np.ndarray:
    """``value`` as a float array of ``shape``; a vector may also be a column or a row.

    Raises:
        ValueError: not numbers, or another shape (the message says what was expected).
    """
    if value is None:
        raise ValueError("returned None (a missing return?)")
    if np.iscomplexobj(value):  # a float conversion would drop the imaginary parts silently
        raise ValueError(f"returned complex numbers {np.ravel(value).tolist()}")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"returned a {type(value).__name__} that is not an array of numbers "
                         f"({one_line(exc)})") from None
    n = arm.chain.nv
    if array.shape == shape or array.size == 1 == n:
        return array.reshape(shape)
    if len(shape) == 1 and array.size == n and array.ndim == 2 and 1 in array.shape:
        return array.reshape(shape)
    expected = f"({n}, {n})" if len(shape) == 2 else f"({n},) (or a column ({n}, 1))"
    rows = (f"v's entries {', '.join(_rows(arm))} (nv = n + {n - arm.dof}: a "
            f"{arm.chain.root_joint} base's first)" if arm.chain.floating
            else f"the joints {', '.join(arm.joint_names)}")
    raise ValueError(f"returned shape {array.shape}; expected {expected} for {rows}")


def _at_state(quantity: Quantity, s: int, states: dict, text: str) -> str:
    return f"{_signature(quantity.name)} {text} at state {s} (q = {_numbers(states['q'][s])})"


def _signature(name: str) -> str:
    quantity = next(q for q in QUANTITIES if q.name == name)
    return f"{name}({', '.join(quantity.inputs)})"


def _described(exc: Exception) -> str:
    """``Type: message (file.py, line N)`` of an exception, at the line that raised it."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" ({Path(frames[-1].filename).name}, line {frames[-1].lineno})" if frames else ""
    return one_line(f"{type(exc).__name__}: {exc}{where}")


def _numbers(array: Any) -> str:
    return "[" + ", ".join(f"{x:.6g}" for x in np.ravel(array)) + "]"
