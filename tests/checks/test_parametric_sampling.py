"""Parameter sets a validation samples are physical: one inertia number (or a file's symbol)
scaled alone is drawn again, and a parameterisation that cannot be physical says so."""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from armdyn.checks.parametric import parameter_references
from armdyn.cli import main
from armdyn.errors import InputError
from conftest import REPO, arm_of, urdf_path

PLANAR = str(urdf_path("planar_2r"))
PLANAR_PARAMS = str(REPO / "tests" / "data" / "planar_2r.params.toml")


@pytest.mark.parametrize("parameters", [PLANAR_PARAMS, "link1.inertia.iyy",
                                        "link1.inertia.izz,link2.inertia.iyy"])
def test_readme_parameter_validation_passes(capsys, parameters):
    code = main(["validate", PLANAR, "--parameters", parameters, "--samples", "10"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "PASS" in out


@pytest.mark.parametrize("parameters", [PLANAR_PARAMS, "link1.inertia.iyy"])
def test_sampled_sets_are_physical_and_not_nominal(parameters):
    arm = arm_of("planar_2r")
    chosen = arm.parameter_map(parameters)
    for seed in range(5):
        _, values = parameter_references(arm, parameters, sets=6, seed=seed)
        for row in values:
            assert arm.parameter_space.non_physical(chosen.urdf_values(row)) is None
        assert not np.allclose(values[1:], values[0])


def _rod(tmp_path):
    """planar_2r with link 1 a thin rod (ixx = 0): iyy = izz exactly, so iyy cannot move alone."""
    text = urdf_path("planar_2r").read_text().replace('ixx="0.00390625"', 'ixx="0.0"')
    path = tmp_path / "rod.urdf"
    path.write_text(text)
    return path


def test_a_parameterisation_that_cannot_be_physical_names_the_parameters(tmp_path):
    arm = armdyn.load_urdf(_rod(tmp_path))
    with pytest.raises(InputError) as caught:
        parameter_references(arm, "link1.inertia.iyy")
    message = str(caught.value)
    assert "(parameters link1.inertia.iyy): no random values within" in message
    assert "keep every body physical" in message and "\n" not in message


def test_parameter_file_with_non_physical_nominal_values_blames_the_file(tmp_path, capsys):
    bad = tmp_path / "bad.params.toml"
    bad.write_text(open(PLANAR_PARAMS).read().replace("I1 = 0.125", "I1 = 0.5"))
    code = main(["validate", PLANAR, "--parameters", str(bad), "--samples", "1"])
    err = capsys.readouterr().err
    assert code == 2
    warning, error = err.strip().splitlines()  # the error is one line, after the warning
    assert warning.startswith(f"armdyn: warning: {bad}: [parameters] link1.inertia.iyy is 0.5 "
                              "at the file's [symbols], the URDF has 0.125")
    assert f"{bad} (parameters " in error and "the nominal values make a body non-physical" in error
