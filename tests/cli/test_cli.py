"""The command line, called in-process through main(argv) (plus one real subprocess)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from armdyn.cli import main
from conftest import urdf_path

DESIGN = str(urdf_path("design_arm"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_inspect_prints_the_chain(capsys):
    """inspect lists joints with type, axis, limits and bodies with mass and CoM."""
    code, out, err = run(capsys, "inspect", DESIGN)
    assert code == 0 and err == ""
    assert "6 joints, base_link -> link6" in out and "13.5 kg" in out
    assert "joint5" in out and "(1, 0, 0)" in out and "CoM (0, 0, 0.125)" in out


def test_inspect_tip_and_locked_joints(capsys):
    """--tip picks the chain; joints off the chain are listed as locked."""
    code, out, _ = run(capsys, "inspect", str(urdf_path("panda")), "--tip", "panda_hand")
    assert code == 0
    assert "7 joints" in out and "locked at 0" in out and "panda_finger_joint1" in out


def test_validate_pass_writes_json_and_junit(capsys, tmp_path):
    """validate exits 0 with a table and verdict, and writes the JSON and JUnit reports."""
    report, junit = tmp_path / "r.json", tmp_path / "r.xml"
    code, out, err = run(capsys, "validate", DESIGN, "--samples", "10", "--json", str(report),
                         "--junit", str(junit))
    assert code == 0, err
    assert "PASS" in out.splitlines()[-1]
    for quantity in ("M ", "C ", "C·dq", "g ", "tau", "ddq", "∂τ/∂q", "∂ddq/∂dq", "M⁻¹"):
        assert quantity in out
    data = json.loads(report.read_text())
    assert data["schema"] == "armdyn.validate/1" and data["inputs"]["samples"] == 10
    assert len(ElementTree.parse(junit).getroot().findall(".//testcase")) == 12


def test_validate_without_derivatives_builds_only_the_model(capsys, monkeypatch):
    """--no-derivatives compares M, C, C·dq, g, τ and ddq, and never builds the derivatives."""
    from armdyn.compiled import build

    loaded = build.load_part

    def no_derivatives(request):
        assert request.part != "derivatives", "the derivative functions were built"
        return loaded(request)

    monkeypatch.setattr(build, "load_part", no_derivatives)
    code, out, err = run(capsys, "validate", DESIGN, "--samples", "3", "--no-derivatives")
    assert code == 0, err
    assert "all 6 quantities match" in out and "∂τ/∂q" not in out


def test_validate_robot_by_name(capsys):
    """--robot takes an example-robot-data robot, modelled whole with no options (Panda: the
    7-DoF arm and its two fingers, as Pinocchio's model of the URDF)."""
    # NumPy: what is checked is the named robot modelled whole (its 9-joint C build, model
    # and derivatives, ~10 s, was used by no other test)
    code, out, _ = run(capsys, "validate", "--robot", "panda", "--samples", "5", "--backend",
                       "numpy")
    assert code == 0 and "panda (9 joints" in out


def test_validate_links_named_like_joints(capsys):
    """ANYmal names links after joints; with the other legs locked, validate passes (it
    crashed in Pinocchio's buildReducedModel with exit 1, the mismatch code)."""
    code, out, _ = run(capsys, "validate", "--robot", "anymal_c", "--tip", "LF_SHANK",
                       "--samples", "2")
    assert code == 0, out
    assert "PASS" in out


def test_validate_mismatch_exit_code(capsys):
    """A tolerance no double-precision model can meet makes validate exit 1 with FAIL."""
    code, out, _ = run(capsys, "validate", DESIGN, "--samples", "5", "--rtol", "0", "--atol",
                       "0")
    assert code == 1
    assert out.splitlines()[-1].startswith("FAIL")


@pytest.mark.parametrize("argv, match", [
    ([], "give a command"),
    (["validate"], "give a URDF path or --robot"),
    (["validate", DESIGN, "--robot", "ur5"], "give a URDF path or --robot"),
    (["validate", "--robot", "no_such_robot"], "not in example-robot-data; valid names:.*ur5"),
    (["validate", DESIGN, "--samples", "-3"], "--samples must be >= 0"),
    (["validate", DESIGN, "--samples", "many"], "invalid int value"),
    (["inspect"], "give a URDF path or --robot"),  # URDF|--robot on every command
    (["validate", DESIGN, "--json", "-", "--junit", "-"], "both want standard output"),
    (["frobnicate"], "invalid choice"),
    (["derive", DESIGN, "--entry", "9,9"], "expected i,j in 1..6"),
])
def test_usage_errors_exit_2_with_one_line(capsys, argv, match):
    """Usage errors exit 2 and print a single line on stderr, no traceback."""
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert pytest.importorskip("re").search(match, err), err


def test_bad_urdf_exit_3(capsys, tmp_path):
    """A bad URDF exits 3 with one line naming the file and the element."""
    bad = tmp_path / "bad.urdf"
    text = urdf_path("design_arm").read_text()
    bad.write_text(text.replace('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0 0 0"/>', 1))
    code, _, err = run(capsys, "validate", str(bad))
    assert code == 3
    assert len(err.strip().splitlines()) == 1
    assert "bad.urdf" in err and "joint 'joint1'" in err and "zero length" in err


@pytest.mark.parametrize("where", ["before", "after"])
def test_verbose_shows_traceback(capsys, tmp_path, where):
    """-v, before or after the command, adds the traceback to the error line."""
    argv = ["inspect", str(tmp_path / "missing.urdf")]
    argv = ["-v", *argv] if where == "before" else [*argv, "-v"]
    code, _, err = run(capsys, *argv)
    assert code == 3 and "Traceback" in err and "cannot be read" in err


def test_missing_dependency_exit_4(capsys, monkeypatch):
    """A missing optional dependency exits 4 with an install hint."""
    monkeypatch.setitem(sys.modules, "pinocchio", None)  # import pinocchio now fails
    monkeypatch.delitem(sys.modules, "armdyn.checks.reference", raising=False)  # ... again
    code, _, err = run(capsys, "validate", DESIGN, "--samples", "1")
    assert code == 4 and "pip install pin" in err


def test_derive_latex_entry(capsys, tmp_path):
    """derive prints chosen entries, as text or LaTeX, to stdout or a file."""
    code, out, _ = run(capsys, "derive", str(urdf_path("pendulum")), "--simplify")
    assert code == 0 and "M[1,1] = 0.51" in out and "g[1] = 9.81*sin(q1)" in out
    target = tmp_path / "g.tex"
    code, out, _ = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "g", "--entry", "2",
                       "--format", "latex", "--simplify", "-o", str(target))
    assert code == 0 and out == ""
    assert "g_{2} = - 1.22625 \\cos{\\left(q_{1} + q_{2} \\right)}" in target.read_text()


