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
