"""Every example in examples/ runs and passes: models by ``armdyn compare``, tests by pytest,
scripts through the commands of their docs page."""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
import subprocess
import sys

import numpy as np
import pytest

import armdyn
from armdyn.cli import main
from armdyn.identification import measurements, read_csv
from conftest import REPO, URDF_DIR, urdf_path

EXAMPLES = REPO / "examples"
# example model -> (URDF, names of its models)
MODELS = {
    "design_arm_sympy.py": ("design_arm.urdf", ["MODEL"]),
    "planar_2r.py": ("planar_2r.urdf", ["christoffel", "alternative"]),
}
# example script -> the docs page whose first shell block runs it
SCRIPTS = {"identify_design_arm.py": REPO / "docs" / "guides" / "identify.md"}
# example script -> the package it needs (the test skips without it), run by
# test_export_examples_solve
EXPORT_SCRIPTS = {"casadi_opti_design_arm.py": "casadi", "jax_payload_fit.py": "jax"}
# example script -> the test below that runs it
RUN_HERE = {"task_space_pd.py": "test_task_space_pd_tracks_the_circle"}


def test_every_example_is_run():
    """A new example file must be added here (models) or be a pytest file (test_*.py)."""
    files = {path.name for path in EXAMPLES.glob("*.py")}
    assert files - set(MODELS) - set(SCRIPTS) - set(EXPORT_SCRIPTS) - set(RUN_HERE) == {
        path.name for path in EXAMPLES.glob("test_*.py")}


# The SymPy model of the design arm takes ~14 s of CPU to compare: a slow test (.ci/run runs
# them as their own step, pytest -m slow).
@pytest.mark.parametrize("example, name", [
    pytest.param(e, n, marks=pytest.mark.slow if e == "design_arm_sympy.py" else ())
    for e, (_, names) in MODELS.items() for n in names])
def test_example_model_passes_armdyn_compare(capsys, example, name):
    """``armdyn compare URDF --model examples/FILE.py:NAME`` exits 0."""
    code = main(["compare", str(URDF_DIR / MODELS[example][0]), "--model",
                 f"{EXAMPLES / example}:{name}", "--samples", "20"])
    out = capsys.readouterr().out
    assert code == 0, out
    if name == "alternative":
        assert "different valid factorisation" in out


# The JAX fit runs its optimiser op by op: ~10 s of CPU, a slow test (.ci/run: pytest -m slow).
@pytest.mark.parametrize("script", [
    pytest.param(s, marks=pytest.mark.slow if s == "jax_payload_fit.py" else ())
    for s in sorted(EXPORT_SCRIPTS)])
def test_export_examples_solve(script, tmp_path, capsys):
    """The Opti example solves (IPOPT from the casadi wheel) with the exported τ equal to
    dyn.tau and writes its plot; the JAX fit finds the simulated mass within 1 %."""
    pytest.importorskip(EXPORT_SCRIPTS[script], reason=f"{script} needs it")
    if script.startswith("casadi"):
        import casadi

        if not casadi.has_nlpsol("ipopt"):
            pytest.skip("this casadi has no IPOPT")
    plot = tmp_path / "torques.png"
    argv = ["--plot", str(plot)] if script.startswith("casadi") else ["--mass", "0.9"]
    assert _run_script(EXAMPLES / script, argv) == 0, capsys.readouterr()
    out = capsys.readouterr().out
    if script.startswith("casadi"):
        assert "against dyn.tau" in out and plot.stat().st_size > 0
    else:
        fitted = float(re.search(r"fitted (\S+) kg", out).group(1))
        assert "simulated 0.9 kg" in out and abs(fitted - 0.9) <= 0.009


@pytest.mark.parametrize("example", sorted(p.name for p in EXAMPLES.glob("test_*.py")))
def test_example_pytest_file_passes(example):
    """The pytest examples pass when run by pytest."""
    # -n 0: one process, as in a user's project (pyproject's addopts start xdist workers).
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-n", "0", str(EXAMPLES / example)], cwd=REPO, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr


def _page_commands(page) -> list[list[str]]:
    block = re.search(r"```sh\n(.+?)\n```", page.read_text(), re.S).group(1).replace("\\\n", " ")
    return [shlex.split(line) for line in block.splitlines() if line.strip()]


def _run_script(path, argv) -> int:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main(argv)


