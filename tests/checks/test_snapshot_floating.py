"""Snapshots and checks of a floating base (``root_joint="free-flyer"``, ``"planar"``).

Real Pinocchio (``buildModelFromUrdf(path, JointModelFreeFlyer())``), solo12 of
example-robot-data and a random floating tree: the snapshot records the root joint and
Pinocchio's states (q of nq with unit quaternions, v of nv), ``check`` rebuilds the robot with
the recorded root joint and finds a changed base mass; a fixed base's snapshot is as before
(format version 2) and still reads as fixed.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn import cli
from armdyn.checks.regression import check_snapshot, check_urdf
from armdyn.checks.snapshot import (
    checksum,
    load_snapshot,
    make_snapshot,
    read_document,
    snapshot_urdf,
    write_snapshot,
)
from armdyn.errors import InputError, SnapshotError
from conftest import urdf_path
from trees.random_trees import random_tree

HAND_PICKED = 6
FRAMES = ["FL_FOOT", "HR_FOOT", "base_link"]
SAMPLES = 4
BASE = ('<link name="base"><inertial><origin xyz="0.02 -0.01 0.03" rpy="0.4 -0.2 0.7"/>'
        '<mass value="2.5"/><inertia ixx="0.02" ixy="0.002" ixz="-0.001" iyy="0.03" '
        'iyz="0.001" izz="0.04"/></inertial></link>')


@pytest.fixture(scope="module")
def solo(tmp_path_factory):
    """solo12 (a copy, so that a test may edit it) and its free-flyer snapshot."""
    folder = tmp_path_factory.mktemp("solo")
    urdf = folder / "solo12.urdf"
    urdf.write_bytes(urdf_path("solo12").read_bytes())
    document, path = snapshot_urdf(urdf, samples=SAMPLES, root_joint="free-flyer")
    return {"urdf": urdf, "document": document, "path": path}


def test_a_free_flyer_snapshot_records_the_root_joint_and_pinocchios_states(solo):
    """Format version 3, ``inputs.root_joint``, the base body in the chain, q of nq = n + 7
    with unit quaternions, v of nv = n + 6, M, C, g, τ of nv rows; the recorded Pinocchio
    values are those of Pinocchio's own free-flyer model at the recorded states."""
    document = solo["document"]
    assert document["schema"] == "armdyn.snapshot/3" and document["format_version"] == 3
    assert document["inputs"]["root_joint"] == "free-flyer"
    assert document["chain"]["root_joint"] == "free-flyer"
    assert document["chain"]["base_inertia"]["mass"] > 0
    count, n = HAND_PICKED + SAMPLES, 12
    q, dq = np.array(document["states"]["q"]), np.array(document["states"]["dq"])
    ddq = np.array(document["states"]["ddq"])
    assert q.shape == (count, n + 7) and dq.shape == ddq.shape == (count, n + 6)
    np.testing.assert_allclose(np.linalg.norm(q[:, 3:7], axis=1), 1.0, rtol=0, atol=1e-15)
    assert np.array(document["armdyn"]["M"]).shape == (count, n + 6, n + 6)
    model = pin.buildModelFromUrdf(str(solo["urdf"]), pin.JointModelFreeFlyer())
    data = model.createData()
    assert list(model.names[2:]) == document["joint_names"]
    for s in (0, 3, count - 1):
        tau = pin.rnea(model, data, q[s], dq[s], ddq[s])
        np.testing.assert_allclose(document["pinocchio"]["tau"][s], tau, rtol=0, atol=1e-12)
        np.testing.assert_allclose(document["armdyn"]["tau"][s], tau, rtol=0,
                                   atol=1e-9 * np.abs(tau).max())
        M = pin.crba(model, data, q[s])
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(document["armdyn"]["M"][s], M, rtol=0, atol=1e-12)
    # the file read back has the same content
    recorded = read_document(load_snapshot(solo["path"]), str(solo["path"]))
    assert recorded.root_joint == "free-flyer" and recorded.chain.floating
    assert recorded.chain.base_inertia.mass == document["chain"]["base_inertia"]["mass"]


def test_check_rebuilds_the_free_flyer_from_the_snapshot(solo):
    """``check`` loads the URDF with the recorded root joint (no ``root_joint`` given) and
    passes; the rewrite command repeats the root joint."""
    result = check_urdf(solo["urdf"], solo["path"])
    assert result.passed, result.message()
    assert "root_joint='free-flyer'" in result.rewrite


