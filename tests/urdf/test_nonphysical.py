"""Links whose mass or inertia no rigid body has: refused by default in one line naming the
file, the link, its numbers and the way out; modelled as given with ``allow_nonphysical=True``
(``--allow-nonphysical``), one warning per link, and then equal to Pinocchio, which computes
with them. Also the ``root_joint`` argument (only ``"fixed"`` so far)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

import armdyn
from armdyn import cli
from armdyn.errors import InputError, NonPhysicalWarning, URDFInertiaError
from conftest import urdf_path

NONPHYSICAL = Path(__file__).resolve().parents[1] / "data" / "nonphysical.urdf"
# link2 breaks the triangle inequality; link3 is not positive semi-definite.
PHYSICAL_LINK2 = ('ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.05"',
                  'ixx="0.03" ixy="0.0" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.05"')


@pytest.mark.parametrize("edit, link, problem", [
    (None, "link2", "breaks the triangle inequality: principal moments 0.01 + 0.01 < 0.05"),
    (PHYSICAL_LINK2, "link3", "is not positive semi-definite (principal moment -0.002)"),
    (('<mass value="1.0"/>', '<mass value="-1.0"/>'), "link2", "mass -1.0 is negative"),
])
def test_a_nonphysical_link_is_refused_naming_it_and_the_way_out(edit, link, problem):
    """The one-line error names the file, the link, its numbers, and allow_nonphysical=True."""
    text = NONPHYSICAL.read_text()
    if edit is not None:
        text = text.replace(*edit)
    with pytest.raises(URDFInertiaError, match=link) as caught:
        armdyn.load_urdf_string(text, source="arm.urdf")
    message = str(caught.value)
    assert message.startswith(f"arm.urdf: link '{link}': ") and problem in message
    assert message.endswith("(or load with allow_nonphysical=True to model it as given, as "
                            "Pinocchio does)")
    assert "\n" not in message and caught.value.name == link


def test_allowed_each_link_is_warned_about_and_the_model_matches_pinocchio():
    """One NonPhysicalWarning per link, and every quantity equal to Pinocchio's."""
    with pytest.warns(NonPhysicalWarning) as caught:
        arm = armdyn.load_urdf(NONPHYSICAL, allow_nonphysical=True)
    ours = [str(w.message) for w in caught if w.category is NonPhysicalWarning]
    assert len(ours) == 2, ours
    assert "link 'link2'" in ours[0] and "triangle inequality" in ours[0]
    assert "link 'link3'" in ours[1] and "not positive semi-definite" in ours[1]
    assert all(m.endswith("(modelled as given: allow_nonphysical=True)") for m in ours)
    assert arm.allow_nonphysical and arm.dof == 3
    report = armdyn.validate(arm, samples=5, seed=1)
    assert report.passed, report.table()
    assert report.to_json()["inputs"]["allow_nonphysical"] is True
    assert ", non-physical inertias allowed" in report.table().splitlines()[0]
    plain = armdyn.validate(armdyn.load_urdf(urdf_path("planar_2r")), samples=1,
                            derivatives=False)
    assert "allow_nonphysical" not in plain.to_json()["inputs"]


def test_the_cached_chain_says_it_again_and_does_not_serve_the_refusing_load():
    """A load from the chain cache repeats the warnings as NonPhysicalWarning; a later load
    without allow_nonphysical is still refused (the two are cached apart)."""
    for _ in range(2):
        with pytest.warns(NonPhysicalWarning, match="link2"):
            armdyn.load_urdf(NONPHYSICAL, allow_nonphysical=True)
    with pytest.raises(URDFInertiaError, match="link2"):
        armdyn.load_urdf(NONPHYSICAL)


