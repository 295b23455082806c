"""The physically consistent fit against data from Pinocchio's model of a perturbed arm."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from pinocchio_truth import TERMS, pinocchio_torques, true_parameters

from armdyn.errors import IdentificationError, InputError, MissingDependencyError
from armdyn.identification.consistent import (
    ConsistentFit,
    fit_consistent,
    non_physical_bodies,
    pseudo_inertia,
)
from conftest import arm_of, random_states

# The consistent fit may give up this much of OLS's torque RMS (it is constrained; the issue
# allows "a few percent" held out).
RMS_SLACK = 0.03
# The solver's tolerances (1e-10 .. 1e-11) leave the pull towards the prior resolved to ~1e-8.
PRIOR_RTOL = 1e-6


def _data(name, count, noise, seed, hold=None):
    """(arm, Y, τ, names, prior, truth): Pinocchio's torques of a perturbed arm, with noise."""
    arm = arm_of(name)
    rng = np.random.default_rng(seed)
    prior, names = arm.inertial_parameters({"armature": 0.0, "viscous": 0.0, "coulomb": 0.0})
    truth = true_parameters(arm, rng)
    q, dq, ddq = random_states(arm, count, seed=seed)
    if hold is not None:
        q[:, hold], dq[:, hold], ddq[:, hold] = 0.3, 0.0, 0.0
    tau = pinocchio_torques(arm, truth, q, dq, ddq).ravel()
    Y = arm.dynamics().regressor(q, dq, ddq, columns=TERMS).reshape(tau.size, -1)
    return arm, Y, tau + rng.normal(0.0, noise, tau.size), names, prior, truth


def _rms(Y, values, tau) -> float:
    return float(np.sqrt(np.mean((Y @ values - tau) ** 2)))


def _ols(Y, tau, prior):
    """Least squares closest to the prior (the unidentifiable part at the URDF's values)."""
    return prior + np.linalg.lstsq(Y, tau - Y @ prior, rcond=None)[0]


def test_pinocchio_truth_is_the_regressor_times_its_parameters():
    """The oracle: Pinocchio's rnea with armature, plus friction, equals Y π of the truth."""
    _, Y, tau, _, _, truth = _data("ur5", 50, 0.0, seed=7)
    np.testing.assert_allclose(Y @ truth, tau, rtol=0, atol=1e-12 * np.abs(tau).max())


def test_consistent_fit_is_physical_where_least_squares_is_not():
    """UR5 with noise: OLS leaves bodies non-physical; the consistent fit none, at OLS's RMS."""
    arm, Y, tau, names, prior, _ = _data("ur5", 600, 0.01, seed=1)
    _, Y_held, tau_held, *_ = _data("ur5", 300, 0.01, seed=2)
    ols = _ols(Y, tau, prior)
    assert non_physical_bodies(ols, names), "OLS is physical here: the test shows nothing"
    fit = fit_consistent(Y, tau, names, prior)
    assert isinstance(fit, ConsistentFit) and fit.status == "optimal" and fit.optimal
    assert non_physical_bodies(fit.values, names) == []
    assert _rms(Y, fit.values, tau) <= (1 + 1e-3) * _rms(Y, ols, tau)
    assert _rms(Y_held, fit.values, tau_held) <= (1 + RMS_SLACK) * _rms(Y_held, ols, tau_held)
    np.testing.assert_allclose(fit.objective, np.sum((Y @ fit.values - tau) ** 2), rtol=1e-9)
    assert fit.seconds > 0


def test_noise_free_fit_reproduces_pinocchio_and_the_base_parameters():
    """Without noise the truth is feasible: the fit's torques are Pinocchio's, β the truth's."""
    arm, Y, tau, names, prior, truth = _data("ur5", 400, 0.0, seed=3)
    fit = fit_consistent(Y, tau, names, prior)
    assert non_physical_bodies(fit.values, names) == []
    np.testing.assert_allclose(Y @ fit.values, tau, rtol=0, atol=1e-6 * np.abs(tau).max())
    K = arm.base_parameters(joint_terms={"armature": 0.0, "viscous": 0.0,
                                         "coulomb": 0.0}).matrix
    np.testing.assert_allclose(K @ fit.values, K @ truth, rtol=1e-5, atol=1e-7)


