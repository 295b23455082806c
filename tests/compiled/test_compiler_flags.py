"""The extension's machine flags: AVX changes no bit; the derivative unit's FMA only round-off.

The builds here use the flags of this machine (the session's models, as every other test has
them) and, patched away, the ones without them (each in a cache folder of its own, though the
flags are part of the cache key anyway).
"""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.compiled import build, c_extension, compile_dynamics
from conftest import arm_of, prismatic_arm, random_states

pytestmark = pytest.mark.skipif("avx" not in c_extension._cpu_flags(),
                                reason="the processor has no AVX: the flags are the plain ones")


def _build(chain, monkeypatch, tmp_path, name, **patched):
    """The C model of ``chain`` built in a cache folder of its own with ``patched`` flags."""
    with monkeypatch.context() as patch:
        for attribute, value in patched.items():
            patch.setattr(c_extension, attribute, value)
        patch.setenv("ARMDYN_CACHE_DIR", str(tmp_path / name))
        patch.setattr(build, "_loaded", {})  # the session's memo is back afterwards
        c_extension.wrapper_fingerprint.cache_clear()  # the flags are part of it
        dynamics = compile_dynamics(chain, "c")
        dynamics.derivative_kernels()
    c_extension.wrapper_fingerprint.cache_clear()
    assert not dynamics.from_cache
    return dynamics


def _as_built(chain):
    """The C model of ``chain`` with this machine's flags, as the other tests have it (from the
    session's cache when built before: the flags are part of its key, so it is the same)."""
    dynamics = compile_dynamics(chain, "c")
    dynamics.derivative_kernels()
    return dynamics


def test_avx_gives_the_same_bits_as_sse2(monkeypatch, tmp_path):
    """-mavx is the VEX encoding of the same instructions: M, C, g, τ, ddq are bit for bit
    those of the SSE2 build, single states and batches (two-state vector kernels)."""
    arm = arm_of("ur5")
    q, dq, ddq = random_states(arm, 64, seed=4)
    with_avx = _as_built(arm.chain)
    without = _build(arm.chain, monkeypatch, tmp_path, "sse2", AVX_FLAGS=())
    assert "-mavx" in c_extension.c_flags()
    assert with_avx._model.kernels.__file__ != without._model.kernels.__file__  # two builds
    for name, inputs in (("M", (q,)), ("C", (q, dq)), ("g", (q,)), ("tau", (q, dq, ddq)),
                         ("ddq", (q, dq, ddq))):
        np.testing.assert_array_equal(getattr(with_avx, name)(*inputs),
                                      getattr(without, name)(*inputs), err_msg=name)
        np.testing.assert_array_equal(getattr(with_avx, name)(*(x[5] for x in inputs)),
                                      getattr(without, name)(*(x[5] for x in inputs)))


def test_fused_multiply_add_changes_the_derivatives_by_round_off_only(monkeypatch, tmp_path):
    """The derivative unit (-O2, FMA where there is one) against the plain -O1 build: the same
    to 1e-12 of each block's largest entry, on a general arm with prismatic joints; for the
    blocks that go through M⁻¹ (∂ddq/∂q, ∂ddq/∂dq, M⁻¹) to 4 ε cond(M) where that is larger,
    the bound of docs/guides/derivatives.md (a different last bit in M is amplified by the
    solve: AMD EPYC's FMA contractions gave 1.06e-12 at cond(M) = 5.6e3)."""
    arm = prismatic_arm()
    q, dq, ddq = random_states(arm, 32, seed=5)
    tuned = _as_built(arm.chain)
    plain = _build(arm.chain, monkeypatch, tmp_path, "plain", DERIVATIVE_FLAGS=(), FMA_FLAGS=())
    tau = tuned.tau(q, dq, ddq)
    if c_extension.derivative_flags(c_extension.compiler_command())[-1:] == ("-mfma",):
        # the flags took effect: one rounding instead of two shows in some last bit
        assert not np.array_equal(tuned.tau_derivatives(q, dq, ddq)[0],
                                  plain.tau_derivatives(q, dq, ddq)[0])
    inversion = np.maximum(1e-12, 4 * np.finfo(float).eps
                           * np.linalg.cond(plain.M(q)))[:, None, None]
    for name, inputs in (("tau_derivatives", (q, dq, ddq)), ("ddq_derivatives", (q, dq, tau)),
                         ("g_derivative", (q,)), ("Minv", (q,))):
        mine, theirs = getattr(tuned, name)(*inputs), getattr(plain, name)(*inputs)
        relative = inversion if name in ("ddq_derivatives", "Minv") else 1e-12
        for block, other in zip(*((x,) if name in ("g_derivative", "Minv") else x
                                  for x in (mine, theirs))):
            scale = np.abs(other).max(axis=(-2, -1), keepdims=True)
            assert (np.abs(block - other) <= relative * scale).all(), name