@pytest.mark.slow  # the identification end to end: ~14 s of CPU (.ci/run: pytest -m slow)
@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_readme_commands_of_the_script_run(script, tmp_path, monkeypatch, capsys):
    """The page's commands, as written (the optimiser cut to 3 iterations), from a folder
    where urdf/ and examples/ are the repository's: the identification end to end."""
    for folder in ("urdf", "examples"):
        (tmp_path / folder).symlink_to(REPO / folder)
    monkeypatch.chdir(tmp_path)
    commands = _page_commands(SCRIPTS[script])
    assert any(words[:2] == ["python", f"examples/{script}"] for words in commands)
    for words in commands:
        if words[0] == "armdyn":
            extra = ["--iterations", "3"] if words[1] == "excite" else []
            code = main(words[1:] + extra)
        else:
            assert words[0] == "python"
            code = _run_script(tmp_path / words[1], words[2:])
        assert code == 0, (words, capsys.readouterr())
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["non_physical_bodies"] == [] and report["solver"]["status"] == "optimal"
    assert (tmp_path / "identified.urdf").exists() and (tmp_path / "plots" / "torques.png").exists()


def test_identify_script_simulates_an_arm_with_a_gripper(tmp_path, capsys):
    """Panda (example-robot-data) with ``--tip panda_hand``: without ``--tip`` the whole robot
    (fingers too) is modelled, so a trajectory of the 7 arm joints is refused in one line
    naming the fingers' columns, exit 2; with it, the 7 arm joints' t, q, τ are written, τ the
    true arm's (no noise asked)."""
    pytest.importorskip("example_robot_data")
    script = EXAMPLES / "identify_design_arm.py"
    panda = str(urdf_path("panda"))
    arm = armdyn.load_urdf(panda, tip="panda_hand")
    t = np.arange(200) / 100.0
    phase = np.outer(t, np.linspace(0.5, 1.1, arm.dof))
    q = 0.5 * np.sin(phase) + np.array([0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0])
    trajectory = tmp_path / "trajectory.csv"
    measurements(t, q, None, 0.5 * np.cos(phase) * np.linspace(0.5, 1.1, arm.dof),
                 -0.5 * np.sin(phase) * np.linspace(0.5, 1.1, arm.dof) ** 2,
                 arm.joint_names, "<test>").to_csv(trajectory)
    measured = tmp_path / "measured.csv"
    argv = [str(trajectory), "-o", str(measured), "--urdf", panda, "--tau-noise", "0"]
    assert _run_script(script, argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("identify_design_arm.py: error: ") and len(err.splitlines()) == 1
    assert "q.panda_finger_joint1, q.panda_finger_joint2 missing" in err, err  # the library's
    assert _run_script(script, [*argv, "--tip", "panda_hand"]) == 0, capsys.readouterr()
    data = read_csv(measured, arm.joint_names)
    assert data.samples == 200 and data.joint_names == tuple(arm.joint_names)
    module = importlib.util.module_from_spec(importlib.util.spec_from_file_location("s", script))
    module.__spec__.loader.exec_module(module)
    truth = module.Truth(arm, 0)
    source = read_csv(trajectory, arm.joint_names)
    np.testing.assert_allclose(data.tau, truth.tau(source.q, source.dq, source.ddq), rtol=0,
                               atol=1e-9)


def test_identify_script_takes_xacro_arguments(tmp_path, capsys):
    """``--xacro-arg payload:=2`` reaches the .xacro whose mass needs it."""
    xacro = str(REPO / "tests" / "data" / "needs_payload.urdf.xacro")
    arm = armdyn.load_urdf(xacro, xacro_args={"payload": "2"})
    t = np.arange(50) / 50.0
    trajectory = tmp_path / "trajectory.csv"
    measurements(t, np.sin(t)[:, None], None, np.cos(t)[:, None], -np.sin(t)[:, None],
                 arm.joint_names, "<test>").to_csv(trajectory)
    argv = [str(trajectory), "-o", str(tmp_path / "m.csv"), "--urdf", xacro]
    assert _run_script(EXAMPLES / "identify_design_arm.py", argv) == 3
    assert "payload" in capsys.readouterr().err
    assert _run_script(EXAMPLES / "identify_design_arm.py",
                       [*argv, "--xacro-arg", "payload:=2"]) == 0
    assert read_csv(tmp_path / "m.csv", arm.joint_names).samples == 50


def test_task_space_pd_tracks_the_circle(tmp_path, capsys):
    """The task-space PD example: with the 2 kg payload in its gravity compensation the tool
    follows the circle within 1 cm after 1 s, without it sags by over 2 cm; the plot is
    written."""
    pytest.importorskip("matplotlib")
    path = EXAMPLES / "task_space_pd.py"
    plot = tmp_path / "tracking.png"
    assert _run_script(path, ["--duration", "2", "--plot", str(plot)]) == 0
    out = capsys.readouterr().out
    rms = [float(x) for x in re.findall(r"RMS ([\d.]+) mm", out)]
    assert len(rms) == 2 and rms[0] < 10 < 20 < rms[1], out
    assert plot.stat().st_size > 10000
