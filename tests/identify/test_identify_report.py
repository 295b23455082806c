"""The report: the URDF as given against the identified model, the default method, the offset.

The arm: the 2R arm of ``urdf/planar_2r.urdf`` with ``<dynamics damping friction>`` on both
joints (so "the URDF as given" has friction); the truth: its bodies changed, armature and
friction added (``pinocchio_truth``), τ by Pinocchio's ``rnea``. q, dq, ddq are given, so
nothing is filtered and each held-out sample is one of the trajectory's.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from pinocchio_truth import pinocchio_torques, true_parameters

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.identification import excite, identify, measurements, write_identified
from conftest import urdf_path

JOINTS = ("joint1", "joint2")
DAMPING, FRICTION = 0.05, 0.02
BIAS = np.array([0.3, -0.2])  # N·m, the torque sensors' offsets
NOISE = 1e-3  # N·m
HELD_OUT = 0.3


@pytest.fixture(scope="module")
def arm_file(tmp_path_factory):
    text = urdf_path("planar_2r").read_text()
    text = text.replace("</joint>", f'  <dynamics damping="{DAMPING}" friction="{FRICTION}"/>\n'
                                    "  </joint>")
    path = tmp_path_factory.mktemp("report") / "planar_2r_friction.urdf"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def arm(arm_file):
    return armdyn.load_urdf(arm_file)


@pytest.fixture(scope="module")
def trajectory(arm):
    return excite(arm, duration=20.0, iterations=0, seed=3)


@pytest.fixture(scope="module")
def truth(arm, trajectory):
    """τ of the true arm (Pinocchio), with noise of NOISE N·m."""
    parameters = true_parameters(arm, np.random.default_rng(5))
    clean = pinocchio_torques(arm, parameters, trajectory.q, trajectory.dq, trajectory.ddq)
    tau = clean + np.random.default_rng(6).normal(0.0, NOISE, clean.shape)
    return tau


def _data(trajectory, tau):
    return measurements(trajectory.t, trajectory.q, tau, trajectory.dq, trajectory.ddq, JOINTS)


@pytest.fixture(scope="module")
def result(arm, trajectory, truth):
    return identify(arm, _data(trajectory, truth), validation=HELD_OUT)


def _urdf_torques(arm, trajectory):
    """τ of the URDF as given: Pinocchio's rnea of its bodies plus its <dynamics> friction."""
    reference = PinocchioReference(arm)
    states = zip(trajectory.q, trajectory.dq, trajectory.ddq)
    rigid = np.array([reference.tau(*state) for state in states])
    return rigid + DAMPING * trajectory.dq + FRICTION * np.sign(trajectory.dq)


def test_the_urdf_as_given_is_compared_with_the_identified_model(arm, trajectory, truth,
                                                                  result):
    """Held out and fitted: ‖τ − τ̂‖/‖τ‖ over all joints and per joint for the URDF as given
    (Pinocchio's rnea of it, with its friction) and for the identified model, in Python."""
    assert result.method == "consistent"
    urdf = _urdf_torques(arm, trajectory)
    held = result.validation
    cut = len(trajectory.t) - held.samples
    np.testing.assert_array_equal(held.t, trajectory.t[cut:])
    measured, predicted = truth[cut:], urdf[cut:]
    expected = np.linalg.norm(measured - predicted) / np.linalg.norm(measured)
    assert held.urdf_relative_error == pytest.approx(expected, rel=1e-9)
    per_joint = np.linalg.norm(measured - predicted, axis=0) / np.linalg.norm(measured, axis=0)
    np.testing.assert_allclose(held.urdf_relative_rms, per_joint, rtol=1e-9)
    fitted = np.linalg.norm(truth[:cut] - urdf[:cut]) / np.linalg.norm(truth[:cut])
    assert result.fit.urdf_relative_error == pytest.approx(fitted, rel=1e-9)
    identified = np.linalg.norm(measured - held.predicted) / np.linalg.norm(measured)
    assert held.relative_error == pytest.approx(identified, rel=1e-12)
    # the truth differs from the URDF by tens of percent; the fit is at the noise
    assert expected > 0.05 and identified < 0.01


