"""``armdyn excite`` and ``armdyn identify``: files written, exit codes; errors write nothing."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import armdyn
from armdyn.cli import main
from armdyn.identification import measurements, read_csv
from conftest import arm_of, urdf_path

PLANAR = str(urdf_path("planar_2r"))


def run(capsys, *argv):
    code = main([str(arg) for arg in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    """The 2R arm's excitation (armdyn excite) and t, q, τ of its own model + friction."""
    folder = tmp_path_factory.mktemp("identify")
    trajectory = folder / "trajectory.csv"
    assert main(["excite", PLANAR, "-o", str(trajectory), "--iterations", "3", "--duration",
                 "20"]) == 0
    arm = arm_of("planar_2r")
    data = read_csv(trajectory, arm.joint_names)
    tau = arm.dynamics().tau(data.q, data.dq, data.ddq) + 0.3 * data.dq + 0.2 * np.sign(data.dq)
    tau += np.random.default_rng(0).normal(0.0, 1e-3, tau.shape)
    path = folder / "measured.csv"
    measurements(data.t, data.q, tau, joint_names=arm.joint_names).to_csv(path)
    return trajectory, path


def test_excite_writes_q_dq_ddq_and_prints_the_condition_number(capsys, measured):
    trajectory, _ = measured
    header = trajectory.read_text().splitlines()[0]
    assert header == ("t,q.joint1,q.joint2,dq.joint1,dq.joint2,ddq.joint1,ddq.joint2")
    assert len(trajectory.read_text().splitlines()) == 1 + 2000
    code, out, _ = run(capsys, "excite", PLANAR, "-o", trajectory.parent / "again.csv",
                       "--iterations", "3", "--duration", "20")
    assert code == 0 and "condition number of the base regressor" in out
    assert (trajectory.parent / "again.csv").read_text() == trajectory.read_text()


def test_identify_prints_writes_the_report_and_the_plot(capsys, tmp_path, measured):
    _, data = measured
    report, plots = tmp_path / "report.json", tmp_path / "plots"
    code, out, err = run(capsys, "identify", PLANAR, "--data", data, "--method", "wls",
                         "--json", report, "--plots", plots)
    assert code == 0, err
    assert "wls: " in out and "torque RMS per joint" in out
    document = json.loads(report.read_text())
    assert document["schema"] == "armdyn.identify/2" and document["method"] == "wls"
    viscous = {p["name"]: p["estimate"] for p in document["base_parameters"]}
    assert viscous["joint1.viscous"] == pytest.approx(0.3, rel=0.05)
    assert (plots / "torques.png").stat().st_size > 1000


def test_report_to_stdout_puts_the_table_on_stderr(capsys, measured):
    _, data = measured
    code, out, err = run(capsys, "identify", PLANAR, "--data", data, "--json", "-")
    assert code == 0 and json.loads(out)["schema"] == "armdyn.identify/2"
    assert "torque RMS per joint" in err


def test_bad_data_exit_2_and_write_nothing(capsys, tmp_path, measured):
    _, data = measured
    bad = tmp_path / "bad.csv"
    bad.write_text(data.read_text().replace("q.joint2", "q.elbow", 1))
    report = tmp_path / "report.json"
    code, out, err = run(capsys, "identify", PLANAR, "--data", bad, "--json", report,
                         "--plots", tmp_path / "plots")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "'q.elbow' not known" in err
    assert not report.exists() and not (tmp_path / "plots" / "torques.png").exists()


@pytest.mark.parametrize("module, argv, match", [
    ("cvxpy", ["--method", "consistent"], "CVXPY and Clarabel"),
    ("cvxpy", [], r"the consistent fit \(the default method\) needs CVXPY and Clarabel: pip "
                  r"install 'armdyn\[identify\]', or choose method 'ols' or 'wls'"),
    ("scipy", [], "SciPy"),
])
def test_a_missing_optional_package_exits_4(capsys, monkeypatch, measured, module, argv,
                                            match):
    """Without CVXPY (consistent) or SciPy (filtering q): exit 4 naming armdyn[identify]."""
    _, data = measured
    for name in [name for name in sys.modules if name.split(".")[0] == module]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)
    code, _, err = run(capsys, "identify", PLANAR, "--data", data, *argv)
    assert code == 4, err
    assert re.search(match, err) and "armdyn[identify]" in err


def test_identify_o_writes_the_urdf_and_its_joint_terms_file(capsys, tmp_path, measured):
    """--method consistent -o: the identified URDF and the armature beside it, loadable."""
    _, data = measured
    out = tmp_path / "identified.urdf"
    code, stdout, err = run(capsys, "identify", PLANAR, "--data", data, "--method",
                            "consistent", "-o", out)
    assert code == 0, err
    sidecar = next(tmp_path.glob("identified*.toml"))
    assert f"wrote {out} and {sidecar}" in stdout
    reloaded = armdyn.load_urdf(out, joint_terms_file=sidecar)
    viscous = reloaded.joint_terms("viscous").viscous
    assert viscous == pytest.approx((0.3, 0.3), rel=0.05)


