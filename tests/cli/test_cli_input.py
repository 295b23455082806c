"""URDF|--robot NAME on every command, ``armdyn robots``, and the robots extra."""

from __future__ import annotations

import json
import sys

import pytest

from armdyn.cli import _parser, bench, main

# A small fixed-base arm of example-robot-data: every command runs on it in seconds.
ROBOT = "double_pendulum"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_inspect_derive_export_take_robot(capsys, tmp_path):
    """inspect, derive and export read the URDF of --robot NAME (Panda: the whole robot, or
    the arm with --tip panda_hand)."""
    code, out, err = run(capsys, "inspect", "--robot", "panda")
    assert code == 0, err
    assert "9 joints" in out and "panda_finger_joint2" in out
    code, out, err = run(capsys, "inspect", "--robot", "panda", "--tip", "panda_hand")
    assert code == 0, err
    assert "7 joints, panda_link0 -> panda_hand" in out
    code, out, err = run(capsys, "derive", "--robot", ROBOT, "-q", "g", "--entry", "2")
    assert code == 0, err
    assert out.splitlines()[-1].startswith("g[2] = ")
    code, out, err = run(capsys, "export", "--robot", ROBOT, "-o", str(tmp_path), "--name", "dp")
    assert code == 0, err
    assert (tmp_path / "dp.c").is_file() and (tmp_path / "dp.h").is_file()


def test_snapshot_and_check_take_robot(capsys, tmp_path, monkeypatch):
    """snapshot --robot writes NAME.dyn.json in the current folder; check --robot finds it;
    their text names the robot (the JSON keeps the file's path)."""
    from armdyn.urdf.example_robots import robot_urdf

    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "snapshot", "--robot", ROBOT, "--samples", "1")
    assert code == 0, err
    assert (tmp_path / f"{ROBOT}.dyn.json").is_file()
    code, out, err = run(capsys, "check", "--robot", ROBOT, "--json", "-")
    assert code == 0, err
    assert json.loads(out)["passed"] is True
    assert json.loads(out)["urdf"] == str(robot_urdf(ROBOT))  # the file's path, in the JSON
    code, out, err = run(capsys, "check", "--robot", ROBOT)  # the text names the robot
    assert code == 0 and out.startswith(f"PASS: robot {ROBOT} ({robot_urdf(ROBOT).name}) "), out
    code, out, err = run(capsys, "validate", "--robot", ROBOT, "--samples", "2")
    assert code == 0 and f"PASS: robot {ROBOT} ({robot_urdf(ROBOT).name}): " in out, out


def test_bench_takes_robot():
    """bench --robot NAME benchmarks that robot's URDF (the whole robot; --tip one chain)."""
    args = _parser().parse_args(["bench", "--robot", "panda"])
    (spec,) = bench.models_from_args(args)
    assert spec.tip is None and spec.path.name.startswith("panda")
    args = _parser().parse_args(["bench", "--robot", "panda", "--tip", "panda_hand"])
    (spec,) = bench.models_from_args(args)
    assert spec.tip == "panda_hand"


@pytest.mark.parametrize("command", ["inspect", "derive", "export", "validate", "snapshot",
                                     "check", "bench"])
def test_urdf_and_robot_together_is_a_usage_error(capsys, command):
    """Every command taking an arm refuses a URDF path and --robot together (exit 2)."""
    extra = ["-o", "out"] if command == "export" else []
    code, _, err = run(capsys, command, "urdf/pendulum.urdf", "--robot", ROBOT, *extra)
    assert code == 2 and "give a URDF path or --robot NAME, not both" in err


def test_robots_lists_every_robot_robot_takes(capsys):
    """armdyn robots lists every robot --robot takes (example-robot-data's loaders with a
    URDF, read at run time: so100 and so101 too), with the whole robot's joints, free-flyer
    robots marked; an unknown name's error counts the same list."""
    import example_robot_data

    code, out, err = run(capsys, "robots")
    assert code == 0, err
    lines = out.splitlines()
    rows = {line.split()[0]: line for line in lines[1:-1]}
    expected = {name for name, loader in example_robot_data.ROBOTS.items()
                if loader.urdf_filename}
    assert set(rows) == expected and "cassie" not in rows  # cassie: SDF only
    assert lines[-1].startswith(f"{len(expected)} robots.")
    assert rows["ur5"].split()[1:] == ["fixed", "6", "world", "->", "wrist_3_link"]
    assert rows["panda"].split()[1:] == ["fixed", "9", "panda_link0:", "a", "tree,", "2", "ends"]
    assert rows["so100"].split()[1:3] == ["free-flyer", "6"]
    assert "so101" in rows
    assert rows["baxter"].split()[1:] == ["fixed", "19", "base:", "a", "tree,", "5", "ends"]
    assert "a tree" in rows["anymal_c"]
    assert "free-flyer" in rows["anymal_c"]
    assert rows["iris"].endswith("base link 'iris__base_link' has no actuated joint below it "
                                 "(--root-joint free-flyer: one floating body)")
    for name in ("ur55", "cassie"):
        code, _, err = run(capsys, "inspect", "--robot", name)
        assert code == 2 and f"armdyn robots lists all {len(expected)})" in err, err
    code, _, err = run(capsys, "inspect", "--robot", "so101")
    assert code == 0, err


def test_robot_errors_and_warnings_name_the_robot(capsys):
    """An error or warning about a --robot names the robot and its file, not the path into
    site-packages."""
    from armdyn.urdf.example_robots import robot_urdf

    code, _, err = run(capsys, "inspect", "--robot", "ur5", "--tip", "nope")
    assert code == 2
    assert err.startswith("armdyn: error: robot ur5 (ur5_robot.urdf): tip link 'nope': ")
    code, _, err = run(capsys, "inspect", "--robot", "anymal_c", "--tip", "LF_SHANK")
    assert code == 0
    warned = [line for line in err.splitlines() if line.startswith("armdyn: warning:")]
    assert warned and all(line.startswith("armdyn: warning: robot anymal_c (anymal.urdf): ")
                          for line in warned)
    assert str(robot_urdf("anymal_c")) not in err
    code, _, err = run(capsys, "inspect", str(robot_urdf("ur5")), "--tip", "nope")
    assert err.startswith(f"armdyn: error: {robot_urdf('ur5')}: tip link")  # a path: as given


@pytest.mark.parametrize("argv", [["inspect", "--robot", "ur5"], ["robots"]])
def test_robot_without_the_extra_exits_4(capsys, monkeypatch, argv):
    """Without example-robot-data, --robot and armdyn robots exit 4 with one line naming the
    extra to install."""
    monkeypatch.setitem(sys.modules, "example_robot_data", None)  # its import now fails
    code, _, err = run(capsys, *argv)
    assert code == 4
    assert len(err.strip().splitlines()) == 1 and 'pip install "armdyn[robots]"' in err


def test_example_robot_data_is_an_extra():
    """example-robot-data is not a core dependency; [robots] and [test] install it."""
    tomllib = pytest.importorskip("tomllib")
    from conftest import REPO

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    robots = {"example-robot-data-loaders>=5.0", "example-robot-data>=5.0"}
    assert not any(d.startswith("example-robot-data") for d in project["dependencies"])
    assert set(project["optional-dependencies"]["robots"]) == robots
    assert robots <= set(project["optional-dependencies"]["test"])
    assert {"hypothesis", "ruff"} <= {d.split(">")[0] for d in
                                      project["optional-dependencies"]["test"]}
