"""The single-call fast entries of the C extension and the batch pool.

Every argument the fast entry does not take (another dtype or shape, a view, a subclass, a
non-finite value, a wrong ``out``) must give what the checked path gives: the same numbers
or the same error. Batches over the pool must equal one thread bitwise.
"""

from __future__ import annotations

import multiprocessing
import re
import threading

import numpy as np
import pytest

from armdyn.bench.generated import general_urdf
from armdyn.compiled import batch_threads, compile_dynamics
from armdyn.errors import ArmdynError, ArmdynWarning, SingularMassMatrixError
from armdyn.urdf.build import chain_from_string
from conftest import arm_of, random_states

NAMES = {"M": ("q",), "C": ("q", "dq"), "g": ("q",), "tau": ("q", "dq", "ddq"),
         "ddq": ("q", "dq", "tau")}


@pytest.fixture(scope="module")
def ur5():
    arm = arm_of("ur5")
    dynamics = arm.dynamics()
    q, dq, ddq = random_states(arm, 9, seed=4)
    return dynamics, {"q": q, "dq": dq, "ddq": ddq, "tau": dynamics.tau(q, dq, ddq)}


def _checked(dynamics, name, arguments, out=None):
    """The checked path alone (what every refused argument used to get)."""
    return dynamics._model.checked(name, arguments, out)


def _outcome(function):
    try:
        return "value", function()
    except ArmdynError as exc:
        return type(exc).__name__, str(exc)


def _same(dynamics, name, arguments, out=None, out_checked=None):
    """The method and the checked path agree: bitwise equal results, or the same error."""
    got = _outcome(lambda: getattr(dynamics, name)(*arguments, out=out))
    expected = _outcome(lambda: _checked(dynamics, name, arguments, out_checked))
    assert got[0] == expected[0], (got, expected)
    if got[0] == "value":
        np.testing.assert_array_equal(got[1], expected[1])
        assert got[1].dtype == np.float64 and got[1].flags.c_contiguous
    else:
        assert got[1] == expected[1]
    return got


def _variants(array):
    """The same numbers in forms the fast entry refuses, and forms it takes."""
    swapped = array.astype(array.dtype.newbyteorder(">"))
    fortran = np.asfortranarray(array) if array.ndim == 2 else array
    strided = np.repeat(array, 2, axis=-1)[..., ::2]
    readonly = array.copy()
    readonly.setflags(write=False)

    class Sub(np.ndarray):
        pass

    return {"array": array, "list": array.tolist(), "float32": array.astype(np.float32),
            "int": np.round(array).astype(int), "bool": array > 0, "byte-swapped": swapped,
            "fortran": fortran, "strided": strided, "read-only": readonly,
            "subclass": array.view(Sub), "complex": array.astype(complex),
            "wrong n": array[..., :5], "scalar": 0.5, "3-d": array[None]}


@pytest.mark.parametrize("name", list(NAMES))
@pytest.mark.parametrize("batch", [False, True])
def test_every_form_of_input_gives_the_checked_paths_answer(ur5, name, batch):
    """Each input in each form (one state or a batch): same numbers or same error."""
    dynamics, states = ur5
    base = [states[k] if batch else states[k][0] for k in NAMES[name]]
    for position in range(len(base)):
        for label, variant in _variants(base[position]).items():
            arguments = list(base)
            arguments[position] = variant
            _same(dynamics, name, tuple(arguments))


@pytest.mark.parametrize("name", list(NAMES))
def test_non_finite_values_are_named_as_before(ur5, name):
    """NaN or inf in one state or deep in a batch: the checked path's message."""
    dynamics, states = ur5
    for position in range(len(NAMES[name])):
        for batch in (False, True):
            arguments = [states[k].copy() if batch else states[k][0].copy()
                         for k in NAMES[name]]
            bad = arguments[position].reshape(-1)
            bad[-3] = np.nan if position % 2 == 0 else np.inf
            kind, message = _same(dynamics, name, tuple(arguments))
            assert kind == "InputError" and "is not finite" in message


