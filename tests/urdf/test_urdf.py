"""URDF import: what a URDF means (checked against Pinocchio), and every way it can be wrong.

Import features are built as small inline URDFs and compared body by body with
Pinocchio's model of the same text (reduced to the chain with
``pinocchio.buildReducedModel`` at the neutral configuration, which is what armdyn's
locking at 0 means): masses, centres of mass and inertias in the joint frames,
joint placements, and forward kinematics at a random configuration (which also pins
the axes and the continuous-joint convention). Real robots of example-robot-data
get the same comparison. Bad input is a table of inline URDFs, each with the error
class it must raise and a regular expression its message must match.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.errors import (
    ArmdynWarning,
    ChainSelectionError,
    UnsupportedJointError,
    URDFAxisError,
    URDFError,
    URDFInertiaError,
    URDFSecurityError,
    URDFStructureError,
    URDFSyntaxError,
    URDFValueError,
)
from armdyn.urdf import chain_from_string, robot_urdf
from conftest import LOCAL_ARMS, REAL_ARMS, arm_of, urdf_path

# The source name given to chain_from_string; errors must report it as their .path.
SOURCE = "inline_test_arm.urdf"
# Both sides compute in double precision from the same numbers; only the order of the
# sums (merging links, composing placements) differs, so round-off is ~1e-15.
ATOL = 1e-12
# The real URDFs print 6-9 digits and hold masses up to ~20 kg: same round-off argument.
REAL_ATOL = 1e-10

# ---------------------------------------------------------------------------- URDF builders


def tensor(ixx=0.02, ixy=0.001, ixz=-0.002, iyy=0.03, iyz=0.0015, izz=0.025) -> str:
    """The attributes of an <inertia> element (a full, valid tensor by default); None omits one."""
    values = {"ixx": ixx, "ixy": ixy, "ixz": ixz, "iyy": iyy, "iyz": iyz, "izz": izz}
    return " ".join(f'{key}="{value}"' for key, value in values.items() if value is not None)


def link(name, mass=1.0, com="0 0 0", rpy="0 0 0", inertia=None, origin=True) -> str:
    """A <link>; ``mass=None`` gives one without <inertial>, ``origin=False`` one without its
    <origin>."""
    if mass is None:
        return f'<link name="{name}"/>'
    origin_xml = f'<origin xyz="{com}" rpy="{rpy}"/>' if origin else ""
    return (f'<link name="{name}"><inertial>{origin_xml}<mass value="{mass}"/>'
            f'<inertia {inertia if inertia is not None else tensor()}/></inertial></link>')


def joint(name, parent, child, type="revolute", xyz="0 0 0.1", rpy="0 0 0", axis="0 0 1",
          origin=True, extra="") -> str:
    """A <joint>; limits as the type needs them, no axis for fixed joints."""
    parts = [f'<parent link="{parent}"/>', f'<child link="{child}"/>']
    if origin:
        parts.append(f'<origin xyz="{xyz}" rpy="{rpy}"/>')
    if type != "fixed" and axis is not None:
        parts.append(f'<axis xyz="{axis}"/>')
    if type in ("revolute", "prismatic"):
        parts.append('<limit lower="-2" upper="2" effort="10" velocity="3"/>')
    elif type == "continuous":
        parts.append('<limit effort="10" velocity="3"/>')
    parts.append(extra)
    return f'<joint name="{name}" type="{type}">{"".join(parts)}</joint>'


def robot(*elements, name="test_arm") -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(elements) + "\n</robot>\n"


# A valid two-link arm; bad-input cases add a defective "elbow" joint or "forearm" link to it.
ARM = (
    link("base", mass=1.5, com="0 0 0.05"),
    joint("shoulder", "base", "upper_arm", xyz="0 0 0.2"),
    link("upper_arm", mass=2.0, com="0.1 0 0.02"),
)


def arm_with(*elements) -> str:
    return robot(*ARM, *elements)


def three_joint_arm(**overrides) -> list[str]:
    """Base, shoulder (revolute), upper_arm, elbow (revolute), forearm, wrist (revolute), hand.

    ``overrides`` replaces elements by name, e.g. ``elbow=joint(...)``.
    """
    elements = {
        "base": link("base", mass=3.0, com="0 0 0.05"),
        "shoulder": joint("shoulder", "base", "upper_arm", xyz="0 0 0.3", rpy="0 0 0.2"),
        "upper_arm": link("upper_arm", mass=2.0, com="0.15 0.01 0", rpy="0.1 0.2 0.3"),
        "elbow": joint("elbow", "upper_arm", "forearm", xyz="0.3 0 0.05", rpy="1.5707963 0 0",
                       axis="0 1 0"),
        "forearm": link("forearm", mass=1.2, com="0.1 0 0"),
        "wrist": joint("wrist", "forearm", "hand", xyz="0.25 0.01 0", rpy="0.2 -0.1 0.4",
                       axis="1 0 0"),
        "hand": link("hand", mass=0.5, com="0.02 0 0.01",
                     inertia=tensor(0.003, 0.0001, 0.0002, 0.004, -0.0003, 0.005)),
    }
    elements.update(overrides)
    return list(elements.values())


# ---------------------------------------------------------------------------- independent maths


def rpy_matrix(roll, pitch, yaw) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                              np.cos(yaw), np.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotation_about(axis, angle) -> np.ndarray:
    """Rodrigues' formula for a unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def joint_poses(chain, q):
    """World pose (R, p) of every joint frame after its motion, from the chain's own data."""
    poses = []
    for i, (joint_, angle) in enumerate(zip(chain.joints, q, strict=True)):
        parent = chain.parent(i)
        rotation, translation = (poses[parent] if parent >= 0
                                 else (chain.base_rotation, chain.base_translation))
        translation = translation + rotation @ joint_.origin_translation
        rotation = rotation @ joint_.origin_rotation
        if joint_.is_revolute:
            rotation = rotation @ rotation_about(joint_.axis, angle)
        else:
            translation = translation + rotation @ (joint_.axis * angle)
        poses.append((rotation, translation))
    return poses


