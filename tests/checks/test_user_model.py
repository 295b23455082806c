"""armdyn.compare: a user's own per-state model against Pinocchio (armdyn/checks/user_model.py)."""

from __future__ import annotations

import importlib.util
import json
from xml.etree import ElementTree

import numpy as np
import pytest
import sympy as sp

import armdyn
from conftest import REPO, arm_of


def _example(name: str):
    path = REPO / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"example_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


PLANAR = _example("planar_2r")
ALL = ("M", "C", "g", "tau", "ddq")


def _functions(model, names=ALL):
    return {name: getattr(model, name) for name in names}


def test_correct_per_state_model_passes():
    """The closed form of the planar 2R arm, one state per call, passes every quantity."""
    report = armdyn.compare(arm_of("planar_2r"), **_functions(PLANAR.christoffel), samples=20)
    assert report.passed, report.table()
    assert [q.name for q in report.quantities] == ["M", "C", "C·dq", "g", "tau", "ddq"]
    assert report.model == "your model" and "your model vs Pinocchio" in report.table()


def test_compiled_model_per_state_passes_on_continuous_joints():
    """armdyn's own functions, called one state at a time, pass on a continuous-joint arm."""
    arm = arm_of("double_pendulum_continuous")
    report = armdyn.compare(arm, **_functions(arm.dynamics()), samples=10)
    assert report.passed, report.table()


def test_wrong_mass_fails_naming_the_quantity():
    """One mass 2 % off: tau fails, and the verdict line names it."""
    wrong = PLANAR.Planar2R(m2=0.51)
    report = armdyn.compare(arm_of("planar_2r"), tau=wrong.tau, samples=10)
    assert not report.passed and report.failed() == ["tau"]
    assert report.table().splitlines()[-1].startswith("FAIL: ")
    assert "tau off by" in report.table().splitlines()[-1]


def test_tau_alone():
    """compare(arm, tau=f) compares inverse dynamics only."""
    report = armdyn.compare(arm_of("planar_2r"), tau=PLANAR.christoffel.tau, samples=5)
    assert report.passed and [q.name for q in report.quantities] == ["tau"]


def test_other_factorisation_of_C_is_reported_as_such():
    """The 2R arm's other factorisation of C: C·dq PASS, C a different valid factorisation."""
    report = armdyn.compare(arm_of("planar_2r"), C=PLANAR.alternative.C, samples=10)
    by_name = {q.name: q for q in report.quantities}
    assert list(by_name) == ["C", "C·dq"]
    assert by_name["C·dq"].passed and by_name["C"].passed and report.passed
    assert by_name["C"].max_abs_error > 0.01
    assert "different valid factorisation" in by_name["C"].note
    # Ṁ − 2C of this factorisation has a non-zero diagonal: not skew-symmetric.
    assert "is not skew-symmetric" in by_name["C"].note
    assert "different valid factorisation" in report.table()


def test_other_skew_symmetric_factorisation():
    """C + N with N skew and N·dq = 0 (the cross-product matrix of three of dq's entries) is
    another valid factorisation that keeps Ṁ − 2C skew-symmetric: the note says so."""
    arm = arm_of("design_arm")
    dynamics = arm.dynamics()

    def C(q, dq):
        N = np.zeros((6, 6))
        x, y, z = dq[:3]
        N[:3, :3] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
        return dynamics.C(q, dq) + N

    report = armdyn.compare(arm, C=C, samples=10)
    assert report.passed, report.table()
    note = report.quantities[0].note
    assert "different valid factorisation" in note and "is skew-symmetric at every state" in note


def test_wrong_C_fails_both_rows():
    """A C whose C·dq is wrong too fails C and C·dq, with no note of another factorisation."""
    def C(q, dq):
        return 1.1 * PLANAR.christoffel.C(q, dq)
    report = armdyn.compare(arm_of("planar_2r"), C=C, samples=10)
    assert report.failed() == ["C", "C·dq"]
    assert not report.quantities[0].note


@pytest.mark.parametrize("name, function, words", [
    ("M", lambda q: np.zeros((3, 3)), "returned shape (3, 3); expected (2, 2)"),
    ("g", lambda q: [np.nan, 1.0], "returned non-finite numbers [nan, 1]"),
    ("tau", lambda q, dq, ddq: 1 / 0, "raised ZeroDivisionError: division by zero"),
    ("C", lambda q, dq: sp.Matrix([[sp.Symbol("x"), 0], [0, 0]]), "is not an array of numbers"),
    ("ddq", lambda q: q, "raised TypeError"),
    ("g", lambda q: None, "returned None"),
    ("M", lambda q: np.eye(2) * (1 + 1j), "returned complex numbers"),
])
def test_bad_function_is_reported_per_quantity(name, function, words):
    """Wrong shape, NaN, an exception: the quantity fails with the state and its q, in every
    format; the other quantities are still compared; no traceback."""
    report = armdyn.compare(arm_of("planar_2r"), **{name: function, "g": PLANAR.christoffel.g}
                            if name != "g" else {name: function, "M": PLANAR.christoffel.M},
                            samples=3)
    bad = report.quantities[[q.name for q in report.quantities].index(name)]
    assert not bad.passed and words in bad.problem and "at state 0 (q = [0, 0])" in bad.problem
    others = [q for q in report.quantities if q.name not in (name, "C·dq")]
    assert others and all(q.passed for q in others)
    assert words in report.table()
    data = json.loads(json.dumps(report.to_json()))
    row = next(q for q in data["quantities"] if q["name"] == name)
    assert words in row["problem"] and row["worst_state"]["q"] == [0.0, 0.0]
    failures = [f.get("message") for f in ElementTree.fromstring(report.to_junit()).iter("failure")]
    assert any(words in message for message in failures)


@pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")
def test_lists_sympy_and_numpy_matrices_work():
    """Lists, SymPy matrices (g as a column) and numpy.matrix are all accepted."""
    model = PLANAR.christoffel
    report = armdyn.compare(
        arm_of("planar_2r"), samples=5,
        M=lambda q: model.M(q).tolist(),
        C=lambda q, dq: sp.Matrix(model.C(q, dq)),
        g=lambda q: sp.Matrix(model.g(q)),
        tau=lambda q, dq, ddq: np.matrix(model.tau(q, dq, ddq)),
        ddq=lambda q, dq, tau: list(model.ddq(q, dq, tau)))
    assert report.passed, report.table()


def test_arguments_are_one_state_in_joint_order_and_copies():
    """Each call gets 1-D float arrays of n entries; changing them changes nothing."""
    seen = []

    def tau(q, dq, ddq):
        seen.append((q.shape, str(q.dtype), dq.shape, ddq.shape))
        result = PLANAR.christoffel.tau(q, dq, ddq)
        q[:] = 99.0
        return result

    report = armdyn.compare(arm_of("planar_2r"), tau=tau, samples=3)
    assert report.passed and set(seen) == {((2,), "float64", (2,), (2,))}
    assert not np.any(report.states["q"] == 99.0)


def test_no_function_or_not_callable_is_an_input_error():
    """compare without a function, or with a non-callable, is an InputError saying so."""
    with pytest.raises(armdyn.InputError, match="at least one of M, C, g, tau, ddq"):
        armdyn.compare(arm_of("planar_2r"))
    with pytest.raises(armdyn.InputError, match="M is a ndarray, not a function"):
        armdyn.compare(arm_of("planar_2r"), M=np.eye(2))
