"""URDF input a fuzzer or a new user found wrong: each test names the defect it pins.

Overflowing literals and folded sums, axes far from unit length, deep chains, messages that
must stay one line, joints without limits, URDF text where a path is expected, grippers
without a tip, floating joints above the base, and xacro arguments.
"""

from __future__ import annotations

import io
import warnings

import numpy as np
import pytest
from test_urdf import (
    ARM,
    FOREARM,
    SOURCE,
    check_against_pinocchio,
    elbow,
    joint,
    link,
    robot,
    tensor,
    three_joint_arm,
)

import armdyn
import armdyn.loading
from armdyn import cli
from armdyn.errors import (
    ArmdynWarning,
    InputError,
    UnsupportedJointError,
    URDFError,
    URDFValueError,
    URDFWarning,
    XacroError,
)
from armdyn.urdf import chain_from_string, robot_urdf
from conftest import REPO, URDF_DIR

TWO_LINK_XACRO = REPO / "tests" / "data" / "two_link.urdf.xacro"


def refused(text, error=URDFError, **selection):
    """The error ``chain_from_string`` raises for ``text`` (it must raise ``error``)."""
    with pytest.raises(error) as excinfo:
        chain_from_string(text, source=SOURCE, **selection)
    return excinfo.value


def assert_one_line(text: str) -> None:
    assert "\n" not in text and "\r" not in text and "\x00" not in text, repr(text)


# ---------------------------------------------------------------------------- non-finite numbers

OVERFLOWS = {
    "mass": (link("forearm", mass="1e999"), "link", "forearm", "1e999"),
    "inertial-xyz": (link("forearm", com="0 2e308 0"), "link", "forearm", "2e308"),
    "inertial-rpy": (link("forearm", rpy="0 0 -1e999"), "link", "forearm", "-1e999"),
    "ixz": (link("forearm", inertia=tensor(ixz="2e308")), "link", "forearm", "2e308"),
    "ixx": (link("forearm", inertia=tensor(ixx="1e400")), "link", "forearm", "1e400"),
    "joint-xyz": (elbow(xyz="0 0 2e308"), "joint", "elbow", "2e308"),
    "joint-rpy": (elbow(rpy="1e999 0 0"), "joint", "elbow", "1e999"),
    "axis": (elbow(axis="0 0 1e999"), "joint", "elbow", "1e999"),
}


@pytest.mark.parametrize("element, kind, name, value", OVERFLOWS.values(), ids=OVERFLOWS.keys())
def test_overflowing_literal_is_refused(element, kind, name, value):
    """A decimal literal beyond double range (it would read as ±inf) is a URDFValueError naming
    the element and the literal, on the chain or off it."""
    parts = [*ARM, element, FOREARM if kind == "joint" else elbow()]
    error = refused(robot(*parts), URDFValueError)
    assert (error.element, error.name) == (kind, name)
    assert value in str(error) and "finite" in str(error)


def test_overflowing_inertia_on_a_link_that_does_not_move_is_refused():
    """ixz = 2e308 on a link fixed to the world: a URDFValueError, not numpy's LinAlgError."""
    text = robot(link("world", inertia=tensor(ixz="2e308")),
                 joint("mount", "world", "base", type="fixed"), *ARM)
    error = refused(text, URDFValueError)
    assert error.name == "world"


def test_huge_but_finite_inertia_is_checked_without_overflow():
    """A tensor of entries near 1e308 is checked in scaled units: no overflow (an infinite
    trace once made every tolerance infinite), a real verdict."""
    good = tensor(1.5e308, 0.0, 0.0, 1.5e308, 0.0, 1.5e308)
    bad = tensor(1e308, 0.0, 0.0, 1e308, 0.0, -1e308)
    fixed_to_world = (joint("stand_mount", "base", "stand", type="fixed"),)
    assert chain_from_string(robot(*ARM, *fixed_to_world, link("stand", inertia=good)),
                             source=SOURCE).dof == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from numpy either
        error = refused(robot(*ARM, elbow(), link("forearm", inertia=bad)))
    assert "not positive semi-definite" in str(error)