def test_identify_o_refuses_a_non_physical_result(capsys, tmp_path, measured):
    """-o with OLS whose bodies are not physical: the table, then one line; nothing written."""
    _, data = measured
    bad = tmp_path / "bad.csv"
    text = data.read_text().splitlines()
    # the 2R arm's second body made to "weigh" less than nothing: τ of joint 2 negated
    rows = [line.split(",") for line in text[1:]]
    for row in rows:
        row[-1] = repr(-float(row[-1]))
    bad.write_text("\n".join([text[0]] + [",".join(row) for row in rows]) + "\n")
    out, report = tmp_path / "identified.urdf", tmp_path / "report.json"
    code, stdout, err = run(capsys, "identify", PLANAR, "--data", bad, "--method", "ols",
                            "-o", out, "--json", report)
    assert code == 2 and "torque RMS per joint" in stdout
    assert "not physically consistent; use --method consistent" in err
    assert not out.exists() and not report.exists()


def test_identify_again_from_the_identified_urdf_and_its_joint_terms_file(capsys, tmp_path,
                                                                           measured):
    """--joint-terms-file: the earlier armature is the prior (the table's URDF column)."""
    _, data = measured
    out = tmp_path / "identified.urdf"
    assert main(["identify", PLANAR, "--data", str(data), "--method", "consistent", "-o",
                 str(out)]) == 0
    sidecar = next(tmp_path.glob("identified*.toml"))
    prior = armdyn.load_urdf(out, joint_terms_file=sidecar).file_joint_terms["armature"]
    capsys.readouterr()
    code, stdout, err = run(capsys, "identify", out, "--joint-terms-file", sidecar, "--data",
                            data, "--json", tmp_path / "again.json")
    assert code == 0, err
    document = json.loads((tmp_path / "again.json").read_text())
    urdf = {p["name"]: p["urdf"] for p in document["parameters"]}
    assert urdf["joint2.armature"] == pytest.approx(prior[1], rel=1e-12) and prior[1] > 0


def test_report_is_the_deprecated_spelling_of_json(capsys, measured):
    """identify says --json like every command; --report still works for a release, warning."""
    _, data = measured
    assert run(capsys, "identify", PLANAR, "--data", data, "--json", "x", "--report", "y")[0] == 2
    code, out, err = run(capsys, "identify", PLANAR, "--data", data, "--report", "-")
    assert code == 0 and json.loads(out)["schema"] == "armdyn.identify/2"
    assert "armdyn: warning: armdyn identify: --report is deprecated, use --json" in err


PANDA = Path("/work/shared/realdata/panda_gaz2019")
PANDA_CSV = PANDA / "panda_exciting_traj1.csv"


@pytest.mark.skipif(not PANDA_CSV.exists(), reason=f"the real Panda recording is not here: "
                    f"{PANDA_CSV} (Gaz et al. 2019; see its README)")
def test_the_real_panda_recording_is_identified_as_recorded(capsys, tmp_path):
    """The Panda's 1 kHz log (steps 0.7-8.8 ms, 504 longer than 1.5 ms), no preprocessing:
    one warning line saying what was resampled, and a held-out fit of the last 40 %."""
    report = tmp_path / "panda.json"
    code, out, err = run(capsys, "identify", PANDA / "panda_gaz2019_mdh.urdf", "--data",
                         PANDA_CSV, "--validation", "0.4", "--joint-terms",
                         "armature,viscous,coulomb,offset", "--json", report)
    assert code == 0, err
    warning, = err.strip().splitlines()
    assert warning.startswith(f"armdyn: warning: {PANDA_CSV}: time stamps resampled onto a "
                              "uniform grid of the median step 1 ms (1000 Hz)")
    assert "504 long steps" in warning and "(steps 0.7-8.81 ms)" in warning
    document = json.loads(report.read_text())
    timing = document["filter"]["timing"]
    assert document["filter"]["recorded_samples"] == 20544 and timing["long_steps"] == 504
    assert timing["gaps"] == [] and document["filter"]["segments"] == 1
    held = document["validation"]
    assert held["samples"] > 50
    # The paper's constrained fit predicts this trajectory to 1.41 %; the joints with large
    # torques to about 1 % here.
    assert held["relative_rms"]["panda_joint2"] < 0.02
    assert held["relative_rms"]["panda_joint4"] < 0.02
    # Over all joints, the default (consistent) fit: about 0.9 % held out, every body
    # physical. The URDF as given (the paper's parameters, without its friction or the
    # sensors' offsets) predicts the same samples to about 4 %: a model that far off fails.
    assert document["method"] == "consistent" and document["non_physical_bodies"] == []
    assert held["relative_error"] < 0.02 < held["urdf"]["relative_error"]
    assert f"URDF {100 * held['urdf']['relative_error']:.3g} % → identified" in out
