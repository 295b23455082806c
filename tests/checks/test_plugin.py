"""The pytest plugin (armdyn/pytest_plugin.py): the ``armdyn_check`` fixture and
``--armdyn-update``, exercised in a user's test suite run by ``pytester``.

The plugin is registered by the ``pytest11`` entry point once armdyn is installed with it;
before that (or with plugin autoloading off) the runs load it with ``-p``.
"""

from __future__ import annotations

import os
from importlib.metadata import entry_points

import pytest

import armdyn.pytest_plugin  # noqa: F401
from armdyn.checks.snapshot import load_snapshot, make_snapshot, snapshot_urdf
from conftest import arm_of, urdf_path

pytest_plugins = ["pytester"]

TEST_FILE = """
def test_arm(armdyn_check):
    result = armdyn_check("urdf/my_arm.urdf")
    assert result.passed
"""


def _plugin_options() -> list:
    registered = any(ep.value.split(":")[0] == "armdyn.pytest_plugin"
                     for ep in entry_points(group="pytest11"))
    if registered and not os.environ.get("PYTEST_DISABLE_PLUGIN_AUTOLOAD"):
        return []
    return ["-p", "armdyn.pytest_plugin"]


@pytest.fixture(scope="module", autouse=True)
def _imports_before_inner_runs():
    """Run the plugin's code path once here first: pytester's in-process runs drop the modules
    first imported inside them, and some extension modules (Pinocchio's, trimesh's via
    yourdfpy) abort the process when imported a second time."""
    import armdyn.symbolic.christoffel  # noqa: F401  (the inner runs compile changed URDFs)

    make_snapshot(arm_of("planar_2r"))


@pytest.fixture
def project(pytester):
    """A user's repository: urdf/my_arm.urdf (the planar 2R arm) and a test of it."""
    (pytester.path / "urdf").mkdir()
    (pytester.path / "urdf" / "my_arm.urdf").write_bytes(urdf_path("planar_2r").read_bytes())
    pytester.makepyfile(test_arm=TEST_FILE)
    return pytester


def run(pytester, *args):
    return pytester.runpytest(*_plugin_options(), "-p", "no:cacheprovider",
                              "-W", "ignore::pytest.PytestAssertRewriteWarning", *args)


def test_missing_snapshot_fails_and_says_how_to_write_it(project):
    result = run(project)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines([("*my_arm.dyn.json: no armdyn snapshot of urdf/my_arm.urdf yet; "
                                 "write it with: pytest --armdyn-update*")])
    assert not (project.path / "urdf" / "my_arm.dyn.json").exists()


def test_update_writes_then_check_passes_then_a_change_fails(project):
    """--armdyn-update writes the snapshot; a plain run passes; a changed mass fails, named."""
    result = run(project, "--armdyn-update")
    result.assert_outcomes(passed=1)
    result.stdout.fnmatch_lines(["*armdyn: wrote 1 snapshot(s)*", "*urdf/my_arm.dyn.json"])
    snapshot = project.path / "urdf" / "my_arm.dyn.json"
    written = snapshot.read_text()
    assert written.startswith('{\n "schema": "armdyn.snapshot/2"')

    run(project).assert_outcomes(passed=1)

    urdf = project.path / "urdf" / "my_arm.urdf"
    urdf.write_text(urdf.read_text().replace('<mass value="0.5"/>', '<mass value="0.6"/>'))
    result = run(project)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines([
        "*FAIL: urdf/my_arm.urdf differs from urdf/my_arm.dyn.json*",
        "*link 'link2': mass: 0.5 -> 0.6 kg*",
        "*M    armdyn    FAIL*",
        "*cause: armdyn and Pinocchio both changed*",
    ])
    assert "worst M[joint1, joint1] at state 0: 1.21875 -> 1.375" in result.stdout.str()
    assert "Traceback" not in result.stdout.str()
    assert snapshot.read_text() == written  # a failing check never rewrites

    run(project, "--armdyn-update").assert_outcomes(passed=1)  # deliberately accepted
    run(project).assert_outcomes(passed=1)
    assert '"mass": 0.6' in snapshot.read_text()


def test_corrupt_snapshot_fails_clearly(project):
    (project.path / "urdf" / "my_arm.dyn.json").write_text('{"schema": "armdyn.snapshot/1", ')
    result = run(project)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines([("*armdyn: urdf/my_arm.dyn.json: snapshot: is corrupt: not valid "
                                 "JSON*")])


def test_explicit_snapshot_path_and_chain_options(project):
    """snapshot=, tip= and tolerances are passed through; the result is returned."""
    project.makepyfile(test_arm="""
        def test_arm(armdyn_check):
            result = armdyn_check("urdf/my_arm.urdf", snapshot="snapshots/arm.json",
                                  tip="link2", rtol=1e-8, atol=1e-9)
            assert result.rtol == 1e-8 and result.joint_names == ["joint1", "joint2"]
    """)
    run(project, "--armdyn-update").assert_outcomes(passed=1)
    assert (project.path / "snapshots" / "arm.json").exists()
    run(project).assert_outcomes(passed=1)