def test_a_parametric_model_of_an_allowed_arm_is_validated():
    """Its nominal values are non-physical, yet allowed: the parametric check samples them."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPhysicalWarning)
        arm = armdyn.load_urdf(NONPHYSICAL, allow_nonphysical=True)
        report = armdyn.validate(arm, samples=3, parameters=["link2.mass", "link3.com.x"],
                                 derivatives=False)
    assert report.passed, report.table()


def test_the_command_line_refuses_then_allows(capsys):
    """Exit 3 with the flag named; with --allow-nonphysical a warning per link and exit 0."""
    args = ["validate", str(NONPHYSICAL), "--samples", "2", "--no-derivatives"]
    assert cli.main(args) == cli.ExitCode.BAD_INPUT_FILE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "link 'link2'" in err
    assert "(or load with --allow-nonphysical to model it as given" in err
    assert cli.main(args + ["--allow-nonphysical"]) == cli.ExitCode.OK
    err = capsys.readouterr().err
    warned = [line for line in err.splitlines() if line.startswith("armdyn: warning:")]
    assert len(warned) == 2 and all("(modelled as given: --allow-nonphysical)" in line
                                    for line in warned), err


@pytest.mark.parametrize("robot, tip, link", [
    ("allegro_left_hand", "link_3.0", "link_3.0"),
    ("hyq", "lf_lowerleg", "lf_foot"),
    ("pr2", "head_tilt_link", "sensor_mount_link"),
])
def test_example_robot_data_robots_validate_when_allowed(robot, tip, link):
    """The robots issue 26 names as refused on every chain: refused by default naming the
    link, and equal to Pinocchio when allowed."""
    with pytest.raises(URDFInertiaError, match=f"link '{link}'"):
        armdyn.load_urdf(urdf_path(robot), tip=tip)
    with pytest.warns(NonPhysicalWarning, match=f"link '{link}'"):
        arm = armdyn.load_urdf(urdf_path(robot), tip=tip, allow_nonphysical=True)
    report = armdyn.validate(arm, samples=3, derivatives=False)
    assert report.passed, report.table()


def test_an_unknown_root_joint_is_refused_listing_the_valid_ones(capsys):
    """root_joint="fixed" is the default; a name armdyn does not model is one line listing
    the valid ones (Python's names from the library, the flag's from the command line)."""
    assert armdyn.load_urdf(urdf_path("planar_2r"), root_joint="fixed").dof == 2
    for call in (lambda: armdyn.load_urdf(urdf_path("planar_2r"), root_joint="floating"),
                 lambda: armdyn.load_urdf_string(urdf_path("planar_2r").read_text(),
                                                 root_joint="free_flyer")):
        with pytest.raises(InputError, match=r"root_joint='(floating|free_flyer)': not a root "
                                             r"joint armdyn models; give one of 'fixed', "
                                             r"'free-flyer', 'planar'"):
            call()
    assert cli.main(["inspect", str(urdf_path("planar_2r")), "--root-joint", "floating"]
                    ) == cli.ExitCode.USAGE
    err = capsys.readouterr().err
    assert err == ("armdyn inspect: --root-joint floating: not a root joint armdyn models; "
                   "valid: fixed, free-flyer, planar\n")


def test_lint_looks_at_an_allowed_chain_and_still_reports_its_links():
    """By default the import refuses the tree and lint goes link by link (each non-physical
    link an inertia-invalid error, no chain checks); allowed, it lints the chain too."""
    from armdyn.checks.plausibility import ERROR, lint

    refused = lint(NONPHYSICAL)
    found = {(f.name, f.level) for f in refused.findings if f.id == "inertia-invalid"}
    assert found == {("link2", ERROR), ("link3", ERROR)}, refused.table()
    assert refused.tip == "" and not refused.passed  # no chain: linted link by link
    with pytest.raises(URDFInertiaError, match="link2"):  # the import itself refuses it
        armdyn.load_urdf(NONPHYSICAL)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPhysicalWarning)
        report = lint(NONPHYSICAL, allow_nonphysical=True)
    found = {(f.name, f.level) for f in report.findings if f.id == "inertia-invalid"}
    assert found == {("link2", ERROR), ("link3", ERROR)}, report.table()
    assert report.tip == "link3" and not report.passed


def test_the_benchmark_builds_an_allowed_arm_in_its_fresh_process(tmp_path):
    """armdyn bench's build and cached-load children load the URDF as the parent did."""
    from armdyn.bench.builds import measure_build, measure_cached_load

    build = measure_build(NONPHYSICAL, None, None, tmp_path, allow_nonphysical=True)
    assert build["derive_s"] > 0 and build["compile_s"] > 0
    cached = measure_cached_load(NONPHYSICAL, None, None, tmp_path, allow_nonphysical=True)
    assert cached["dynamics_s"] >= 0


def test_a_snapshot_records_the_option_and_the_check_loads_so_too(tmp_path):
    """snapshot_urdf(allow_nonphysical=True) records it; check_urdf without it passes."""
    from armdyn.checks import check_urdf
    from armdyn.checks.snapshot import snapshot_urdf

    out = tmp_path / "arm.dyn.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPhysicalWarning)
        document, _ = snapshot_urdf(NONPHYSICAL, out, samples=2, allow_nonphysical=True)
        assert document["inputs"]["allow_nonphysical"] is True
        result = check_urdf(NONPHYSICAL, out)
    assert result.passed, result.message()
    assert "allow_nonphysical=True" in result.rewrite


def test_the_command_line_rewrite_hint_repeats_the_option(tmp_path):
    """The command `check` prints to rewrite the snapshot keeps --allow-nonphysical."""
    from armdyn.checks import check_urdf
    from armdyn.checks.snapshot import snapshot_urdf
    from armdyn.cli.snapshot import snapshot_command

    out = tmp_path / "arm.dyn.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPhysicalWarning)
        snapshot_urdf(NONPHYSICAL, out, samples=2, allow_nonphysical=True)
        result = check_urdf(NONPHYSICAL, out, rewrite=snapshot_command)
    assert result.rewrite.endswith(f"--allow-nonphysical -o {out}"), result.rewrite
