"""``armdyn robots --validate``: each robot of example-robot-data through ``armdyn validate`` in
a process of its own, one row each (PASS, FAIL, REFUSED) with its dof, times, worst error and
reason, written as JSON and markdown."""

from __future__ import annotations

import json
import os

import pytest

from armdyn import cli
from armdyn.cli._sweep import SWEEP_SCHEMA, sweep_document, sweep_markdown, sweep_robot


def _cache() -> str:
    return os.environ["ARMDYN_CACHE_DIR"]  # the test session's: models built once


def test_the_sweep_passes_an_arm_and_refuses_a_robot_without_joints(tmp_path, capsys):
    """A row per robot as armdyn validate ends: the pendulum passes (2 dof, error ~1e-15),
    hector (a quadrotor: no actuated joint) is refused with its root link fixed and passes on
    a free flyer (one floating body, 0 joints); the JSON and markdown hold every row."""
    out, table = tmp_path / "robots.json", tmp_path / "robots.md"
    code = cli.main(["robots", "--validate", "--only", "double_pendulum,hector", "--samples",
                     "1", "--json", str(out), "--markdown", str(table)])
    assert code == cli.ExitCode.OK
    printed = capsys.readouterr().out.splitlines()
    assert printed[1].split()[:4] == ["double_pendulum", "default", "PASS", "2"]
    assert printed[2].split()[:4] == ["hector", "default", "REFUSED", "-"]
    assert printed[3].split()[:4] == ["hector", "free-flyer", "PASS", "0"]
    assert printed[-1] == "2 robots: 1 PASS, 0 FAIL, 1 REFUSED (default runs)"
    document = json.loads(out.read_text())
    assert document["schema"] == SWEEP_SCHEMA and not document["every_robot"]
    passed, refused, floating = document["rows"]  # hector is a free flyer: a row of its own
    assert (floating["robot"], floating["mode"], floating["result"], floating["dof"]) == (
        "hector", "free-flyer", "PASS", 0)
    assert floating["joint_names"] == [] and 0 <= floating["worst"][1] < 1e-9
    assert passed["result"] == "PASS" and passed["dof"] == 2 and passed["exit_code"] == 0
    assert passed["joint_names"] == ["joint1", "joint2"]
    assert 0 <= passed["worst"][1] < 1e-9 and passed["reason"] == ""
    assert refused["result"] == "REFUSED" and refused["exit_code"] == 2
    assert "has no actuated joint below it" in refused["reason"]
    markdown = table.read_text()
    assert "**1 PASS, 0 FAIL, 1 REFUSED**" in markdown
    assert "Refused for: no actuated joint 1." in markdown
    assert "| double_pendulum | PASS | 2 |" in markdown and "| hector | REFUSED | – |" in markdown
    assert "| *hector --root-joint free-flyer* | PASS | 0 |" in markdown


def test_a_non_physical_refusal_names_the_option_the_sweep_retries_with():
    """Refused for its inertias, the reason names --allow-nonphysical (which the sweep keys its
    extra row on); with it, the same chain passes."""
    tip = ["--tip", "link_3.0"]
    refused = sweep_robot("allegro_left_hand", options=tip, samples=1, cache_dir=_cache())
    assert refused.result == "REFUSED", refused
    assert refused.reason.startswith("link 'link_3.0': inertia (")
    assert "--allow-nonphysical" in refused.reason
    allowed = sweep_robot("allegro_left_hand", "allow-nonphysical",
                          tip + ["--allow-nonphysical"], samples=1, cache_dir=_cache())
    assert allowed.result == "PASS" and allowed.dof == 4, allowed


def test_a_run_out_of_time_is_killed_and_fails():
    """The process (and its compiler jobs) is killed at the time limit: FAIL, no exit code."""
    row = sweep_robot("double_pendulum", samples=1, timeout=0.2)
    assert row.result == "FAIL" and row.exit_code is None
    assert row.reason == "out of time: killed after 0.2 s" and row.wall_s < 30


def test_the_markdown_marks_extra_runs_and_escapes_pipes():
    """Rows of extra runs are in italics with their options; a | in a reason is escaped."""
    from armdyn.cli._sweep import SweepRow

    rows = [SweepRow("hand", "default", [], "REFUSED", reason="a | b --allow-nonphysical"),
            SweepRow("hand", "allow-nonphysical", ["--allow-nonphysical"], "PASS", dof=4,
                     build_s=1.5, wall_s=3.0, worst=("M", 1e-15))]
    markdown = sweep_markdown(sweep_document(rows, 5, 60.0))
    assert "| hand | REFUSED | – | – | 0.0 | – | a \\| b --allow-nonphysical |" in markdown
    assert "| *hand --allow-nonphysical* | PASS | 4 | 1.5 | 3.0 | 1.0e-15 (M) |  |" in markdown
    assert "**0 PASS, 0 FAIL, 1 REFUSED**" in markdown
    assert "Refused for: a non-physical inertia 1." in markdown


@pytest.mark.parametrize("args, message", [
    (["--json", "x.json"], "armdyn robots: --json goes with --validate"),
    (["--validate", "--only", "nosuchrobot"], "unknown robot(s) nosuchrobot"),
    (["--validate", "--timeout", "0"], "--timeout must be > 0 s, got 0.0"),
])
def test_bad_options_are_one_line(args, message, capsys):
    assert cli.main(["robots", *args]) == cli.ExitCode.USAGE
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_merge_replaces_only_the_rerun_robots_rows():
    """benchmarks/robots_sweep.py --only A --merge: A's rows (each mode) take the place of its
    recorded ones, the others stay, the counts follow; another --samples is refused."""
    import sys
    from pathlib import Path

    from armdyn.cli._sweep import SweepRow

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    from robots_sweep import merged

    old = sweep_document([SweepRow("a", "default", [], "FAIL", reason="ddq"),
                          SweepRow("a", "free-flyer", ["--root-joint", "free-flyer"], "FAIL"),
                          SweepRow("b", "default", [], "PASS")], 2, 300.0, every_robot=True)
    new = sweep_document([SweepRow("a", "default", [], "PASS", reason="ddq: judged by"),
                          SweepRow("a", "free-flyer", ["--root-joint", "free-flyer"], "PASS")],
                         2, 300.0)
    document = merged(old, new)
    assert [(r["robot"], r["mode"], r["result"]) for r in document["rows"]] == [
        ("a", "default", "PASS"), ("a", "free-flyer", "PASS"), ("b", "default", "PASS")]
    assert document["counts"] == {"PASS": 2, "FAIL": 0, "REFUSED": 0}
    assert document["every_robot"]  # still the whole sweep's table
    # The sweep's stamps stay; the re-run's are recorded and stated beside them.
    again = merged(old, {**new, "timeout_s": 600.0, "git_revision": "f" * 40,
                         "versions": {**new["versions"], "armdyn": "9.9"}})
    assert again["timeout_s"] == 300.0 and again["git_revision"] == old["git_revision"]
    assert again["reruns"] == [{"robots": ["a"], "timeout_s": 600.0, "git_revision": "f" * 40,
                                "versions": {**new["versions"], "armdyn": "9.9"}}]
    assert "Re-run later: a (armdyn 9.9, revision ffffffffff, at most 600 s)." in (
        sweep_markdown(again))
    # Re-run once more: stated once, with its latest run.
    assert [r["robots"] for r in merged(again, new)["reruns"]] == [["a"]]
    with pytest.raises(SystemExit, match="--samples 2"):
        merged(old, {**new, "samples": 5})
