"""Inputs of Dynamics: NumPy broadcasting, out=, and the names benchmarks and reports use."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from armdyn.compiled import QUANTITIES, batch_threads
from armdyn.errors import InputError
from conftest import arm_of, random_states


@pytest.fixture(scope="module")
def ur5():
    arm = arm_of("ur5")
    return arm.dynamics(), random_states(arm, 5, seed=2)


def test_a_single_state_broadcasts_over_a_batch(ur5):
    """tau(Q, dq, ddq) with Q of (N, n) and dq, ddq of (n,): the one dq, ddq for every q."""
    dynamics, (q, dq, ddq) = ur5
    N = q.shape[0]
    expected = dynamics.tau(q, np.tile(dq[0], (N, 1)), np.tile(ddq[0], (N, 1)))
    np.testing.assert_array_equal(dynamics.tau(q, dq[0], ddq[0]), expected)
    np.testing.assert_array_equal(dynamics.C(q[0], dq), dynamics.C(np.tile(q[0], (N, 1)), dq))
    np.testing.assert_array_equal(dynamics.ddq(q[:1], dq, ddq),
                                  dynamics.ddq(np.tile(q[0], (N, 1)), dq, ddq))


def test_numbers_stand_for_every_joint(ur5):
    """tau(Q, 0, 0) is the gravity torque of each state; M(0) is M at the zero pose."""
    dynamics, (q, _, _) = ur5
    np.testing.assert_allclose(dynamics.tau(q, 0, 0), dynamics.g(q), rtol=1e-14, atol=1e-14)
    np.testing.assert_array_equal(dynamics.M(0), dynamics.M(np.zeros(6)))
    np.testing.assert_array_equal(dynamics.g(0.5), dynamics.g(np.full(6, 0.5)))


def test_out_receives_the_result(ur5):
    """out= is written and returned, for one state and for a batch; a wrong one is refused."""
    dynamics, (q, dq, ddq) = ur5
    single, batch = np.empty(6), np.empty((q.shape[0], 6, 6))
    assert dynamics.tau(q[0], dq[0], ddq[0], out=single) is single
    np.testing.assert_array_equal(single, dynamics.tau(q[0], dq[0], ddq[0]))
    assert dynamics.M(q, out=batch) is batch
    np.testing.assert_array_equal(batch, dynamics.M(q))
    with pytest.raises(InputError, match=r"out is a float64 array of shape \(6,\); .*\(\d+, 6\)"):
        dynamics.g(q, out=np.empty(6))
    with pytest.raises(InputError, match="out is a list"):
        dynamics.g(q[0], out=[0.0] * 6)


def test_lists_give_the_same_results(ur5):
    """Lists take the checked path and give the same numbers as arrays."""
    dynamics, (q, dq, ddq) = ur5
    np.testing.assert_array_equal(dynamics.tau(q[0].tolist(), dq[0].tolist(), ddq[0].tolist()),
                                  dynamics.tau(q[0], dq[0], ddq[0]))


def test_quantities_table_matches_the_methods(ur5):
    """QUANTITIES names every method with its arguments and its result's shape."""
    dynamics, (q, dq, ddq) = ur5
    inputs = {"q": q, "dq": dq, "ddq": ddq, "tau": ddq}
    assert [quantity.name for quantity in QUANTITIES] == ["M", "C", "g", "tau", "ddq"]
    for quantity in QUANTITIES:
        result = getattr(dynamics, quantity.name)(*(inputs[i] for i in quantity.inputs))
        assert result.shape == (q.shape[0], *quantity.shape(dynamics.dof)), quantity.name


def test_unchecked_kernel_and_set_threads(ur5):
    """unchecked(name) is the bare kernel (status 0, result in out); set_threads keeps
    results identical."""
    dynamics, (q, dq, ddq) = ur5
    kernel, out = dynamics.unchecked("tau"), np.empty(6)
    assert kernel(q[0], dq[0], ddq[0], out) == 0
    np.testing.assert_array_equal(out, dynamics.tau(q[0], dq[0], ddq[0]))
    with pytest.raises(InputError, match="valid: M, C, g, tau, ddq"):
        dynamics.unchecked("Cdq")
    big = np.tile(q, (200, 1))
    dynamics.set_threads(2)
    try:
        two = dynamics.M(big)
    finally:
        dynamics.set_threads(batch_threads())
    np.testing.assert_array_equal(two, dynamics.M(big))


