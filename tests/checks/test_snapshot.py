"""Dynamics snapshots (armdyn/snapshot.py): round trip, detection of changes, bad snapshots,
and the ``armdyn snapshot`` / ``armdyn check`` commands.

The planar 2R arm (compiled once per session by conftest) is the recorded arm; each changed
copy of its URDF costs one derivation and compilation (about a second).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import armdyn
from armdyn import cli
from armdyn.checks.regression import check_snapshot, check_urdf
from armdyn.checks.snapshot import (
    DEFAULT_SAMPLES,
    SnapshotError,
    default_snapshot_path,
    load_snapshot,
    make_snapshot,
    snapshot_text,
    snapshot_urdf,
    write_snapshot,
)
from armdyn.checks.snapshot import checksum as _checksum
from conftest import arm_of, urdf_path

HAND_PICKED_STATES = 6  # armdyn.validate.sample_states' fixed states before the random ones


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """The planar 2R arm's snapshot, as a document and as a file beside a copy of the URDF."""
    folder = tmp_path_factory.mktemp("snapshot")
    urdf = folder / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    document = make_snapshot(arm_of("planar_2r"))
    path = write_snapshot(document, default_snapshot_path(urdf))
    return {"urdf": urdf, "path": path, "document": document}


def changed_copy(folder, old: str, new: str, name: str = "changed.urdf"):
    """A copy of planar_2r.urdf with one piece of text replaced."""
    text = urdf_path("planar_2r").read_text()
    assert text.count(old) == 1, old
    path = folder / name
    path.write_text(text.replace(old, new))
    return path


# --------------------------------------------------------------------------- the format


def test_snapshot_content(recorded):
    """Format, version, states, both libraries' values, the chain and the sha256 are recorded;
    a fixed base's snapshot is format version 2, as before floating bases (version 3)."""
    document, arm = recorded["document"], arm_of("planar_2r")
    assert document["schema"] == "armdyn.snapshot/2"
    assert document["format_version"] == 2
    assert "root_joint" not in document["inputs"] and "root_joint" not in document["chain"]
    assert document["inputs"]["urdf_sha256"] == arm.urdf_sha256
    assert document["joint_names"] == ["joint1", "joint2"]
    count = HAND_PICKED_STATES + DEFAULT_SAMPLES
    assert np.array(document["states"]["q"]).shape == (count, 2)
    for source in ("armdyn", "pinocchio"):
        assert np.array(document[source]["M"]).shape == (count, 2, 2)
        assert np.array(document[source]["tau"]).shape == (count, 2)
    np.testing.assert_allclose(document["armdyn"]["M"], document["pinocchio"]["M"], rtol=1e-12,
                               atol=1e-12)
    assert [b["links"] for b in document["chain"]["bodies"]] == [["link1"], ["link2"]]
    assert document["chain"]["joints"][1]["origin_translation"] == [1.0, 0.0, 0.0]
    assert {"armdyn", "pinocchio", "numpy"} <= set(document["versions"])


def test_snapshot_is_deterministic_and_exact(recorded):
    """The same arm gives the same bytes; the file reads back to the same doubles."""
    again = make_snapshot(arm_of("planar_2r"))
    assert snapshot_text(again) == snapshot_text(recorded["document"])
    assert load_snapshot(recorded["path"]) == recorded["document"]
    assert json.loads(recorded["path"].read_text()) == recorded["document"]


@pytest.mark.parametrize("urdf, expected", [
    ("urdf/arm.urdf", "urdf/arm.dyn.json"),
    ("arm.urdf.xacro", "arm.xacro.dyn.json"),
    ("robot/arm.xacro", "robot/arm.xacro.dyn.json"),
    ("arm", "arm.dyn.json"),
])
def test_default_snapshot_path(urdf, expected):
    assert default_snapshot_path(urdf).as_posix() == expected


# --------------------------------------------------------------------------- checking


def test_round_trip_passes(recorded):
    """Snapshot then check of the same URDF: pass, no changes reported."""
    result = check_urdf(recorded["urdf"], recorded["path"])
    assert result.passed, result.message()
    assert not result.changes and result.structure is None
    assert len(result.quantities) == 8  # M, C, g, tau for armdyn and Pinocchio
    assert result.message().startswith("PASS")
    assert check_snapshot(arm_of("planar_2r"), recorded["document"]).passed