@pytest.mark.parametrize("name", list(NAMES))
def test_out_is_filled_or_refused_as_before(ur5, name):
    """A right out is filled and returned; every wrong one is refused with the same words."""
    dynamics, states = ur5
    for batch in (False, True):
        arguments = tuple(states[k] if batch else states[k][0] for k in NAMES[name])
        expected = getattr(dynamics, name)(*arguments)
        out = np.full(expected.shape, np.nan)
        assert getattr(dynamics, name)(*arguments, out=out) is out
        np.testing.assert_array_equal(out, expected)
        readonly = np.empty(expected.shape)
        readonly.setflags(write=False)
        wrong = {"float32": np.empty(expected.shape, np.float32),
                 "shape": np.empty(expected.shape + (1,)), "list": expected.tolist(),
                 "fortran": np.empty(expected.shape[::-1]).T, "read-only": readonly,
                 "strided": np.empty(expected.shape[:-1] + (2 * expected.shape[-1],))[..., ::2]}
        if expected.ndim == 1:  # a transposed 1-d array is C-contiguous: a right out
            del wrong["fortran"]
        for label, bad in wrong.items():
            kind, _ = _same(dynamics, name, arguments, out=bad, out_checked=bad)
            assert kind == "InputError", label


def test_singular_mass_matrix_is_reported_as_before():
    """ddq and Minv where M is not positive definite (a massless last link): the checked
    path's error, for one state and a batch, over the pool too."""
    text = re.sub(r'(<link name="link2">)\s*<inertial>.*?</inertial>', r"\1", general_urdf(2),
                  flags=re.S)
    with pytest.warns(ArmdynWarning, match="has no mass"):
        chain = chain_from_string(text.encode(), source="<massless last link>")
    dynamics = compile_dynamics(chain, "c")
    for q in (np.zeros(2), np.zeros((300, 2))):
        kind, message = _same(dynamics, "ddq", (q, q, q))
        assert kind == "SingularMassMatrixError" and "state 0" in message
        with pytest.raises(SingularMassMatrixError, match="state 0"):
            dynamics.Minv(q)


def test_derivatives_and_regressor_take_the_fast_entry_too(ur5):
    """Their results equal the checked path's, for one state and a batch, with and without
    out; a wrong input gets the same error."""
    dynamics, states = ur5
    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    for args in ((q[0], dq[0], ddq[0]), (q, dq, ddq)):
        blocks = dynamics.tau_derivatives(*args)
        # the checked path's blocks, stacked again
        checked = np.stack(dynamics._derivatives.checked("tau_derivatives", args), axis=-3)
        for k in range(3):
            np.testing.assert_array_equal(blocks[k], checked[..., k, :, :])
        out = np.empty(checked.shape)
        assert dynamics.tau_derivatives(*args, out=out)[0].base is out
        np.testing.assert_array_equal(out, checked)
        np.testing.assert_array_equal(dynamics.regressor(*args),
                                      dynamics.regressor(*(a.tolist() for a in args)))
        np.testing.assert_array_equal(dynamics.Minv(args[0]),
                                      dynamics.Minv(args[0].tolist()))
    with pytest.raises(ArmdynError, match=r"q has shape \(5,\)"):
        dynamics.g_derivative(q[0, :5])


def test_parametric_fast_entry_takes_p_as_before():
    """p as (k,), per state (N, k), a list, non-finite: as the checked path."""
    arm = arm_of("planar_2r")
    dyn = arm.dynamics(parameters="*.mass")
    q, dq, ddq = (a[:7].copy() for a in random_states(arm, 7, seed=5))
    p = dyn.nominal * 1.5
    ps = np.tile(p, (7, 1)) * np.linspace(0.5, 1.5, 7)[:, None]
    np.testing.assert_array_equal(dyn.tau(q, dq, ddq, p), dyn.tau(q, dq, ddq, p.tolist()))
    np.testing.assert_array_equal(dyn.tau(q, dq, ddq, ps), dyn.tau(q, dq, ddq, ps.tolist()))
    np.testing.assert_array_equal(dyn.M(q[0], ps[:1]), dyn.M(q[0], ps[0]))
    out = np.empty((7, 2, 2))
    assert dyn.M(q, ps, out=out) is out
    np.testing.assert_array_equal(out, dyn.M(q, ps.tolist()))
    ps[3, 0] = np.nan
    with pytest.raises(ArmdynError, match=r"p \(state 3\) is not finite"):
        dyn.tau(q, dq, ddq, ps)


def _pooled(dynamics, count):
    dynamics._model.kernels.set_threads(count, True)


