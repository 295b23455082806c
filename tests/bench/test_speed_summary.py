"""The README's "Speed" tables that ``benchmarks/run.py --readme`` writes, from a document."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from armdyn import bench
from armdyn.bench.markdown import speed_summary

RUN_PY = Path(__file__).resolve().parents[2] / "benchmarks" / "run.py"


def _timing(us: float) -> dict:
    return bench.Timing.of([us * 1e-6], 1).to_json()


def _document() -> dict:
    per_call = {q: {"armdyn": _timing(0.25), "pinocchio": _timing(1.0), "ratio": 0.25}
                for q in ("M", "C", "g", "tau", "ddq")}
    batched = {"tau": [{"N": n, "armdyn": _timing(0.05), "pinocchio_loop": _timing(1.1)}
                       for n in (1000, 10000)]}
    return {"robots": [{"name": "ur5", "per_call": per_call, "batched": batched}],
            "machine": {"cores": 2, "batch_threads": 2}, "mode": "full",
            "armdyn_git": "0123456789abcdef"}


def test_speed_summary_has_every_quantity_and_n():
    """One row per robot with its five ratios; the batched columns as powers of ten."""
    text = speed_summary(_document())
    assert "| UR5 | 0.25 / 1.00 (0.25) |" in text
    assert text.count("(0.25)") == 5
    assert "| robot | N = 10³ | N = 10⁴ | Pinocchio loop (N = 10⁴) |" in text
    assert "| UR5 | 0.050 (0.050×) | 0.050 (0.050×) | 1.10 |" in text
    assert "0123456" in text


def test_replace_section_writes_between_the_markers_only(tmp_path):
    """The text between the markers is replaced; a file without them is left alone."""
    spec = importlib.util.spec_from_file_location("benchmarks_run", RUN_PY)
    run_py = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_py)
    page = tmp_path / "README.md"
    page.write_text(f"before\n{run_py.SPEED_START}\nold\n{run_py.SPEED_END}\nafter\n")
    assert run_py.replace_section(page, run_py.SPEED_START, run_py.SPEED_END, "new\n")
    assert page.read_text() == (f"before\n{run_py.SPEED_START}\nnew\n{run_py.SPEED_END}\n"
                                "after\n")
    plain = tmp_path / "plain.md"
    plain.write_text("no markers\n")
    assert not run_py.replace_section(plain, run_py.SPEED_START, run_py.SPEED_END, "new\n")
    assert plain.read_text() == "no markers\n"


def test_speed_summary_names_the_machine_and_date():
    """The headline says on which CPU and when it was measured."""
    document = _document()
    document["machine"]["cpu"] = "Some CPU 3000"
    document["created"] = "2026-12-14T05:05:06+00:00"
    assert "Measured at 0123456 on Some CPU 3000 (full run, 2026-12-14, 2 cores" in (
        speed_summary(document))
