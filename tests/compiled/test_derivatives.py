"""Derivatives of the dynamics: against Pinocchio's analytical ones and finite differences.

``tau_derivatives``, ``ddq_derivatives``, ``g_derivative`` and ``Minv`` against
computeRNEADerivatives, computeABADerivatives, computeGeneralizedGravityDerivatives (mapped by
joint name), against central differences of armdyn's own τ, ddq and g, and their inputs
(shapes, broadcasting, out=, errors) and building (on first use, cached apart, every backend).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from armdyn.bench.generated import general_urdf
from armdyn.checks.reference import PinocchioReference
from armdyn.compiled import DERIVATIVE_QUANTITIES, compile_dynamics
from armdyn.errors import ArmdynWarning, InputError, SingularMassMatrixError
from armdyn.urdf.build import chain_from_string
from conftest import LOCAL_ARMS, REAL_ARMS, arm_of, prismatic_arm, random_states

# Both sides are exact in double precision: agreement is round-off (measured ≤ 4e-14
# relative for ∂τ and ∂g on every arm here).
PINOCCHIO_RTOL = 1e-12
# M⁻¹ and so ∂ddq/∂x = −M⁻¹ ∂τ/∂x carry M's round-off amplified by its condition number κ:
# ~ε κ relative, whoever computes them (measured 1.2e-12 at κ = 5.6e3 on the generated arm
# with prismatic joints, where M itself agrees to 6e-16). Their tolerance is the larger of
# PINOCCHIO_RTOL and CONDITION_FACTOR ε κ.
CONDITION_FACTOR = 4.0
FORWARD = ("ddq_derivatives", "Minv")

# Central differences (f(x + h) − f(x − h)) / 2h err by truncation ~ h² |f'''| / 6 and by
# round-off ~ ε |f| / h (ε = 2.2e-16). Both are ~1e-11 relative at h = 1e-5 (the optimum
# (3ε)^(1/3) ≈ 1e-5 for the O(1) scales of q in rad or m); the tolerance leaves four
# orders of magnitude for third derivatives and values larger than the Jacobian itself,
# while a wrong entry (a missing term is O(1) relative) is still caught.
FD_STEP = 1e-5
FD_RTOL = 1e-7


ARMS = (*LOCAL_ARMS, *REAL_ARMS, "prismatic_general")


def load(name: str):
    return prismatic_arm() if name == "prismatic_general" else arm_of(name)


def ours(dynamics, q, dq, ddq, tau) -> dict:
    return {"tau_derivatives": dynamics.tau_derivatives(q, dq, ddq),
            "ddq_derivatives": dynamics.ddq_derivatives(q, dq, tau),
            "g_derivative": dynamics.g_derivative(q), "Minv": dynamics.Minv(q)}


@pytest.mark.parametrize("name", ARMS)
def test_derivatives_match_pinocchio(name):
    """Every block of every derivative within 1e-12 of Pinocchio's, relative to its size
    (M⁻¹ and ∂ddq: or within the round-off of inverting M, when that is larger)."""
    arm = load(name)
    dynamics, reference = arm.dynamics(), PinocchioReference(arm)
    q, dq, ddq = random_states(arm, 8, seed=5)
    assert any(joint.type == "prismatic" for joint in arm.chain.joints) or name != (
        "prismatic_general")
    for s in range(q.shape[0]):
        tau = dynamics.tau(q[s], dq[s], ddq[s])
        expected = reference.derivatives(q[s], dq[s], ddq[s], tau)
        amplified = CONDITION_FACTOR * np.finfo(float).eps * np.linalg.cond(dynamics.M(q[s]))
        for quantity, value in ours(dynamics, q[s], dq[s], ddq[s], tau).items():
            rtol = max(PINOCCHIO_RTOL, amplified) if quantity in FORWARD else PINOCCHIO_RTOL
            blocks = value if isinstance(value, tuple) else (value,)
            references = expected[quantity]
            references = references if isinstance(references, tuple) else (references,)
            for k, (mine, theirs) in enumerate(zip(blocks, references)):
                scale = np.abs(theirs).max()
                assert np.abs(mine - theirs).max() <= rtol * scale, (quantity, k, s)


def central_difference(function, x: np.ndarray) -> np.ndarray:
    """The Jacobian ∂function/∂x, column k from x ± FD_STEP along coordinate k."""
    return np.stack([(function(x + FD_STEP * e) - function(x - FD_STEP * e)) / (2 * FD_STEP)
                     for e in np.eye(x.size)], axis=-1)


def assert_close(analytic, numeric, values):
    scale = np.abs(analytic).max() + np.abs(values).max()
    assert np.abs(analytic - numeric).max() <= FD_RTOL * scale


@pytest.mark.parametrize("name", ["ur5", "panda", "double_pendulum_continuous",
                                  "prismatic_general"])
def test_derivatives_match_central_differences(name):
    """∂τ, ∂ddq and ∂g/∂q against central differences of armdyn's own τ, ddq and g."""
    arm = load(name)
    dynamics = arm.dynamics()
    q, dq, ddq = (x[0] for x in random_states(arm, 1, seed=7))
    tau = dynamics.tau(q, dq, ddq)
    tau_q, tau_dq, M = dynamics.tau_derivatives(q, dq, ddq)
    assert_close(tau_q, central_difference(lambda x: dynamics.tau(x, dq, ddq), q), tau)
    assert_close(tau_dq, central_difference(lambda x: dynamics.tau(q, x, ddq), dq), tau)
    assert_close(M, central_difference(lambda x: dynamics.tau(q, dq, x), ddq), tau)
    ddq_q, ddq_dq, Minv = dynamics.ddq_derivatives(q, dq, tau)
    assert_close(ddq_q, central_difference(lambda x: dynamics.ddq(x, dq, tau), q), ddq)
    assert_close(ddq_dq, central_difference(lambda x: dynamics.ddq(q, x, tau), dq), ddq)
    assert_close(Minv, central_difference(lambda x: dynamics.ddq(q, dq, x), tau), ddq)
    g = dynamics.g(q)
    assert_close(dynamics.g_derivative(q), central_difference(dynamics.g, q), g)