def test_unexcited_directions_keep_the_prior():
    """A joint that never moves: its armature and friction stay at the prior; the rest fit."""
    arm, Y, tau, names, prior, truth = _data("ur5", 600, 0.01, seed=4, hold=5)
    n = arm.dof
    prior = prior.copy()
    last = [10 * n + 5, 11 * n + 5, 12 * n + 5]  # wrist_3_joint's armature, viscous, Coulomb
    prior[last] = [0.03, 0.2, 0.4]
    fit = fit_consistent(Y, tau, names, prior)
    assert not np.any(Y[:, last]), "the held joint moves: the test shows nothing"
    np.testing.assert_allclose(fit.values[last], prior[last], rtol=PRIOR_RTOL)
    viscous = slice(11 * n, 11 * n + 5)
    np.testing.assert_allclose(fit.values[viscous], truth[viscous], rtol=0.05)
    unseen = ~np.any(Y, axis=0)
    assert unseen.sum() > len(last)
    np.testing.assert_allclose(fit.values[unseen], prior[unseen], rtol=PRIOR_RTOL,
                               atol=PRIOR_RTOL * np.abs(prior).max())


def test_zero_weights_drop_rows():
    """Rows of weight 0 (outliers here) change nothing: the fit is that of the other rows."""
    arm, Y, tau, names, prior, _ = _data("planar_2r", 200, 0.01, seed=5)
    spoiled = tau.copy()
    spoiled[::7] += 50.0
    weights = np.ones(tau.size)
    weights[::7] = 0.0
    kept = weights > 0
    weighted = fit_consistent(Y, spoiled, names, prior, weights=weights)
    plain = fit_consistent(Y[kept], tau[kept], names, prior)
    np.testing.assert_allclose(Y @ weighted.values, Y @ plain.values, rtol=0,
                               atol=1e-6 * np.abs(tau).max())


def test_non_physical_bodies_names_each_kind_of_violation():
    """Negative mass and a broken triangle inequality are found; the URDF's bodies pass."""
    arm = arm_of("ur5")
    values, names = arm.inertial_parameters()
    assert non_physical_bodies(values, names) == []
    broken = values.copy()
    broken[10] = -1.0  # upper_arm_link.m
    inertia = slice(24, 30)  # forearm_link's Ixx .. Izz about the origin
    broken[inertia] = [0.01, 0.0, 0.01, 0.0, 0.0, 5.0]  # Izz > Ixx + Iyy: no body has that
    assert non_physical_bodies(broken, names) == ["upper_arm_link", "forearm_link"]
    assert np.linalg.eigvalsh(pseudo_inertia(broken[20:30]))[0] < 0


@pytest.mark.parametrize(("change", "match"), [
    (lambda Y, tau, names, prior: (Y[:, :-1], tau, names, prior), "shape"),
    (lambda Y, tau, names, prior: (Y, tau, names, prior[:-1]), "prior has"),
    (lambda Y, tau, names, prior: (Y, np.where(np.arange(tau.size) == 3, np.nan, tau), names,
                                   prior), "tau has non-finite"),
    (lambda Y, tau, names, prior: (Y, tau, [names[1], names[0], *names[2:]], prior),
     "ten columns"),
])
def test_bad_input_is_one_line(change, match):
    """Mismatched shapes, NaN and columns out of order: one InputError line."""
    _, Y, tau, names, prior, _ = _data("planar_2r", 20, 0.0, seed=6)
    with pytest.raises(InputError, match=match) as caught:
        fit_consistent(*change(Y, tau, list(names), prior))
    assert "\n" not in str(caught.value)


def test_negative_weights_are_refused():
    """A weight below zero is not an inverse variance."""
    _, Y, tau, names, prior, _ = _data("planar_2r", 20, 0.0, seed=6)
    with pytest.raises(InputError, match="weights"):
        fit_consistent(Y, tau, names, prior, weights=-np.ones(tau.size))


def test_missing_solver_names_the_extra(monkeypatch):
    """Without CVXPY the fit says which extra to install (exit code 4 on the command line)."""
    _, Y, tau, names, prior, _ = _data("planar_2r", 20, 0.0, seed=6)
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    with pytest.raises(MissingDependencyError, match=r"armdyn\[identify\]"):
        fit_consistent(Y, tau, names, prior)


def test_a_failed_solve_is_an_error():
    """A status other than optimal is never returned as a result: an IdentificationError,
    exit 3 (the data), not 5 (the environment)."""
    import cvxpy as cp

    from armdyn.cli.exit_codes import ExitCode, exit_code
    from armdyn.identification.consistent import _solve

    x = cp.Variable()
    with pytest.raises(IdentificationError, match="infeasible") as caught:
        _solve(cp, cp.Problem(cp.Minimize(x), [x >= 1, x <= 0]))
    assert exit_code(caught.value) == ExitCode.BAD_INPUT_FILE