def test_check_finds_a_changed_base_mass(solo, tmp_path):
    """A heavier base link (which a fixed base would not feel) changes τ and g of the base's
    rows: the check fails, names the base link's mass, and Pinocchio changed too."""
    text = solo["urdf"].read_text()
    start = text.index('<link name="base_link">')
    mass = text.index("<mass value=", start)
    end = text.index("/>", mass)
    edited = text[:mass] + '<mass value="2.0"' + text[end:]
    urdf = tmp_path / "solo12.urdf"
    urdf.write_text(edited)
    # the edited robot on the NumPy backend: the check's comparison is what is tested, not a
    # C build of a solo12 no other test uses (~5 s)
    result = check_urdf(urdf, solo["path"], backend="numpy")
    assert not result.passed
    assert any(c.kind == "mass" and c.link == "base_link" for c in result.changes), \
        result.message()
    failed = {(q.quantity, q.source) for q in result.quantities if not q.passed}
    assert {("tau", "armdyn"), ("tau", "pinocchio"), ("g", "armdyn")} <= failed
    assert "vz" in result.message() or "wx" in result.message()  # the base's rows named


def test_a_fixed_base_arm_against_a_floating_snapshot_is_a_structure_change(solo):
    """The same URDF loaded with a fixed base (root_joint given) is not compared entry by
    entry (the states have other lengths): the check fails saying the root joint changed."""
    result = check_urdf(solo["urdf"], solo["path"], root_joint="fixed")
    assert not result.passed
    assert result.structure is not None and "root joint changed" in result.structure
    assert "'free-flyer'" in result.structure and "'fixed'" in result.structure


def test_a_fixed_base_snapshot_reads_as_fixed(tmp_path):
    """A snapshot without a root joint (version 1 files, version 2 files, fixed bases now) is
    of a fixed base: checked with a fixed base, and a floating arm against it fails."""
    path = tmp_path / "planar_2r.dyn.json"
    path.write_bytes((urdf_path("planar_2r").parent.parent / "tests" / "data" /
                      "planar_2r.v1.dyn.json").read_bytes())
    recorded = read_document(load_snapshot(path), str(path))
    assert recorded.root_joint == "fixed" and not recorded.chain.floating
    arm = armdyn.load_urdf(urdf_path("design_arm"))
    document = make_snapshot(arm, samples=1)
    assert document["format_version"] == 2 and "root_joint" not in document["inputs"]
    again = read_document(json.loads(json.dumps(document)), "<snapshot>")
    assert again.root_joint == "fixed"


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(format_version=2, schema="armdyn.snapshot/2"),
     r"'inputs.root_joint' in format version 2"),
    (lambda d: d["inputs"].update(root_joint="fixed"), r"'inputs.root_joint' is 'fixed'"),
    (lambda d: d["inputs"].update(root_joint="planar"), r"'states.q' has shape \(10, 19\), "
     r"expected \(10, 16\)"),
    (lambda d: d["chain"].pop("base_inertia"), r"'chain.base_inertia' is missing"),
    (lambda d: d["inputs"].pop("root_joint"), r"'states.q' has shape \(10, 19\), expected "
     r"\(10, 12\)"),
])
def test_a_damaged_floating_snapshot_is_refused(solo, edit, match):
    """Each inconsistency of a floating snapshot (checksum made good) is a SnapshotError."""
    document = json.loads(json.dumps(solo["document"]))
    edit(document)
    document["checksum"] = checksum(document)
    with pytest.raises(SnapshotError, match=match):
        read_document(document, "solo.dyn.json")


def test_a_random_floating_tree_snapshot_checks_on_a_planar_base(tmp_path):
    """A random tree on a planar base (q of n + 4, v of n + 3), with a frame: the snapshot of
    the NumPy backend passes its check with the compiled default backend."""
    urdf = tmp_path / "tree.urdf"
    urdf.write_text(random_tree(5, 3, 7).replace('<link name="base"/>', BASE))
    document, path = snapshot_urdf(urdf, samples=2, root_joint="planar", backend="numpy",
                                   frames="j04_link")
    assert np.array(document["states"]["q"]).shape == (HAND_PICKED + 2, 9)
    assert np.array(document["pinocchio"]["C"]).shape == (HAND_PICKED + 2, 8, 8)
    # the frame's Jacobian has the planar base's three columns: nv = 5 + 3
    jacobian = np.array(document["armdyn"]["frames"]["j04_link"]["jacobian"])
    assert jacobian.shape == (HAND_PICKED + 2, 6, 8)
    np.testing.assert_allclose(jacobian, document["pinocchio"]["frames"]["j04_link"]["jacobian"],
                               rtol=0, atol=1e-12)
    result = check_urdf(urdf, path)
    assert result.passed, result.message()


