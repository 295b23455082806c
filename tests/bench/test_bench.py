"""The benchmark harness: generated chains, output structure of a quick ``armdyn bench`` run.

No test here asserts a speed: only that every figure is there, positive and finite.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from armdyn import bench
from armdyn.cli import bench as bench_cli
from armdyn.errors import InputError, MissingDependencyError
from conftest import URDF_DIR


def _finite_positive(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def _args(argv):
    parser = argparse.ArgumentParser()
    bench_cli.add_arguments(parser)
    return parser.parse_args(argv)


# --------------------------------------------------------------------------- generated chains


def test_general_urdf_is_reproducible():
    """The same joint count and seed give the same URDF text; another seed another arm."""
    assert bench.general_urdf(4, seed=1) == bench.general_urdf(4, seed=1)
    assert bench.general_urdf(4, seed=1) != bench.general_urdf(4, seed=2)


def test_general_chain_is_general():
    """Axes are unit but not along a frame axis, origins are rotated, inertias are full."""
    chain = bench.general_chain(5, seed=0)
    assert chain.dof == 5
    for joint, body in zip(chain.joints, chain.bodies):
        np.testing.assert_allclose(np.linalg.norm(joint.axis), 1.0, rtol=1e-12)
        assert np.count_nonzero(np.abs(joint.axis) > 1e-3) == 3
        assert not np.allclose(joint.origin_rotation, np.eye(3))
        inertia = body.inertia.inertia
        assert np.all(np.abs(inertia[np.triu_indices(3, 1)]) > 0)
        moments = np.linalg.eigvalsh(inertia)
        assert moments[0] > 0 and moments[0] + moments[1] >= moments[2]


def test_general_arm_validates_against_pinocchio():
    """A generated 3-joint general arm's compiled model matches Pinocchio's."""
    from armdyn.checks.validate import validate

    report = validate(bench.general_arm(3, seed=0), samples=10)
    assert report.passed, report.table()


def test_general_urdf_needs_a_joint():
    """Zero joints is refused with the count in the message."""
    with pytest.raises(InputError, match="got 0"):
        bench.general_urdf(0)


# --------------------------------------------------------------------------- a quick run


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """``armdyn bench urdf/planar_2r.urdf --quick`` with every output, run once."""
    folder = tmp_path_factory.mktemp("bench")
    args = _args([str(URDF_DIR / "planar_2r.urdf"), "--quick", "--json",
                  str(folder / "bench.json"), "--markdown", str(folder / "bench.md"),
                  "--plots", str(folder / "plots")])
    code = bench_cli.run(args)
    return code, folder, json.loads((folder / "bench.json").read_text())


def test_quick_run_succeeds(quick_run):
    """The command returns 0 and writes the JSON and the markdown."""
    code, folder, _ = quick_run
    assert code == 0
    assert (folder / "bench.md").exists()


def test_quick_run_json_records_machine_and_versions(quick_run):
    """The JSON carries its schema, the CPU, the core count and the package versions."""
    _, _, document = quick_run
    assert document["schema"] == bench.JSON_SCHEMA
    assert document["mode"] == "quick"
    assert document["machine"]["cpu"] and document["machine"]["cores"] >= 1
    for package in ("armdyn", "pinocchio", "numpy", "sympy", "symengine", "python"):
        assert document["versions"][package]


def test_quick_run_per_call_figures(quick_run):
    """Every quantity has armdyn and Pinocchio per-call times and a positive, finite ratio."""
    _, _, document = quick_run
    (robot,) = document["robots"]
    assert robot["name"] == "planar_2r" and robot["dof"] == 2
    for quantity in bench.TIMED:
        entry = robot["per_call"][quantity]
        assert entry["pinocchio_function"] == bench.PINOCCHIO_FUNCTIONS[quantity]
        for library in ("armdyn", "pinocchio"):
            timing = entry[library]
            assert _finite_positive(timing["median_us"])
            assert timing["min_us"] <= timing["p25_us"] <= timing["median_us"]
            assert timing["median_us"] <= timing["p75_us"] <= timing["max_us"]
            assert timing["samples"] >= bench.MIN_SAMPLES
        assert _finite_positive(entry["ratio"])


def test_quick_run_batched_figures(quick_run):
    """Every quantity has a time per state at each N, for armdyn and the Pinocchio loop."""
    _, _, document = quick_run
    robot = document["robots"][0]
    sizes = list(bench.Config.quick_mode().batch_sizes)
    for quantity in bench.TIMED:
        entries = robot["batched"][quantity]
        assert [entry["N"] for entry in entries] == sizes
        for entry in entries:
            assert _finite_positive(entry["armdyn"]["median_us"])
            assert _finite_positive(entry["pinocchio_loop"]["median_us"])
            assert _finite_positive(entry["ratio"])


def test_quick_run_build_figures(quick_run):
    """Build, cached load and memory figures are there; the cached load used the cache."""
    _, _, document = quick_run
    robot = document["robots"][0]
    build = robot["build"]
    for key in ("load_urdf_s", "derive_s", "compile_s", "total_s", "import_armdyn_s"):
        assert _finite_positive(build[key]), key
    assert build["total_s"] >= build["derive_s"] + build["compile_s"]
    for key in ("python_peak_mb", "compiler_peak_mb", "peak_bound_mb"):
        assert _finite_positive(build["memory"][key]), key
    assert _finite_positive(robot["cached_load"]["total_s"])
    assert _finite_positive(robot["pinocchio_model_s"])


def test_bench_output_has_no_targets(quick_run):
    """``armdyn bench`` reports figures and ratios only: no goal, no met/missed column."""
    _, folder, document = quick_run
    assert "targets" not in document
    assert all("targets" not in robot and "build_target_s" not in robot
               for robot in document["robots"])
    table = (folder / "bench.md").read_text()
    assert "Targets" not in table and "target" not in table.lower()
    assert "missed" not in table and "| met |" not in table


def test_quick_run_scaling(quick_run):
    """The scaling figures cover the quick mode's generated chains."""
    _, _, document = quick_run
    assert [model["dof"] for model in document["scaling"]] == list(
        bench.Config.quick_mode().scaling_joints)
    for model in document["scaling"]:
        assert model["source"].startswith("armdyn.bench.general_urdf(")
        assert _finite_positive(model["per_call"]["tau"]["ratio"])


