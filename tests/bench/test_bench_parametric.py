"""``armdyn bench URDF --parameters``: the parametric model (p nominal) beside the plain one.

Figures only: every one is there, positive and finite; no speed is asserted.
"""

from __future__ import annotations

import argparse
import json
import math

import pytest

from armdyn.cli import bench as bench_cli
from armdyn.errors import InputError
from conftest import URDF_DIR


def _args(argv):
    parser = argparse.ArgumentParser()
    bench_cli.add_arguments(parser)
    return parser.parse_args(argv)


def _positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def test_bench_times_the_parametric_model_beside_the_plain_one(tmp_path, capsys):
    report = tmp_path / "bench.json"
    code = bench_cli.run(_args([str(URDF_DIR / "planar_2r.urdf"), "--quick", "--no-scaling",
                                "--calls", "50", "--parameters", "*.mass,gravity.z",
                                "--json", str(report)]))
    assert code == 0
    out = capsys.readouterr().out
    figures = json.loads(report.read_text())["robots"][0]["parametric"]
    assert figures["parameters"] == ["link1.mass", "link2.mass", "gravity.z"]
    assert figures["count"] == 3 and figures["p"] == "nominal" and _positive(figures["build_s"])
    for quantity in ("tau", "M"):
        call = figures["per_call"][quantity]
        assert _positive(call["plain"]["median_us"]) and _positive(call["parametric"]["median_us"])
        assert math.isclose(call["ratio"], call["parametric"]["median_us"]
                            / call["plain"]["median_us"])
        assert [row["N"] for row in figures["batched"][quantity]] == [10, 100]
        assert all(_positive(row["ratio"]) for row in figures["batched"][quantity])
    assert "**Parametric model** (p = nominal values)" in out
    assert sum(line.startswith("| planar_2r | 3 |") for line in out.splitlines()) == 2


def test_bench_refuses_bad_parameters_before_timing():
    with pytest.raises(InputError, match="matches no number"):
        bench_cli.measure(_args([str(URDF_DIR / "planar_2r.urdf"), "--quick", "--parameters",
                                 "link9.mass"]))
    with pytest.raises(InputError, match="--parameters and --joint-terms need a URDF"):
        bench_cli.measure(_args(["--quick", "--parameters", "*.mass"]))


def test_bench_times_the_model_with_joint_terms_beside_the_plain_one(tmp_path, capsys):
    """``--joint-terms viscous,coulomb``: τ and M of the model with friction beside the plain
    one's, in the JSON and in their own table."""
    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_text((URDF_DIR / "planar_2r.urdf").read_text().replace(
        'velocity="5.0"/>', 'velocity="5.0"/>\n    <dynamics damping="0.7" friction="1.3"/>', 1))
    report = tmp_path / "bench.json"
    assert bench_cli.run(_args([str(urdf), "--quick", "--no-scaling", "--calls", "50",
                                "--joint-terms", "viscous,coulomb", "--json", str(report)])) == 0
    out = capsys.readouterr().out
    figures = json.loads(report.read_text())["robots"][0]["joint_terms"]
    assert figures["kinds"] == ["viscous", "coulomb"] and _positive(figures["build_s"])
    for quantity in ("tau", "M"):
        call = figures["per_call"][quantity]
        assert _positive(call["plain"]["median_us"]) and _positive(call["joint_terms"]["median_us"])
        assert [row["N"] for row in figures["batched"][quantity]] == [10, 100]
    assert "**Joint terms** (armature, friction) against the plain model" in out
    assert sum(line.startswith("| planar_2r | viscous, coulomb |")
               for line in out.splitlines()) == 2
