"""Bad measured data: one clear line naming the file, the column or row, and what is valid."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.errors import InputError
from armdyn.identification import FilterSettings, excite, identify, measurements, read_csv
from conftest import arm_of

JOINTS = ("joint1", "joint2")


@pytest.fixture(scope="module")
def planar():
    """The 2R arm, and 10 s of its excitation with τ from its own model (noise-free)."""
    arm = arm_of("planar_2r")
    trajectory = excite(arm, iterations=0, seed=3)
    tau = arm.dynamics().tau(trajectory.q, trajectory.dq, trajectory.ddq)
    return arm, measurements(trajectory.t, trajectory.q, tau, trajectory.dq, trajectory.ddq,
                             JOINTS)


def _write(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, row))
                                                         for row in rows) + "\n")
    return path


GOOD = ["t", "q.joint1", "q.joint2", "tau.joint1", "tau.joint2"]
ROWS = [[0.0, 0.1, 0.2, 1.0, 2.0], [0.01, 0.1, 0.2, 1.0, 2.0], [0.02, 0.1, 0.2, 1.0, 2.0]]


@pytest.mark.parametrize("header, rows, match", [
    (["t", "q.joint1", "tau.joint1", "tau.joint2"], [r[:2] + r[3:] for r in ROWS],
     r"q\.joint2 missing"),
    (GOOD + ["q.elbow"], [r + [0.0] for r in ROWS], r"'q\.elbow' not known"),
    (["t", "q.joint1", "q.joint2", "tau.joint1"], [r[:4] for r in ROWS],
     r"tau\.joint2 missing; tau is given for every joint or for none"),
    (["q.joint1", "q.joint2", "tau.joint1", "tau.joint2"], [r[1:] for r in ROWS],
     r"column 't' is missing"),
    (GOOD, [ROWS[0], [0.01, "nan", 0.2, 1.0, 2.0], ROWS[2]],
     r"line 3, column 'q\.joint1': nan is not a finite number"),
    (GOOD, [ROWS[0], ROWS[2], ROWS[1]], r"column 't', line 4: .*t must increase strictly"),
    (GOOD, [ROWS[0], [0.01, "abc", 0.2, 1.0, 2.0]],
     r"line 3, column 'q\.joint1': 'abc' is not a number"),
    (GOOD, [ROWS[0], ROWS[1][:4]], r"line 3: 4 values for 5 columns"),
    (GOOD + ["q.joint1"], [r + [0.0] for r in ROWS], r"'q\.joint1' appears more than once"),
])
def test_a_bad_csv_is_one_line_naming_what_is_wrong(tmp_path, header, rows, match):
    path = _write(tmp_path / "bad.csv", header, rows)
    with pytest.raises(InputError, match=match) as caught:
        read_csv(path, JOINTS)
    assert "\n" not in str(caught.value) and str(path) in str(caught.value)


def test_a_missing_or_binary_file_is_one_line(tmp_path):
    """The reason in words (the OS's, or the decoding's), not a Python exception's repr."""
    with pytest.raises(InputError, match=r"none\.csv: cannot read it \(No such file or "
                                         r"directory\); give a CSV file of joint data$"):
        read_csv(tmp_path / "none.csv", JOINTS)
    (tmp_path / "bin.csv").write_bytes(b"\xff\xfe")
    with pytest.raises(InputError, match=r"bin\.csv: cannot read it \('utf-8' codec"):
        read_csv(tmp_path / "bin.csv", JOINTS)


def test_the_csv_round_trips(tmp_path, planar):
    """to_csv writes what read_csv reads back, exactly."""
    _, data = planar
    back = read_csv(data.to_csv(tmp_path / "data.csv"), JOINTS)
    for kind in ("t", "q", "dq", "ddq", "tau"):
        np.testing.assert_array_equal(getattr(back, kind), getattr(data, kind))
    assert back.header() == data.header()


def test_too_few_samples_for_the_base_parameters(planar):
    """Fewer equations than base parameters: refused, with the samples that would do."""
    arm, data = planar
    with pytest.raises(InputError, match=r"2 samples give 4 equations .* give at least"):
        identify(arm, {"t": data.t[:2], "q": data.q[:2], "dq": data.q[:2] * 0 + 1,
                       "ddq": data.q[:2], "tau": data.tau[:2]}, validation=0)


