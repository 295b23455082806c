"""--parameters on the command line, and derive's straight-line and expanded forms."""

from __future__ import annotations

import json
import math

from armdyn.cli import main
from conftest import REPO, urdf_path

PLANAR_PARAMS = str(REPO / "tests" / "data" / "planar_2r.params.toml")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_derive_default_is_straight_line_code(capsys):
    """Named intermediates (t…), inputs c_i, s_i, then the entries in terms of them."""
    code, out, err = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "M")
    assert code == 0, err
    lines = out.splitlines()
    assert "c2 = cos(q2)" in lines
    assert any(line.startswith("t") and " = " in line for line in lines)
    entry = next(line for line in lines if line.startswith("M[1,1] = "))
    assert "cos" not in entry  # written in the intermediates


def test_derive_with_parameters_names_them(capsys):
    code, out, err = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "M", "--entry",
                         "2,2", "--simplify", "--parameters", PLANAR_PARAMS)
    assert code == 0, err
    assert "# parameters (nominal): l1 = 1, lc1 = 0.5" in out
    assert out.splitlines()[-1] == "M[2,2] = I2 + lc2**2*m2"


def test_derive_python_form_and_budget(capsys):
    code, out, err = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "g",
                         "--format", "python", "--parameters", "link2.mass,gravity.z")
    assert code == 0, err
    namespace = {"q1": 0.3, "q2": 0.2, "link2_mass": 0.5, "gravity_z": -9.81, "math": math}
    exec("\n".join(line for line in out.splitlines() if not line.startswith("#")), namespace)
    assert abs(namespace["g_2"] - (-1.22625 * math.cos(0.5))) < 1e-12
    code, out, err = run(capsys, "derive", str(urdf_path("design_arm")), "-q", "M", "--entry",
                         "1,1", "--simplify", "--budget", "1e-6")
    assert code == 0, err
    assert "# M[1,1]: trigsimp did not finish within 1e-06 s; unsimplified" in out


def test_validate_and_export_take_parameters(capsys, tmp_path):
    report = tmp_path / "r.json"
    code, out, err = run(capsys, "validate", str(urdf_path("design_arm")), "--samples", "4",
                         "--parameters", str(REPO / "urdf" / "design_arm.params.toml"),
                         "--json", str(report))
    assert code == 0, out + err
    assert "parameters sampled" in out
    assert "m6" in json.loads(report.read_text())["inputs"]["parameters"]
    code, out, err = run(capsys, "export", str(urdf_path("design_arm")), "-o", str(tmp_path),
                         "--parameters", "*.mass")
    assert code == 0, err
    assert "functions take p[6]" in out
    assert "const double p[6], double tau[6]" in (tmp_path / "design_arm.h").read_text()
    code, out, err = run(capsys, "validate", str(urdf_path("design_arm")), "--parameters",
                         "link9.mass")
    assert code == 2 and "matches no number" in err and "\n" not in err.strip()