def test_installed_console_script():
    """The installed `armdyn` command runs and exits with validate's code."""
    executable = shutil.which("armdyn") or str(
        __import__("pathlib").Path(sys.executable).with_name("armdyn"))
    done = subprocess.run([executable, "validate", DESIGN, "--samples", "3"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1].startswith("PASS")
    module = subprocess.run([sys.executable, "-m", "armdyn", "--version"], capture_output=True,
                            text=True, timeout=60)
    assert module.returncode == 0 and module.stdout.startswith("armdyn ")


def test_json_to_stdout_is_pure_json(capsys):
    """--json - writes only the JSON on stdout (the table goes to stderr), for pipes."""
    code, out, err = run(capsys, "validate", str(urdf_path("pendulum")), "--samples", "2",
                         "--json", "-")
    assert code == 0
    assert json.loads(out)["passed"] is True
    assert "PASS" in err


def test_unwritable_report_path_is_a_usage_error(capsys, tmp_path):
    """A report path in a missing folder is one line and exit 2, never a traceback or 1."""
    target = tmp_path / "missing" / "r.json"
    code, _, err = run(capsys, "validate", str(urdf_path("pendulum")), "--samples", "1",
                       "--json", str(target))
    assert code == 2 and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("armdyn validate: --json")
    assert "cannot write" in err


def test_massless_joint_is_a_bad_urdf(capsys, tmp_path):
    """A chain whose last joint moves no mass exits 3 naming the link, instead of failing on
    a singular M halfway through the validation."""
    text = urdf_path("planar_2r").read_text()
    start = text.index("<inertial>", text.index('<link name="link2"'))
    end = text.index("</inertial>", start) + len("</inertial>")
    bad = tmp_path / "massless.urdf"
    bad.write_text(text[:start] + text[end:])
    code, _, err = run(capsys, "validate", str(bad), "--samples", "2")
    assert code == 3 and "link 'link2'" in err and "singular" in err
    assert len([line for line in err.splitlines() if line.strip()]) == 2  # warning + error


def test_sdf_robot_is_a_usage_error(capsys):
    """--robot of a robot example-robot-data ships only as SDF exits 2 and says so."""
    code, _, err = run(capsys, "validate", "--robot", "cassie")
    assert code == 2 and "SDF" in err