def test_a_wrong_derivative_fails_the_difference_check():
    """The finite-difference check can fail: one entry off by 1e-5 of the scale is caught."""
    dynamics = arm_of("ur5").dynamics()
    q, dq, ddq = (x[0] for x in random_states(arm_of("ur5"), 1, seed=7))
    tau = dynamics.tau(q, dq, ddq)
    tau_q = dynamics.tau_derivatives(q, dq, ddq)[0].copy()
    tau_q[2, 1] += 1e-5 * (np.abs(tau_q).max() + np.abs(tau).max())
    with pytest.raises(AssertionError):
        assert_close(tau_q, central_difference(lambda x: dynamics.tau(x, dq, ddq), q), tau)


@pytest.mark.parametrize("backend", ["llvm", "numpy"])
def test_array_backends_agree_with_c(backend):
    """LLVM and NumPy compute the same derivatives as the C extension (to round-off)."""
    arm = prismatic_arm(3, seed=4)
    c, other = compile_dynamics(arm.chain, "c"), compile_dynamics(arm.chain, backend)
    q, dq, ddq = random_states(arm, 4, seed=1)
    tau = c.tau(q, dq, ddq)
    for (quantity, mine), theirs in zip(ours(other, q, dq, ddq, tau).items(),
                                        ours(c, q, dq, ddq, tau).values()):
        np.testing.assert_allclose(np.array(mine), np.array(theirs), rtol=1e-11, atol=1e-11,
                                   err_msg=quantity)


def test_batches_broadcast_and_out():
    """A batch gives each state's result; one dq goes with every q; out= receives blocks."""
    arm = arm_of("ur5")
    dynamics = arm.dynamics()
    q, dq, ddq = random_states(arm, 4, seed=2)
    N = q.shape[0]
    batch = dynamics.tau_derivatives(q, dq[0], 0)
    assert [b.shape for b in batch] == [(N, 6, 6)] * 3
    for s in range(N):
        single = dynamics.tau_derivatives(q[s], dq[0], np.zeros(6))
        for block, one in zip(batch, single):
            np.testing.assert_array_equal(block[s], one)
    assert dynamics.g_derivative(q).shape == (N, 6, 6)
    np.testing.assert_array_equal(dynamics.Minv(q.tolist())[1], dynamics.Minv(q[1]))
    out = np.empty((N, 3, 6, 6))
    blocks = dynamics.ddq_derivatives(q, dq, ddq, out=out)
    assert all(np.shares_memory(block, out) for block in blocks)
    inverse = dynamics.Minv(q)  # from its own kernel of M: the same to round-off
    np.testing.assert_allclose(out[:, 2], inverse, rtol=0, atol=1e-11 * np.abs(inverse).max())


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_batch_rows_are_single_calls_bit_for_bit(name):
    """Batches run two states per kernel call in vector registers (odd counts too): each
    row is the single call's result to the last bit, at states with every input nonzero."""
    arm = arm_of(name)
    dynamics = arm.dynamics()
    q, dq, ddq = random_states(arm, 9, seed=6)
    tau = dynamics.tau(q, dq, ddq)
    for function, inputs in ((dynamics.tau_derivatives, (q, dq, ddq)),
                             (dynamics.ddq_derivatives, (q, dq, tau)),
                             (dynamics.g_derivative, (q,)), (dynamics.Minv, (q,))):
        batch = function(*inputs)
        for s in range(q.shape[0]):
            single = function(*(x[s] for x in inputs))
            for block, one in zip(*((batch, single) if isinstance(batch, tuple)
                                    else ((batch,), (single,)))):
                np.testing.assert_array_equal(block[s], one)