def test_folded_mass_that_overflows_is_refused_naming_the_link():
    """Two masses of 1e308 merged into one body sum to inf: refused, naming the body's link."""
    text = robot(*three_joint_arm(hand=link("hand", mass="1e308")),
                 joint("finger_mount", "hand", "finger", type="fixed"),
                 link("finger", mass="1e308"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        error = refused(text, URDFValueError)
    assert (error.element, error.name) == ("link", "hand")
    assert "finger" in str(error) and "not finite" in str(error)


def test_body_whose_inertia_about_its_joint_overflows_is_refused():
    """A finite mass far from its joint (1e300 kg at 1e10 m) overflows m·|c|²: refused."""
    text = robot(*three_joint_arm(forearm=link("forearm", mass="1e300", com="1e10 0 0")))
    error = refused(text, URDFValueError)
    assert error.name == "forearm"


def test_fixed_joints_whose_offsets_overflow_are_refused():
    """Two fixed offsets of 1.5e308 above the first joint compose to inf: refused."""
    text = robot(link("world"), joint("a", "world", "mid", type="fixed", xyz="1.5e308 0 0"),
                 link("mid"), joint("b", "mid", "base", type="fixed", xyz="1.5e308 0 0"), *ARM)
    error = refused(text, URDFValueError, base="base")
    assert "not finite" in str(error)


# ---------------------------------------------------------------------------- axes


@pytest.mark.parametrize("axis", ["0 0 1e200", "0 0 1e-160", "0 0 3e-162", "1e-170 0 0",
                                  "1e300 1e300 0"])
def test_axis_of_extreme_magnitude_is_normalised_to_unit_length(axis):
    """Scaling by the largest component first: no overflow to 0 or underflow off unit length."""
    text = robot(*three_joint_arm(elbow=joint("elbow", "upper_arm", "forearm", axis=axis)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ArmdynWarning)
        chain = chain_from_string(text, source=SOURCE)
    unit = chain.joints[1].axis
    direction = np.array([float(x) > 0 for x in axis.split()], dtype=float)
    np.testing.assert_allclose(unit, direction / np.linalg.norm(direction), rtol=1e-15)
    assert abs(np.linalg.norm(unit) - 1.0) < 1e-15


def test_normalised_axis_warning_gives_the_true_length():
    with pytest.warns(ArmdynWarning, match=r"length 1e\+200; normalised"):
        chain_from_string(robot(*three_joint_arm(
            elbow=joint("elbow", "upper_arm", "forearm", axis="0 0 1e200"))), source=SOURCE)


# ---------------------------------------------------------------------------- deep chains


def test_default_tip_of_a_2000_link_chain():
    """The default tip is found without recursion (no RecursionError past ~1000 links)."""
    parts = [link("l0", mass=None)]
    for i in range(1, 2001):
        parts += [joint(f"j{i}", f"l{i - 1}", f"l{i}", xyz="0 0 0.01"), link(f"l{i}", mass=0.1)]
    chain = chain_from_string(robot(*parts), source=SOURCE)
    assert chain.tip == "l2000" and chain.dof == 2000


# ---------------------------------------------------------------------------- one-line messages


def test_name_with_a_newline_does_not_make_a_second_line(capsys, tmp_path):
    """A link named "a&#10;armdyn: error: fake" prints as one escaped line."""
    name = "upper&#10;armdyn: error: fake&#13;&#9;"
    text = robot(*ARM, joint("elbow", name, "forearm"), FOREARM)
    error = refused(text)
    assert_one_line(str(error))
    assert "upper\\narmdyn: error: fake\\r\\t" in str(error)
    assert error.problem.startswith("parent link 'upper\narmdyn")  # the data stays as given
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    assert cli.main(["inspect", str(path)]) == 3
    assert len(capsys.readouterr().err.splitlines()) == 1


def test_nul_byte_in_the_xml_gives_a_one_line_message():
    error = refused(robot(*ARM).replace('<link name="upper_arm"', '\x00<link name="upper_arm"'))
    assert_one_line(str(error))


def test_warnings_quoting_a_name_are_one_line():
    text = robot(*three_joint_arm(elbow=joint("elbow&#10;x", "upper_arm", "forearm",
                                              axis="0 2 0")))
    with pytest.warns(ArmdynWarning) as record:
        chain_from_string(text, source=SOURCE)
    for warning in record:
        assert_one_line(str(warning.message))


# ---------------------------------------------------------------------------- limits


@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_joint_without_limit_is_refused_like_urdfdom(kind):
    """urdfdom (hence Pinocchio) refuses a revolute or prismatic joint without <limit>."""
    bare = f'<joint name="elbow" type="{kind}"><parent link="upper_arm"/>' \
           '<child link="forearm"/><axis xyz="0 0 1"/></joint>'
    error = refused(robot(*ARM, bare, FOREARM), URDFValueError)
    assert error.name == "elbow" and "<limit" in str(error)


def test_continuous_joint_without_limit_is_accepted():
    bare = ('<joint name="elbow" type="continuous"><parent link="upper_arm"/>'
            '<child link="forearm"/><axis xyz="0 0 1"/></joint>')
    assert check_against_pinocchio(robot(*ARM, bare, FOREARM)).dof == 2


@pytest.mark.parametrize("limit, missing", [('<limit lower="0" upper="1" velocity="1"/>',
                                             "effort"),
                                            ('<limit effort="1"/>', "velocity")])
def test_limit_without_effort_or_velocity_is_refused(limit, missing):
    text = robot(*ARM, elbow(type="continuous").replace('<limit effort="10" velocity="3"/>',
                                                         limit), FOREARM)
    error = refused(text, URDFValueError)
    assert error.name == "elbow" and missing in str(error)


def test_every_urdf_of_the_repository_has_its_limits():
    for path in sorted(URDF_DIR.glob("*.urdf")):
        chain_from_string(path.read_bytes(), source=str(path))


# ---------------------------------------------------------------------------- URDF text


def test_load_urdf_string_from_text_and_bytes():
    text = (URDF_DIR / "planar_2r.urdf").read_text()
    from_text = armdyn.loading.load_urdf_string(text)
    from_bytes = armdyn.loading.load_urdf_string(text.encode(), source="planar.urdf", tip="link2")
    assert from_text.joint_names == from_bytes.joint_names == ["joint1", "joint2"]
    assert from_text.source == "<string>" and from_bytes.source == "planar.urdf"
    assert from_bytes.urdf_bytes == text.encode()


def test_load_urdf_takes_a_file_object():
    data = (URDF_DIR / "planar_2r.urdf").read_bytes()
    arm = armdyn.load_urdf(io.BytesIO(data))
    assert arm.urdf_bytes == data and arm.dof == 2
    with open(URDF_DIR / "planar_2r.urdf") as handle:
        arm = armdyn.load_urdf(handle)
    assert arm.source == str(URDF_DIR / "planar_2r.urdf")


@pytest.mark.parametrize("as_bytes", [False, True])
def test_urdf_text_given_as_a_path_says_which_function_to_use(as_bytes):
    text = (URDF_DIR / "design_arm.urdf").read_text()
    with pytest.raises(InputError, match="load_urdf_string") as excinfo:
        armdyn.load_urdf(text.encode() if as_bytes else text)
    assert_one_line(str(excinfo.value))
    assert len(str(excinfo.value)) < 300


# ---------------------------------------------------------------------------- grippers


def test_gripper_without_tip_models_the_fingers():
    """Panda with no tip is the arm and both fingers (the whole tree); tip='panda_hand' locks
    the fingers."""
    assert armdyn.load_urdf(robot_urdf("panda")).dof == 9
    assert armdyn.load_urdf(robot_urdf("panda"), tip="panda_hand").dof == 7


# ---------------------------------------------------------------------------- floating above base


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_joint_above_the_base_is_a_warning(kind):
    """A floating (mobile-base) joint above --base does not move with the chain: a URDFWarning,
    and the chain matches Pinocchio's model with that joint locked."""
    text = robot(link("world", mass=None), joint("mobile", "world", "base", type=kind), *ARM[:1],
                 *three_joint_arm()[1:])
    with pytest.warns(URDFWarning, match=f"mobile.*{kind}"):
        chain = check_against_pinocchio(text, base="base")
    assert chain.joint_names == ["shoulder", "elbow", "wrist"]
    assert "mobile" in chain.locked_joints
    with pytest.raises(UnsupportedJointError, match="mobile"):
        chain_from_string(text, source=SOURCE, tip="hand")  # base = the root: on the chain


# ---------------------------------------------------------------------------- xacro arguments


def test_xacro_arguments_for_a_plain_urdf_warn():
    with pytest.warns(ArmdynWarning, match="xacro.*l1.*ignored"):
        armdyn.load_urdf(URDF_DIR / "planar_2r.urdf", xacro_args={"l1": "2"})


@pytest.mark.parametrize("name, value", [("l1", "abc"), ("m2", "-1"), ("m2", "1e999")])
def test_bad_xacro_argument_value_is_blamed_on_the_argument(name, value):
    pytest.importorskip("xacro")
    with pytest.raises(XacroError) as excinfo:
        armdyn.load_urdf(TWO_LINK_XACRO, xacro_args={name: value})
    error = excinfo.value
    assert error.argument == name and error.name == name and value in str(error)
    assert str(error).startswith(f"{TWO_LINK_XACRO}: xacro arg '{name}': ")


def test_non_finite_visual_origin_does_not_warn_from_numpy():
    """A visual's pose is not used by the dynamics, so not checked; parsing it stays quiet."""
    visual = ('<visual><origin xyz="inf" rpy="0 0 0"/><geometry><box size="1 1 1"/></geometry>'
              '</visual>')
    text = robot(*ARM).replace("</inertial></link>", "</inertial>" + visual + "</link>", 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert chain_from_string(text, source=SOURCE).dof == 1
