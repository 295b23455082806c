"""A snapshot that cannot be used names the concrete command that rewrites it, and another
robot's snapshot is named as such instead of blaming the URDF's links."""

from __future__ import annotations

import json

import pytest

from armdyn.checks.regression import check_urdf
from armdyn.checks.snapshot import checksum, make_snapshot, snapshot_text
from armdyn.cli import main
from armdyn.cli.snapshot import snapshot_command
from armdyn.errors import InputError, SnapshotError
from conftest import arm_of, urdf_path

PLANAR = str(urdf_path("planar_2r"))


def _snapshot(tmp_path, name="planar_2r"):
    path = tmp_path / f"{name}.dyn.json"
    path.write_text(snapshot_text(make_snapshot(arm_of(name), samples=1)))
    return path


def _broken(kind: str, tmp_path):
    path = _snapshot(tmp_path)
    if kind == "missing":
        path.unlink()
    elif kind == "corrupt":
        path.write_text("{")
    else:
        document = json.loads(path.read_text())
        if kind == "edited":
            document["robot"] = "edited"
        else:  # newer
            document["format_version"] = 99
            document["schema"] = "armdyn.snapshot/99"
            document["checksum"] = checksum(document)
        path.write_text(json.dumps(document))
    return path


@pytest.mark.parametrize("kind", ["missing", "corrupt", "edited", "newer"])
def test_snapshot_problems_give_the_concrete_call(tmp_path, kind, capsys):
    """The library names the Python call that rewrites the snapshot; the command line, its
    own command."""
    path = _broken(kind, tmp_path)
    with pytest.raises(SnapshotError) as caught:
        check_urdf(PLANAR, path, tip="link2", xacro_args={"a": "1"})
    message = str(caught.value)
    assert "URDF, SNAPSHOT" not in message and "--" not in message
    assert (f"armdyn.checks.snapshot_urdf('{PLANAR}', '{path}', tip='link2', "
            "xacro_args={'a': '1'})") in message
    assert main(["check", PLANAR, "--against", str(path), "--tip", "link2", "--xacro-arg",
                 "a:=1"]) == 3
    err = capsys.readouterr().err
    assert f"armdyn snapshot {PLANAR} --tip link2 --xacro-arg a:=1 -o {path}" in err


def test_robot_input_names_the_robot_in_the_command(tmp_path, capsys):
    missing = tmp_path / "ur5.dyn.json"
    assert main(["check", "--robot", "ur5", "--against", str(missing)]) == 3
    err = capsys.readouterr().err
    assert f"write it first: armdyn snapshot --robot ur5 -o {missing}" in err


def test_another_robots_snapshot_is_named(tmp_path, capsys):
    other = _snapshot(tmp_path, "ur5")
    with pytest.raises(InputError) as caught:
        check_urdf(PLANAR, other)
    message = str(caught.value)
    assert message.startswith(f"{other}: snapshot: records robot 'ur5' (file ")
    assert f"not a chain of {PLANAR}" in message
    assert "as against=, or write one: armdyn.checks.snapshot_urdf(" in message
    assert main(["check", PLANAR, "--against", str(other)]) == 2
    err = capsys.readouterr().err
    assert "records robot 'ur5'" in err
    assert (f"as --against, or write one: armdyn snapshot {PLANAR} -o "
            f"{urdf_path('planar_2r').with_suffix('.dyn.json')}") in err


def test_rewrite_command_of_a_corrupt_snapshot_of_a_tree_needs_no_tip(tmp_path):
    """Panda's and Baxter's URDFs have several actuated paths, modelled whole by default: the
    rewrite command of a corrupt snapshot (nothing readable) names no tip."""
    path = tmp_path / "panda.dyn.json"
    path.write_text("{")
    for name in ("panda", "baxter"):
        urdf = str(urdf_path(name))
        with pytest.raises(SnapshotError) as caught:
            check_urdf(urdf, path, rewrite=snapshot_command)
        assert f"armdyn snapshot {urdf} -o {path}" in str(caught.value)


def test_rewrite_command_of_a_truncated_snapshot_repeats_its_inputs(tmp_path):
    """A truncated snapshot keeps its inputs (written first): the rewrite command repeats the
    recorded tip, xacro arguments and parameters, none of which were given to check."""
    from conftest import REPO

    xacro = REPO / "tests" / "data" / "two_link.urdf.xacro"
    pytest.importorskip("xacro")
    import armdyn

    arm = armdyn.load_urdf(xacro, tip="link1", xacro_args={"l1": "1.5"})
    text = snapshot_text(make_snapshot(arm, samples=1, xacro_args={"l1": "1.5"},
                                       parameters="link1.mass"))
    path = tmp_path / "two_link.xacro.dyn.json"
    path.write_text(text[:text.index('"joint_names"') + 20])
    with pytest.raises(SnapshotError, match="is corrupt") as caught:
        check_urdf(xacro, path, rewrite=snapshot_command)
    command = (f"armdyn snapshot {xacro} --tip link1 --xacro-arg l1:=1.5 --parameters "
               f"link1.mass -o {path}")
    assert command in str(caught.value)


def test_write_command_for_another_robots_snapshot_names_the_urdf(tmp_path):
    """The command that writes the URDF's own snapshot, when the one given is another
    robot's, is the URDF's (Panda's whole tree: no tip needed)."""
    other = _snapshot(tmp_path, "ur5")
    panda = str(urdf_path("panda"))
    with pytest.raises(InputError) as caught:
        check_urdf(panda, other, rewrite=snapshot_command)
    assert f"write one: armdyn snapshot {panda} -o " in str(caught.value)
