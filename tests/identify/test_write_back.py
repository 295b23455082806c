"""Identified parameters written back: URDF + joint-terms file, reloaded by armdyn and Pinocchio."""

from __future__ import annotations

import difflib
import re
import warnings

import numpy as np
import pytest
from pinocchio_truth import TERMS, true_parameters

import armdyn
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.errors import InputError
from armdyn.identification.consistent import fit_consistent
from armdyn.identification.write_back import WriteBackWarning, write_identified
from armdyn.urdf.joint_terms_file import JOINT_TERMS_FORMAT
from conftest import arm_of, random_states, urdf_path

# Both sides are exact in double precision; the numbers are written with repr (17 digits).
RELOAD_RTOL = 1e-10
NO_TERMS = {"armature": 0.0, "viscous": 0.0, "coulomb": 0.0}

# A small arm written the way people write URDF: comments (one with a link in it), single and
# double quotes, a rotated inertial frame, a link without <inertial> and one self-closing, both
# with a fixed child merged into their body, a joint with <dynamics damping> only, one without.
HAND_WRITTEN = """<?xml version="1.0"?>
<!-- hand written; <link name="not_a_link"/> is only a comment -->
<robot name='hand_written'>
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>  <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>  <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
    <dynamics damping='0.1'/>
  </joint>
  <link name="l1">
    <inertial>
      <origin rpy="0.3 -0.2 0.7" xyz="0.01 0.02 0.15"/>   <!-- rotated inertial frame -->
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
  </joint>
  <link name="l2">
    <visual><geometry><box size="0.1 0.1 0.3"/></geometry></visual>
  </link>
  <joint name="l2_flange" type="fixed">
    <parent link="l2"/><child link="l2_heavy"/>
    <origin xyz="0.25 0 0" rpy="0 0.4 0"/>
  </joint>
  <link name="l2_heavy">
    <inertial>
      <mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="l2_heavy"/><child link="l3"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="0.2" effort="50" velocity="1"/>
  </joint>
  <link name="l3"/>
  <joint name="tool_mount" type="fixed">
    <parent link="l3"/><child link="tool"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0.02 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/>
    </inertial>
  </link>
</robot>
"""
# Changed by the write-back, and nowhere else: inertial numbers and <dynamics>.
EDITED = re.compile(r"^\s*(<mass |<origin |<inertia |<dynamics |<inertial>|</inertial>|"
                    r"<link name=\"l3\"/?>|</link>)")


def _identified(arm, seed=0):
    """Physical values of a perturbed arm (the truth of the identification tests)."""
    return true_parameters(arm, np.random.default_rng(seed))


def _reloaded_torques(out, sidecar, arm, q, dq, ddq):
    """(armdyn's τ, Pinocchio's τ) of the written URDF and joint-terms file (armdyn's on the
    NumPy backend: the same derivation, without a C build of every file written, ~4 s of gcc
    for the Panda; what is checked is the files)."""
    again = armdyn.load_urdf(out, tip=arm.chain.tip, joint_terms_file=sidecar)
    ours = again.dynamics(backend="numpy", joint_terms=TERMS).tau(q, dq, ddq)
    reference = PinocchioReference(again)
    model = reference.model
    index = [model.joints[joint_id(model, name, again.source)].idx_v
             for name in again.joint_names]
    model.armature[index] = again.file_joint_terms["armature"]
    # Pinocchio reads <dynamics damping friction> itself (model.damping, model.friction).
    viscous, coulomb = model.damping[index].copy(), model.friction[index].copy()
    rigid = np.array([reference.tau(*state) for state in zip(q, dq, ddq)])
    return ours, rigid + viscous * dq + coulomb * np.sign(dq)


def _check_round_trip(arm, values, names, out, source=None):
    sidecar = write_identified(source, out, arm, values, names)
    assert sidecar == out.with_name(out.stem + ".joint_terms.toml") and sidecar.exists()
    q, dq, ddq = random_states(arm, 40, seed=9)
    expected = (arm.dynamics().regressor(q, dq, ddq, columns=TERMS) @ values)
    ours, pinocchio = _reloaded_torques(out, sidecar, arm, q, dq, ddq)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(ours, expected, rtol=0, atol=RELOAD_RTOL * scale)
    np.testing.assert_allclose(pinocchio, expected, rtol=0, atol=RELOAD_RTOL * scale)
    return sidecar


def _changed_lines(before: str, after: str) -> list[str]:
    return [line[1:] for line in difflib.unified_diff(before.splitlines(), after.splitlines(),
                                                      lineterm="", n=0)
            if line[:1] in "+-" and not line.startswith(("+++", "---"))]