@pytest.mark.parametrize("old, new, kind, link, detail", [
    ('<mass value="0.5"/>', '<mass value="0.6"/>', "mass", "link2", "0.5 -> 0.6 kg"),
    ('iyy="0.125"', 'iyy="0.126"', "inertia", "link1", "iyy 0.125 -> 0.126"),
    ('<origin xyz="1.0 0.0 0.0" rpy="0 0 0"/>', '<origin xyz="1.0 0.0 0.05" rpy="0 0 0"/>',
     "geometry", "link1", "joint 'joint2' origin xyz (1, 0, 0) -> (1, 0, 0.05) m"),
], ids=["mass", "inertia", "joint-origin"])
def test_a_change_fails_naming_the_link(recorded, tmp_path, old, new, kind, link, detail):
    """One link's mass, one inertia entry, one joint origin: the check fails and says which."""
    result = check_urdf(changed_copy(tmp_path, old, new), recorded["path"])
    assert not result.passed
    assert [(c.kind, c.link) for c in result.changes] == [(kind, link)]
    message = result.message()
    assert message.startswith("FAIL")
    assert f"link '{link}': {kind}: {detail}" in message
    failed = [q for q in result.quantities if not q.passed]
    assert {q.source for q in failed} == {"armdyn", "pinocchio"}
    assert "M" in {q.quantity for q in failed}
    assert "armdyn and Pinocchio both changed" in message
    for q in failed:
        assert set(q.joints) <= {"joint1", "joint2"} and q.joints
        assert q.failed_states > 0
        assert f"{q.quantity}[" in q.summary() and q.worst_entry[0] in q.summary()


def test_mass_change_reports_the_size_of_the_change(recorded, tmp_path):
    """The worst entry's recorded and current values are those of the two models."""
    result = check_urdf(changed_copy(tmp_path, '<mass value="0.5"/>', '<mass value="0.6"/>'),
                        recorded["path"])
    m22 = {q.source: q for q in result.quantities if q.quantity == "M"}["armdyn"]
    # M at q = 0: M11 = I1 + I2 + m1 lc1^2 + m2 (l1 + lc2)^2 grows by 0.1 * 1.25^2.
    assert m22.worst_entry == ("joint1", "joint1")
    assert m22.current - m22.recorded == pytest.approx(0.1 * 1.25 ** 2, rel=1e-9)


def test_change_without_effect_on_the_dynamics_passes_with_a_note(recorded, tmp_path):
    """The planar arm never turns about x: its ixx changes nothing, and the check says so."""
    result = check_urdf(changed_copy(tmp_path, 'ixx="0.00390625"', 'ixx="0.005"'),
                        recorded["path"])
    assert result.passed, result.message()
    assert [(c.kind, c.link) for c in result.changes] == [("inertia", "link1")]
    assert "do not affect M, C, g, tau" in result.message()


def test_comment_only_change_passes(recorded, tmp_path):
    """Other bytes, same chain: pass, with the new sha256 noted."""
    result = check_urdf(changed_copy(tmp_path, "<robot name=", "<!-- edited -->\n<robot name="),
                        recorded["path"])
    assert result.passed and not result.changes
    assert result.urdf_sha256 != result.recorded_urdf_sha256
    assert "its chain did not" in result.message()


class _ScaledGravity:
    """A compiled model whose g (hence tau) is off by a relative 1e-6: a bug in armdyn."""

    def __init__(self, dynamics):
        self.dynamics = dynamics

    def __getattr__(self, name):
        return getattr(self.dynamics, name)

    def g(self, q):
        return self.dynamics.g(q) * (1 + 1e-6)

    def tau(self, q, dq, ddq):
        return self.dynamics.tau(q, dq, ddq) + 1e-6 * self.dynamics.g(q)


def test_a_change_of_armdyn_alone_is_told_apart(recorded):
    """Only armdyn's values moved (Pinocchio's did not): the cause names armdyn."""
    arm = arm_of("planar_2r")
    result = check_snapshot(arm, recorded["document"], dynamics=_ScaledGravity(arm.dynamics()))
    assert not result.passed
    assert sorted(result.failed()) == ["g (armdyn)", "tau (armdyn)"]
    assert "only armdyn's values changed" in result.cause()
    assert not result.changes


def test_other_joints_cannot_be_compared(recorded):
    """A URDF with another chain fails with both joint lists, without comparing values."""
    result = check_snapshot(arm_of("pendulum"), recorded["document"])
    assert not result.passed and not result.quantities
    assert "joint1, joint2" in result.structure and "values cannot be compared" in result.message()


def test_recorded_base_and_tip_are_used(recorded, tmp_path):
    """check_urdf loads the chain the snapshot recorded (base, tip) unless told otherwise."""
    document = make_snapshot(arm_of("planar_2r"))
    document["inputs"]["tip"] = "link1"  # as if recorded with --tip link1 ...
    document["checksum"] = _checksum(document)
    path = write_snapshot(document, tmp_path / "tip.dyn.json")
    result = check_urdf(recorded["urdf"], path)  # ... so the chain has one joint only
    assert not result.passed and "recorded joint1, joint2; now joint1" in result.structure


