"""The model's joint terms on the command line: notes on the <dynamics> a model leaves out, and
--joint-terms / --joint-terms-file on validate, export, snapshot, check, derive and bench."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import armdyn
from armdyn.cli import main
from conftest import MIXED_ARMATURE, REPO

MIXED = str(REPO / "tests" / "data" / "mixed_joints.urdf")


@pytest.mark.parametrize("argv", [["inspect", MIXED, "--tip", "l4"],
                                  ["validate", MIXED, "--tip", "l4", "--samples", "2"]])
def test_note_on_left_out_dynamics(capsys, monkeypatch, tmp_path, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "<dynamics>" in line]
    assert len(lines) == 1 and "damping on j1, j2; friction on j1" in lines[0]


# validate, export, snapshot, check, derive, bench take the model's joint terms as identify
# does (issue 24, item 5): the URDF's <dynamics> for viscous and Coulomb friction, the
# armature from the joint-terms file armdyn identify writes beside its URDF.
ARMATURE = dict(zip(("j1", "j2", "j3", "j4"), MIXED_ARMATURE))
ALL = "armature,viscous,coulomb"


@pytest.fixture()
def terms_file(tmp_path):
    path = tmp_path / "mixed.joint_terms.toml"
    path.write_text('format = "armdyn.joint_terms/1"\nurdf = "mixed_joints.urdf"\n\n[armature]\n'
                    + "".join(f'"{joint}" = {value}\n' for joint, value in ARMATURE.items()))
    return path


def _mixed(terms_file=None):
    return armdyn.load_urdf(MIXED, tip="l4", joint_terms_file=terms_file)


def test_validate_with_joint_terms_against_pinocchio(capsys, tmp_path, terms_file):
    """Armature as Pinocchio's model.armature, friction added to its τ: every quantity passes,
    the report records the values, and no <dynamics> is said to be left out."""
    report = tmp_path / "report.json"
    assert main(["validate", MIXED, "--tip", "l4", "--samples", "3", "--joint-terms", ALL,
                 "--joint-terms-file", str(terms_file), "--json", str(report)]) == 0
    out = capsys.readouterr().out
    assert ", joint terms armature, viscous, coulomb" in out and "<dynamics>" not in out
    recorded = json.loads(report.read_text())["inputs"]["joint_terms"]
    assert recorded == {"armature": list(ARMATURE.values()), "viscous": [0.7, 2.0, 0.0, 0.0],
                        "coulomb": [1.5, 0.0, 0.0, 0.0]}


def test_validate_with_joint_terms_catches_a_wrong_model(terms_file):
    """A model whose viscous friction or armature differs from the reference's fails."""
    arm = _mixed(terms_file)
    wrong = arm.dynamics(joint_terms={"armature": "urdf", "viscous": [0.7, 2.1, 0, 0],
                                      "coulomb": "urdf"})
    report = armdyn.validate(arm, samples=2, joint_terms=ALL, dynamics=wrong)
    assert set(report.failed()) >= {"tau", "∂τ/∂dq", "ddq"} and "M" not in report.failed()
    report = armdyn.validate(arm, samples=2, joint_terms=ALL,
                             dynamics=arm.dynamics(joint_terms="viscous,coulomb"))
    assert {"M", "tau", "ddq"} <= set(report.failed())


@pytest.mark.parametrize("command", ["validate", "export", "snapshot", "derive", "bench"])
@pytest.mark.parametrize("extra, match", [
    (["--joint-terms", "armature"], "--joint-terms armature: URDF has no tag for the armature; "
                                    "give --joint-terms-file FILE"),
    (["--joint-terms", "viscous", "--joint-terms-file", "{file}"],
     "gives the armature, which --joint-terms leaves out; add armature to --joint-terms"),
])
def test_joint_terms_options_are_checked_in_one_line(capsys, tmp_path, terms_file, command,
                                                     extra, match):
    argv = [command, MIXED, "--tip", "l4", *[e.format(file=terms_file) for e in extra]]
    argv += ["-o", str(tmp_path / "out")] if command == "export" else []
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"armdyn {command}: ") and match in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_derive_python_with_joint_terms_is_the_compiled_model(capsys, terms_file):
    """derive --format python with armature and friction: its τ and M are the compiled
    model's with the same joint terms, at a moving state (sign(dq) ≠ 0)."""
    assert main(["derive", MIXED, "--tip", "l4", "-q", "tau", "-q", "M", "--format", "python",
                 "--joint-terms", ALL, "--joint-terms-file", str(terms_file)]) == 0
    namespace = {}
    exec(capsys.readouterr().out, namespace)  # noqa: S102 - armdyn's own output
    arm = _mixed(terms_file)
    dyn = arm.dynamics(joint_terms=ALL)
    q, dq, ddq = np.array([0.3, 0.1, -0.7, 1.1]), np.array([0.5, -0.2, 0.3, -1.0]), \
        np.array([0.2, 0.4, -0.1, 0.6])
    got = namespace["entries"](*q, *dq, *ddq)
    tau, M = dyn.tau(q, dq, ddq), dyn.M(q)
    np.testing.assert_allclose([got[f"tau[{i + 1}]"] for i in range(4)], tau, rtol=1e-12)
    np.testing.assert_allclose([[got[f"M[{i + 1},{j + 1}]"] for j in range(4)] for i in range(4)],
                               M, rtol=1e-12, atol=1e-15)
    plain = arm.dynamics().tau(q, dq, ddq)
    assert np.abs(tau - plain).min() > 1e-3  # every joint has a term here


def test_snapshot_and_check_with_joint_terms(capsys, tmp_path, terms_file):
    """The snapshot records the joint terms; check takes their kinds again, values from the
    URDF now: a changed damping is a change of τ, and the rewrite command repeats them."""
    snapshot = tmp_path / "mixed.dyn.json"
    common = [MIXED, "--tip", "l4"]
    assert main(["snapshot", *common, "-o", str(snapshot), "--samples", "2", "--joint-terms",
                 ALL, "--joint-terms-file", str(terms_file)]) == 0
    assert "; joint terms armature, viscous, coulomb" in capsys.readouterr().out
    assert json.loads(snapshot.read_text())["inputs"]["joint_terms"]["armature"] == \
        list(ARMATURE.values())
    assert main(["check", *common, "--against", str(snapshot), "--joint-terms-file",
                 str(terms_file)]) == 0
    capsys.readouterr()
    assert main(["check", *common, "--against", str(snapshot)]) == 2
    assert "records the armature of its joints" in capsys.readouterr().err
    changed = tmp_path / "mixed_joints.urdf"
    changed.write_text(Path(MIXED).read_text().replace('damping="2.0"', 'damping="2.5"'))
    assert main(["check", str(changed), "--tip", "l4", "--against", str(snapshot),
                 "--joint-terms-file", str(terms_file)]) == 1
    out = capsys.readouterr().out
    assert "tau  armdyn    FAIL" in out
    assert f"--joint-terms {ALL} --joint-terms-file {terms_file}" in out
