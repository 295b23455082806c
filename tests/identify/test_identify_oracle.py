"""identify() against simulated measurements of a "true" design arm computed by Pinocchio.

The oracle is examples/identify_design_arm.py: Pinocchio's model of the URDF with every body
changed (masses ±20 %, centres of mass, inertias) and armature and friction added, moved along
an excitation trajectory; τ = rnea with model.armature + fv dq + fc sign(dq).
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.identification import excite, identify, prepare, write_identified
from armdyn.identification.terms import base_of
from conftest import REPO, arm_of

# Y_b β = τ is exact to round-off (~1e-15), the trajectory's condition number ~40: the base
# parameters come back to this relative accuracy without noise.
NOISE_FREE_RTOL = 1e-8
# Held-out torque RMS may exceed the true parameters' own RMS (the noise floor) by this much.
FLOOR_SLACK = 0.05
# The consistent fit may give up this much of OLS's held-out RMS.
CONSISTENT_SLACK = 0.03
SIGMAS = 3.0


# The oracle is an example script, not a package: imported from its folder.
sys.path.insert(0, str(REPO / "examples"))
import identify_design_arm as EXAMPLE  # noqa: E402


@pytest.fixture(scope="module")
def truth():
    return EXAMPLE.Truth(arm_of("design_arm"), seed=0)


@pytest.fixture(scope="module")
def trajectory():
    # 60 s (six periods) at 200 Hz of the optimiser's random start (no iterations: the
    # optimiser's path, and so the trajectory, would depend on round-off, BLAS threads say).
    return excite(arm_of("design_arm"), duration=60.0, rate=200.0, iterations=0,
                  seed=2).measurements()


@pytest.fixture(scope="module")
def true_base(truth):
    base = base_of(arm_of("design_arm"))
    return base.matrix @ truth.parameters()


@pytest.fixture(scope="module")
def noisy(truth, trajectory):
    return EXAMPLE.simulate(truth, trajectory, seed=0)


@pytest.fixture(scope="module")
def results(noisy):
    arm = arm_of("design_arm")
    return {method: identify(arm, noisy, method=method) for method in ("ols", "wls", "consistent")}


def test_noise_free_data_with_dq_ddq_give_the_true_base_parameters(truth, trajectory, true_base):
    """Noise-free q, dq, ddq and τ: every base parameter to 1e-8 relative."""
    period = trajectory.rows(slice(0, 2000))  # one period is enough without noise
    clean = EXAMPLE.simulate(truth, period, q_noise=0.0, tau_noise=0.0, keep_derivatives=True)
    result = identify(arm_of("design_arm"), clean, validation=0)
    scale = np.maximum(np.abs(true_base), 1e-6 * np.abs(true_base).max())
    error = np.abs(result.estimate.values - true_base) / scale
    worst = int(np.argmax(error))
    assert error[worst] <= NOISE_FREE_RTOL, (result.base_names[worst], error[worst])
    assert result.filter["cutoff_hz"] is None and result.fit.samples == period.samples


@pytest.mark.parametrize("method", ["ols", "wls"])
def test_noisy_q_and_tau_each_well_excited_base_parameter_within_three_sigma(results, method,
                                                                              true_base):
    """Only q and τ, with noise: each base parameter known to 10 % lies within 3 σ of the
    truth (and most are known that well)."""
    result = results[method]
    estimate = result.estimate
    well = estimate.relative_std <= 0.1
    assert well.sum() >= len(true_base) // 2, result.poorly_identified
    z = np.abs(estimate.values - true_base) / estimate.std
    outside = [(name, round(float(value), 2)) for name, value, ok
               in zip(result.base_names, z, well) if ok and value > SIGMAS]
    assert not outside
    assert result.filter["differentiated"] == ["dq", "ddq"]


def test_held_out_rms_is_at_the_noise_floor(results, noisy, true_base):
    """WLS: held-out torque RMS per joint within 5 % of what the true parameters give there.

    (OLS minimises the sum over joints, so it trades a small joint's fit for a large one's.)
    """
    arm = arm_of("design_arm")
    base = base_of(arm)
    prepared = prepare(noisy)
    Yb = prepared.rows(base.regressor(prepared.q, prepared.dq, prepared.ddq))
    tau = prepared.rows(prepared.tau)
    held = results["wls"].validation
    floor = np.sqrt(np.mean((tau[-held.samples:] - Yb[-held.samples:] @ true_base) ** 2,
                            axis=0))
    np.testing.assert_allclose(held.measured, tau[-held.samples:], rtol=0, atol=0)
    assert np.all(held.rms <= (1 + FLOOR_SLACK) * floor), (held.rms / floor)


def _total(fit) -> float:
    return float(np.sqrt(np.mean((fit.measured - fit.predicted) ** 2)))


def test_consistent_is_physical_and_as_good_as_least_squares_held_out(results):
    """OLS leaves some bodies non-physical; consistent none, its held-out RMS within 3 % of
    OLS's over all joints, and of WLS's (the same weights) joint by joint."""
    ols, wls, consistent = results["ols"], results["wls"], results["consistent"]
    assert ols.non_physical and wls.non_physical, "the oracle should need the consistent fit"
    assert consistent.non_physical == []
    assert consistent.solver["status"] == "optimal"
    assert _total(consistent.validation) <= (1 + CONSISTENT_SLACK) * _total(ols.validation)
    ratio = consistent.validation.rms / wls.validation.rms
    assert np.all(ratio <= 1 + CONSISTENT_SLACK), ratio


def test_wls_weights_joints_by_their_noise(results):
    """WLS: each joint's weight is 1 / its residual's standard deviation."""
    result = results["wls"]
    np.testing.assert_allclose(result.estimate.weights * result.estimate.noise, 1, rtol=0.05)
    assert result.to_json()["schema"] == "armdyn.identify/2"


def test_identified_urdf_and_joint_terms_file_reproduce_the_identified_torques(results,
                                                                              tmp_path):
    """The consistent result written back, re-loaded by armdyn and by Pinocchio (rnea with
    model.armature, plus fv dq + fc sign(dq) from <dynamics>): its torques to 1e-10."""
    arm = arm_of("design_arm")
    result = results["consistent"]
    out = tmp_path / "identified.urdf"
    sidecar = write_identified(None, out, arm, result.parameters, result.parameter_names)
    reloaded = armdyn.load_urdf(out, joint_terms_file=sidecar)
    rng = np.random.default_rng(7)
    q, dq, ddq = (rng.uniform(-1.5, 1.5, (20, arm.dof)) for _ in range(3))
    Y = arm.dynamics().regressor(q, dq, ddq, columns=result.columns)
    expected = Y @ result.parameters
    scale = np.abs(expected).max()
    got = reloaded.dynamics(joint_terms="armature,viscous,coulomb").tau(q, dq, ddq)
    assert np.abs(got - expected).max() <= 1e-10 * scale
    reference = PinocchioReference(reloaded)
    terms = reloaded.joint_terms("armature,viscous,coulomb")
    reference.model.armature[reference.v_index] = terms.armature
    pinocchio = np.array([reference.tau(*state) for state in zip(q, dq, ddq)])
    pinocchio += np.asarray(terms.viscous) * dq + np.asarray(terms.coulomb) * np.sign(dq)
    assert np.abs(pinocchio - expected).max() <= 1e-10 * scale


def test_the_report_has_the_documented_fields(results):
    """Schema armdyn.identify/2 as docs/reference/formats.md documents it; no NaN."""
    document = results["consistent"].to_json()
    assert set(document) == {"schema", "method", "urdf", "data", "joints", "joint_terms",
                             "filter", "condition_number", "base_parameters",
                             "poorly_identified", "noise_std", "fit", "validation",
                             "recordings", "parameters", "joint_parameters",
                             "non_physical_bodies", "solver", "seconds", "versions"}
    assert set(document["base_parameters"][0]) == {"name", "estimate", "std", "relative_std",
                                                   "urdf", "identified", "poorly_identified"}
    assert set(document["validation"]) == {"samples", "rms", "relative_rms", "relative_error",
                                           "mean_residual", "urdf"}
    assert set(document["joint_parameters"]["joint1"]) == {"armature", "viscous", "coulomb"}
    assert set(document["filter"]) == {"rate_hz", "cutoff_hz", "order", "decimate", "margin",
                                       "differentiated", "segments", "recorded_samples",
                                       "kept_samples", "timing"}
    text = json.dumps(document, allow_nan=False)
    assert json.loads(text)["poorly_identified"] == results["consistent"].poorly_identified


def test_the_default_method_writes_a_urdf_where_ols_would_refuse(capsys, tmp_path, noisy):
    """armdyn identify URDF --data CSV -o out.urdf, no --method: the consistent fit, written
    (on these data OLS leaves bodies non-physical, which -o refuses), and it reloads."""
    from armdyn.cli import main

    data = noisy.to_csv(tmp_path / "measured.csv")
    out = tmp_path / "identified.urdf"
    code = main(["identify", str(REPO / "urdf" / "design_arm.urdf"), "--data", str(data),
                 "-o", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 0, err
    assert stdout.startswith("consistent: ") and f"wrote {out}" in stdout
    reloaded = armdyn.load_urdf(out)
    assert reloaded.dof == 6 and "→ identified" in stdout
