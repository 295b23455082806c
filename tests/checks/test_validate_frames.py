"""validate(frames=...) and armdyn validate --frames: placement, Jacobian and drift per frame
against Pinocchio, in the table, the JSON and the exit code; on a fixed and a floating base."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import armdyn
from armdyn.checks.validate import validate
from armdyn.cli import main
from armdyn.errors import FrameNotFoundError, InputError
from conftest import arm_of, dynamics_of, urdf_path


def test_frames_match_pinocchio():
    """Each frame asked for adds its three rows, which pass, and the JSON lists the frames."""
    report = validate(arm_of("ur5"), samples=5, seed=3, dynamics=dynamics_of("ur5"),
                      derivatives=False, frames="tool0, wrist_2_link")
    names = [q.name for q in report.quantities]
    assert names[-6:] == ["tool0 placement", "tool0 jacobian", "tool0 drift",
                          "wrist_2_link placement", "wrist_2_link jacobian", "wrist_2_link drift"]
    assert report.passed, report.table()
    assert report.to_json()["inputs"]["frames"] == ["tool0", "wrist_2_link"]
    assert "tool0 placement" in report.table()
    assert all(q.max_rel_error < 1e-12 for q in report.quantities[-6:])


class _MovedTool:
    """The UR5 model with tool0 1 cm further along wrist_3's z: its dynamics the same (tool0
    carries no mass), its frames not."""

    def __init__(self, dyn):
        chain = dyn.chain
        body = chain.bodies[-1]
        parts = tuple(replace(part, origin_translation=part.origin_translation
                              + np.array([0.0, 0.0, 0.01])) if part.link == "tool0" else part
                      for part in body.parts)
        self.chain = replace(chain, bodies=chain.bodies[:-1] + (replace(body, parts=parts),))
        self._dyn = dyn
        self.backend, self.dof, self.joint_names = dyn.backend, dyn.dof, dyn.joint_names

    def __getattr__(self, name):
        return getattr(self._dyn, name)


def test_a_moved_frame_fails():
    """A model whose tool0 is 1 cm off fails tool0's placement and Jacobian, nothing else."""
    arm = arm_of("ur5")
    report = validate(arm, samples=5, seed=3, dynamics=_MovedTool(dynamics_of("ur5")),
                      derivatives=False, frames=["tool0", "wrist_2_link"])
    assert set(report.failed()) == {"tool0 placement", "tool0 jacobian", "tool0 drift"}
    assert "FAIL" in report.table().splitlines()[-1]


@pytest.mark.parametrize("frames, error, match", [
    ("tool", FrameNotFoundError, "frame 'tool' is not a link.*closest: tool0"),
    (3, InputError, "frames=3: give link names"),
])
def test_bad_frames(frames, error, match):
    """An unknown frame names the closest; a frames argument of the wrong kind says what to
    give; both before anything is computed."""
    with pytest.raises(error, match=match):
        validate(arm_of("ur5"), samples=1, frames=frames)


def test_cli_frames(capsys, tmp_path):
    """--frames adds the rows to the table and the JSON; an unknown frame exits 2 with one
    line naming the closest."""
    path = str(urdf_path("ur5"))
    report = tmp_path / "report.json"
    code = main(["validate", path, "--samples", "2", "--no-derivatives", "--frames", "tool0",
                 "--json", str(report)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "tool0 drift" in out
    assert json.loads(report.read_text())["inputs"]["frames"] == ["tool0"]
    assert main(["validate", path, "--samples", "2", "--frames", "tool1"]) == 2
    error = capsys.readouterr().err.strip()
    assert "closest: tool0" in error and "\n" not in error


def solo_free_flyer():
    """solo12 of example-robot-data on a free-flyer base (its base link has a mass)."""
    return armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")


def test_floating_base_frames_match_pinocchio():
    """On a free-flyer base each frame's three rows pass against Pinocchio's free-flyer model
    (the Jacobian with the base's six columns first, 6 × 18), the base link's too."""
    report = validate(solo_free_flyer(), samples=2, seed=1, derivatives=False,
                      frames="FL_FOOT,base_link")
    rows = report.quantities[-6:]
    assert [q.name for q in rows] == ["FL_FOOT placement", "FL_FOOT jacobian", "FL_FOOT drift",
                                      "base_link placement", "base_link jacobian",
                                      "base_link drift"]
    assert report.passed, report.table()
    assert all(q.max_rel_error < 1e-12 for q in rows), report.table()
    assert report.to_json()["inputs"]["frames"] == ["FL_FOOT", "base_link"]


class _MovedFoot:
    """solo12's floating model with FL_FOOT 1 cm lower in its leg's frame: its frames' chain
    moved, everything else the model's own."""

    def __init__(self, dyn):
        chain = dyn.chain
        bodies = tuple(replace(body, parts=tuple(
            replace(part, origin_translation=part.origin_translation
                    + np.array([0.0, 0.0, -0.01])) if part.link == "FL_FOOT" else part
            for part in body.parts)) for body in chain.bodies)
        self.chain = replace(chain, bodies=bodies)
        self._dyn = dyn

    def __getattr__(self, name):
        return getattr(self._dyn, name)


def test_a_moved_floating_frame_fails():
    """A floating model whose FL_FOOT is 1 cm off fails FL_FOOT's rows, nothing else."""
    arm = solo_free_flyer()
    report = validate(arm, samples=2, seed=1, derivatives=False,
                      dynamics=_MovedFoot(arm.dynamics(backend="numpy")),
                      frames=["FL_FOOT", "HR_FOOT"])
    assert set(report.failed()) == {"FL_FOOT placement", "FL_FOOT jacobian", "FL_FOOT drift"}


def test_cli_floating_frames(capsys):
    """``armdyn validate URDF --root-joint free-flyer --frames FL_FOOT`` adds the rows and
    exits 0."""
    code = main(["validate", str(urdf_path("solo12")), "--root-joint", "free-flyer",
                 "--samples", "1", "--no-derivatives", "--frames", "FL_FOOT"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "FL_FOOT jacobian" in out


def test_floating_frames_with_mimic_joints_are_refused_in_one_line():
    """A floating base with mimic joints has no frame functions yet: validate says so in one
    line before computing anything (not an IndexError from deep inside)."""
    arm = armdyn.load_urdf(urdf_path("panda"), root_joint="free-flyer", mimic=True)
    with pytest.raises(InputError, match=r"^frames: not modelled for a floating base with "
                       r"mimic joints yet \(root_joint='free-flyer'\)") as caught:
        validate(arm, samples=1, frames="panda_hand")
    assert "\n" not in str(caught.value)
