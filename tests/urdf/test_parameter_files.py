"""TOML parameter files: URDF numbers as expressions in the file's symbols; bad files are one
line naming the file and the key."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.errors import InputError
from conftest import URDF_DIR, arm_of

DESIGN_PARAMS = URDF_DIR / "design_arm.params.toml"


def _file(tmp_path, parameters: str, symbols: str = "m2 = 4.0\nl2 = 0.375\n"):
    path = tmp_path / "p.toml"
    path.write_text(f"[symbols]\n{symbols}\n[parameters]\n{parameters}\n")
    return path


def test_design_arm_file_is_the_urdf_at_its_nominal_values():
    """The generated file's expressions give back every number of design_arm.urdf."""
    arm = arm_of("design_arm")
    chosen = arm.parameter_map(str(DESIGN_PARAMS))
    assert {"m1", "lc3", "l2", "a6", "b6", "c6"} <= set(chosen.inputs)
    values = chosen.urdf_values(chosen.nominal)
    space = arm.parameter_space
    assert len(values) == 6 * 5 + 5
    for name, value in values.items():
        assert value == pytest.approx(space.nominal[name], rel=1e-15, abs=1e-18), name


def test_design_arm_model_in_the_document_symbols():
    arm = arm_of("design_arm")
    dyn = arm.dynamics(parameters=DESIGN_PARAMS)
    plain = arm.dynamics()
    q = np.linspace(-1.0, 1.0, 6)
    assert np.allclose(dyn.g(q), plain.g(q), rtol=1e-13, atol=1e-13)
    heavier = dyn.values(m6=1.25)  # a payload on the flange
    assert not np.allclose(dyn.g(q, heavier), plain.g(q))


@pytest.mark.parametrize("parameters, symbols, expected", [
    ('"link2.mass" = "m2 +"', None, r'p.toml: parameters."link2.mass" = .*syntax error'),
    ('"link2.mass" = "m3"', None, r"unknown symbol 'm3'; the file's \[symbols\] are m2, l2"),
    ('"link2.mass" = "__import__(1)"', None, "only sqrt, sin, cos, tan"),
    ('"link2.mass" = "m2.real"', None, "'Attribute' is not allowed"),
    ('"link2.mas" = "m2"', None, "closest: link2.mass"),
    ('"link2.mass" = "m2"', 'm2 = "heavy"', "symbols.m2 = 'heavy'"),
    ('"link2.mass" = true', None, "give an expression"),
])
def test_bad_files_are_one_line_naming_file_and_key(tmp_path, parameters, symbols, expected):
    arm = arm_of("design_arm")
    path = _file(tmp_path, parameters, *(() if symbols is None else (symbols,)))
    with pytest.raises(InputError, match=expected) as caught:
        arm.parameter_map(str(path))
    assert "\n" not in str(caught.value) and "p.toml" in str(caught.value)


def test_unreadable_file(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[symbols\n")
    with pytest.raises(InputError, match="broken.toml: cannot read the parameter file"):
        arm_of("design_arm").parameter_map(str(path))


def test_unknown_key_names_one_file(tmp_path):
    """The parameter file, not also the URDF, opens the line."""
    path = _file(tmp_path, '"link2.mas" = "m2"')
    with pytest.raises(InputError) as caught:
        arm_of("design_arm").parameter_map(str(path))
    message = str(caught.value)
    assert message.startswith(f"{path}: [parameters]") and ".urdf" not in message


def test_unknown_tables_are_refused(tmp_path):
    path = _file(tmp_path, '"link2.mass" = "m2"\n\n[other]\nx = 1')
    with pytest.raises(InputError, match=r"p.toml: unknown table or key 'other'") as caught:
        arm_of("design_arm").parameter_map(str(path))
    assert "\n" not in str(caught.value)


def test_unused_symbols_warn(tmp_path):
    from armdyn.errors import ArmdynWarning

    path = _file(tmp_path, '"link2.mass" = "m2"')  # l2 unused
    with pytest.warns(ArmdynWarning, match=r"p.toml: \[symbols\] l2 not used"):
        arm_of("design_arm").parameter_map(str(path))


def test_values_refuses_non_finite():
    dyn = arm_of("design_arm").dynamics(parameters=["link2.mass"])
    for bad in (float("nan"), float("inf"), "heavy"):
        with pytest.raises(InputError, match=r"values: link2.mass = .* is not a finite number"):
            dyn.values(**{"link2.mass": bad})
    assert dyn.values(**{"link2.mass": 2})[0] == 2.0


@pytest.mark.parametrize("parameters", [5, 5.0, [5], {"link2.mass": 1}, 0, False, {}])
def test_parameters_of_a_wrong_type(parameters):
    with pytest.raises(InputError, match=r"parameters=.*: give names or glob patterns") as caught:
        arm_of("design_arm").dynamics(parameters=parameters)
    assert "\n" not in str(caught.value)


@pytest.mark.parametrize("path", [None, 5])
def test_load_urdf_of_a_wrong_type(path):
    import armdyn

    with pytest.raises(InputError, match=r"load_urdf: got .*; give the path"):
        armdyn.load_urdf(path)
    with pytest.raises(InputError, match=r"load_urdf_string: got"):
        armdyn.load_urdf_string(path)


PLANAR_PARAMS = URDF_DIR.parent / "tests" / "data" / "planar_2r.params.toml"


def test_nominal_values_that_are_not_the_urdfs_warn_when_the_model_loads(tmp_path, capsys):
    """A parameter file whose [symbols] do not reproduce the URDF gives a "nominal" model
    that is another arm's: a ParameterWarning naming the file, the URDF parameter and both
    values when it is read (the API and every command), none when they do reproduce it."""
    import warnings

    from armdyn.cli import main
    from armdyn.errors import ParameterWarning

    arm = arm_of("planar_2r")
    with warnings.catch_warnings():
        warnings.simplefilter("error", ParameterWarning)
        arm.parameter_map(str(PLANAR_PARAMS))  # reproduces the URDF: no warning
    wrong = tmp_path / "wrong.params.toml"
    wrong.write_text(PLANAR_PARAMS.read_text().replace("m2 = 0.5", "m2 = 0.6"))
    expected = (rf"{wrong}: \[parameters\] link2.mass is 0.6 at the file's \[symbols\], the "
                r"URDF has 0.5: the model without p \(the nominal one\) is not the URDF's")
    with pytest.warns(ParameterWarning, match=expected):
        dyn = arm.dynamics(parameters=wrong)
    q = np.array([0.3, -0.7])
    assert abs(dyn.g(q) - arm.dynamics().g(q)).max() > 1e-3  # what the warning is about
    assert main(["validate", str(URDF_DIR / "planar_2r.urdf"), "--parameters", str(wrong),
                 "--samples", "1"]) == 0
    err = capsys.readouterr().err
    assert "armdyn: warning: " in err and "link2.mass is 0.6 at the file's [symbols]" in err