def test_bad_urdf_fails_with_its_message(project):
    (project.path / "urdf" / "my_arm.urdf").write_text("<robot name='r'><link name='a'>")
    result = run(project, "--armdyn-update")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*armdyn: urdf/my_arm.urdf: XML: malformed*"])


def test_option_is_listed_in_help(pytester):
    result = pytester.runpytest(*_plugin_options(), "--help")
    result.stdout.fnmatch_lines(["*--armdyn-update*"])


def test_missing_snapshot_command_carries_the_fixture_options(project):
    """The suggested `armdyn snapshot` command repeats the fixture's --tip (and base, xacro)."""
    project.makepyfile(test_arm=(
        "def test_arm(armdyn_check):\n"
        "    armdyn_check('urdf/my_arm.urdf', tip='link2')\n"))
    result = run(project)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*armdyn snapshot urdf/my_arm.urdf --tip link2 -o *"])


def test_update_keeps_a_parametric_snapshots_parameters(project):
    """--armdyn-update rewrites a parametric snapshot with its parameters, not a plain one."""
    snapshot = project.path / "urdf" / "my_arm.dyn.json"
    snapshot_urdf(project.path / "urdf" / "my_arm.urdf", snapshot, parameters="link2.mass")
    urdf = project.path / "urdf" / "my_arm.urdf"
    urdf.write_text(urdf.read_text().replace('<mass value="0.5"/>', '<mass value="0.6"/>'))
    run(project, "--armdyn-update").assert_outcomes(passed=1)
    record = load_snapshot(snapshot)["inputs"]["parameters"]
    assert record["names"] == ["link2.mass"] and record["nominal"] == [0.6]
    run(project).assert_outcomes(passed=1)


def test_update_records_a_snapshots_frames_again(project):
    """--armdyn-update rewrites a snapshot with frames (snapshot --frames) with the same frames,
    their values those of the changed URDF, and the check after it passes."""
    urdf = project.path / "urdf" / "my_arm.urdf"
    snapshot = project.path / "urdf" / "my_arm.dyn.json"
    snapshot_urdf(urdf, snapshot, frames="link2")
    before = load_snapshot(snapshot)["armdyn"]["frames"]["link2"]["placement"]
    text = urdf.read_text()
    assert text.count('<origin xyz="1.0 0.0 0.0" rpy="0 0 0"/>') == 1  # joint2's origin
    urdf.write_text(text.replace('<origin xyz="1.0 0.0 0.0" rpy="0 0 0"/>',
                                 '<origin xyz="1.2 0.0 0.0" rpy="0 0 0"/>'))
    run(project).assert_outcomes(failed=1)
    run(project, "--armdyn-update").assert_outcomes(passed=1)
    document = load_snapshot(snapshot)
    assert document["inputs"]["frames"] == ["link2"]
    after = document["armdyn"]["frames"]["link2"]["placement"]
    assert abs(after[0][0][3] - before[0][0][3] - 0.2) < 1e-12  # link2 moved 0.2 m along x at q=0
    run(project).assert_outcomes(passed=1)


def test_fixture_takes_parameters(project):
    """parameters= is passed to the snapshot written and to the check."""
    project.makepyfile(test_arm="""
        def test_arm(armdyn_check):
            result = armdyn_check("urdf/my_arm.urdf", parameters="link*.mass")
            assert result.parameters["names"] == ["link1.mass", "link2.mass"]
    """)
    run(project, "--armdyn-update").assert_outcomes(passed=1)
    record = load_snapshot(project.path / "urdf" / "my_arm.dyn.json")["inputs"]["parameters"]
    assert record["names"] == ["link1.mass", "link2.mass"]
    run(project).assert_outcomes(passed=1)


def test_a_floating_base_is_recorded_checked_and_kept(pytester):
    """``armdyn_check(urdf, root_joint="free-flyer")`` with --armdyn-update records the root
    joint; a check without it takes the snapshot's; a rewrite without it keeps it."""
    (pytester.path / "urdf").mkdir()
    (pytester.path / "urdf" / "solo.urdf").write_bytes(urdf_path("solo12").read_bytes())
    snapshot = pytester.path / "urdf" / "solo.dyn.json"
    call = 'def test_solo(armdyn_check):\n    assert armdyn_check("urdf/solo.urdf"{}).passed\n'
    pytester.makepyfile(test_solo=call.format(', root_joint="free-flyer"'))
    run(pytester, "--armdyn-update").assert_outcomes(passed=1)
    assert load_snapshot(snapshot)["inputs"]["root_joint"] == "free-flyer"
    pytester.makepyfile(test_solo=call.format(""))
    run(pytester).assert_outcomes(passed=1)
    run(pytester, "--armdyn-update").assert_outcomes(passed=1)
    assert load_snapshot(snapshot)["inputs"]["root_joint"] == "free-flyer"
    pytester.makepyfile(test_solo=call.format(', root_joint="fixed"'))
    result = run(pytester)
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*the root joint changed: recorded 'free-flyer'; now 'fixed'*"])