# ---------------------------------------------------------------------------- Pinocchio oracle


def pinocchio_model(text, chain):
    """Pinocchio's model of the URDF text, reduced to the chain (other joints locked at 0)."""
    model = pin.buildModelFromXML(text)
    locked = [model.getJointId(name) for name in chain.locked_joints]
    if locked:
        model = pin.buildReducedModel(model, locked, pin.neutral(model))
    return model


def pinocchio_configuration(model, chain, q):
    """Pinocchio's q for the chain angles q: by joint name; continuous joints as (cos, sin)."""
    config = pin.neutral(model)
    for name, angle in zip(chain.joint_names, q, strict=True):
        joint_model = model.joints[model.getJointId(name)]
        if joint_model.nq == 2:
            config[joint_model.idx_q:joint_model.idx_q + 2] = np.cos(angle), np.sin(angle)
        else:
            config[joint_model.idx_q] = angle
    return config


def assert_matches_pinocchio(chain, model, atol=ATOL, seed=0):
    """Joint names, every body's inertia, every placement and the kinematics agree."""
    assert list(model.names)[1:] == chain.joint_names
    for i, (joint_, body) in enumerate(zip(chain.joints, chain.bodies, strict=True)):
        jid = model.getJointId(joint_.name)
        expected = model.inertias[jid]
        what = f"{chain.source} body {i} ({joint_.name})"
        np.testing.assert_allclose(body.inertia.mass, expected.mass, atol=atol, err_msg=what)
        np.testing.assert_allclose(body.inertia.com, expected.lever, atol=atol, err_msg=what)
        np.testing.assert_allclose(body.inertia.inertia, expected.inertia, atol=atol,
                                   err_msg=what)
        rotation, translation = joint_.origin_rotation, joint_.origin_translation
        if chain.parent(i) < 0:  # Pinocchio's world is the root link; armdyn's sit in the base
            translation = chain.base_rotation @ translation + chain.base_translation
            rotation = chain.base_rotation @ rotation
        placement = model.jointPlacements[jid]
        np.testing.assert_allclose(rotation, placement.rotation, atol=atol, err_msg=what)
        np.testing.assert_allclose(translation, placement.translation, atol=atol, err_msg=what)

    q = np.random.default_rng(seed).uniform(-1.5, 1.5, chain.dof)
    data = model.createData()
    pin.forwardKinematics(model, data, pinocchio_configuration(model, chain, q))
    for joint_, (rotation, translation) in zip(chain.joints, joint_poses(chain, q), strict=True):
        pose = data.oMi[model.getJointId(joint_.name)]
        np.testing.assert_allclose(rotation, pose.rotation, atol=atol, err_msg=joint_.name)
        np.testing.assert_allclose(translation, pose.translation, atol=atol, err_msg=joint_.name)


def check_against_pinocchio(text, base=None, tip=None):
    """Load ``text`` with armdyn, compare with Pinocchio, and return the chain."""
    chain = chain_from_string(text, base=base, tip=tip, source=SOURCE)
    assert_matches_pinocchio(chain, pinocchio_model(text, chain))
    return chain


# ---------------------------------------------------------------------------- import features


def test_three_joint_arm_matches_pinocchio():
    """A plain revolute arm with rotated joint origins and inertial frames matches Pinocchio."""
    chain = check_against_pinocchio(robot(*three_joint_arm()))
    assert chain.joint_names == ["shoulder", "elbow", "wrist"]
    assert [body.links for body in chain.bodies] == [("upper_arm",), ("forearm",), ("hand",)]
    assert (chain.root, chain.base, chain.tip) == ("base", "base", "hand")
    assert chain.locked_joints == ()
    assert chain.source == SOURCE and chain.robot_name == "test_arm"


def test_continuous_joint():
    """A continuous joint has no position limits, keeps its effort limit, and is Pinocchio's
    nq = 2 (cos, sin) joint."""
    text = robot(*three_joint_arm(elbow=joint("elbow", "upper_arm", "forearm", type="continuous",
                                              xyz="0.3 0 0.05", axis="0 1 0")))
    chain = check_against_pinocchio(text)
    elbow = chain.joints[1]
    assert (elbow.type, elbow.lower, elbow.upper) == ("continuous", None, None)
    assert (elbow.effort, elbow.velocity) == (10.0, 3.0)
    assert elbow.is_revolute
    model = pin.buildModelFromXML(text)
    assert (model.joints[model.getJointId("elbow")].nq, model.nq, model.nv) == (2, 4, 3)