def test_a_wrong_floating_model_fails_its_check(solo):
    """The check can fail: a model whose base gravity is off (g_B not rotated) disagrees
    with the recorded armdyn values."""
    arm = armdyn.load_urdf(solo["urdf"], root_joint="free-flyer")
    dynamics = arm.dynamics()

    class Unrotated:
        """solo12's model with gravity in the world's axes instead of the base's."""

        def __getattr__(self, name):
            return getattr(dynamics, name)

        def g(self, q):
            q = np.array(q, dtype=float)
            q[..., 3:7] = (0, 0, 0, 1)
            return dynamics.g(q)

    result = check_snapshot(arm, solo["document"], dynamics=Unrotated())
    failed = {(q.quantity, q.source) for q in result.quantities if not q.passed}
    assert failed == {("g", "armdyn")}, result.message()


def test_floating_joint_terms_are_not_recorded_yet(solo):
    """One line, naming the root joint."""
    arm = armdyn.load_urdf(solo["urdf"], root_joint="free-flyer")
    with pytest.raises(InputError, match=r"^snapshot: joint terms of a floating base "
                       r"\(root_joint='free-flyer'\) are not recorded yet") as caught:
        make_snapshot(arm, samples=0, joint_terms=["viscous"])
    assert "\n" not in str(caught.value)


@pytest.fixture(scope="module")
def solo_frames(solo):
    """solo12's free-flyer snapshot with frames (two feet and the base link itself)."""
    arm = armdyn.load_urdf(solo["urdf"], root_joint="free-flyer")
    document = make_snapshot(arm, samples=2, frames=FRAMES)
    path = write_snapshot(document, solo["urdf"].parent / "solo12.frames.dyn.json")
    return {"document": document, "path": path}


def test_free_flyer_frames_are_recorded_as_pinocchios(solo, solo_frames):
    """Per frame and library, the placement, the Jacobian in world axes with the base's six
    columns first (6 × nv) and the drift at every state: both equal to what Pinocchio's own
    free-flyer model gives at the recorded states (framesForwardKinematics, getFrameJacobian,
    getFrameClassicalAcceleration at a = 0, LOCAL_WORLD_ALIGNED)."""
    document = solo_frames["document"]
    assert document["inputs"]["frames"] == FRAMES and document["format_version"] == 3
    q, dq = np.array(document["states"]["q"]), np.array(document["states"]["dq"])
    count, nv = dq.shape
    model = pin.buildModelFromUrdf(str(solo["urdf"]), pin.JointModelFreeFlyer())
    data = model.createData()
    aligned = pin.LOCAL_WORLD_ALIGNED
    for frame in FRAMES:
        i = model.getFrameId(frame, pin.BODY)
        recorded = {source: {k: np.array(v) for k, v in document[source]["frames"][frame].items()}
                    for source in ("armdyn", "pinocchio")}
        assert recorded["armdyn"]["jacobian"].shape == (count, 6, nv) == (count, 6, 18)
        assert recorded["pinocchio"]["placement"].shape == (count, 4, 4)
        assert recorded["armdyn"]["drift"].shape == (count, 6)
        for s in range(count):
            pin.computeJointJacobians(model, data, q[s])
            pin.framesForwardKinematics(model, data, q[s])
            expected = {"placement": data.oMf[i].homogeneous.copy(),
                        "jacobian": pin.getFrameJacobian(model, data, i, aligned).copy()}
            pin.forwardKinematics(model, data, q[s], dq[s], np.zeros(nv))
            expected["drift"] = pin.getFrameClassicalAcceleration(model, data, i,
                                                                  aligned).vector.copy()
            for quantity, value in expected.items():
                for source in ("armdyn", "pinocchio"):
                    np.testing.assert_allclose(
                        recorded[source][quantity][s], value, rtol=0,
                        atol=1e-12 * max(1.0, np.abs(value).max()),
                        err_msg=f"{source} {frame} {quantity} state {s}")
    # the base link's placement is the base pose: q[:3] and the quaternion
    np.testing.assert_allclose(np.array(document["armdyn"]["frames"]["base_link"]["placement"])
                               [:, :3, 3], q[:, :3], rtol=0, atol=1e-15)


def test_check_compares_the_free_flyer_frames(solo, solo_frames):
    """``check`` of the same URDF passes with each frame's three rows for both libraries; the
    rewrite command repeats the root joint and the frames."""
    result = check_urdf(solo["urdf"], solo_frames["path"])
    assert result.passed, result.message()
    assert len(result.quantities) == 8 + 2 * 3 * len(FRAMES)
    assert {q.quantity for q in result.quantities} >= {"FL_FOOT jacobian", "base_link drift"}
    assert "root_joint='free-flyer'" in result.rewrite and "FL_FOOT" in result.rewrite


