"""Every example in examples/ runs and passes: models by ``armdyn compare``, tests by pytest,
scripts through the README's commands."""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
import subprocess
import sys

import pytest

from armdyn.cli import main
from conftest import REPO, URDF_DIR

EXAMPLES = REPO / "examples"
# example model -> (URDF, names of its models)
MODELS = {
    "design_arm_sympy.py": ("design_arm.urdf", ["MODEL"]),
    "planar_2r.py": ("planar_2r.urdf", ["christoffel", "alternative"]),
}
# example script -> the README section whose commands run it
SCRIPTS = {"identify_design_arm.py": "## Identify your arm"}


def test_every_example_is_run():
    """A new example file must be added here (models) or be a pytest file (test_*.py)."""
    files = {path.name for path in EXAMPLES.glob("*.py")}
    assert files - set(MODELS) - set(SCRIPTS) == {path.name for path in EXAMPLES.glob("test_*.py")}


@pytest.mark.parametrize("example, name", [(e, n) for e, (_, names) in MODELS.items()
                                           for n in names])
def test_example_model_passes_armdyn_compare(capsys, example, name):
    """``armdyn compare URDF --model examples/FILE.py:NAME`` exits 0."""
    code = main(["compare", str(URDF_DIR / MODELS[example][0]), "--model",
                 f"{EXAMPLES / example}:{name}", "--samples", "20"])
    out = capsys.readouterr().out
    assert code == 0, out
    if name == "alternative":
        assert "different valid factorisation" in out


@pytest.mark.parametrize("example", sorted(p.name for p in EXAMPLES.glob("test_*.py")))
def test_example_pytest_file_passes(example):
    """The pytest examples pass when run by pytest."""
    # -n 0: one process, as in a user's project (pyproject's addopts start xdist workers).
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-n", "0", str(EXAMPLES / example)], cwd=REPO, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr


def _readme_commands(section: str) -> list[list[str]]:
    text = (REPO / "README.md").read_text()
    start = text.index(section + "\n")
    body = text[start:text.index("\n## ", start + 1)]
    block = re.search(r"```sh\n(.+?)\n```", body, re.S).group(1).replace("\\\n", " ")
    return [shlex.split(line) for line in block.splitlines() if line.strip()]


def _run_script(path, argv) -> int:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main(argv)


@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_readme_commands_of_the_script_run(script, tmp_path, monkeypatch, capsys):
    """The README's commands, as written (the optimiser cut to 3 iterations), from a folder
    where urdf/ and examples/ are the repository's: the identification end to end."""
    for folder in ("urdf", "examples"):
        (tmp_path / folder).symlink_to(REPO / folder)
    monkeypatch.chdir(tmp_path)
    commands = _readme_commands(SCRIPTS[script])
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