def test_rotated_inertial_frame_with_full_tensor():
    """The tensor of a rotated <inertial> frame is R I Rᵀ in the link frame, as in Pinocchio."""
    rpy = (0.3, -0.4, 1.1)
    values = {"ixx": 0.05, "ixy": 0.004, "ixz": -0.006, "iyy": 0.04, "iyz": 0.003, "izz": 0.03}
    forearm = link("forearm", mass=1.7, com="0.12 -0.03 0.02", rpy=" ".join(map(str, rpy)),
                   inertia=tensor(**values))
    chain = check_against_pinocchio(robot(*three_joint_arm(forearm=forearm)))
    given = np.array([[values["ixx"], values["ixy"], values["ixz"]],
                      [values["ixy"], values["iyy"], values["iyz"]],
                      [values["ixz"], values["iyz"], values["izz"]]])
    rotation = rpy_matrix(*rpy)
    inertia = chain.bodies[1].inertia
    np.testing.assert_allclose(inertia.inertia, rotation @ given @ rotation.T, atol=ATOL)
    np.testing.assert_allclose(inertia.com, [0.12, -0.03, 0.02], atol=ATOL)
    assert inertia.mass == 1.7


def test_massive_fixed_side_branch_is_merged():
    """A camera on a fixed joint off a middle link adds its mass, com and inertia to that body."""
    text = robot(*three_joint_arm(), joint("camera_mount", "upper_arm", "camera", type="fixed",
                                           xyz="0.1 -0.05 0.08", rpy="0.4 0.7 -0.9"),
                 link("camera", mass=0.7, com="0.01 0.02 -0.03", rpy="0.2 0 0.5",
                      inertia=tensor(0.001, 0.0001, 0.0, 0.002, 0.0002, 0.0015)))
    chain = check_against_pinocchio(text, tip="hand")
    body = chain.bodies[0]
    assert body.links == ("upper_arm", "camera")
    np.testing.assert_allclose(body.inertia.mass, 2.0 + 0.7, atol=ATOL)
    # The merged com by hand: the camera's com carried through the mount's pose.
    camera_com = rpy_matrix(0.4, 0.7, -0.9) @ [0.01, 0.02, -0.03] + [0.1, -0.05, 0.08]
    expected_com = (2.0 * np.array([0.15, 0.01, 0.0]) + 0.7 * camera_com) / 2.7
    np.testing.assert_allclose(body.inertia.com, expected_com, atol=ATOL)
    assert chain.joint_names == ["shoulder", "elbow", "wrist"]


def test_fixed_side_branch_does_not_make_the_default_tip_ambiguous():
    """A camera on a fixed joint off a middle link is not an actuated path: the default tip is
    still the end of the arm."""
    text = robot(*three_joint_arm(), joint("camera_mount", "upper_arm", "camera", type="fixed"),
                 link("camera", mass=0.7))
    assert chain_from_string(text, source=SOURCE).tip == "hand"


def test_prismatic_joint_with_unnormalised_axis():
    """A prismatic axis "0 2 0" is normalised to (0, 1, 0) with an ArmdynWarning, as Pinocchio
    does."""
    text = robot(*three_joint_arm(elbow=joint("elbow", "upper_arm", "forearm", type="prismatic",
                                              xyz="0.3 0 0.05", axis="0 2 0")))
    with pytest.warns(ArmdynWarning, match="elbow.*normalised"):
        chain = check_against_pinocchio(text)
    elbow = chain.joints[1]
    assert elbow.type == "prismatic" and not elbow.is_revolute
    np.testing.assert_array_equal(elbow.axis, [0.0, 1.0, 0.0])
    assert (elbow.lower, elbow.upper) == (-2.0, 2.0)


def test_joint_order_in_file_does_not_matter():
    """Joints and links listed in reverse in the XML give the same chain, in tree order."""
    elements = three_joint_arm()
    forward = chain_from_string(robot(*elements), source=SOURCE)
    backward = check_against_pinocchio(robot(*elements[::-1]))
    assert backward.joint_names == ["shoulder", "elbow", "wrist"]
    for a, b in zip(forward.joints, backward.joints, strict=True):
        np.testing.assert_array_equal(a.origin_rotation, b.origin_rotation)
        np.testing.assert_array_equal(a.origin_translation, b.origin_translation)
    for a, b in zip(forward.bodies, backward.bodies, strict=True):
        assert a.links == b.links
        np.testing.assert_array_equal(a.inertia.inertia, b.inertia.inertia)


def test_missing_joint_origin_is_identity():
    """A joint without <origin> sits exactly at its parent's frame."""
    chain = check_against_pinocchio(robot(*three_joint_arm(
        elbow=joint("elbow", "upper_arm", "forearm", axis="0 1 0", origin=False))))
    np.testing.assert_array_equal(chain.joints[1].origin_rotation, np.eye(3))
    np.testing.assert_array_equal(chain.joints[1].origin_translation, np.zeros(3))


