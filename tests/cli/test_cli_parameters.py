"""--parameters on the command line, and derive's straight-line and expanded forms."""

from __future__ import annotations

import json
import math
import re

import pytest

from armdyn.cli import main
from conftest import REPO, dynamics_of, urdf_path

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
    namespace = {}
    exec(out, namespace)  # runs as printed: imports, one function
    assert "# parameter identifiers: link2_mass = link2.mass, gravity_z = gravity.z" in out
    g = namespace["entries"](0.3, 0.2, link2_mass=0.5, gravity_z=-9.81)
    assert abs(g["g[2]"] - (-1.22625 * math.cos(0.5))) < 1e-12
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


DESIGN_PARAMS = str(REPO / "urdf" / "design_arm.params.toml")
Q6 = (0.3, -0.4, 0.5, 0.2, -0.6, 0.9)


def test_derive_python_with_clashing_symbols_matches_the_model(capsys):
    """Parameter symbols c1..c6 (cuboid edges) are not the program's cos q_i: values agree."""
    import numpy as np

    code, out, err = run(capsys, "derive", str(urdf_path("design_arm")), "--parameters",
                         DESIGN_PARAMS, "-q", "M", "--format", "python")
    assert code == 0, err
    namespace = {}
    exec(out, namespace)
    M = namespace["entries"](*Q6)
    expected = dynamics_of("design_arm").M(np.array(Q6))
    for i in range(6):
        for j in range(6):
            assert abs(M[f"M[{i + 1},{j + 1}]"] - expected[i, j]) < 1e-12
    code, out, err = run(capsys, "derive", str(urdf_path("design_arm")), "--parameters",
                         DESIGN_PARAMS, "-q", "M", "--entry", "1,1")
    assert code == 0, err
    lines = out.splitlines()
    assert "c2 = cos(q2)" not in lines and "cc2 = cos(q2)" in lines


def test_derive_symbol_named_like_an_intermediate(capsys, tmp_path):
    """A parameter symbol t65 does not meet the intermediate t65 (t65 = 9.81*t52*t65 before)."""
    params = tmp_path / "t.toml"
    params.write_text('[symbols]\nt65 = 0.5\n[parameters]\n"link2.mass" = "t65"\n')
    code, out, err = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "g",
                         "--parameters", str(params))
    assert code == 0, err
    for line in out.splitlines():
        if line.startswith("t") and " = " in line:
            left, right = line.split(" = ")
            assert left not in right.replace("*", " ").split(), line
    namespace = {}
    code, out, err = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "g",
                         "--parameters", str(params), "--format", "python")
    exec(out, namespace)
    g = namespace["entries"](0.3, 0.2, t65=0.5)
    assert abs(g["g[2]"] - (-1.22625 * math.cos(0.5))) < 1e-12


def test_derive_latex_names_both_sides_alike(capsys):
    code, out, err = run(capsys, "derive", str(urdf_path("planar_2r")), "-q", "g",
                         "--format", "latex", "--parameters", "link2.mass,gravity.z")
    assert code == 0, err
    lines = out.splitlines()
    assert all(line.startswith("%") for line in lines[:2])
    assert "c_{1} = \\cos{\\left(q_{1} \\right)}" in lines
    assert "link2.mass" not in out.replace("\\mathrm{link2.mass}", "").split("\n", 2)[2]
    assert any(line.startswith("g_{2} = ") for line in lines)
    assert not any(re.match(r"([cst]\d|g\[)", line) for line in lines)


@pytest.mark.slow  # trigsimp: ~8 s of CPU (.ci/run: pytest -m slow)
def test_simplify_snaps_round_off_after_trigsimp(capsys):
    """g_4 of the design arm does not depend on q1 (a 2.8e-17 coefficient was left). The
    budget is generous: trigsimp takes ~5 s of CPU here, so a loaded machine ran past the 10 s
    default and printed the entry unsimplified, which this test is not about."""
    code, out, err = run(capsys, "derive", str(urdf_path("design_arm")), "--simplify",
                         "--budget", "300", "-q", "g", "--entry", "4")
    assert code == 0, err
    entry = out.splitlines()[-1]
    assert entry.startswith("g[4] = ") and "q1" not in entry and "e-17" not in entry


def test_derive_budget_must_be_positive(capsys):
    for budget in ("-1", "0", "nan", "inf"):
        code, out, err = run(capsys, "derive", str(urdf_path("pendulum")), "--simplify",
                             "--budget", budget)
        assert code == 2 and "--budget" in err and "\n" not in err.strip(), (budget, err)