def test_the_json_report_and_the_table_give_both_errors(result):
    """Schema 2: fit and validation carry relative_error, mean_residual and the URDF's figures;
    the table's last line reads 'URDF x % → identified y %'."""
    document = json.loads(json.dumps(result.to_json(), allow_nan=False))
    assert document["schema"] == "armdyn.identify/2"
    held = document["validation"]
    assert set(held) == {"samples", "rms", "relative_rms", "relative_error", "mean_residual",
                         "urdf"}
    assert set(held["urdf"]) == {"rms", "relative_rms", "relative_error"}
    assert held["urdf"]["relative_error"] == pytest.approx(result.validation.urdf_relative_error)
    assert held["relative_error"] == pytest.approx(result.validation.relative_error)
    assert held["urdf"]["relative_rms"]["joint2"] == pytest.approx(
        result.validation.urdf_relative_rms[1])
    last = result.table().splitlines()[-1]
    urdf, ours = (100 * result.validation.urdf_relative_error,
                  100 * result.validation.relative_error)
    assert f"held out ({result.validation.samples} samples): URDF {urdf:.3g} % → identified " \
           f"{ours:.3g} %" in last
    assert "fitted (" in last


def test_the_cli_summary_shows_the_urdf_against_the_identified_model(capsys, tmp_path,
                                                                     arm_file, trajectory,
                                                                     truth, result):
    """armdyn identify prints the same line (the same data from a CSV)."""
    from armdyn.cli import main

    data = _data(trajectory, truth).to_csv(tmp_path / "measured.csv")
    assert main(["identify", str(arm_file), "--data", str(data), "--validation",
                 str(HELD_OUT)]) == 0
    out = capsys.readouterr().out
    urdf = 100 * result.validation.urdf_relative_error
    assert f"URDF {urdf:.3g} % → identified" in out


def test_no_offset_hint_on_data_without_a_bias(result):
    """Unbiased sensors: the table suggests no offset (the hint is not always on)."""
    assert "bias" not in result.table()


def test_a_torque_offset_is_identified_reported_and_written(arm, trajectory, truth, tmp_path):
    """Sensors with a bias: without the offset the table suggests one for both joints; with
    it the offsets come back to the noise, in the table, the JSON and the joint-terms file
    (read again by load_urdf)."""
    biased = _data(trajectory, truth + BIAS)
    plain = identify(arm, biased, validation=HELD_OUT)
    hint = [line for line in plain.table().splitlines() if "bias" in line]
    assert len(hint) == 1 and "joint1" in hint[0] and "joint2" in hint[0]
    assert "joint term 'offset'" in hint[0]
    result = identify(arm, biased, joint_terms="armature,viscous,coulomb,offset",
                      validation=HELD_OUT)
    offsets = [result.joint_parameters[joint]["offset"] for joint in JOINTS]
    np.testing.assert_allclose(offsets, BIAS, atol=10 * NOISE)
    assert result.validation.relative_error < 0.3 * plain.validation.relative_error
    assert "bias" not in result.table()
    header = next(line for line in result.table().splitlines() if "offset" in line.split())
    assert header.split() == ["joint", "armature", "viscous", "coulomb", "offset"]
    document = result.to_json()
    assert document["joint_parameters"]["joint2"]["offset"] == pytest.approx(offsets[1])
    sidecar = write_identified(None, tmp_path / "identified.urdf", arm, result.parameters,
                               result.parameter_names)
    assert "[offset]" in sidecar.read_text()
    again = armdyn.load_urdf(tmp_path / "identified.urdf", joint_terms_file=sidecar)
    np.testing.assert_allclose(again.file_joint_terms["offset"], offsets, rtol=1e-15)
    # the next identification starts from the file's offsets: they are its prior
    following = identify(again, biased, joint_terms="armature,viscous,coulomb,offset")
    urdf = {name: value for name, value in zip(following.parameter_names,
                                               following.parameters_urdf)}
    assert urdf["joint1.offset"] == pytest.approx(offsets[0], rel=1e-15)