def test_missing_inertial_is_massless_link():
    """A link without <inertial> has no mass; an <inertial> without <origin> is at the link
    frame."""
    chain = check_against_pinocchio(robot(*three_joint_arm(
        forearm=link("forearm", mass=None),
        hand=link("hand", mass=0.5, inertia=tensor(0.003, 0.0, 0.0, 0.004, 0.0, 0.005),
                  origin=False))))
    assert chain.bodies[1].inertia.mass == 0.0
    np.testing.assert_array_equal(chain.bodies[1].inertia.inertia, np.zeros((3, 3)))
    np.testing.assert_array_equal(chain.bodies[2].inertia.com, np.zeros(3))
    np.testing.assert_array_equal(chain.bodies[2].inertia.inertia,
                                  np.diag([0.003, 0.004, 0.005]))


def test_missing_axis_defaults_to_x():
    """A joint without <axis> turns about x, the URDF default (as in Pinocchio)."""
    chain = check_against_pinocchio(robot(*three_joint_arm(
        elbow=joint("elbow", "upper_arm", "forearm", xyz="0.3 0 0.05", axis=None))))
    np.testing.assert_array_equal(chain.joints[1].axis, [1.0, 0.0, 0.0])


def test_massless_last_body_warns():
    """A chain whose last body has no mass warns: its joint has no effect on the dynamics."""
    with pytest.warns(ArmdynWarning, match="hand"):
        chain = chain_from_string(robot(*three_joint_arm(hand=link("hand", mass=None))),
                                  source=SOURCE)
    assert chain.bodies[-1].inertia.mass == 0.0


def gripper_robot(mimic: str) -> str:
    """An arm ending in a hand with two prismatic fingers; the right one carries ``mimic``."""
    return robot(
        *three_joint_arm(),
        joint("left_finger_joint", "hand", "left_finger", type="prismatic", xyz="0 0.02 0.05",
              axis="0 1 0"),
        link("left_finger", mass=0.05, com="0 0.01 0.02"),
        joint("right_finger_joint", "hand", "right_finger", type="prismatic", xyz="0 -0.02 0.05",
              axis="0 -1 0", extra=mimic),
        link("right_finger", mass=0.05, com="0 -0.01 0.02"),
    )


def test_mimic_joint_off_the_chain_is_locked():
    """A mimic finger off the chain is locked at 0 and its mass merged into the hand."""
    chain = check_against_pinocchio(gripper_robot('<mimic joint="left_finger_joint"/>'),
                                    tip="hand")
    assert chain.joint_names == ["shoulder", "elbow", "wrist"]
    assert chain.locked_joints == ("left_finger_joint", "right_finger_joint")
    assert chain.bodies[-1].links == ("hand", "left_finger", "right_finger")
    np.testing.assert_allclose(chain.total_mass, 2.0 + 1.2 + 0.5 + 0.1, atol=ATOL)


def test_base_below_the_root():
    """A base below the root is placed through the (locked) joints above it; what hangs off
    the base does not move with the chain."""
    text = robot(*three_joint_arm())
    chain = check_against_pinocchio(text, base="upper_arm")
    assert chain.joint_names == ["elbow", "wrist"]
    assert chain.locked_joints == ("shoulder",)
    np.testing.assert_allclose(chain.base_translation, [0.0, 0.0, 0.3], atol=ATOL)
    np.testing.assert_allclose(chain.base_rotation, rpy_matrix(0, 0, 0.2), atol=ATOL)
    np.testing.assert_allclose(chain.total_mass, 1.2 + 0.5, atol=ATOL)


# ---------------------------------------------------------------------------- real robots


@pytest.mark.parametrize("name", [*LOCAL_ARMS, *REAL_ARMS])
def test_robot_file_matches_pinocchio(name):
    """Joint names, total mass and every body and placement agree with Pinocchio's (reduced)
    model."""
    chain = arm_of(name).chain
    model = pinocchio_model(urdf_path(name).read_text(), chain)
    chain_ids = [model.getJointId(joint_name) for joint_name in chain.joint_names]
    np.testing.assert_allclose(chain.total_mass, sum(model.inertias[i].mass for i in chain_ids),
                               atol=REAL_ATOL)
    assert_matches_pinocchio(chain, model, atol=REAL_ATOL)


def test_panda_hand_chain():
    """Panda to panda_hand: joints 1..7, fingers locked and merged into the last body, so the
    chain carries all the mass Pinocchio's full model moves."""
    arm = armdyn.load_urdf(robot_urdf("panda"), tip="panda_hand")
    chain = arm.chain
    assert chain.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    assert chain.locked_joints == ("panda_finger_joint1", "panda_finger_joint2")
    assert {"panda_hand", "panda_leftfinger", "panda_rightfinger"} <= set(chain.bodies[-1].links)
    full = pin.buildModelFromUrdf(str(robot_urdf("panda")))
    moving_mass = sum(inertia.mass for inertia in list(full.inertias)[1:])  # [0]: the world
    np.testing.assert_allclose(chain.total_mass, moving_mass, atol=REAL_ATOL)


def test_panda_without_tip_is_the_whole_tree():
    """Without a tip Panda is its arm and both fingers, in Pinocchio's order and placements."""
    chain = armdyn.load_urdf(robot_urdf("panda")).chain
    model = pin.buildModelFromUrdf(str(robot_urdf("panda")))
    assert_matches_pinocchio(chain, model)
    assert chain.joint_names[-2:] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert chain.parents == (-1, 0, 1, 2, 3, 4, 5, 6, 6) and not chain.is_serial
    assert chain.tips == ("panda_leftfinger", "panda_rightfinger")
    assert chain.locked_joints == ()


