"""Snapshots taken with frames (``make_snapshot(frames=...)``, ``armdyn snapshot --frames``):
the frames' placement, Jacobian and drift recorded per library, and compared by ``check``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from armdyn import cli
from armdyn.checks.regression import check_urdf
from armdyn.checks.snapshot import (
    SnapshotError,
    checksum,
    load_snapshot,
    make_snapshot,
    write_snapshot,
)
from armdyn.errors import FrameNotFoundError
from conftest import arm_of, urdf_path

FRAMES = ["link2", "link1"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The planar 2R arm's snapshot with two frames, beside a copy of its URDF."""
    folder = tmp_path_factory.mktemp("snapshot_frames")
    urdf = folder / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    document = make_snapshot(arm_of("planar_2r"), frames=FRAMES)
    return {"urdf": urdf, "path": write_snapshot(document, folder / "planar_2r.dyn.json"),
            "document": document}


def test_frames_are_recorded_for_both_libraries(recorded):
    """inputs.frames and, per library, each frame's placement, Jacobian and drift at every
    state; armdyn's equal Pinocchio's."""
    document = recorded["document"]
    assert document["inputs"]["frames"] == FRAMES
    states = len(document["states"]["q"])
    for frame in FRAMES:
        ours, theirs = (document[source]["frames"][frame] for source in ("armdyn", "pinocchio"))
        assert np.array(ours["placement"]).shape == (states, 4, 4)
        assert np.array(ours["jacobian"]).shape == (states, 6, 2)
        assert np.array(ours["drift"]).shape == (states, 6)
        for quantity in ("placement", "jacobian", "drift"):
            np.testing.assert_allclose(ours[quantity], theirs[quantity], rtol=0, atol=1e-12)
    q = np.array(document["states"]["q"][7])  # link2's origin 1 m along link1 (about +y)
    np.testing.assert_allclose(np.array(document["armdyn"]["frames"]["link2"]["placement"][7])
                               [:3, 3], [np.cos(q[0]), 0.0, -np.sin(q[0])], atol=1e-15)


def test_round_trip_passes_with_the_frame_rows(recorded):
    """Check of the same URDF: M, C, g, tau and 3 quantities per frame, both libraries."""
    result = check_urdf(recorded["urdf"], recorded["path"])
    assert result.passed, result.message()
    assert len(result.quantities) == 8 + 2 * 3 * len(FRAMES)
    assert {q.quantity for q in result.quantities} >= {"link2 placement", "link1 drift"}
    assert ("M, C, g, tau and the placement, Jacobian and drift of frames link2, link1 of "
            "armdyn and Pinocchio unchanged") in result.message().splitlines()[0]


def test_moved_first_joint_fails_on_the_frames_alone(recorded, tmp_path):
    """joint1's origin 0.3 m along x (gravity is along -z): the dynamics are unchanged (they
    are measured from the first joint), the frames are not, and the check fails on them."""
    text = urdf_path("planar_2r").read_text()
    old = '<origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>'
    assert text.count(old) == 1
    moved = tmp_path / "planar_2r.urdf"
    moved.write_text(text.replace(old, '<origin xyz="0.3 0.0 0.0" rpy="0 0 0"/>'))
    result = check_urdf(moved, recorded["path"])
    assert not result.passed
    failed = {(q.quantity, q.source) for q in result.quantities if not q.passed}
    assert failed == {(f"{frame} placement", source) for frame in FRAMES
                      for source in ("armdyn", "pinocchio")}
    assert "link2 placement" in result.message()


def test_a_frame_no_longer_in_the_urdf_fails(recorded, tmp_path):
    """A recorded frame whose link was renamed fails its rows (not an error)."""
    moved = tmp_path / "planar_2r.urdf"
    moved.write_text(urdf_path("planar_2r").read_text().replace('"link1"', '"upper_arm"'))
    result = check_urdf(moved, recorded["path"])
    assert not result.passed
    failed = {q.quantity for q in result.quantities if not q.passed}
    assert failed == {"link1 placement", "link1 jacobian", "link1 drift"}


def test_unknown_frame_and_damaged_frame_block(recorded, tmp_path):
    """An unknown frame names the closest; a frames block of the wrong shape is corrupt."""
    with pytest.raises(FrameNotFoundError, match="link2"):
        make_snapshot(arm_of("planar_2r"), samples=1, frames=["link3"])
    document = json.loads(json.dumps(recorded["document"]))
    document["armdyn"]["frames"]["link1"]["jacobian"] = [[0.0]]
    document["checksum"] = checksum(document)
    path = write_snapshot(document, tmp_path / "damaged.dyn.json")
    with pytest.raises(SnapshotError, match=r"'armdyn.frames.link1.jacobian' has shape"):
        load_snapshot(path)


def test_cli_snapshot_frames_then_check(tmp_path, capsys):
    """armdyn snapshot --frames records them (said in its line); armdyn check compares them
    and its rewrite hint repeats --frames."""
    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    assert cli.main(["snapshot", str(urdf), "--samples", "2", "--frames", "link2"]) == 0
    assert "; frames link2" in capsys.readouterr().out
    assert cli.main(["check", str(urdf), "--json", str(tmp_path / "r.json")]) == 0
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["passed"] is True
    urdf.write_text(urdf.read_text().replace('<origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>',
                                             '<origin xyz="0.0 0.2 0.0" rpy="0 0 0"/>'))
    assert cli.main(["check", str(urdf)]) == 1
    assert "--frames link2" in capsys.readouterr().out
