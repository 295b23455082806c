"""Every example in examples/ runs and passes: models by ``armdyn compare``, tests by pytest."""

from __future__ import annotations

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


def test_every_example_is_run():
    """A new example file must be added here (models) or be a pytest file (test_*.py)."""
    files = {path.name for path in EXAMPLES.glob("*.py")}
    assert files - set(MODELS) == {path.name for path in EXAMPLES.glob("test_*.py")}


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
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(EXAMPLES / example)], cwd=REPO, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