BAXTER_RIGHT_ARM = ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1",
                    "right_w2"]


@pytest.mark.parametrize("base, tip", [("right_arm_mount", "right_wrist"),
                                       ("torso", "right_gripper")])
def test_baxter_right_arm(base, tip):
    """Baxter's right arm from a chosen base to a chosen tip is its 7 joints, the rest locked,
    and matches Pinocchio's reduced model."""
    path = robot_urdf("baxter")
    chain = armdyn.load_urdf(path, base=base, tip=tip).chain
    assert chain.joint_names == BAXTER_RIGHT_ARM
    assert (chain.base, chain.tip, chain.root) == (base, tip, "base")
    assert "left_s0" in chain.locked_joints and "r_gripper_r_finger_joint" in chain.locked_joints
    model = pinocchio_model(path.read_text(), chain)
    chain_mass = sum(model.inertias[model.getJointId(name)].mass for name in BAXTER_RIGHT_ARM)
    np.testing.assert_allclose(chain.total_mass, chain_mass, atol=REAL_ATOL)
    assert_matches_pinocchio(chain, model, atol=REAL_ATOL)


# ---------------------------------------------------------------------------- the user's input


def test_loading_leaves_the_file_unchanged():
    """armdyn reads the user's file without touching it, and keeps its exact bytes."""
    path = robot_urdf("ur5")
    before, mtime = path.read_bytes(), path.stat().st_mtime_ns
    arm = armdyn.load_urdf(path)
    assert path.read_bytes() == before and path.stat().st_mtime_ns == mtime
    assert arm.urdf_bytes == before
    assert arm.source == str(path) and arm.chain.source == str(path)


def test_urdf_bytes_are_not_normalised(tmp_path):
    """CRLF line endings, a byte-order mark and comments are kept in urdf_bytes as given."""
    text = robot("<!-- a comment the user wrote -->", *three_joint_arm()).replace("\n", "\r\n")
    data = b"\xef\xbb\xbf" + text.encode()
    path = tmp_path / "crlf.urdf"
    path.write_bytes(data)
    arm = armdyn.load_urdf(path)
    assert arm.urdf_bytes == data and path.read_bytes() == data
    assert arm.joint_names == ["shoulder", "elbow", "wrist"]


# ---------------------------------------------------------------------------- bad input

DOCUMENT = arm_with()
FOREARM = link("forearm", mass=1.0)


def elbow(**kwargs) -> str:
    """The joint a bad case adds to ARM: upper_arm → forearm, with ``kwargs`` for joint()."""
    return joint("elbow", "upper_arm", "forearm", **kwargs)


def with_doctype(declarations: str, use: str) -> str:
    """ARM behind a DOCTYPE with ``declarations``; ``use`` is where the payload entity is used."""
    name = "&payload;" if use == "attribute" else "test_arm"
    text = "&payload;" if use == "text" else ""
    return ('<?xml version="1.0"?>\n<!DOCTYPE robot [\n' + declarations + ']>\n'
            f'<robot name="{name}">' + "".join(ARM) + f"<material name='m'>{text}</material>"
            "</robot>\n")


