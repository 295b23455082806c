"""Where the commands write: --json - / --junit - on stdout, and a stdout closed early."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

from armdyn.cli import main
from conftest import REPO, urdf_path

PENDULUM = str(urdf_path("pendulum"))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("command", ["validate", "check"])
def test_junit_to_stdout(capsys, tmp_path, command):
    """--junit - writes the JUnit XML to stdout, like --json -; the table goes to stderr."""
    argv = [command, PENDULUM]
    if command == "validate":
        argv += ["--samples", "1"]
    else:
        snapshot = tmp_path / "p.dyn.json"
        assert main(["snapshot", PENDULUM, "-o", str(snapshot), "--samples", "1"]) == 0
        argv += ["--against", str(snapshot)]
        capsys.readouterr()
    code, out, err = run(capsys, *argv, "--junit", "-")
    assert code == 0, err
    assert ElementTree.fromstring(out).findall(".//testcase")
    assert "PASS" in err
    assert not (tmp_path / "-").exists() and not (REPO / "-").exists()


def test_json_to_file_junit_to_stdout(capsys, tmp_path):
    """One report may go to stdout while the other goes to a file."""
    report = tmp_path / "r.json"
    code, out, _ = run(capsys, "validate", PENDULUM, "--samples", "1", "--json", str(report),
                       "--junit", "-")
    assert code == 0
    assert ElementTree.fromstring(out).findall(".//testcase")
    assert json.loads(report.read_text())["passed"] is True


@pytest.mark.parametrize("argv", [
    ["validate", PENDULUM, "--samples", "2"],
    ["validate", PENDULUM, "--samples", "2", "--json", "-"],
    ["inspect", PENDULUM],
])
def test_closed_stdout_is_quiet(argv):
    """A reader that closes the pipe early (`armdyn validate ... | head`) gives no traceback
    and leaves the command's exit code (0 here)."""
    child = subprocess.Popen([sys.executable, "-m", "armdyn", *argv], cwd=REPO,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    child.stdout.close()  # the reader is gone before the first line
    err = child.stderr.read().decode()
    child.stderr.close()
    assert child.wait(timeout=600) == 0, err
    assert "Traceback" not in err and "BrokenPipe" not in err and "Exception" not in err, err


def test_piped_into_head(tmp_path):
    """`armdyn validate ... | head -1` prints the first line and ends quietly."""
    done = subprocess.run(f"{sys.executable} -m armdyn validate {PENDULUM} --samples 2 "
                          f"| head -1", shell=True, cwd=REPO, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0 and len(done.stdout.splitlines()) == 1
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr


@pytest.mark.parametrize("path", sorted((REPO / "armdyn" / "cli").glob("*.py")),
                         ids=lambda p: p.name)
def test_commands_return_exit_codes(path):
    """The commands return ExitCode members, never bare numbers."""
    numbers = [node.lineno for node in ast.walk(ast.parse(path.read_text()))
               if isinstance(node, ast.Return) and isinstance(node.value, ast.Constant)
               and isinstance(node.value.value, int)]
    assert not numbers, f"{path.name}: return of a bare number at lines {numbers}"