# --------------------------------------------------------------------------- bad snapshots


def _edited(document, edit):
    document = json.loads(json.dumps(document))
    edit(document)
    return document


def _resealed(edit):
    """An edit after which the checksum is recomputed (a well-formed but wrong document)."""
    def apply(document):
        edit(document)
        document["checksum"] = _checksum(document)
    return apply


@pytest.mark.parametrize("text, match", [
    ("{", r"is corrupt: not valid JSON at line 1"),
    ("", r"is corrupt: not valid JSON"),
    ("[1, 2]", r"is not an armdyn snapshot"),
    ('{"schema": "armdyn.validate/1"}', r"is not an armdyn snapshot"),
], ids=["truncated", "empty", "array", "other-schema"])
def test_corrupt_snapshot_text(tmp_path, text, match):
    path = tmp_path / "bad.dyn.json"
    path.write_text(text)
    with pytest.raises(SnapshotError, match=match) as info:
        load_snapshot(path)
    assert info.value.path == str(path) and info.value.element == "snapshot"


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["armdyn"]["M"][3][0].__setitem__(0, 1.5), r"checksum does not match"),
    (lambda d: d.pop("checksum"), r"'checksum' is missing"),
    (lambda d: d.__setitem__("format_version", 999), r"format version 999, newer than"),
    (lambda d: d.__setitem__("format_version", "1"), r"format_version '1' does not match"),
    (_resealed(lambda d: d["pinocchio"].pop("g")), r"'pinocchio.g' is missing"),
    (_resealed(lambda d: d["armdyn"]["C"].pop()), (r"'armdyn.C' has shape \(25, 2, 2\), "
     r"expected \(26, 2, 2\)")),
    (_resealed(lambda d: d["states"]["q"][0].__setitem__(0, "x")), (r"'states.q' is not an "
     r"array of numbers")),
    (_resealed(lambda d: d["chain"]["bodies"].pop()), r"'chain' has 2 joints and 1 bodies"),
    (_resealed(lambda d: d["chain"]["joints"][0].__setitem__("name", "other")),
     r"'chain.joints\[0\].name' is 'other'"),
], ids=["edited-number", "no-checksum", "future-version", "version-type", "missing-quantity",
        "short-array", "not-a-number", "missing-body", "joint-name"])
def test_corrupt_or_future_snapshot(recorded, tmp_path, edit, match):
    """Anything but an intact snapshot of this format version is refused, never passed."""
    path = tmp_path / "bad.dyn.json"
    path.write_text(json.dumps(_edited(recorded["document"], edit)))
    with pytest.raises(SnapshotError, match=match):
        load_snapshot(path)
    with pytest.raises(SnapshotError, match=match):
        check_urdf(recorded["urdf"], path)


def test_future_version_says_to_upgrade(recorded, tmp_path):
    """A newer format (which may look entirely different) is told apart from corruption."""
    path = tmp_path / "future.dyn.json"
    path.write_text(json.dumps({"schema": "armdyn.snapshot/999", "format_version": 999,
                                "anything": "new"}))
    with pytest.raises(SnapshotError, match=r"format version 999.*reads \(version 3\); upgrade "
                       r"armdyn"):
        load_snapshot(path)


def test_non_finite_number_is_corrupt(recorded, tmp_path):
    path = tmp_path / "nan.dyn.json"
    path.write_text(recorded["path"].read_text().replace('"mass": 0.5', '"mass": NaN'))
    with pytest.raises(SnapshotError, match="non-finite"):
        load_snapshot(path)


def test_missing_snapshot(tmp_path):
    with pytest.raises(SnapshotError, match=r"does not exist; write it first: "
                       r"armdyn\.checks\.snapshot_urdf\(URDF, SNAPSHOT\)"):
        load_snapshot(tmp_path / "none.dyn.json")


def test_snapshot_error_exits_3_like_a_bad_urdf():
    """A bad snapshot is a bad input file: exit 3, from the CLI's one table (not a URDFError)."""
    error = SnapshotError("x.dyn.json", "is corrupt")
    assert cli.exit_code(error) == cli.ExitCode.BAD_INPUT_FILE == 3
    assert isinstance(error, armdyn.ArmdynError) and not isinstance(error, armdyn.URDFError)


# --------------------------------------------------------------------------- the commands


