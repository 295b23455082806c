"""Derivatives of a parametric model at p: against Pinocchio on the URDF with the values
written in (gravity and locked joints set on Pinocchio's model), at nominal values equal to
the plain model's, batches of p, and the array backends."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.checks.parametric import parameter_references
from armdyn.compiled import compile_dynamics
from conftest import arm_of, random_states

# Both sides are exact: agreement is round-off, as for the plain model (test_derivatives.py).
RTOL = 1e-12
# M⁻¹ and ∂ddq carry M's round-off times its condition number κ: tolerance max(RTOL, 4 ε κ).
CONDITION_FACTOR = 4.0


def _blocks(value):
    return value if isinstance(value, tuple) else (value,)


def _ours(dyn, q, dq, ddq, tau, p) -> dict:
    return {"tau_derivatives": dyn.tau_derivatives(q, dq, ddq, p),
            "ddq_derivatives": dyn.ddq_derivatives(q, dq, tau, p),
            "g_derivative": dyn.g_derivative(q, p), "Minv": dyn.Minv(q, p)}


def _worst(dyn, reference, p, arm, seed) -> float:
    """The largest error of any block over a few states, in units of its tolerance."""
    q, dq, ddq = random_states(arm, 3, seed=seed)
    worst = 0.0
    for s in range(q.shape[0]):
        tau = dyn.tau(q[s], dq[s], ddq[s], p)
        expected = reference.derivatives(q[s], dq[s], ddq[s], tau)
        amplified = CONDITION_FACTOR * np.finfo(float).eps * np.linalg.cond(dyn.M(q[s], p))
        for name, value in _ours(dyn, q[s], dq[s], ddq[s], tau, p).items():
            rtol = max(RTOL, amplified) if name in ("ddq_derivatives", "Minv") else RTOL
            for mine, theirs in zip(_blocks(value), _blocks(expected[name])):
                scale = max(np.abs(theirs).max(), 1e-300)
                worst = max(worst, np.abs(mine - theirs).max() / (rtol * scale))
    return worst


# Panda with every number a parameter: ~19 s of CPU (its derivative kernels), a slow test
# (.ci/run: pytest -m slow).
@pytest.mark.parametrize("robot", ["ur5", pytest.param("panda", marks=pytest.mark.slow)])
def test_parametric_derivatives_match_pinocchio(robot):
    """Every parameter (Panda: merged hand links, locked fingers, joint rpy, gravity) at random
    physical values; the check can fail (one set's values against another's reference)."""
    arm = arm_of(robot)
    dyn = arm.dynamics(parameters=["*"])
    references, values = parameter_references(arm, dyn.parameter_map, sets=3, seed=5)
    for k, (reference, p) in enumerate(zip(references, values)):
        assert _worst(dyn, reference, p, arm, seed=k) <= 1.0, k
    assert _worst(dyn, references[1], values[2], arm, seed=0) > 1.0


def test_nominal_values_give_the_plain_models_derivatives():
    """p omitted is the URDF's model: the same derivatives as arm.dynamics() to round-off."""
    arm = arm_of("ur5")
    # every parameter: the model test_parametric_derivatives_match_pinocchio[ur5] builds
    dyn, plain = arm.dynamics(parameters=["*"]), arm.dynamics()
    q, dq, ddq = random_states(arm, 3, seed=2)
    tau = plain.tau(q, dq, ddq)
    for name, args in (("tau_derivatives", (q, dq, ddq)), ("ddq_derivatives", (q, dq, tau)),
                       ("g_derivative", (q,)), ("Minv", (q,))):
        for mine, theirs in zip(_blocks(getattr(dyn, name)(*args)),
                                _blocks(getattr(plain, name)(*args))):
            np.testing.assert_allclose(mine, theirs, rtol=1e-13, atol=1e-13, err_msg=name)


def test_a_batch_of_parameter_sets_gives_each_states_derivatives():
    """p of shape (N, k) goes with the N states, one set (k,) with every state; out= works."""
    arm = arm_of("ur5")
    dyn = arm.dynamics(parameters=["*"])  # built once for the file (the Pinocchio test's)
    q, dq, ddq = random_states(arm, 3, seed=4)
    N = q.shape[0]
    p = np.tile(dyn.nominal, (N, 1))
    p[:, dyn.parameters.index("tool0.mass")] = np.linspace(0.5, 3.0, N)
    p[:, dyn.parameters.index("gravity.z")] = np.linspace(-9.81, -1.0, N)
    batch = dyn.tau_derivatives(q, dq, ddq, p)
    out = np.empty((N, 3, 6, 6))
    blocks = dyn.ddq_derivatives(q, dq, dyn.tau(q, dq, ddq, p), p, out=out)
    assert all(np.shares_memory(block, out) for block in blocks)
    for s in range(N):
        single = dyn.tau_derivatives(q[s], dq[s], ddq[s], p[s])
        for block, one in zip(batch, single):
            np.testing.assert_array_equal(block[s], one)
        np.testing.assert_allclose(blocks[1][s], dyn.ddq_derivatives(
            q[s], dq[s], dyn.tau(q[s], dq[s], ddq[s], p[s]), p[s])[1], rtol=1e-13, atol=1e-13)
    assert dyn.g_derivative(q, p[0]).shape == (N, 6, 6)
    assert not np.allclose(dyn.g_derivative(q[0], p[0]), dyn.g_derivative(q[0], p[-1]))


@pytest.mark.parametrize("backend", ["llvm", "numpy"])
def test_parametric_array_backends_agree_with_c(backend):
    """LLVM and NumPy compute the parametric derivatives the C extension does."""
    arm = arm_of("planar_2r")
    names = arm.parameter_space.select(["*.mass", "gravity.*"])
    c = compile_dynamics(arm.chain, "c", space=arm.parameter_space, parameters=names)
    other = compile_dynamics(arm.chain, backend, space=arm.parameter_space, parameters=names)
    q, dq, ddq = random_states(arm, 3, seed=1)
    p = c.nominal * 1.3
    tau = c.tau(q, dq, ddq, p)
    for (name, mine), theirs in zip(_ours(other, q, dq, ddq, tau, p).items(),
                                    _ours(c, q, dq, ddq, tau, p).values()):
        np.testing.assert_allclose(np.array(mine), np.array(theirs), rtol=1e-11, atol=1e-11,
                                   err_msg=name)
