"""Command-line defects a new user's review found: each fails in one line, exit 2, early."""

from __future__ import annotations

import pytest

import armdyn
from armdyn.cli import main
from armdyn.errors import InputError
from conftest import arm_of, urdf_path

PENDULUM = str(urdf_path("pendulum"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("command", ["validate", "snapshot", "compare", "crosscheck"])
def test_negative_seed_is_a_usage_error(capsys, tmp_path, command):
    argv = [command, PENDULUM, "--seed", "-1"]
    if command == "compare":
        argv += ["--model", str(tmp_path / "m.py")]
    if command == "snapshot":
        argv += ["-o", str(tmp_path / "p.dyn.json")]
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert f"armdyn {command}: --seed must be an integer >= 0, got -1" in one_error_line(err)


def test_negative_seed_in_the_api_is_an_input_error():
    with pytest.raises(InputError, match="seed must be an integer >= 0, got -1"):
        armdyn.validate(arm_of("pendulum"), samples=1, seed=-1)


def test_huge_samples_is_refused_before_any_work(capsys):
    code, _, err = run(capsys, "validate", PENDULUM, "--samples", "100000000000")
    assert code == 2
    assert "--samples must be <= 1,000,000, got 100000000000" in one_error_line(err)
    with pytest.raises(InputError, match="samples must be <= 1,000,000"):
        armdyn.validate(arm_of("pendulum"), samples=10**11)


@pytest.mark.parametrize("option", ["--rtol", "--atol"])
@pytest.mark.parametrize("value", ["inf", "nan"])
def test_tolerances_must_be_finite(capsys, option, value):
    code, _, err = run(capsys, "validate", PENDULUM, "--samples", "1", option, value)
    assert code == 2
    assert f"{option} must be a finite number >= 0" in one_error_line(err)
    with pytest.raises(InputError, match="finite"):
        armdyn.validate(arm_of("pendulum"), samples=1, **{option[2:]: float(value)})


@pytest.mark.parametrize("option,name", [("--json", "missing/x.json"),
                                         ("--markdown", "missing/x.md"),
                                         ("--json", "."),
                                         ("--plots", "missing/deeper/plots")])
def test_bench_checks_its_output_paths_first(capsys, tmp_path, option, name):
    path = tmp_path / name
    code, out, err = run(capsys, "bench", PENDULUM, "--quick", "--no-scaling", option, str(path))
    assert code == 2
    assert one_error_line(err).startswith(f"armdyn bench: {option} {path}: ")
    assert out == ""  # refused before the timing
    assert not (tmp_path / "missing").exists()


@pytest.mark.parametrize("name,problem", [("missing/x.dyn.json", "does not exist"),
                                          (".", "is a folder")])
def test_snapshot_output_must_be_a_file_in_an_existing_folder(capsys, tmp_path, name, problem):
    code, _, err = run(capsys, "snapshot", PENDULUM, "-o", str(tmp_path / name), "--samples", "1")
    assert code == 2
    assert problem in one_error_line(err)
    assert not (tmp_path / "missing").exists()


def test_control_characters_in_a_quoted_value_stay_on_one_line(capsys):
    code, _, err = run(capsys, "lint", PENDULUM, "--ignore", "x\ny")
    assert code == 2
    assert "x\\ny" in one_error_line(err)


@pytest.mark.parametrize("argv,prefix", [
    (["validate", PENDULUM, "--bogus"], "armdyn validate: unrecognized arguments: --bogus"),
    (["derive", PENDULUM, "--entry", "zz"], "armdyn derive: --entry zz"),
    (["validate", "--samples", "x"], "armdyn validate: argument --samples"),
])
def test_usage_errors_name_their_command(capsys, argv, prefix):
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert one_error_line(err).startswith(prefix)


@pytest.mark.parametrize("name,closest", [("UR5", "closest: ur5"), ("ur5x", "closest: ur5")])
def test_unknown_robot_gives_the_closest_names(capsys, name, closest):
    code, _, err = run(capsys, "validate", "--robot", name)
    assert code == 2
    line = one_error_line(err)
    assert closest in line and "armdyn robots lists all" in line
    assert len(line) < 200  # not the whole list of names


@pytest.mark.parametrize("command", ["inspect", "validate", "lint", "snapshot"])
def test_urdf_text_as_the_path_asks_for_a_file(capsys, command):
    code, _, err = run(capsys, command, '<robot name="x"/>')
    assert code == 2
    line = one_error_line(err)
    assert line.startswith(f"armdyn {command}: got URDF text ('<robot name=\"x\"/>...')")
    assert line.endswith("give the path of a URDF file") and "load_urdf_string" not in line


def test_compare_model_that_is_a_folder(capsys, tmp_path):
    code, _, err = run(capsys, "compare", PENDULUM, "--model", str(tmp_path))
    assert code == 2
    line = one_error_line(err)
    assert f"--model {tmp_path}: is a folder" in line and "no such file" not in line


def test_compare_model_that_is_not_a_python_file(capsys, tmp_path):
    """A model file whose suffix Python does not import is one usage line, not a traceback."""
    model = tmp_path / "model.txt"
    model.write_text("def M(q):\n    return q\n")
    code, _, err = run(capsys, "compare", PENDULUM, "--model", str(model))
    assert code == 2
    assert f"--model {model}: not a Python file; give the .py file" in one_error_line(err)