def test_a_joint_that_never_moves_is_rank_deficient(planar):
    """Joint 2 held still: its armature and friction columns are not excited; named."""
    arm, data = planar
    q, dq, ddq = data.q.copy(), data.dq.copy(), data.ddq.copy()
    q[:, 1], dq[:, 1], ddq[:, 1] = 0.3, 0.0, 0.0
    with pytest.raises(InputError, match=r"do not excite every base parameter: rank \d+ of "
                                         r"\d+; not excited: .*joint2\.armature"):
        identify(arm, {"t": data.t, "q": q, "dq": dq, "ddq": ddq, "tau": data.tau},
                 validation=0)


def test_missing_tau_is_refused(planar):
    arm, data = planar
    with pytest.raises(InputError, match="no tau columns"):
        identify(arm, {"t": data.t, "q": data.q, "dq": data.dq})


@pytest.mark.parametrize("kwargs, match", [
    ({"method": "lasso"}, "method 'lasso'; give one of ols, wls, consistent"),
    ({"validation": 1.5}, r"validation = 1.5; give a fraction in \[0, 1\)"),
    ({"joint_terms": "armature,stiction"}, "unknown regressor column 'stiction'"),
])
def test_bad_options_are_one_line(planar, kwargs, match):
    arm, data = planar
    with pytest.raises(InputError, match=match):
        identify(arm, data, **kwargs)


def test_arrays_of_the_wrong_shape(planar):
    _, data = planar
    with pytest.raises(InputError, match=r"tau has shape \(3,\); give shape \(1000, 2\)"):
        measurements(data.t, data.q, np.zeros(3), joint_names=JOINTS)


def test_measured_dq_ddq_are_used_as_given(planar):
    """With dq and ddq measured nothing is filtered; noise-free data fit to round-off (by
    least squares: the consistent fit keeps a margin inside the physical bodies)."""
    arm, data = planar
    result = identify(arm, data, method="ols", validation=0.25)
    assert result.filter["cutoff_hz"] is None and result.validation.samples == 250
    assert np.all(result.validation.rms <= 1e-9 * np.abs(data.tau).max())


def test_validation_on_another_recording(tmp_path, planar):
    """validation=<CSV path>: every sample fitted, the other file's held out."""
    arm, data = planar
    other = data.rows(slice(0, 300)).to_csv(tmp_path / "other.csv")
    result = identify(arm, data.rows(slice(300, None)), method="ols", validation=str(other))
    assert result.fit.samples == 700 and result.validation.samples == 300
    assert np.all(result.validation.rms <= 1e-9 * np.abs(data.tau).max())


def test_armdyn_identify_is_the_function_beside_its_package(planar):
    """armdyn.identify(arm, data) runs identify(); the package's modules import and patch."""
    import armdyn
    import armdyn.identification.plots as plots

    arm, data = planar
    assert armdyn.identification.plots is plots and armdyn.excite is excite
    assert armdyn.identify is identify and armdyn.identification.identify is identify
    assert armdyn.identify(arm, data, validation=0).method == "consistent"  # the default


@pytest.mark.parametrize("cutoff", [0.0, -1.0, 60.0])
def test_a_cutoff_outside_the_nyquist_band_is_refused(planar, cutoff):
    arm, data = planar
    with pytest.raises(InputError, match=rf"cut-off {cutoff:g} Hz; give one between 0 and the "
                                         r"Nyquist frequency 50 Hz"):
        identify(arm, {"t": data.t, "q": data.q, "tau": data.tau},
                 filter=FilterSettings(cutoff=cutoff))


@pytest.mark.parametrize("settings, match", [
    (FilterSettings(order=0), "filter order = 0; give a whole number >= 1"),
    (FilterSettings(decimate=-2), "filter decimate = -2; give a whole number >= 1"),
])
def test_bad_filter_settings_are_one_line(planar, settings, match):
    arm, data = planar
    with pytest.raises(InputError, match=match):
        identify(arm, data, filter=settings)