def test_cli_snapshot_then_check(tmp_path, capsys):
    """armdyn snapshot writes NAME.dyn.json next to the URDF; armdyn check passes on it."""
    urdf = tmp_path / "planar_2r.urdf"
    urdf.write_bytes(urdf_path("planar_2r").read_bytes())
    assert cli.main(["snapshot", str(urdf)]) == cli.ExitCode.OK
    out = capsys.readouterr().out
    assert f"wrote {tmp_path / 'planar_2r.dyn.json'}" in out and "26 states" in out
    junit = tmp_path / "check.xml"
    report = tmp_path / "check.json"
    assert cli.main(["check", str(urdf), "--junit", str(junit), "--json",
                          str(report)]) == cli.ExitCode.OK
    assert capsys.readouterr().out.startswith("PASS")
    suite = ET.parse(junit).getroot()
    assert suite.get("tests") == "9" and suite.get("failures") == "0"
    assert json.loads(report.read_text())["passed"] is True


def test_cli_check_reports_a_change(recorded, tmp_path, capsys):
    """Exit 1, the link and the quantities on stdout, failures in the JUnit XML."""
    urdf = changed_copy(tmp_path, '<mass value="0.5"/>', '<mass value="0.6"/>')
    junit = tmp_path / "check.xml"
    code = cli.main(["check", str(urdf), "--against", str(recorded["path"]), "--junit",
                          str(junit)])
    assert code == cli.ExitCode.MISMATCH
    out = capsys.readouterr().out
    assert "link 'link2': mass: 0.5 -> 0.6 kg" in out and "M[joint1, joint1]" in out
    suite = ET.parse(junit).getroot()
    assert suite.get("failures") == "8"
    assert "link2" in suite.find(".//failure").text


@pytest.mark.parametrize("text", ["{", '{"schema": "armdyn.snapshot/999", "format_version": 999}'],
                         ids=["corrupt", "future"])
def test_cli_bad_snapshot_exits_3(recorded, tmp_path, capsys, text):
    path = tmp_path / "bad.dyn.json"
    path.write_text(text)
    assert cli.main(["check", str(recorded["urdf"]), "--against", str(path)]) == \
        cli.ExitCode.BAD_INPUT_FILE
    err = capsys.readouterr().err
    assert str(path) in err and len(err.strip().splitlines()) == 1


def test_cli_usage_errors(recorded, capsys):
    assert cli.main(["snapshot", str(recorded["urdf"]), "--samples", "-1"]) == cli.ExitCode.USAGE
    assert cli.main(["check", str(recorded["urdf"]), "--rtol", "-1"]) == cli.ExitCode.USAGE
    capsys.readouterr()


def test_cli_xacro_snapshot(tmp_path, capsys):
    """A .xacro input with arguments: recorded, and used again by check."""
    pytest.importorskip("xacro")
    from conftest import REPO

    source = REPO / "tests" / "data"
    for name in ("two_link.urdf.xacro", "two_link_macros.xacro"):
        (tmp_path / name).write_bytes((source / name).read_bytes())
    xacro = tmp_path / "two_link.urdf.xacro"
    assert cli.main(["snapshot", str(xacro), "--xacro-arg", "m2:=0.5"]) == cli.ExitCode.OK
    document = load_snapshot(tmp_path / "two_link.xacro.dyn.json")
    assert document["inputs"]["xacro_args"] == {"m2": "0.5"} and "xacro" in document["versions"]
    assert cli.main(["check", str(xacro)]) == cli.ExitCode.OK
    assert cli.main(["check", str(xacro), "--xacro-arg", "m2:=0.6"]) == cli.ExitCode.MISMATCH
    assert "link 'link2': mass: 0.5 -> 0.6 kg" in capsys.readouterr().out


FLANGE = """
  <joint name="flange_mount" type="fixed">
    <parent link="link2"/>
    <child link="flange"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange">
    <inertial>
      <mass value="MASS"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
</robot>"""


def test_change_of_a_merged_link_names_its_body(tmp_path):
    """A link on a fixed joint is part of its parent's body: the change names the link, and
    the body it is merged into."""
    before = changed_copy(tmp_path, "</robot>", FLANGE.replace("MASS", "0.2"), "before.urdf")
    after = changed_copy(tmp_path, "</robot>", FLANGE.replace("MASS", "0.3"), "after.urdf")
    _, path = snapshot_urdf(before, tmp_path / "before.dyn.json")
    result = check_urdf(after, path)
    assert not result.passed
    assert [str(c) for c in result.changes][0].startswith(
        "link 'flange': mass: 0.2 -> 0.3 kg (merged into the body of joint 'joint2')")
