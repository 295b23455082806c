"""Snapshots of a parametric model: ``armdyn snapshot/check --parameters NAMES|FILE``."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from armdyn.checks.regression import check_urdf
from armdyn.checks.snapshot import load_snapshot, make_snapshot
from armdyn.cli import main
from armdyn.errors import InputError
from conftest import REPO, arm_of, urdf_path

PARAMS = REPO / "tests" / "data" / "planar_2r.params.toml"


def test_snapshot_records_the_parameters_and_equals_the_plain_one(tmp_path, capsys):
    path = tmp_path / "arm.dyn.json"
    code = main(["snapshot", str(urdf_path("planar_2r")), "--samples", "3", "--parameters",
                 str(PARAMS), "-o", str(path)])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "nominal values of 7 parameters from planar_2r.params.toml" in out
    document = load_snapshot(path)
    record = document["inputs"]["parameters"]
    assert record["names"] == ["l1", "lc1", "lc2", "m1", "m2", "I1", "I2"]
    assert record["file_sha256"] == hashlib.sha256(PARAMS.read_bytes()).hexdigest()
    assert record["expressions"]["joint2.origin.x"] == "l1"
    plain = make_snapshot(arm_of("planar_2r"), samples=3)
    for quantity in ("M", "C", "g", "tau"):
        np.testing.assert_allclose(document["armdyn"][quantity], plain["armdyn"][quantity],
                                   rtol=1e-12, atol=1e-13)
    assert "parameters" not in plain["inputs"]


def test_check_uses_the_recorded_parameters_and_says_when_others_are_given(tmp_path, capsys):
    path = tmp_path / "arm.dyn.json"
    assert main(["snapshot", str(urdf_path("planar_2r")), "--samples", "2", "--parameters",
                 "*.mass", "-o", str(path)]) == 0
    result = check_urdf(urdf_path("planar_2r"), path)
    assert result.passed and result.parameter_change is None
    assert result.parameters["names"] == ["link1.mass", "link2.mass"]
    code = main(["check", str(urdf_path("planar_2r")), "--against", str(path), "--parameters",
                 str(PARAMS)])
    out, err = capsys.readouterr()
    assert code == 0, out + err
    lines = [line for line in out.splitlines() if "parameters differ" in line]
    assert len(lines) == 1
    assert "recorded 2 (link1.mass, link2.mass); now 7 (l1, lc1, lc2, m1, ...)" in lines[0]


def test_nominal_values_must_reproduce_the_urdf(tmp_path):
    wrong = tmp_path / "wrong.params.toml"
    wrong.write_text(PARAMS.read_text().replace("m2 = 0.5", "m2 = 0.6"))
    with pytest.raises(InputError, match=r"link2.mass is 0.6 at the nominal values, the URDF "
                                         r"has 0.5"):
        make_snapshot(arm_of("planar_2r"), samples=1, parameters=str(wrong))
    path = tmp_path / "arm.dyn.json"
    path.write_text(json.dumps(make_snapshot(arm_of("planar_2r"), samples=1,
                                             parameters=str(PARAMS))))
    result = check_urdf(urdf_path("planar_2r"), path, parameters=str(wrong))
    assert not result.passed  # armdyn's values at these nominal values are another arm's
    assert "link2.mass is 0.6 at the nominal values" in result.message()
    assert f"parameters='{wrong}')" in result.message()  # the rewrite keeps them


def test_recorded_names_the_urdf_lost_are_one_line_not_an_error(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(urdf_path("planar_2r").read_text())
    path = tmp_path / "arm.dyn.json"
    path.write_text(json.dumps(make_snapshot(arm_of("planar_2r"), samples=1,
                                             parameters="joint2.origin.x")))
    urdf.write_text(urdf.read_text().replace('"joint2"', '"elbow"'))
    result = check_urdf(urdf, path)
    assert result.parameters is None
    assert "the snapshot's parameters 1 (joint2.origin.x) are not all this URDF's" in (
        result.parameter_change)
    assert "checked without parameters" in result.message()