@pytest.mark.parametrize("count", [2, 3])
def test_pool_results_equal_one_thread_bitwise(ur5, count):
    """Batches over the pool (forced, whatever the load) equal one thread bitwise, at sizes
    around the chunking; the earliest non-finite state is named."""
    dynamics, _ = ur5
    rng = np.random.default_rng(7)
    before = dynamics.pool_stats()["pooled"]
    try:
        for size in (47, 48, 49, 50, 127, 1001, 4097):
            q, dq, ddq = (rng.uniform(-2, 2, size=(size, 6)) for _ in range(3))
            dynamics.set_threads(1)
            alone = [dynamics.M(q), dynamics.C(q, dq), dynamics.tau(q, dq, ddq),
                     dynamics.ddq(q, dq, ddq)]
            _pooled(dynamics, count)
            pooled = [dynamics.M(q), dynamics.C(q, dq), dynamics.tau(q, dq, ddq),
                      dynamics.ddq(q, dq, ddq)]
            for a, b in zip(alone, pooled):
                np.testing.assert_array_equal(a, b)
            ddq[size - 2, 1] = np.inf
            q[size // 2, 0] = np.nan
            with pytest.raises(ArmdynError, match=rf"q \(state {size // 2}\) is not finite"):
                dynamics.tau(q, dq, ddq)
    finally:
        dynamics.set_threads(batch_threads())
    assert dynamics.pool_stats()["pooled"] > before


def test_concurrent_callers_share_the_pool(ur5):
    """Python threads calling batches at once (one gets the pool, the others run alone)
    get the results of one thread."""
    dynamics, _ = ur5
    rng = np.random.default_rng(8)
    q = rng.uniform(-2, 2, size=(3000, 6))
    dynamics.set_threads(1)
    expected = dynamics.M(q)
    _pooled(dynamics, 2)
    results, errors = [], []

    def run():
        try:
            for _ in range(20):
                results.append(dynamics.M(q))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    try:
        workers = [threading.Thread(target=run) for _ in range(3)]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
    finally:
        dynamics.set_threads(batch_threads())
    assert not errors and len(results) == 60
    for result in results:
        np.testing.assert_array_equal(result, expected)


def _child_batch(connection):
    dynamics = arm_of("ur5").dynamics()
    q = np.random.default_rng(9).uniform(-2, 2, size=(2000, 6))
    _pooled(dynamics, 2)
    connection.send(dynamics.M(q))
    connection.close()


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(), reason="no fork")
def test_a_forked_child_runs_batches(ur5):
    """After fork (the pool's workers are not in the child) a batch still runs."""
    dynamics, _ = ur5
    q = np.random.default_rng(9).uniform(-2, 2, size=(2000, 6))
    _pooled(dynamics, 2)
    try:
        expected = dynamics.M(q)  # the parent's pool has started its worker
        context = multiprocessing.get_context("fork")
        receive, send = context.Pipe(duplex=False)
        child = context.Process(target=_child_batch, args=(send,))
        child.start()
        assert receive.poll(60), "the child did not answer"
        np.testing.assert_array_equal(receive.recv(), expected)
        child.join(10)
        assert child.exitcode == 0
    finally:
        dynamics.set_threads(batch_threads())


def test_bound_methods_answer_every_call_form_as_the_method(ur5):
    """The C callables bound as M, C, g, tau, ddq: positional or keyword out, keyword
    inputs, missing or extra arguments give what the class's method gives."""
    dynamics, states = ur5
    assert type(dynamics.M).__name__ == "builtin_function_or_method"
    for name, inputs in NAMES.items():
        method = getattr(type(dynamics), name).__get__(dynamics)
        arguments = tuple(states[k][0] for k in inputs)
        shape = method(*arguments).shape
        forms = [((), {}), (arguments, {}), (arguments, {"out": np.empty(shape)}),
                 (arguments + (np.empty(shape),), {}), (arguments[:-1], {}),
                 (arguments, {"out": None}), (arguments + (None, None), {}),
                 ((), dict(zip(inputs, arguments))), (arguments, {"p": 1})]
        for positional, keywords in forms:
            got = _outcome_any(lambda: getattr(dynamics, name)(*positional, **keywords))
            expected = _outcome_any(lambda: method(*positional, **keywords))
            assert got[0] == expected[0], (name, positional, keywords)
            if got[0] == "value":
                np.testing.assert_array_equal(got[1], expected[1])
            else:
                assert got[1] == expected[1]


def _outcome_any(function):
    try:
        return "value", function()
    except (ArmdynError, TypeError) as exc:
        return type(exc).__name__, str(exc)
