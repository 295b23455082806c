"""What ``armdyn check`` says changed: fixed joints and merged links by name, renamed joints,
the command that rewrites a snapshot, snapshot names, JUnit suite names of variants, and
snapshots of format version 1."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest
from test_snapshot import FLANGE

from armdyn import cli
from armdyn.checks.regression import check_urdf
from armdyn.checks.snapshot import default_snapshot_path, snapshot_urdf
from armdyn.checks.validate import validate
from conftest import REPO, arm_of, urdf_path

# The flange of test_snapshot, as a camera on a mount whose origin the tests move.
CAMERA = FLANGE.replace("flange", "camera").replace('xyz="0.5 0 0"', 'xyz="XYZ"')


def _arm_with_camera(folder, name: str, xyz: str = "0.5 0 0", mass: str = "0.2"):
    text = urdf_path("planar_2r").read_text()
    path = folder / name
    path.write_text(text.replace("</robot>", CAMERA.replace("XYZ", xyz).replace("MASS", mass)))
    return path


def _renamed(folder, old: str, new: str, name: str = "renamed.urdf", text: str | None = None):
    text = text or urdf_path("planar_2r").read_text()
    path = folder / name
    path.write_text(text.replace(f'"{old}"', f'"{new}"'))
    return path


def test_moved_fixed_joint_is_named(tmp_path):
    """A camera mount moved 0.1 m: the change names the fixed joint, not the merged body."""
    _, path = snapshot_urdf(_arm_with_camera(tmp_path, "before.urdf"), tmp_path / "s.dyn.json")
    result = check_urdf(_arm_with_camera(tmp_path, "after.urdf", xyz="0.6 0 0"), path)
    assert not result.passed
    texts = [str(c) for c in result.changes]
    assert texts == [("link 'link2': geometry: fixed joint 'camera_mount' origin xyz "
                      "(0.5, 0, 0) -> (0.6, 0, 0) m")], texts


def test_changed_merged_link_is_named(tmp_path):
    """The camera's own mass changed: the change names the camera link, in its own frame."""
    _, path = snapshot_urdf(_arm_with_camera(tmp_path, "before.urdf"), tmp_path / "s.dyn.json")
    result = check_urdf(_arm_with_camera(tmp_path, "after.urdf", mass="0.3"), path)
    assert not result.passed
    assert [str(c) for c in result.changes] == [
        "link 'camera': mass: 0.2 -> 0.3 kg (merged into the body of joint 'joint2')"]


def test_renamed_joint_is_mapped_by_position(tmp_path):
    """Only a joint's name changed: the rename is reported, the values are compared by
    position, and the message does not also say that the chain did not change."""
    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    _, path = snapshot_urdf(urdf)
    result = check_urdf(_renamed(tmp_path, "joint2", "elbow"), path)
    assert result.passed and result.quantities and result.structure is None
    assert [str(c) for c in result.changes] == [("joint 'elbow': joint: renamed: 'joint2' -> "
                                                 "'elbow' (same place in the chain)")]
    message = result.message()
    assert "its chain did not" not in message and "renamed" in message


def test_renamed_and_changed_joint_is_one_consistent_story(tmp_path):
    """A rename together with another change: the joints cannot be mapped, and the message
    lists what changed instead of saying the chain did not."""
    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    _, path = snapshot_urdf(urdf)
    text = urdf_path("planar_2r").read_text().replace('<mass value="0.5"/>', '<mass value="0.6"/>')
    result = check_urdf(_renamed(tmp_path, "joint2", "elbow", text=text), path)
    assert not result.passed and "the chain's joints changed" in result.structure
    message = result.message()
    assert "its chain did not" not in message
    assert "joints: +elbow, -joint2" in message