def test_quick_run_markdown(quick_run, capsys):
    """The table names the robot and each Pinocchio function."""
    _, folder, document = quick_run
    table = (folder / "bench.md").read_text()
    assert table == bench.markdown(document)
    assert "planar_2r" in table
    for function in bench.PINOCCHIO_FUNCTIONS.values():
        assert f"`{function}`" in table


def test_quick_run_plots(quick_run):
    """Both plots are written as PNG files when matplotlib is installed."""
    pytest.importorskip("matplotlib")
    _, folder, _ = quick_run
    for name in bench.PLOT_FILES:
        assert (folder / "plots" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_plot_without_matplotlib_says_how_to_install(quick_run, monkeypatch, tmp_path):
    """Without matplotlib, plotting fails with an install hint (run() then skips plots)."""
    import sys

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(MissingDependencyError, match="pip install"):
        bench.plot(quick_run[2], tmp_path)


# --------------------------------------------------------------------------- pieces


def test_command_line_refuses_a_urdf_and_a_robot():
    """A URDF and --robot together are a usage error."""
    with pytest.raises(InputError, match="not both"):
        bench_cli.run(_args([str(URDF_DIR / "pendulum.urdf"), "--robot", "ur5", "--quick"]))


def test_compare_per_call_reports_a_spread():
    """Per-call timing of trivial functions gives ordered statistics for each candidate."""
    timed = bench.compare_per_call({"a": (abs, [(-1.0,)]), "b": (max, [(1, 2)])},
                                   calls=200, warmup=10)
    for timing in timed.values():
        assert timing.min <= timing.p25 <= timing.median <= timing.p75 <= timing.max
        assert timing.samples >= bench.MIN_SAMPLES and timing.per_sample >= 1


def test_default_models_include_the_design_arm_in_a_checkout(tmp_path):
    """Run from the repository, the default set starts with urdf/design_arm.urdf (no warning)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        specs = bench.default_models(tmp_path)
    assert specs[0].name == "design_arm"
    assert specs[0].path.resolve() == (URDF_DIR / "design_arm.urdf").resolve()
