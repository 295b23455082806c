"""``armdyn compare URDF --model FILE.py:NAME``: exit codes, reports, broken user files."""

from __future__ import annotations

import json
from xml.etree import ElementTree

import pytest

from armdyn.cli import main
from conftest import URDF_DIR

PLANAR = str(URDF_DIR / "planar_2r.urdf")

# A per-state model of the planar 2R arm (textbook closed form), in every form NAME may take.
MODEL = '''
import numpy as np

def M(q):
    c2 = np.cos(q[1])
    return [[0.96875 + 0.25 * c2, 0.09375 + 0.125 * c2], [0.09375 + 0.125 * c2, 0.09375]]

def g(q):
    return [-9.81 * np.cos(q[0]) - 1.22625 * np.cos(q[0] + q[1]), -1.22625 * np.cos(q[0] + q[1])]

def tau(q, dq, ddq):
    h = 0.125 * np.sin(q[1])
    bias = np.array([-h * (2 * dq[0] * dq[1] + dq[1] ** 2), h * dq[0] ** 2])
    return np.array(M(q)) @ ddq + bias + np.array(g(q))

AS_DICT = {"M": M, "g": g, "tau": tau}

class Model:
    def __init__(self, arm=None):
        self.joints = arm.joint_names if arm is not None else None
    M = staticmethod(M)
    tau = staticmethod(tau)

def factory(arm):
    assert arm.joint_names == ["joint1", "joint2"]
    return AS_DICT

def heavier():
    return {"M": lambda q: 1.01 * np.array(M(q))}

def raising():
    return {"tau": lambda q, dq, ddq: q[5]}

NOTHING = 3
'''


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def model_file(tmp_path):
    path = tmp_path / "my_model.py"
    path.write_text(MODEL)
    return path


@pytest.mark.parametrize("name", ["", ":AS_DICT", ":Model", ":factory"])
def test_compare_a_user_file_passes(capsys, model_file, name, tmp_path):
    """The file's functions, a dict, a class and a factory taking the arm: exit 0."""
    code, out, err = run(capsys, "compare", PLANAR, "--model", f"{model_file}{name}",
                         "--samples", "5", "--json", str(tmp_path / "r.json"),
                         "--junit", str(tmp_path / "r.xml"))
    assert code == 0, out + err
    assert "PASS: " in out and f"{model_file}{name} vs Pinocchio" in out
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["passed"] is True and data["model"] == f"{model_file}{name}"
    suite = ElementTree.parse(tmp_path / "r.xml").getroot().find("testsuite")
    assert suite.get("name").startswith("armdyn.compare.planar_2r[")
    assert suite.get("failures") == "0"


@pytest.mark.parametrize("name, words", [(":heavier", "M off by"),
                                         (":raising", "raised IndexError")])
def test_mismatch_or_failing_function_exits_1(capsys, model_file, name, words):
    """A wrong M, or a function that raises at a state: exit 1, the table says which and where."""
    code, out, err = run(capsys, "compare", PLANAR, "--model", f"{model_file}{name}",
                         "--samples", "3")
    assert code == 1 and words in out and "Traceback" not in out + err


@pytest.mark.parametrize("source, name, words", [
    ("import no_such_module_here\n", "", "importing it raised ModuleNotFoundError"),
    ("x = 1\nraise RuntimeError('broken')\n", "", "RuntimeError: broken (line 2)"),
    ("def tau(q:\n", "", "importing it raised SyntaxError"),
    (MODEL, ":missing", "has no 'missing' (it defines: AS_DICT, M, Model, NOTHING, factory, g, "
                        "heavier, raising, tau)"),
    (MODEL, ":NOTHING", "provides none of M, C, g, tau, ddq"),
    ("M = 3\n", "", "its M is a int, not a function"),
    ("def make():\n    raise ValueError('no')\n", ":make", "calling it raised ValueError: no"),
])
def test_broken_user_file_is_one_line_exit_2(capsys, tmp_path, source, name, words):
    """An import error, a missing name, nothing provided: one line naming the file, exit 2."""
    path = tmp_path / "broken.py"
    path.write_text(source)
    code, out, err = run(capsys, "compare", PLANAR, "--model", f"{path}{name}")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and str(path) in err and words in err, err


def test_missing_model_file_exit_2(capsys, tmp_path):
    """A --model file that does not exist: exit 2, naming it."""
    code, _, err = run(capsys, "compare", PLANAR, "--model", str(tmp_path / "nope.py:M"))
    assert code == 2 and "nope.py: no such file" in err
