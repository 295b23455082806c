"""Several recordings fitted together, motor currents with drive gains, short files explained.

Recordings of the 2R arm from Pinocchio's truth (pinocchio_truth.recorder), so the true torque
at every time stamp is known.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pinocchio_truth
import pytest
from pinocchio_truth import TERMS, pinocchio_torques

from armdyn.cli import main
from armdyn.errors import DataWarning, InputError
from armdyn.identification import identify, measurements, prepare, read_csv
from armdyn.identification.drives import with_drive_gains
from conftest import arm_of, urdf_path

RATE = 200.0
# Noise-free data: held-out error from the filter and the differences alone (~1e-4).
NOISE_FREE = 3e-3
GAINS = {"joint1": 12.5, "joint2": -8.0}  # N·m/A; joint 2's drive counts the other way


@pytest.fixture(scope="module")
def arm():
    return arm_of("planar_2r")


@pytest.fixture(scope="module")
def record(arm):
    return pinocchio_truth.recorder(arm)


def _quiet(function, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataWarning)
        return function(*args, **kwargs)


def _held_still(arm, record, t):
    """Joint 2 held at 0.4 rad while joint 1 moves: alone, joint 2's terms are not excited.

    dq and ddq measured (exact zeros for joint 2: differences of a filtered constant would be
    round-off, whose sign excites Coulomb's column).
    """
    q, dq, ddq = record.states(t)
    q[:, 1], dq[:, 1], ddq[:, 1] = 0.4, 0.0, 0.0
    tau = pinocchio_torques(arm, record.truth, q, dq, ddq)
    return measurements(t, q, tau, dq, ddq, arm.joint_names, "<held>")


def test_two_recordings_are_fitted_together_each_prepared_on_its_own(arm, record):
    """A recording that alone cannot identify joint 2 (it never moves) and a short one with a
    gap: together every base parameter, each with its own segments and figures."""
    still = _held_still(arm, record, np.arange(3000) / RATE)
    with pytest.raises(InputError, match="do not excite every base parameter"):
        identify(arm, still, TERMS, validation=0)
    t = np.arange(2400) / RATE
    moving = record(np.concatenate([t[t < 5], t[t > 7] + 20.0]))  # a 2 s gap, a clock jump
    moving = {"t": moving.t, "q": moving.q, "tau": moving.tau}  # arrays, named by place
    result = _quiet(identify, arm, [still, moving], TERMS, validation=0.25)
    first, second = result.recordings
    assert (first.role, second.role) == ("fitted", "fitted")
    assert first.preparation["cutoff_hz"] is None and second.preparation["segments"] == 2
    assert first.fit.samples + second.fit.samples == result.fit.samples
    assert first.validation.samples + second.validation.samples == result.validation.samples
    assert result.source == "<held>, <arrays 2>"
    assert first.source == "<held>" and second.source == "<arrays 2>"
    for recording in result.recordings:  # each file's tail predicted from the joint fit
        assert recording.validation.relative_error < NOISE_FREE


def test_several_validation_recordings(tmp_path, arm, record):
    """validation=[a, b]: every sample of the data fitted, each validation file held out whole
    and reported on its own."""
    data = record(np.arange(4000) / RATE)
    others = [record(np.arange(1500) / RATE + offset).to_csv(tmp_path / f"other{i}.csv")
              for i, offset in enumerate((40.0, 70.0))]
    result = _quiet(identify, arm, data, TERMS, validation=[str(p) for p in others])
    fitted, *held = result.recordings
    assert fitted.validation is None and fitted.fit.samples == result.fit.samples
    assert [r.source for r in held] == [str(p) for p in others]
    assert [r.role for r in held] == ["validation", "validation"]
    assert sum(r.validation.samples for r in held) == result.validation.samples
    assert all(r.validation.relative_error < NOISE_FREE for r in held)


def test_the_cli_takes_several_data_and_validation_files(capsys, tmp_path, record):
    """--data a --data b --validation c --validation d: the table and the JSON per file."""
    paths = [record(np.arange(2000) / RATE + 30.0 * i).to_csv(tmp_path / f"run{i}.csv")
             for i in range(4)]
    report = tmp_path / "report.json"
    code = main(["identify", str(urdf_path("planar_2r")), "--data", str(paths[0]), "--data",
                 str(paths[1]), "--validation", str(paths[2]), "--validation", str(paths[3]),
                 "--json", str(report)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "per recording, ‖τ − τ̂‖ / ‖τ‖ over all joints:" in out
    for path in paths[:2]:
        assert f"  {path}: fitted " in out
    for path in paths[2:]:
        assert f"  {path}: held out " in out
    document = json.loads(report.read_text())
    assert [r["data"] for r in document["recordings"]] == [str(p) for p in paths]
    assert [r["role"] for r in document["recordings"]] == ["fitted"] * 2 + ["validation"] * 2
    assert document["recordings"][2]["fit"] is None
    assert document["recordings"][2]["relative_error"]["validation"] < NOISE_FREE
    assert document["data"] == f"{paths[0]}, {paths[1]}"


def test_a_fraction_with_validation_files_is_a_usage_error(capsys, tmp_path, record):
    path = record(np.arange(2000) / RATE).to_csv(tmp_path / "run.csv")
    code = main(["identify", str(urdf_path("planar_2r")), "--data", str(path),
                 "--validation", "0.3", "--validation", str(path)])
    _, err = capsys.readouterr()
    assert code == 2 and "--validation 0.3 given with other --validation" in err


def test_currents_with_drive_gains_identify_as_torques_do(arm, record):
    """current = τ / gain: the same estimate as from τ, to round-off; the currents stay on the
    prepared data (where identifying the gains would hook in)."""
    t = np.arange(4000) / RATE
    torques = record(t)
    currents = record(t, current_gains=np.array([GAINS["joint1"], GAINS["joint2"]]))
    assert currents.tau is None and currents.current is not None
    expected = identify(arm, torques, TERMS)
    got = identify(arm, currents, TERMS, drive_gains=GAINS)
    np.testing.assert_allclose(got.estimate.values, expected.estimate.values, rtol=1e-9,
                               atol=1e-12 * np.abs(expected.estimate.values).max())
    prepared = prepare(with_drive_gains(currents, GAINS))
    np.testing.assert_allclose(prepared.current * [12.5, -8.0], prepared.tau, rtol=1e-15)


def test_drive_gains_as_text_and_as_toml_on_the_cli(capsys, tmp_path, arm, record):
    t = np.arange(4000) / RATE
    path = record(t, current_gains=np.array([12.5, -8.0])).to_csv(tmp_path / "currents.csv")
    assert "current.joint1" in path.read_text().splitlines()[0]
    toml = tmp_path / "gains.toml"
    toml.write_text('[drive_gains]  # N·m/A\n"joint1" = 12.5\njoint2 = -8.0\n')
    planar = str(urdf_path("planar_2r"))
    reports = []
    for gains in ("joint1=12.5,joint2=-8", str(toml)):
        report = tmp_path / f"report{len(reports)}.json"
        code = main(["identify", planar, "--data", str(path), "--drive-gains", gains,
                     "--json", str(report)])
        _, err = capsys.readouterr()
        assert code == 0, err
        reports.append(json.loads(report.read_text()))
    torques = identify(arm, record(t), TERMS).to_json()
    for document in reports:
        got = [p["estimate"] for p in document["base_parameters"]]
        want = [p["estimate"] for p in torques["base_parameters"]]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("gains, data, match", [
    (None, "currents", r"<recorded>: current\.joint1 recorded but no drive gain for joint1, "
                       r"joint2; give each joint's gain \(τ = gain × current\)"),
    ({"joint1": 12.5}, "currents", r"current\.joint2 recorded but no drive gain for joint2"),
    ({"joint1": 1.0, "elbow": 2.0}, "currents", r"drive gains: joint 'elbow' is not a chain "
                                                r"joint; give gains of joint1, joint2"),
    ("joint1=12.5,joint2=abc", "currents", r"joint 'joint2': gain 'abc'; give a finite number "
                                           r"other than 0"),
    ("joint1=0,joint2=1", "currents", r"joint 'joint1': gain '0'"),
    ("joint1", "currents", r"cannot read the drive gains"),
    ("joint1=1,,joint2=2", "currents", r"'' is not joint=gain"),
    (GAINS, "torques", r"drive gains given \(joint1, joint2\) but no recording has "
                       r"current\.<joint> columns \(<recorded> give tau\)"),
])
def test_drive_gain_errors_are_one_line(arm, record, gains, data, match):
    t = np.arange(1000) / RATE
    recording = record(t) if data == "torques" else record(t, current_gains=np.ones(2))
    with pytest.raises(InputError, match=match) as caught:
        identify(arm, recording, TERMS, drive_gains=gains)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("text, match", [
    ("[drive_gains]\njoint1 = 1.0\n[friction]\nx = 1\n", r"key 'friction' not known"),
    ("gains = 1\n", r"key 'gains' not known"),
    ('format = "armdyn.joint_terms/1"\n', r"no \[drive_gains\] table"),
    ("[drive_gains]\njoint1 = true\njoint2 = 1.0\n", r"joint 'joint1': gain True"),
])
def test_a_bad_drive_gains_file_is_one_line(tmp_path, arm, record, text, match):
    path = tmp_path / "gains.toml"
    path.write_text(text)
    recording = record(np.arange(1000) / RATE, current_gains=np.ones(2))
    with pytest.raises(InputError, match=match):
        identify(arm, recording, TERMS, drive_gains=path)


def test_tau_and_current_for_a_joint_is_refused(tmp_path, arm, record):
    data = record(np.arange(100) / RATE)
    path = data.to_csv(tmp_path / "both.csv")
    lines = path.read_text().splitlines()
    lines = [lines[0] + ",current.joint1"] + [line + ",0.5" for line in lines[1:]]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"both\.csv: header: columns tau\.joint1 and "
                                         r"current\.joint1 both given; give each joint's "
                                         r"torque once"):
        read_csv(path, arm.joint_names)


def test_tau_for_one_joint_and_current_for_another_is_refused(tmp_path, arm, record):
    path = record(np.arange(100) / RATE).to_csv(tmp_path / "mixed.csv")
    path.write_text(path.read_text().replace("tau.joint2", "current.joint2", 1))
    with pytest.raises(InputError, match=r"mixed\.csv: header: tau for joint1 but current for "
                                         r"joint2; give tau\.<joint> for every joint or "
                                         r"current\.<joint> for every joint"):
        read_csv(path, arm.joint_names)


def test_a_short_file_says_where_its_rows_went(tmp_path, arm, record):
    """180 rows at 100 Hz: margins of 60 at each end, decimation by 10, the held-out tail:
    the message accounts for every row."""
    path = record(np.arange(180) / 100.0).to_csv(tmp_path / "short.csv")
    with pytest.raises(InputError, match=r"short\.csv: 180 rows: 120 dropped at the filter "
                                         r"margins \(60 at each end\), decimated by 10 → 6 "
                                         r"samples, 1 held out for validation → 5 samples "
                                         r"give 10 equations \(2 joints each\) for 13 base "
                                         r"parameters; give at least 7 samples"):
        identify(arm, str(path), TERMS + ",offset")


def test_consistent_fit_and_plot_over_two_recordings(tmp_path, arm, record):
    """method consistent stacks the full regressor of both files alike: physical, and its
    held-out error per file as small as least squares'; the plot draws each file."""
    pytest.importorskip("matplotlib")
    pytest.importorskip("cvxpy")
    from armdyn.identification.plots import plot_torques

    data = [record(np.arange(3000) / RATE), record(np.arange(3000) / RATE + 50.0)]
    consistent = _quiet(identify, arm, data, TERMS, method="consistent")
    ols = _quiet(identify, arm, data, TERMS)
    assert consistent.non_physical == [] and consistent.solver["status"] == "optimal"
    for mine, theirs in zip(consistent.recordings, ols.recordings):
        assert mine.validation.relative_error < theirs.validation.relative_error + NOISE_FREE
    assert plot_torques(consistent, tmp_path).stat().st_size > 1000