def test_check_hint_repeats_the_chain_options(tmp_path, capsys):
    """The command a failed check suggests rewrites the same chain: --base, --tip, and the
    xacro arguments, as the pytest plugin's suggestion does; the library's result names the
    Python call instead."""
    from armdyn.cli.snapshot import snapshot_command

    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    _, path = snapshot_urdf(urdf, base="base_link", tip="link2")
    urdf.write_text(urdf.read_text().replace('<mass value="0.5"/>', '<mass value="0.6"/>'))
    assert cli.main(["check", str(urdf)]) == cli.ExitCode.MISMATCH
    out = capsys.readouterr().out
    command = snapshot_command(urdf, path, base="base_link", tip="link2")
    assert command == f"armdyn snapshot {urdf} --base base_link --tip link2 -o {path}"
    assert f"rewrite the snapshot: {command}" in out
    result = check_urdf(urdf)
    assert not result.passed and result.message().endswith(
        f"rewrite the snapshot: armdyn.checks.snapshot_urdf('{urdf}', '{path}', "
        "base='base_link', tip='link2')")


def test_urdf_and_xacro_of_one_name_get_two_snapshots():
    assert default_snapshot_path("robot/arm.urdf").as_posix() == "robot/arm.dyn.json"
    assert default_snapshot_path("robot/arm.urdf.xacro").as_posix() == "robot/arm.xacro.dyn.json"
    assert default_snapshot_path("robot/arm.xacro").as_posix() == "robot/arm.xacro.dyn.json"


def test_xacro_snapshot_of_the_old_name_is_still_found(tmp_path):
    """A .xacro snapshot written under the old default name (arm.dyn.json) is still used."""
    pytest.importorskip("xacro")
    for name in ("two_link.urdf.xacro", "two_link_macros.xacro"):
        (tmp_path / name).write_bytes((REPO / "tests" / "data" / name).read_bytes())
    xacro = tmp_path / "two_link.urdf.xacro"
    snapshot_urdf(xacro, tmp_path / "two_link.dyn.json", xacro_args={"m2": "0.5"})
    assert check_urdf(xacro).passed


def test_version_1_snapshot_is_still_read(tmp_path):
    """A snapshot of format version 1 (written before the per-link records) still checks."""
    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    result = check_urdf(urdf, REPO / "tests" / "data" / "planar_2r.v1.dyn.json")
    assert result.passed and not result.changes
    urdf.write_text(urdf.read_text().replace('<mass value="0.5"/>', '<mass value="0.6"/>'))
    result = check_urdf(urdf, REPO / "tests" / "data" / "planar_2r.v1.dyn.json")
    assert not result.passed and "link 'link2': mass: 0.5 -> 0.6 kg" in str(result.changes[0])


def test_validate_json_records_xacro_args(tmp_path):
    """validate --json records the xacro arguments, and the JUnit suite names the variant."""
    pytest.importorskip("xacro")
    xacro = REPO / "tests" / "data" / "two_link.urdf.xacro"
    report, junit = tmp_path / "r.json", tmp_path / "r.xml"
    assert cli.main(["validate", str(xacro), "--xacro-arg", "m2:=0.7", "--samples", "2",
                     "--json", str(report), "--junit", str(junit)]) == cli.ExitCode.OK
    assert json.loads(report.read_text())["inputs"]["xacro_args"] == {"m2": "0.7"}
    suite = ET.parse(junit).getroot().find("testsuite").get("name")
    assert "m2:=0.7" in suite


def test_junit_suite_names_differ_between_variants():
    """Two chains of one robot (another tip) are two JUnit suites, not one name twice."""
    whole = validate(arm_of("planar_2r"), samples=1)
    from armdyn import load_urdf

    short = validate(load_urdf(urdf_path("planar_2r"), tip="link1"), samples=1)
    names = [ET.fromstring(r.to_junit()).find("testsuite").get("name") for r in (whole, short)]
    assert names[0] != names[1] and "link1" in names[1]


def test_check_result_is_frozen(tmp_path):
    """A CheckResult is built once with named fields and cannot be changed afterwards."""
    import dataclasses

    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    snapshot_urdf(urdf)
    result = check_urdf(urdf)
    assert result.passed and isinstance(result.quantities, tuple)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.structure = "edited"
