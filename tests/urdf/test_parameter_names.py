"""Parameter names: every URDF number entering the dynamics, merged links by their own names,
globs, and one-line errors with the closest names for unknown ones."""

from __future__ import annotations

import pytest

from armdyn.errors import InputError
from conftest import arm_of


def test_names_cover_links_joints_gravity_and_locked_joints():
    """Panda to its hand: merged links (link8, hand) and the locked fingers have names."""
    space = arm_of("panda").parameter_space
    names = space.names
    for expected in ("panda_link1.mass", "panda_link3.com.y", "panda_link7.inertia.ixy",
                     "panda_hand.mass", "panda_joint4.origin.x", "panda_joint4.origin.roll",
                     "panda_hand_joint.origin.yaw", "panda_finger_joint1.q", "gravity.z",
                     "panda_leftfinger.mass"):
        assert expected in names, expected
    assert space.nominal["gravity.z"] == -9.81
    assert space.nominal["panda_finger_joint1.q"] == 0.0
    # Joints above the first chain joint only place the base: no parameters.
    assert not any(name.startswith("panda_joint_world") for name in names)


def test_nominal_values_are_the_urdf_numbers_as_written():
    """rpy as written (not recovered from a matrix, ill-conditioned at pitch ±π/2)."""
    space = arm_of("ur5").parameter_space
    assert space.nominal["shoulder_lift_joint.origin.pitch"] == 1.57079632679  # as in the file
    assert space.nominal["shoulder_link.mass"] == 3.7


def test_glob_selection_keeps_the_space_order():
    space = arm_of("ur5").parameter_space
    masses = space.select("*.mass")
    assert all(name.endswith(".mass") for name in masses)
    assert "tool0.mass" in masses and "ee_link.mass" in masses  # merged on fixed joints
    assert len(masses) == 8
    selected = space.select(["gravity.*", "wrist_3_link.*"])
    assert selected[-3:] == ("gravity.x", "gravity.y", "gravity.z")
    assert len(selected) == 3 + 10
    assert space.select(["*.mass", "shoulder_link.mass"]) == masses  # no duplicates


def test_unknown_name_is_one_line_with_the_closest_names():
    space = arm_of("ur5").parameter_space
    with pytest.raises(InputError) as caught:
        space.select("shoulder_link.mas")
    message = str(caught.value)
    assert "\n" not in message
    assert "'shoulder_link.mas'" in message and "closest: shoulder_link.mass" in message
    with pytest.raises(InputError, match="matches no number"):
        arm_of("ur5").dynamics("numpy", parameters=["nothing.*"])


def test_non_physical_values_name_the_link():
    space = arm_of("ur5").parameter_space
    assert space.non_physical({}) is None
    problem = space.non_physical({"forearm_link.mass": -1.0})
    assert "forearm_link" in problem and "negative" in problem
    problem = space.non_physical({"wrist_1_link.inertia.izz": 10.0})
    assert "wrist_1_link" in problem and "triangle inequality" in problem
    problem = space.non_physical({"wrist_2_link.inertia.ixx": -1.0})
    assert "wrist_2_link" in problem
