"""The goals benchmarks/run.py checks: met, missed, or not measured when a run did not measure them.

No test here asserts a speed: the figures are made up, or only their labels are checked.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from armdyn import bench
from armdyn.bench.targets import MET, MISSED, NOT_MEASURED, TARGETS, check_targets
from conftest import URDF_DIR

RUN_PY = Path(__file__).resolve().parents[2] / "benchmarks" / "run.py"


def _timing(us: float) -> dict:
    return bench.Timing.of([us * 1e-6], 1).to_json()


def _model(name: str, armdyn_us: float, pinocchio_us: float, build_s: float,
           sizes=(1000, 10000, 100000), batched_us: float | None = None) -> dict:
    """A benchmarked model's figures in the document's JSON form, every time as given."""
    per_call = {q: {"pinocchio_function": f, "armdyn": _timing(armdyn_us),
                    "pinocchio": _timing(pinocchio_us), "ratio": armdyn_us / pinocchio_us}
                for q, f in bench.PINOCCHIO_FUNCTIONS.items()}
    each = armdyn_us / 100 if batched_us is None else batched_us
    batched = {q: [{"N": size, "armdyn": _timing(each)} for size in sizes]
               for q in ("tau", "M", "tau_derivatives", "ddq_derivatives")}
    threads = {q: [{"N": size, "ratio": armdyn_us / pinocchio_us} for size in sizes]
               for q in ("tau", "M")}
    return {"name": name, "per_call": per_call, "batched": batched,
            "threads_under_load": {"quiet": threads, "under_load": threads},
            "derivatives": {"build_s": build_s},
            "build": {"total_s": build_s, "c_compiler_s": build_s / 2,
                      "memory": {"peak_bound_mb": 300.0}},
            "cached_load": {"total_s": 0.1}}


def _rows(*models) -> dict:
    """``{(goal, robot): row}`` of :func:`check_targets` on a document of ``models``."""
    return {(row["goal"], row["robot"]): row for row in check_targets({"robots": list(models)})}


def _goal(start: str) -> str:
    (goal,) = [target.goal for target in TARGETS if target.goal.startswith(start)]
    return goal


def test_targets_met_when_armdyn_is_fast():
    """Figures inside every goal of a measured model are all reported as met."""
    rows = _rows(_model("ur5", armdyn_us=0.5, pinocchio_us=2.0, build_s=1.0))
    ur5 = [row for (_, robot), row in rows.items() if robot == "ur5"]
    assert ur5 and all(row["status"] == MET and row["met"] for row in ur5), ur5


def test_targets_missed_with_the_ratio():
    """A slow single call and a slow build are reported missed, with the measured ratio."""
    rows = _rows(_model("ur5", armdyn_us=3.0, pinocchio_us=2.0, build_s=3.0))
    tau = rows[("single-call tau <= Pinocchio rnea", "ur5")]
    assert tau["status"] == MISSED and tau["measured"] == pytest.approx(1.5)
    build = rows[(_goal("URDF -> compiled, empty cache <= 2 s"), "ur5")]
    assert build["status"] == MISSED and build["ratio_to_target"] == pytest.approx(1.5)
    batched = rows[(_goal("batched tau per state, N = 100000"), "ur5")]
    assert batched["status"] == MET and batched["measured"] == pytest.approx(0.015)


def test_batched_goal_at_an_unmeasured_n_is_not_measured():
    """A quick run (N = 10, 100) never reports the N = 10⁴ and 10⁵ goals missed, however slow."""
    sizes = bench.Config.quick_mode().batch_sizes
    rows = _rows(_model("ur5", armdyn_us=1.0, pinocchio_us=2.0, build_s=1.0, sizes=sizes,
                        batched_us=50.0))
    for start in ("batched tau per state, N = 100000", "batched tau per state, N = 10000,"):
        row = rows[(_goal(start), "ur5")]
        assert row["status"] == NOT_MEASURED and row["met"] is None, row
        assert row["measured"] is None and row["ratio_to_target"] is None
    assert rows[("single-call tau <= Pinocchio rnea", "ur5")]["status"] == MET


def test_goal_of_an_unmeasured_model_is_not_measured():
    """Every goal names its models; one the run did not benchmark is not measured."""
    rows = _rows(_model("ur5", armdyn_us=9.0, pinocchio_us=1.0, build_s=99.0))
    panda = [row for (_, robot), row in rows.items() if robot == "panda"]
    assert panda and all(row["status"] == NOT_MEASURED for row in panda)
    assert rows[("single-call tau <= Pinocchio rnea", "ur5")]["status"] == MISSED


def test_run_py_quick_marks_no_unmeasured_target_missed(tmp_path):
    """``benchmarks/run.py URDF --quick`` lists every goal, none measured here, none missed."""
    spec = importlib.util.spec_from_file_location("benchmarks_run", RUN_PY)
    run_py = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_py)
    code = run_py.main([str(URDF_DIR / "planar_2r.urdf"), "--quick", "--no-scaling",
                        "--calls", "50", "--out", str(tmp_path)])
    assert code == 0
    document = json.loads((tmp_path / "bench.json").read_text())
    statuses = {row["status"] for row in document["targets"]}
    assert statuses == {NOT_MEASURED}  # planar_2r is none of the goals' models
    assert len(document["targets"]) == sum(len(target.robots) for target in TARGETS)
    table = (tmp_path / "bench.md").read_text()
    assert "missed" not in table
    assert table.count("| not measured |") == len(document["targets"])