# Nine levels of ten references each: 10⁹ "lol"s if anything expanded it.
LAUGHS = ('<!ENTITY lol0 "lol">\n'
          + "".join(f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">\n' for i in range(1, 10))
          + '<!ENTITY payload "&lol9;">\n')
PASSWD = '<!ENTITY payload SYSTEM "file:///etc/passwd">\n'
BILLION_LAUGHS = with_doctype(LAUGHS, use="text")
EXTERNAL_ENTITY = with_doctype(PASSWD, use="text")

# id: (URDF text, the exact error class, a regular expression the message matches).
BAD_URDFS = {
    # ---- not XML, not a URDF, or dangerous
    "truncated": (DOCUMENT[: len(DOCUMENT) // 2], URDFSyntaxError, r"malformed at line \d+"),
    "no-closing-robot": (DOCUMENT.replace("</robot>", ""), URDFSyntaxError, "malformed at line"),
    "unclosed-tag": (DOCUMENT.replace('<link name="base">', '<link name="base"><visual>'),
                     URDFSyntaxError, r"XML: malformed at line \d+"),
    "empty": ("", URDFSyntaxError, "XML: malformed"),
    "root-not-robot": (DOCUMENT.replace("robot", "sdf"), URDFSyntaxError, "<sdf>.*not <robot>"),
    "robot-without-name": (DOCUMENT.replace(' name="test_arm"', ""), URDFSyntaxError,
                           "robot: has no name"),
    "external-entity": (EXTERNAL_ENTITY, URDFSecurityError, "DOCTYPE.*refused"),
    "external-entity-in-attribute": (with_doctype(PASSWD, use="attribute"), URDFSecurityError,
                                     "DOCTYPE.*refused"),
    "entity-declared-not-used": (with_doctype(PASSWD, use="nowhere"), URDFSecurityError,
                                 "DOCTYPE.*refused"),
    "external-dtd": (DOCUMENT.replace("<robot", '<!DOCTYPE robot SYSTEM "http://127.0.0.1:9/x.dtd">'
                                      "\n<robot"), URDFSecurityError, "DOCTYPE.*refused"),
    "billion-laughs": (BILLION_LAUGHS, URDFSecurityError, "DOCTYPE.*expand without bound"),
    "billion-laughs-in-attribute": (with_doctype(LAUGHS, use="attribute"), URDFSecurityError,
                                    "DOCTYPE.*expand without bound"),
    "billion-laughs-not-used": (with_doctype(LAUGHS, use="nowhere"), URDFSecurityError,
                                "DOCTYPE.*expand without bound"),
    # ---- joints armdyn does not model
    "floating": (arm_with(elbow(type="floating"), FOREARM), UnsupportedJointError,
                 "joint 'elbow': type 'floating' is not supported.*revolute"),
    "planar": (arm_with(elbow(type="planar"), FOREARM), UnsupportedJointError,
               "joint 'elbow': type 'planar' is not supported"),
    "unknown-type": (arm_with(elbow(type="hinge"), FOREARM), URDFValueError,
                     ("joint 'elbow': unknown type 'hinge'; "
                      "valid types: revolute, continuous, prismatic, fixed")),
    # ---- structure
    "missing-child": (arm_with(elbow()), URDFStructureError,
                      "joint 'elbow': child link 'forearm' is not defined"),
    "missing-parent": (arm_with(joint("elbow", "lower_arm", "forearm"), FOREARM),
                       URDFStructureError, "joint 'elbow': parent link 'lower_arm' is not defined"),
    "no-parent-element": (arm_with('<joint name="elbow" type="revolute"><child link="forearm"/>'
                                   '</joint>', FOREARM),
                          URDFStructureError, "joint 'elbow': has no <parent link=...>"),
    "link-with-two-parents": (arm_with(joint("elbow", "base", "upper_arm")), URDFStructureError,
                              ("link 'upper_arm': is the child of two joints "
                               r"\('shoulder' and 'elbow'\)")),
    "several-roots": (arm_with(FOREARM), URDFStructureError,
                      "robot 'test_arm': several root links: base, forearm"),
    "cycle-through-root": (arm_with(joint("elbow", "upper_arm", "base")), URDFStructureError,
                           "no root link"),
    "detached-cycle": (arm_with(joint("elbow", "forearm", "hand"),
                                joint("wrist", "hand", "forearm"), FOREARM, link("hand")),
                       URDFStructureError, "link 'forearm': is not reachable from the root"),
    "duplicate-link": (arm_with(link("upper_arm")), URDFStructureError,
                       "link 'upper_arm': is defined twice"),
    "duplicate-joint": (arm_with(joint("shoulder", "upper_arm", "forearm"), FOREARM),
                        URDFStructureError, "joint 'shoulder': is defined twice"),
    # ---- numbers
    "negative-mass": (arm_with(elbow(), link("forearm", mass=-1.0)), URDFInertiaError,
                      "link 'forearm': mass -1.0 is negative; a mass is >= 0"),
    "nan-mass": (arm_with(elbow(), link("forearm", mass="nan")), URDFValueError,
                 "link 'forearm': .*nan is not finite"),
    "inf-in-origin": (arm_with(elbow(xyz="0 inf 0.1"), FOREARM), URDFValueError,
                      "joint 'elbow': .*inf is not finite"),
    "abc-in-axis": (arm_with(elbow(axis="0 abc 1"), FOREARM), URDFValueError,
                    "joint 'elbow': .*'abc' is not a number"),
    "xyz-two-values": (arm_with(elbow(xyz="0 0.1"), FOREARM), URDFValueError,
                       "joint 'elbow': .*has 2 number.*give exactly 3"),
    "inertial-xyz-four-values": (arm_with(elbow(), link("forearm", com="0 0 0 0")),
                                 URDFValueError, "link 'forearm': .*has 4 number.*exactly 3"),
    "ixx-negative": (arm_with(elbow(), link("forearm", inertia=tensor(ixx=-1))), URDFInertiaError,
                     "link 'forearm': inertia .* is not positive semi-definite"),
    "triangle": (arm_with(elbow(), link("forearm", inertia=tensor(0.1, 0, 0, 0.1, 0, 1))),
                 URDFInertiaError, "link 'forearm': inertia .* breaks the triangle inequality"),
    "missing-ixx": (arm_with(elbow(), link("forearm", inertia=tensor(ixx=None))), URDFValueError,
                    "link 'forearm': <inertia> has no 'ixx' attribute"),
    "inertial-without-mass": (arm_with(elbow(), '<link name="forearm"><inertial><inertia '
                                       + tensor() + '/></inertial></link>'),
                              URDFValueError, "link 'forearm': <inertial> has no <mass>"),
    "zero-axis": (arm_with(elbow(axis="0 0 0"), FOREARM), URDFAxisError,
                  "joint 'elbow': axis .* has zero length"),
    "lower-above-upper": (arm_with(elbow().replace('lower="-2"', 'lower="3"'), FOREARM),
                          URDFValueError, "joint 'elbow': .*lower > upper"),
    # <dynamics>: read by the same checks, not by a plain float() where joint terms ask.
    "nan-damping": (arm_with(elbow().replace("</joint>", '<dynamics damping="nan"/></joint>'),
                             FOREARM), URDFValueError,
                    "joint 'elbow': <dynamics damping=\"nan\">: nan is not finite"),
    "two-frictions": (arm_with(elbow().replace("</joint>",
                                              '<dynamics friction="0.1 0.2"/></joint>'),
                              FOREARM), URDFValueError,
                     "joint 'elbow': <dynamics friction=\"0.1 0.2\"> has 2 number"),
}


@pytest.mark.parametrize("text, error, match", [
    pytest.param(*case, id=name) for name, case in BAD_URDFS.items()
])
def test_bad_urdf_is_refused(text, error, match):
    """Each defect raises its own URDFError subclass, naming the source, element and problem."""
    with pytest.raises(error, match=match) as excinfo:
        chain_from_string(text, source=SOURCE)
    assert type(excinfo.value) is error  # its own class, not merely a subclass of the expected
    assert excinfo.value.path == SOURCE
    assert str(excinfo.value).startswith(f"{SOURCE}: ")
    assert "; " in str(excinfo.value), "the message says what would be valid"


@pytest.mark.parametrize("case, element, name", [
    ("floating", "joint", "elbow"),
    ("missing-child", "joint", "elbow"),
    ("link-with-two-parents", "link", "upper_arm"),
    ("negative-mass", "link", "forearm"),
    ("triangle", "link", "forearm"),
    ("abc-in-axis", "joint", "elbow"),
    ("zero-axis", "joint", "elbow"),
    ("root-not-robot", "<sdf>", None),
])
def test_error_attributes_name_the_offender(case, element, name):
    """The exception carries the source, the offending element and its name as attributes."""
    with pytest.raises(URDFError) as excinfo:
        chain_from_string(BAD_URDFS[case][0], source=SOURCE)
    error = excinfo.value
    assert (error.path, error.element, error.name) == (SOURCE, element, name)


@pytest.mark.parametrize("use", ["text", "attribute"])
def test_external_entity_is_not_read(use):
    """A DOCTYPE reading /etc/passwd is refused without the file's contents reaching anyone
    (the exact class is pinned in the table above)."""
    with pytest.raises(URDFError) as excinfo:
        chain_from_string(with_doctype(PASSWD, use=use), source=SOURCE)
    assert "root:" not in str(excinfo.value)


@pytest.mark.parametrize("use", ["text", "attribute"])
def test_billion_laughs_is_refused_fast(use):
    """Entity expansion (10⁹ 'lol's) is refused before anything expands: well under a second."""
    start = time.perf_counter()
    with pytest.raises(URDFError):
        chain_from_string(with_doctype(LAUGHS, use=use), source=SOURCE)
    assert time.perf_counter() - start < 1.0


def test_syntax_error_gives_the_line():
    """A malformed file's message gives the line of the problem."""
    text = DOCUMENT.replace('<link name="upper_arm"', '<link name="upper_arm" <')
    line = next(number for number, content in enumerate(text.splitlines(), 1)
                if "upper_arm\" <" in content)
    with pytest.raises(URDFSyntaxError, match=f"malformed at line {line}:") as excinfo:
        chain_from_string(text, source=SOURCE)
    assert excinfo.value.element == "XML"


def test_mimic_joint_is_an_independent_joint():
    """A mimic finger is modelled as an independent joint, as Pinocchio's default model does;
    with the chain ending above it, it is locked."""
    text = gripper_robot('<mimic joint="left_finger_joint"/>')
    chain = check_against_pinocchio(text)
    assert chain.joint_names == ["shoulder", "elbow", "wrist", "left_finger_joint",
                                 "right_finger_joint"]
    assert chain.parents == (-1, 0, 1, 2, 2)
    assert check_against_pinocchio(text, tip="right_finger").joint_names[-1] == \
        "right_finger_joint"
    assert chain_from_string(text, tip="hand", source=SOURCE).dof == 3


# An arm with a fixed side link on the base and an actuated side branch off the upper arm.
BRANCHED_ARM = robot(*three_joint_arm(),
                     joint("side_mount", "base", "side_link", type="fixed", xyz="0.1 0 0"),
                     link("side_link", mass=0.3),
                     joint("side_joint", "upper_arm", "elbow_side", xyz="0 0.1 0"),
                     link("elbow_side", mass=0.2))

# (base, tip, regular expression the message matches)
BAD_SELECTIONS = {
    "unknown-base": ("pedestal", "hand",
                     "base link 'pedestal': is not a link of the URDF; valid links: base, "),
    "unknown-tip": (None, "gripper", "tip link 'gripper': is not a link of the URDF; valid links"),
    "tip-above-base": ("forearm", "upper_arm",
                       "tip link 'upper_arm': is not below the base link 'forearm'"),
    "tip-in-other-branch": ("side_link", "hand",
                            "tip link 'hand': is not below the base link 'side_link'"),
    "no-joint-between": ("base", "side_link", "tip link 'side_link': no actuated joint"),
    "base-at-leaf": ("hand", None, "base link 'hand': has no actuated joint below it"),
}


@pytest.mark.parametrize("base, tip, match", BAD_SELECTIONS.values(), ids=BAD_SELECTIONS.keys())
def test_bad_base_or_tip_is_refused(base, tip, match):
    """Unknown base or tip names, and tips not below the base, are ChainSelectionErrors naming
    the link."""
    with pytest.raises(ChainSelectionError, match=match) as excinfo:
        chain_from_string(BRANCHED_ARM, base=base, tip=tip, source=SOURCE)
    assert type(excinfo.value) is ChainSelectionError
    assert excinfo.value.path == SOURCE
    assert excinfo.value.name in (base, tip)


def test_branched_arm_is_a_tree_by_default_and_tips_choose_chains():
    """No tip: every actuated joint, in Pinocchio's order, the side joint hanging from the
    upper arm; tips= the union of the chains to those links; tip= one chain."""
    chain = check_against_pinocchio(BRANCHED_ARM)
    assert chain.joint_names == ["shoulder", "elbow", "wrist", "side_joint"]
    assert chain.parents == (-1, 0, 1, 0) and chain.tips == ("hand", "elbow_side")
    assert chain.supports(3) == [0, 3] and chain.children(0) == [1, 3]
    assert chain.subtree(0) == [0, 1, 2, 3] and chain.subtree(1) == [1, 2]
    both = chain_from_string(BRANCHED_ARM, tips=["elbow_side", "forearm"], source=SOURCE)
    assert both.joint_names == ["shoulder", "elbow", "side_joint"]
    assert both.parents == (-1, 0, 0) and both.locked_joints == ("wrist",)
    assert_matches_pinocchio(both, pinocchio_model(BRANCHED_ARM, both))
    one = chain_from_string(BRANCHED_ARM, tips=["hand"], source=SOURCE)
    assert one.is_serial and one.parents == () and one.tips == ()
    assert one.joint_names == ["shoulder", "elbow", "wrist"] and one.tip == "hand"


@pytest.mark.parametrize("tips, match", [
    (["hand", "pedestal"], "tip link 'pedestal': is not a link of the URDF"),
    (["side_link"], "tip link 'side_link': no actuated joint"),
    ([], "tips: is empty"),
])
def test_bad_tips_are_refused(tips, match):
    """A tips= link that is not a link, has no joint above it, or no tips at all: one line."""
    with pytest.raises(ChainSelectionError, match=match):
        chain_from_string(BRANCHED_ARM, tips=tips, source=SOURCE)


def test_tip_and_tips_together_are_refused():
    """tip= and tips= at once is a ChainSelectionError saying to pass one of them."""
    with pytest.raises(ChainSelectionError, match="either tip= .* or tips="):
        chain_from_string(BRANCHED_ARM, tip="hand", tips=["hand"], source=SOURCE)


def test_nonexistent_file(tmp_path):
    """A path that does not exist is a URDFError naming the path, not an OSError."""
    path = tmp_path / "no_such_arm.urdf"
    with pytest.raises(URDFError, match="no_such_arm.urdf.*cannot be read") as excinfo:
        armdyn.load_urdf(path)
    assert excinfo.value.path == str(path)
    assert not isinstance(excinfo.value, OSError)


def test_massless_link_with_rotational_inertia_keeps_it():
    """A link of mass 0 with a non-zero tensor keeps its rotational inertia, as in Pinocchio."""
    text = robot(link("base", mass=None), joint("j1", "base", "wheel"),
                 link("wheel", mass=0.0, inertia=tensor(0.02, 0.0, 0.0, 0.03, 0.0, 0.04)))
    chain = check_against_pinocchio(text)
    np.testing.assert_allclose(np.diag(chain.bodies[0].inertia.inertia), [0.02, 0.03, 0.04])


@pytest.mark.parametrize("value", ["1_5", "\uff11.5", "0x1p3", "1.5.2", "infinity"])
def test_numbers_python_reads_but_urdf_does_not_are_refused(value):
    """Only plain ASCII decimals are numbers: float() would read "1_5" as 15 and fullwidth
    digits as digits, which urdfdom (Pinocchio) refuses, so the two models would differ."""
    text = arm_with(elbow(), link("forearm", mass=value))
    with pytest.raises(URDFValueError, match="forearm.*(not a number|not finite)"):
        chain_from_string(text, source=SOURCE)


def test_bad_inertia_off_the_chain_is_a_warning():
    """A link that cannot move with the chain (fixed to the root) may carry an impossible
    tensor: it is reported as a warning and ignored; on the chain it is an error."""
    broken = tensor(-0.5, 0.0, 0.0, 0.1, 0.0, 0.1)
    text = robot(*three_joint_arm(), joint("antenna_mount", "base", "antenna", type="fixed"),
                 link("antenna", mass=0.1, inertia=broken))
    with pytest.warns(ArmdynWarning, match="antenna.*not positive semi-definite.*ignored"):
        chain = chain_from_string(text, source=SOURCE, tip="hand")
    assert chain.joint_names == ["shoulder", "elbow", "wrist"]
    moving = robot(*three_joint_arm(), joint("camera_mount", "forearm", "antenna",
                                             type="fixed"), link("antenna", mass=0.1,
                                                                  inertia=broken))
    with pytest.raises(URDFInertiaError, match="antenna"):
        chain_from_string(moving, source=SOURCE, tip="hand")


def test_round_off_inertia_is_accepted():
    """A tensor that is zero but for round-off (2.4e-35) is positive semi-definite."""
    text = robot(*three_joint_arm(hand=link("hand", mass=0.5,
                                            inertia=tensor(0.0, 0.0, 2.4e-35, 0.0, 0.0, 0.0))))
    assert chain_from_string(text, source=SOURCE).tip == "hand"
