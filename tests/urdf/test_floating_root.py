"""A floating (or planar) root joint: the error names base= <the link below it> as the fix
(``--base`` on the command line)."""

from __future__ import annotations

import pytest

import armdyn
from armdyn import cli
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
