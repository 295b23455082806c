"""inspect and validate say in one line which URDF <dynamics> values the model leaves out."""

from __future__ import annotations

import pytest

from armdyn.cli import main
from conftest import REPO

MIXED = str(REPO / "tests" / "data" / "mixed_joints.urdf")


@pytest.mark.parametrize("argv", [["inspect", MIXED, "--tip", "l4"],
                                  ["validate", MIXED, "--tip", "l4", "--samples", "2"]])
def test_note_on_left_out_dynamics(capsys, monkeypatch, tmp_path, argv):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if "<dynamics>" in line]
    assert len(lines) == 1 and "damping on j1, j2; friction on j1" in lines[0]
