"""Drive gains identified with the other parameters from recordings with a known payload.

The truth: the 2R arm's bodies changed, armature and friction added (``pinocchio_truth``),
moved along an excitation; one recording as it is, one with a point mass fixed to link2
(Pinocchio's ``rnea`` with that link's inertia plus ``pin.Inertia`` of the mass). Both log
motor currents, τ / k with the true gains k; nothing in the data says what k is.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pinocchio as pin
import pytest
from pinocchio_truth import pinocchio_torques, true_parameters

import armdyn
from armdyn.cli import main
from armdyn.errors import InputError
from armdyn.identification import excite, identify, measurements, write_identified
from conftest import arm_of, urdf_path

GAINS = np.array([12.5, -8.0])  # N·m/A; joint 2's drive counts the other way
MASS, COM = 2.0, np.array([0.6, 0.0, 0.05])  # kg, m in link2's frame
PAYLOAD = "link2=2,0.6,0,0.05"
TERMS = "armature,viscous,coulomb"


@pytest.fixture(scope="module")
def arm():
    return arm_of("planar_2r")


@pytest.fixture(scope="module")
def recordings(arm):
    """(without payload, with payload): Measurements of t, q and current."""
    trajectory = excite(arm, duration=30.0, rate=200.0, iterations=0, seed=3)
    truth = true_parameters(arm, np.random.default_rng(5))
    payload = pin.Inertia(MASS, COM, np.zeros((3, 3))).toDynamicParameters()
    loaded = truth.copy()
    loaded[10:20] += payload  # link2 is joint2's body, its frame the joint's
    data = []
    for parameters in (truth, loaded):
        tau = pinocchio_torques(arm, parameters, trajectory.q, trajectory.dq, trajectory.ddq)
        data.append(measurements(trajectory.t, trajectory.q, None, joint_names=arm.joint_names,
                                 current=tau / GAINS))
    return data


@pytest.mark.parametrize("method", ["ols", "consistent"])
def test_the_gains_come_back_from_two_recordings_that_differ_by_the_payload(arm, recordings,
                                                                           method):
    """Currents only, the payload known: k to 0.1 %, in the table (a drive_gain column with
    σ beside the base parameters) and the report's joint_parameters; the fit predicts
    the held-out currents' torques (k̂ × current) to the filter's error."""
    result = identify(arm, recordings, TERMS, method, payload=[None, PAYLOAD])
    gains = [result.joint_parameters[joint]["drive_gain"] for joint in arm.joint_names]
    np.testing.assert_allclose(gains, GAINS, rtol=1e-3)
    assert result.validation.relative_error < 3e-3
    estimate = dict(zip(result.base_names, result.estimate.values))
    assert estimate["joint1.drive_gain"] == pytest.approx(GAINS[0], rel=1e-3)
    table = result.table()
    assert "joint1.drive_gain" in table and "drive_gain" in table.split("joint terms")[-1]
    document = json.loads(json.dumps(result.to_json(), allow_nan=False))
    assert document["joint_parameters"]["joint2"]["drive_gain"] == pytest.approx(gains[1])


def test_the_gains_go_into_the_joint_terms_file_and_serve_as_drive_gains(arm, recordings,
                                                                        tmp_path):
    """write_identified puts them into [drive_gains]; that file, as drive_gains, converts
    the currents of the recording without payload well enough to fit it to the filter's
    error."""
    result = identify(arm, recordings, TERMS, payload=[None, PAYLOAD])
    sidecar = write_identified(None, tmp_path / "identified.urdf", arm, result.parameters,
                               result.parameter_names)
    assert "[drive_gains]" in sidecar.read_text()
    again = armdyn.load_urdf(tmp_path / "identified.urdf", joint_terms_file=sidecar)
    gains = [result.joint_parameters[joint]["drive_gain"] for joint in arm.joint_names]
    np.testing.assert_allclose(again.file_joint_terms["drive_gains"], gains, rtol=1e-15)
    known = identify(arm, recordings[0], TERMS, drive_gains=str(sidecar))
    assert known.validation.relative_error < 3e-3


def test_one_payload_state_is_refused(arm, recordings):
    """Both recordings with the payload (or one recording alone): the scale of k and β is
    not in the data; one line says what would do."""
    with pytest.raises(InputError, match=r"every recording of currents carries the payload "
                                         r"link2=2,0.6,0,0.05; the drive gains need two that "
                                         r"differ"):
        identify(arm, recordings, TERMS, payload=[PAYLOAD, PAYLOAD])
    with pytest.raises(InputError, match="need two that differ"):
        identify(arm, recordings[1], TERMS, payload=PAYLOAD)


@pytest.mark.parametrize("payload, match", [
    ("link9=2", r"link 'link9' is not a link of the chain's bodies; give one of"),
    ("link2=-1", r"give a mass > 0 kg"),
    ("link2=2,0.1", r"give link=kg .* or link=kg,x,y,z"),
    ("link2", r"give link=kg"),
])
def test_a_bad_payload_is_one_line(arm, recordings, payload, match):
    with pytest.raises(InputError, match=match) as caught:
        identify(arm, recordings, TERMS, payload=[None, payload])
    assert "\n" not in str(caught.value)


def test_a_payload_without_currents_is_refused(arm, recordings):
    torques = [measurements(r.t, r.q, r.current * GAINS, joint_names=arm.joint_names)
               for r in recordings]
    with pytest.raises(InputError, match="no recording has current"):
        identify(arm, torques, TERMS, payload=[None, PAYLOAD])


def test_the_cli_takes_a_payload_after_its_data_file(capsys, tmp_path, recordings):
    """--data a.csv --data b.csv --payload link2=...: the payload is b's; the gains reported."""
    paths = [r.to_csv(tmp_path / f"run{i}.csv") for i, r in enumerate(recordings)]
    report = tmp_path / "report.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(["identify", str(urdf_path("planar_2r")), "--data", str(paths[0]),
                     "--data", str(paths[1]), "--payload", PAYLOAD, "--json", str(report)])
    out, err = capsys.readouterr()
    assert code == 0, err
    document = json.loads(report.read_text())
    gains = [document["joint_parameters"][j]["drive_gain"] for j in ("joint1", "joint2")]
    np.testing.assert_allclose(gains, GAINS, rtol=1e-3)
    assert "drive_gain" in out
    code = main(["identify", str(urdf_path("planar_2r")), "--payload", PAYLOAD, "--data",
                 str(paths[0])])
    _, err = capsys.readouterr()
    assert code == 2 and f"--payload {PAYLOAD} before any --data" in err
