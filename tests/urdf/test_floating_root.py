"""A floating (or planar) joint: the error names base= <the link below it> as the fix at the
root (``--base`` on the command line), the joint and its type when it is the only moving joint,
and says when it is off the chain."""

from __future__ import annotations

import pytest

import armdyn
from armdyn import cli
from armdyn.cli import main
from armdyn.errors import UnsupportedJointError
from conftest import urdf_path


def _on_a_base(kind: str) -> str:
    text = urdf_path("planar_2r").read_text()
    return text.replace('<robot name="planar_2r">', '<robot name="planar_2r"><link name="world"/>'
                        f'<joint name="mount" type="{kind}"><parent link="world"/>'
                        '<child link="base_link"/></joint>')


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_floating_root_joint_suggests_the_base_below_it(kind, tmp_path, capsys):
    with pytest.raises(UnsupportedJointError) as caught:
        armdyn.load_urdf_string(_on_a_base(kind), source="mounted.urdf")
    message = str(caught.value)
    assert message.startswith(f"mounted.urdf: joint 'mount': type '{kind}' is not supported")
    assert message.endswith("start the chain below the joint: base='base_link'")
    root = {"floating": "free-flyer", "planar": "planar"}[kind]
    assert (f"for the robot on its {kind} base, make 'base_link' the URDF's root link (remove "
            f"the joint and the links above it) and give root_joint='{root}'") in message
    floating = armdyn.load_urdf(urdf_path("planar_2r"), root_joint=root)  # the advice followed
    assert floating.chain.root_joint == root and floating.chain.base == "base_link"
    path = tmp_path / "mounted.urdf"
    path.write_text(_on_a_base(kind))
    assert cli.main(["inspect", str(path)]) == cli.ExitCode.BAD_INPUT_FILE
    assert capsys.readouterr().err.rstrip().endswith("below the joint: --base base_link")
    with pytest.warns(armdyn.errors.URDFWarning, match="does not move with the chain"):
        arm = armdyn.load_urdf_string(_on_a_base(kind), base="base_link")
    assert list(arm.joint_names) == ["joint1", "joint2"]


def test_floating_joint_below_a_moving_joint_does_not_suggest_a_base():
    text = urdf_path("planar_2r").read_text()
    start = text.index('<joint name="joint2"')
    joint = text[start:text.index("</joint>", start)]
    kind = joint[joint.index('type="'):].split('"')[1]
    text = text.replace(joint, joint.replace(f'type="{kind}"', 'type="floating"'), 1)
    with pytest.raises(UnsupportedJointError) as caught:
        armdyn.load_urdf_string(text, tip="link2")
    assert "base=" not in str(caught.value)


ONLY_PLANAR = ('<robot name="cart"><link name="base"/><joint name="slide" type="planar">'
               '<parent link="base"/><child link="cart"/><axis xyz="0 0 1"/></joint>'
               '<link name="cart"><inertial><mass value="1"/>'
               '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
               '</robot>')


def test_only_joint_planar_names_the_joint_and_its_type(tmp_path, capsys):
    """A URDF whose only joint is planar names that joint and its type (a bad URDF, exit 3),
    not "base link 'base': has no actuated joint below it" (a usage error, exit 2)."""
    with pytest.raises(UnsupportedJointError) as caught:
        armdyn.load_urdf_string(ONLY_PLANAR, source="cart.urdf")
    assert str(caught.value).startswith("cart.urdf: joint 'slide': type 'planar' is not "
                                        "supported (base link 'base' has no other kind of "
                                        "moving joint below it)")
    assert caught.value.name == "slide" and "--base" not in str(caught.value)
    path = tmp_path / "cart.urdf"
    path.write_text(ONLY_PLANAR)
    assert main(["inspect", str(path)]) == 3
    assert "joint 'slide': type 'planar'" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_unsupported_joint_off_the_chain_says_so(kind):
    """A floating joint off the chain whose parent moves with it (an object held by link1) is
    refused saying that it is off the chain, which chain joint moves it, and the fix."""
    text = urdf_path("planar_2r").read_text().replace("</robot>", (
        f'<joint name="held" type="{kind}"><parent link="link1"/><child link="object"/></joint>'
        '<link name="object"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>'
        '</robot>'))
    for tip in (None, "link1"):
        with pytest.raises(UnsupportedJointError) as caught:
            armdyn.load_urdf_string(text, tip=tip, source="held.urdf")
        message = str(caught.value)
        assert message.startswith(f"held.urdf: joint 'held': type '{kind}' is not supported "
                                  f"where the chain moves: it is off the chain base_link -> "
                                  f"{tip or 'link2'}, but its parent link 'link1' moves with "
                                  "chain joint 'joint1'; make it a fixed joint")
    fixed = text.replace(f'name="held" type="{kind}"', 'name="held" type="fixed"')
    assert armdyn.load_urdf_string(fixed).chain.bodies[0].links == ("link1", "object")