def test_out_errors_say_which_property_fails(ur5):
    """Fortran order, a strided view, read-only and a wrong dtype each get their own words."""
    dynamics, (q, _, _) = ur5
    fortran = np.empty((6, 6), order="F")
    strided = np.empty((6, 12))[:, ::2]
    readonly = np.empty((6, 6))
    readonly.setflags(write=False)
    for out, words in ((fortran, "Fortran-order"), (strided, "not contiguous"),
                       (readonly, "read-only"), (np.empty((6, 6), dtype=np.float32),
                                                 "dtype is float32")):
        with pytest.raises(InputError, match=words):
            dynamics.M(q[0], out=out)


def test_parameters_given_to_a_plain_model(ur5):
    """tau(q, dq, ddq, [1, 2, 3]) on a model without parameters says so."""
    dynamics, (q, dq, ddq) = ur5
    with pytest.raises(InputError, match=r"no parameters p.*arm\.dynamics\(parameters="):
        dynamics.tau(q[0], dq[0], ddq[0], [1, 2, 3])


@pytest.mark.parametrize("value", ["0", "-1", "abc", "2.5"])
def test_armdyn_threads_must_be_at_least_one(monkeypatch, value):
    monkeypatch.setenv("ARMDYN_THREADS", value)
    with pytest.raises(InputError, match=r"ARMDYN_THREADS=.*whole number >= 1"):
        batch_threads()


def test_cache_dir_that_is_a_file_warns_once(monkeypatch, tmp_path):
    from armdyn import _files
    from armdyn.errors import ArmdynWarning

    target = tmp_path / "not-a-folder"
    target.write_text("")
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(target))
    with pytest.warns(ArmdynWarning, match=f"ARMDYN_CACHE_DIR={target}: that is a file"):
        assert _files.cache_dir() is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _files.cache_dir() is None  # once per path


@pytest.mark.parametrize("value, match", [
    (None, r"q is None; give an array of numbers of shape \(6,\) or \(N, 6\)"),
    ([0.0, None, 0, 0, 0, 0], r"q holds None \(\[0\.0, None, .*\); give numbers"),
])
def test_none_is_named_not_called_non_finite(ur5, value, match):
    """None (or a None inside a list) says so, not 'q is not finite: [nan, ...]'."""
    dynamics, _ = ur5
    with pytest.raises(InputError, match=match):
        dynamics.M(value)
    with pytest.raises(InputError, match=match.replace("q ", "dq ", 1)):
        dynamics.C(np.zeros(6), value)


def test_straight_line_form_of_the_symbolic_model():
    """dyn.straight_line() is the CSE'd program armdyn derive prints; its python form runs
    and gives the compiled M and g."""
    arm = arm_of("planar_2r")
    dynamics = arm.dynamics()
    text = dynamics.straight_line(("M", "g"))
    assert "c1 = cos(q1)" in text and "M[1,1]" in text
    namespace: dict = {}
    exec(dynamics.straight_line(("M", "g"), language="python"), namespace)
    q = np.array([0.3, -0.7])
    values = namespace["entries"](*q)
    np.testing.assert_allclose([values[f"M[{i},{j}]"] for i in (1, 2) for j in (1, 2)],
                               dynamics.M(q).ravel(), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose([values["g[1]"], values["g[2]"]], dynamics.g(q), rtol=1e-12,
                               atol=1e-12)
    with pytest.raises(InputError, match="quantities='X'"):
        dynamics.straight_line("X")


@pytest.mark.parametrize("shape, hint", [
    ((4,), "4 = 2 + 2 is Pinocchio's nq, which stores each continuous joint (joint1, joint2) "
           "as (cos, sin)"),
    ((9,), "9 = 2 + 7 is a free-flyer q (base position and quaternion first), but this "
           "model's base is fixed (root_joint='fixed')"),
    ((5, 8), "8 = 2 + 6 is a free-flyer velocity or torque"),
    ((3,), None),
])
def test_a_wrong_length_says_what_was_expected_and_what_it_looks_like(shape, hint):
    """The expected length and joints, and Pinocchio's nq or nv when the length is theirs."""
    dynamics = arm_of("double_pendulum_continuous").dynamics()
    with pytest.raises(InputError) as caught:
        dynamics.M(np.zeros(shape))
    message = str(caught.value)
    assert message.startswith(f"q has shape {shape}; expected (2,) or (N, 2) for the joints "
                              "joint1, joint2")
    if hint is None:
        assert message.endswith("(or a number for all of them)")
    else:
        assert hint in message
