"""Excitation trajectories: Fourier series within the joint limits, optimised, deterministic."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from armdyn.errors import InputError
from armdyn.identification import excite
from armdyn.identification.excitation import POSITION_MARGIN, fourier, log_condition
from armdyn.identification.terms import base_of
from conftest import arm_of


@pytest.fixture(scope="module")
def trajectories():
    arm = arm_of("planar_2r")
    return {name: excite(arm, seed=seed, iterations=iterations, acceleration=8.0)
            for name, seed, iterations in (("start", 4, 0), ("optimised", 4, 20),
                                           ("again", 4, 20))}


def test_the_trajectory_keeps_the_joint_limits(trajectories):
    """q inside the URDF limits (5 % margin), |dq| <= velocity limit, |ddq| <= the given one."""
    arm = arm_of("planar_2r")
    for trajectory in trajectories.values():
        for j, joint in enumerate(arm.chain.joints):
            margin = POSITION_MARGIN * (joint.upper - joint.lower)
            assert trajectory.q[:, j].min() >= joint.lower + margin - 1e-9
            assert trajectory.q[:, j].max() <= joint.upper - margin + 1e-9
            assert np.abs(trajectory.dq[:, j]).max() <= joint.velocity + 1e-9
            assert np.abs(trajectory.ddq[:, j]).max() <= 8.0 + 1e-9


def test_optimising_lowers_the_condition_number_and_is_deterministic(trajectories):
    start, optimised, again = (trajectories[k] for k in ("start", "optimised", "again"))
    assert optimised.condition_number < start.condition_number
    np.testing.assert_array_equal(optimised.q, again.q)


def test_dq_and_ddq_are_the_derivatives_of_q(trajectories):
    """The series' derivatives, against central differences."""
    trajectory = trajectories["optimised"]
    omega = 2 * np.pi * trajectory.base_frequency
    h = 1e-5
    t = trajectory.t[:50]
    plus, minus = (fourier(trajectory.a, trajectory.b, trajectory.q0, omega, t + s)
                   for s in (h, -h))
    np.testing.assert_allclose((plus[0] - minus[0]) / (2 * h), trajectory.dq[:50], atol=1e-6)
    np.testing.assert_allclose((plus[1] - minus[1]) / (2 * h), trajectory.ddq[:50], atol=1e-5)


def test_the_trajectory_is_periodic():
    trajectory = excite(arm_of("planar_2r"), duration=20.0, rate=50.0, iterations=0)
    np.testing.assert_allclose(trajectory.q[:500], trajectory.q[500:], atol=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    ({"harmonics": 0}, "harmonics = 0; give a whole number >= 1"),
    ({"rate": -1.0}, "rate = -1.0; give > 0 Hz"),
    ({"duration": 0.001}, "fewer than two samples"),
    ({"acceleration": 0.0}, "acceleration limit 0.0; give numbers > 0"),
])
def test_bad_options_are_one_line(kwargs, match):
    with pytest.raises(InputError, match=match):
        excite(arm_of("planar_2r"), iterations=0, **kwargs)


def test_log_condition_of_a_rank_deficient_regressor_is_finite_without_a_warning():
    """Joint 2 held still, joint 1 fast: the viscous and Coulomb columns of joint 2 are zero, so
    WᵀW has a zero eigenvalue next to one of 3e9; their ratio overflowed (issue 24, item 7)."""
    base = base_of(arm_of("planar_2r"), "viscous,coulomb", None)
    rng = np.random.default_rng(0)
    q, dq, ddq = rng.uniform(-1, 1, (100, 2)), 50 * rng.normal(size=(100, 2)), \
        500 * rng.normal(size=(100, 2))
    q[:, 1], dq[:, 1], ddq[:, 1] = 0.3, 0.0, 0.0
    W = base.regressor(q, dq, ddq).reshape(-1, base.count)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value = log_condition(W)
    largest = np.linalg.eigvalsh(W.T @ W)[-1]
    assert value == pytest.approx(0.5 * (math.log(largest) + 300 * math.log(10)))
    good = W[:, np.linalg.norm(W, axis=0) > 0]
    assert log_condition(good) == pytest.approx(math.log(np.linalg.cond(good)), rel=1e-6)