def test_ur5_consistent_fit_round_trip(tmp_path):
    """Fit → URDF + joint-terms file → armdyn and Pinocchio give Y·values; little else changes."""
    arm = arm_of("ur5")
    prior, names = arm.inertial_parameters(NO_TERMS)
    q, dq, ddq = random_states(arm, 200, seed=8)
    Y = arm.dynamics().regressor(q, dq, ddq, columns=TERMS).reshape(-1, len(names))
    fit = fit_consistent(Y, Y @ _identified(arm), names, prior)
    out = tmp_path / "identified.urdf"
    sidecar = _check_round_trip(arm, fit.values, names, out, urdf_path("ur5"))
    changed = _changed_lines(urdf_path("ur5").read_text(), out.read_text())
    assert changed and all(EDITED.match(line) for line in changed), changed
    assert f'format = "{JOINT_TERMS_FORMAT}"' in sidecar.read_text()


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_hand_written_urdf_keeps_every_other_byte(tmp_path, newline):
    """Inserted <inertial> and <dynamics>, a rotated inertial frame, merged links, CRLF."""
    source = tmp_path / "arm.urdf"
    source.write_bytes(HAND_WRITTEN.replace("\n", newline).encode())
    arm = armdyn.load_urdf(source)
    prior, names = arm.inertial_parameters(NO_TERMS)
    values = _identified(arm, seed=2)
    values[10:30] = prior[10:30] * 1.2  # heavier bodies 2, 3: their child links take the rest
    out = tmp_path / "identified.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("error", WriteBackWarning)  # every difference is physical
        _check_round_trip(arm, values, names, out, source)
    before, after = source.read_bytes().decode(), out.read_bytes().decode()
    assert after.count("\r\n") == (after.count("\n") if newline == "\r\n" else 0)
    changed = _changed_lines(before, after)
    assert all(EDITED.match(line) for line in changed), changed
    again = armdyn.load_urdf(out)
    for link in ("l2_heavy", "tool"):  # the merged links keep their own values
        assert after.count(f'<link name="{link}">') == 1
    assert [part.inertia.mass for part in again.chain.bodies[1].parts] == pytest.approx(
        [0.3, 1.5], rel=1e-12)
    assert "<!-- rotated inertial frame -->" in after and 'rpy="0.3 -0.2 0.7"' in after


def test_panda_hand_and_fingers(tmp_path):
    """Panda, fingers locked: the hand keeps its links; a body too light for them is folded."""
    arm = arm_of("panda")
    prior, names = arm.inertial_parameters(NO_TERMS)
    values = np.concatenate([prior[:70], np.full(7, 0.02), np.full(7, 0.3), np.full(7, 0.6)])
    last = slice(60, 70)
    values[last] *= 1.1  # the whole last body 10 % heavier: its child link takes the difference
    with warnings.catch_warnings():
        warnings.simplefilter("error", WriteBackWarning)
        _check_round_trip(arm, values, names, tmp_path / "heavier.urdf", urdf_path("panda"))
    hand = '<link name="panda_hand">'
    source = urdf_path("panda").read_text()
    assert _block(source, hand) == _block((tmp_path / "heavier.urdf").read_text(), hand)
    values[last] = prior[last] * 0.5  # lighter than hand and fingers together: folded
    with pytest.warns(WriteBackWarning, match="panda_link7.*panda_hand"):
        _check_round_trip(arm, values, names, tmp_path / "lighter.urdf", urdf_path("panda"))
    folded = armdyn.load_urdf(tmp_path / "lighter.urdf", tip="panda_hand")
    assert {part.link: part.inertia.mass for part in folded.chain.bodies[-1].parts}[
        "panda_hand"] == 0.0


def _block(text: str, start: str) -> str:
    begin = text.index(start)
    return text[begin:text.index("</link>", begin)]


def test_refuses_non_physical_values_and_another_file(tmp_path):
    """A non-physical body or a file other than the arm's: one line, nothing written."""
    arm = arm_of("planar_2r")
    values, names = arm.inertial_parameters()
    bad = values.copy()
    bad[10] = -1.0
    out = tmp_path / "out.urdf"
    with pytest.raises(InputError, match="not physical.*consistent"):
        write_identified(None, out, arm, bad, names)
    with pytest.raises(InputError, match="is not the URDF"):
        write_identified(urdf_path("pendulum"), out, arm, values, names)
    assert not out.exists()
    assert write_identified(None, out, arm, values, names) is None  # no armature: no file
    np.testing.assert_allclose(armdyn.load_urdf(out).inertial_parameters()[0], values,
                               rtol=1e-12)