def test_bad_inputs_are_refused():
    """Shapes, non-finite values and out= are checked as for the other functions."""
    dynamics = arm_of("ur5").dynamics()
    with pytest.raises(InputError, match=r"dq has shape \(5,\); expected \(6,\)"):
        dynamics.tau_derivatives(np.zeros(6), np.zeros(5), np.zeros(6))
    with pytest.raises(InputError, match="q is not finite"):
        dynamics.g_derivative([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(InputError, match=r"tau \(state 1\) is not finite"):
        dynamics.ddq_derivatives(np.zeros((2, 6)), 0, [[0] * 6, [np.inf] * 6])
    with pytest.raises(InputError, match=re.escape("shape (3, 6, 6)")):
        dynamics.tau_derivatives(np.zeros(6), 0, 0, out=np.empty((6, 6)))


def test_singular_mass_matrix_is_refused():
    """Minv and ddq_derivatives name the state where M is not positive definite."""
    text = re.sub(r'(<link name="link2">)\s*<inertial>.*?</inertial>', r"\1", general_urdf(2),
                  flags=re.S)
    with pytest.warns(ArmdynWarning, match="has no mass"):
        chain = chain_from_string(text.encode(), source="<massless last link>")
    for backend in ("c", "numpy"):
        dynamics = compile_dynamics(chain, backend)
        with pytest.raises(SingularMassMatrixError, match="state 0"):
            dynamics.Minv(np.zeros(2))
        with pytest.raises(SingularMassMatrixError, match="state 0"):
            dynamics.ddq_derivatives(np.zeros((2, 2)), 0, 0)


def test_derivatives_are_built_on_first_use_and_cached():
    """M, C, g, τ users pay nothing; the first derivative builds them, a new Dynamics of the
    same model loads them from the cache."""
    chain = prismatic_arm(2, seed=9).chain
    dynamics = compile_dynamics(chain, "c")
    dynamics.M(np.zeros(2))
    assert "derivatives" not in dynamics.timings
    dynamics.g_derivative(np.zeros(2))
    assert dynamics.timings["derivatives"] > 0
    from armdyn.compiled import build

    build._loaded.clear()
    again = compile_dynamics(chain, "c")
    np.testing.assert_array_equal(again.Minv(np.ones(2)), dynamics.Minv(np.ones(2)))
    assert again.timings["derivatives"] == 0.0


def test_derivative_quantities_table_matches_the_methods():
    """DERIVATIVE_QUANTITIES names each derivative method, its arguments and its shape."""
    dynamics = arm_of("planar_2r").dynamics()
    inputs = {"q": np.zeros((3, 2)), "dq": np.ones(2), "ddq": 0.5, "tau": 1.0}
    for quantity in DERIVATIVE_QUANTITIES:
        result = getattr(dynamics, quantity.name)(*(inputs[i] for i in quantity.inputs))
        stacked = np.stack(result, axis=1) if isinstance(result, tuple) else result
        assert stacked.shape == (3, *quantity.shape(2)), quantity.name
        kernel = dynamics.unchecked(quantity.name)
        out = np.empty(quantity.shape(2))
        assert kernel(*(np.zeros(2) for _ in quantity.inputs), out) == 0


@pytest.mark.parametrize("name", ["ur5", "panda", "prismatic_general"])
def test_third_block_of_tau_derivatives_is_m_to_round_off(name):
    """∂τ/∂ddq comes from the derivative kernel's own composite bodies (or the model's M,
    whichever is cheaper with ∂τ/∂q and ∂τ/∂dq): dyn.M(q) to a few units of round-off of M's
    largest entry, at every state; M⁻¹ of ddq_derivatives is Minv to round-off of M⁻¹."""
    arm = load(name)
    dynamics = arm.dynamics()
    q, dq, ddq = random_states(arm, 12, seed=1)
    M = dynamics.M(q)
    scale = np.abs(M).max(axis=(1, 2), keepdims=True)
    difference = np.abs(dynamics.tau_derivatives(q, dq, ddq)[2] - M)
    assert (difference <= 8 * np.finfo(float).eps * scale).all(), difference.max()
    inverse = dynamics.Minv(q)
    np.testing.assert_allclose(dynamics.ddq_derivatives(q, dq, ddq)[2], inverse, rtol=0,
                               atol=1e-11 * np.abs(inverse).max())
    np.testing.assert_allclose(inverse @ M, np.broadcast_to(np.eye(M.shape[1]), M.shape),
                               rtol=0, atol=1e-11)


def test_christoffel_models_derivatives_match_the_fast_ones():
    """method="christoffel" (τ = M ddq + C dq + g of Christoffel symbols) has the same
    derivatives as the default method, to round-off."""
    arm = arm_of("ur5")
    christoffel, fast = arm.dynamics(method="christoffel"), arm.dynamics()
    q, dq, ddq = random_states(arm, 3, seed=8)
    tau = fast.tau(q, dq, ddq)
    for mine, theirs in zip((*christoffel.tau_derivatives(q, dq, ddq),
                             *christoffel.ddq_derivatives(q, dq, tau)),
                            (*fast.tau_derivatives(q, dq, ddq), *fast.ddq_derivatives(q, dq, tau))):
        assert np.abs(mine - theirs).max() <= PINOCCHIO_RTOL * np.abs(theirs).max()