def test_a_moved_foot_frame_fails_the_check_on_its_rows(solo, solo_frames, tmp_path):
    """FL_FOOT 1 cm further down its leg, its inertial 1 cm up again: the dynamics are the same
    (the foot's mass stays where it was), FL_FOOT's placement, Jacobian and drift are not, and
    the check fails on exactly those rows of both libraries."""
    text = solo["urdf"].read_text()
    joint = text.index('<joint name="FL_ANKLE"')
    old = 'xyz="0 0.008 -0.16"'
    at = text.index(old, joint)
    text = text[:at] + 'xyz="0 0.008 -0.17"' + text[at + len(old):]
    link = text.index('<link name="FL_FOOT">')
    old = 'xyz="0 0 0.00035767"'
    at = text.index(old, link)
    text = text[:at] + 'xyz="0 0 0.01035767"' + text[at + len(old):]
    urdf = tmp_path / "solo12.urdf"
    urdf.write_text(text)
    result = check_urdf(urdf, solo_frames["path"])
    assert not result.passed
    failed = {(q.quantity, q.source) for q in result.quantities if not q.passed}
    assert failed == {(f"FL_FOOT {quantity}", source)
                      for quantity in ("placement", "jacobian", "drift")
                      for source in ("armdyn", "pinocchio")}, result.message()
    assert "FL_FOOT placement" in result.message()


def test_the_command_line_snapshots_and_checks_a_free_flyer(solo, tmp_path, capsys):
    """``armdyn snapshot URDF --root-joint free-flyer`` says the base and the lengths;
    ``armdyn check URDF`` takes the root joint from the snapshot (exit 0); a check with
    ``--root-joint fixed`` fails (exit 1) and its rewrite command repeats the flag."""
    out = tmp_path / "solo.dyn.json"
    assert cli.main(["snapshot", str(solo["urdf"]), "--root-joint", "free-flyer",
                     "--samples", "1", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "on a free-flyer base, q of 19 and v of 18 entries" in printed
    assert cli.main(["check", str(solo["urdf"]), "--against", str(out)]) == 0
    assert "PASS" in capsys.readouterr().out
    assert cli.main(["check", str(solo["urdf"]), "--against", str(out),
                     "--root-joint", "fixed"]) == 1
    printed = capsys.readouterr().out
    assert "root joint changed" in printed


def test_the_rewrite_hint_of_an_unusable_snapshot_repeats_the_root_joint(solo, tmp_path,
                                                                         capsys):
    """A missing snapshot (root joint given) and a damaged one (root joint recorded): the
    command that writes it again floats the base too."""
    with pytest.raises(SnapshotError, match=r"does not exist.*root_joint='free-flyer'"):
        check_urdf(solo["urdf"], tmp_path / "missing.dyn.json", root_joint="free-flyer")
    damaged = tmp_path / "damaged.dyn.json"
    damaged.write_text(solo["path"].read_text().replace('"samples": 4', '"samples": 5'))
    with pytest.raises(SnapshotError, match=r"checksum.*root_joint='free-flyer'"):
        check_urdf(solo["urdf"], damaged)
    assert cli.main(["check", str(solo["urdf"]), "--against", str(damaged)]) == 3
    assert "armdyn snapshot" in (err := capsys.readouterr().err) and \
        "--root-joint free-flyer" in err, err


def test_the_command_line_records_and_checks_free_flyer_frames(solo, tmp_path, capsys):
    """``armdyn snapshot URDF --root-joint free-flyer --frames FL_FOOT`` writes the frame
    (exit 0, named in the summary); ``armdyn check`` compares it (exit 0, its rows PASS)."""
    out = tmp_path / "solo.dyn.json"
    assert cli.main(["snapshot", str(solo["urdf"]), "--root-joint", "free-flyer",
                     "--frames", "FL_FOOT", "--samples", "0", "-o", str(out)]) == 0
    assert "frames FL_FOOT" in capsys.readouterr().out
    assert json.loads(out.read_text())["inputs"]["frames"] == ["FL_FOOT"]
    assert cli.main(["check", str(solo["urdf"]), "--against", str(out), "--json",
                     str(tmp_path / "check.json")]) == 0
    report = json.loads((tmp_path / "check.json").read_text())
    assert "FL_FOOT jacobian" in json.dumps(report), report