def _sidecar(tmp_path, text):
    path = tmp_path / "arm.joint_terms.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(("text", "match"), [
    ("format = 'armdyn.joint_terms/1'\n[armature\n", "cannot read"),
    ("format = 'armdyn.joint_terms/9'\n", "format = 'armdyn.joint_terms/9'"),
    ("format = 'armdyn.joint_terms/1'\nviscous = 1\n", "unknown key 'viscous'"),
    ("format = 'armdyn.joint_terms/1'\n[armature]\nelbow = 0.1\n", r"armature\.elbow = 0\.1"),
    ("format = 'armdyn.joint_terms/1'\n[armature]\njoint1 = -0.1\n", r"joint1 = -0\.1.*>= 0"),
    ("format = 'armdyn.joint_terms/1'\n[armature]\njoint1 = 'big'\n", "joint1 = 'big'"),
    ("format = 'armdyn.joint_terms/1'\n[armature]\njoint1 = nan\n", "joint1 = nan"),
    ("format = 'armdyn.joint_terms/1'\n[offset]\njoint1 = 0.1\n",
     r"\[offset\] in format 'armdyn.joint_terms/1'"),
    ("format = 'armdyn.joint_terms/2'\n[offset]\njoint1 = 'big'\n",
     r"offset\.joint1 = 'big': give a finite number \(N·m or N\)"),
    ("format = 'armdyn.joint_terms/2'\n[drive_gains]\njoint2 = 0.0\n",
     r"drive_gains\.joint2 = 0\.0: give a finite number other than 0"),
    ("format = 'armdyn.joint_terms/2'\n[offset]\nelbow = 0.1\n", r"offset\.elbow = 0\.1"),
])
def test_bad_joint_terms_file_is_one_line(tmp_path, text, match):
    """Each problem of a joint-terms file: one InputError line naming the file and the key."""
    path = _sidecar(tmp_path, text)
    with pytest.raises(InputError, match=match) as caught:
        armdyn.load_urdf(urdf_path("planar_2r"), joint_terms_file=path)
    assert str(path) in str(caught.value) and "\n" not in str(caught.value)


def test_joint_terms_file_gives_armature_when_asked(tmp_path):
    """The file's armature enters a model asking for it; without the file, armature is refused."""
    path = _sidecar(tmp_path, "format = 'armdyn.joint_terms/1'\n[armature]\njoint2 = 0.25\n")
    arm = armdyn.load_urdf(urdf_path("planar_2r"), joint_terms_file=path)
    assert arm.joint_terms("armature").armature == (0.0, 0.25)
    assert arm.joint_terms(None).armature is None
    rigid = arm.dynamics().M(np.zeros(2))
    np.testing.assert_allclose(arm.dynamics(joint_terms="armature").M(np.zeros(2)),
                               rigid + np.diag([0.0, 0.25]), rtol=1e-14)
    with pytest.raises(InputError, match="joint_terms_file"):
        armdyn.load_urdf(urdf_path("planar_2r")).joint_terms("armature")


def test_joint_terms_file_2_reads_offset_and_drive_gains(tmp_path):
    """Format 2: [offset] (a negative bias too) and [drive_gains] (a joint left out: NaN)."""
    path = _sidecar(tmp_path, "format = 'armdyn.joint_terms/2'\n[armature]\njoint2 = 0.25\n"
                              "[offset]\njoint1 = -0.13\n[drive_gains]\njoint2 = -0.77\n")
    terms = armdyn.load_urdf(urdf_path("planar_2r"), joint_terms_file=path).file_joint_terms
    assert terms["armature"] == (0.0, 0.25) and terms["offset"] == (-0.13, 0.0)
    assert np.isnan(terms["drive_gains"][0]) and terms["drive_gains"][1] == -0.77


def test_xacro_source_writes_its_expansion(tmp_path):
    """A .xacro file's macros cannot be edited number by number: its expansion is written."""
    source = urdf_path("planar_2r").parent.parent / "tests" / "data" / "two_link.urdf.xacro"
    arm = armdyn.load_urdf(source)
    prior, names = arm.inertial_parameters(NO_TERMS)
    values = prior + np.concatenate([prior[:20] * 0.1, [0.01, 0.02, 0.1, 0.2, 0.3, 0.4]])
    out = tmp_path / "identified.urdf"
    _check_round_trip(arm, values, names, out, source)
    assert b"<xacro:" not in out.read_bytes() and out.read_bytes().startswith(b"<?xml")
