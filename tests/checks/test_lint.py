"""armdyn lint: the unmodified arms pass, every seeded slip is an error naming its link."""

from __future__ import annotations

from pathlib import Path

import pytest
from lxml import etree

from armdyn.checks.geometry import resolve_mesh
from armdyn.checks.plausibility import ERROR, lint
from armdyn.cli import main
from conftest import REAL_ARMS, urdf_path

# (robot, link seeded, how its decimal point goes missing: the attribute edited)
ARMS = [("design_arm", "link2", "com"), ("ur5", "forearm_link", "mass"),
        ("panda", "panda_link4", "mass")]


def _seeded(name: str, link: str, slip: str, folder: Path) -> Path:
    """The robot's URDF with one slip on one link, meshes as absolute paths."""
    source = urdf_path(name)
    root = etree.fromstring(source.read_bytes())
    for mesh in root.iter("mesh"):
        found = resolve_mesh(mesh.get("filename"), source.parent)
        assert found is not None, mesh.get("filename")
        mesh.set("filename", str(found))
    inertial = root.find(f"link[@name='{link}']/inertial")
    mass, origin, inertia = (inertial.find(t) for t in ("mass", "origin", "inertia"))
    if slip == "mass x 1000":
        mass.set("value", repr(float(mass.get("value")) * 1000))
    elif slip == "com moved 10 m":
        xyz = [float(v) for v in origin.get("xyz").split()]
        origin.set("xyz", f"{xyz[0] + 10.0} {xyz[1]} {xyz[2]}")
    elif slip == "inertia x 1e6":
        for key, value in inertia.attrib.items():
            inertia.set(key, repr(float(value) * 1e6))
    elif slip == "missing decimal point: mass":
        mass.set("value", mass.get("value").replace(".", ""))
    else:  # the CoM's last coordinate, 0.1875 -> 01875
        xyz = origin.get("xyz").split()
        origin.set("xyz", " ".join(xyz[:2] + [xyz[2].replace(".", "")]))
    path = folder / f"{name}.urdf"
    path.write_bytes(etree.tostring(root))
    return path


@pytest.mark.parametrize("name", [arm for arm, _, _ in ARMS])
def test_unmodified_arms_have_no_errors(name):
    report = lint(urdf_path(name), tip=REAL_ARMS.get(name))
    assert report.passed, report.table()


@pytest.mark.parametrize("slip", ["mass x 1000", "com moved 10 m", "inertia x 1e6",
                                  "missing decimal point"])
@pytest.mark.parametrize("name, link, where", ARMS)
def test_every_seeded_slip_is_an_error_naming_the_link(tmp_path, name, link, where, slip):
    if slip == "missing decimal point":
        slip = f"{slip}: {where}"
    path = _seeded(name, link, slip, tmp_path)
    report = lint(path, tip=REAL_ARMS.get(name))
    errors = [f for f in report.findings if f.level == ERROR]
    assert not report.passed
    assert [f for f in errors if f.name == link], report.table()
    assert all(f.name == link for f in errors), report.table()
    args = ["lint", str(path)] + (["--tip", REAL_ARMS[name]] if REAL_ARMS.get(name) else [])
    assert main(args) == 1


def test_strict_ignore_and_mass(tmp_path, capsys):
    ur5 = str(urdf_path("ur5"))
    assert main(["lint", ur5]) == 0
    assert main(["lint", ur5, "--strict"]) == 1
    assert main(["lint", ur5, "--strict", "--ignore",
                 "com-outside-geometry,inertia-size,density"]) == 0
    assert main(["lint", ur5, "--mass", "1.8"]) == 1  # the links weigh 18.4 kg
    assert "total-mass" in capsys.readouterr().out
    assert main(["lint", ur5, "--ignore", "no-such-id"]) == 2
    assert main(["lint", ur5, "--json", str(tmp_path / "l.json"), "--junit",
                 str(tmp_path / "l.xml")]) == 0
    assert '"armdyn.lint/1"' in (tmp_path / "l.json").read_text()


def test_dynamics_and_limits_are_reported(tmp_path):
    text = urdf_path("design_arm").read_text().replace(
        '<limit lower="-3.0" upper="3.0" effort="100.0" velocity="2.0"/>',
        '<limit lower="-3.0" upper="3.0" effort="0" velocity="2.0"/>'
        '<dynamics damping="0.5" friction="0.1"/>', 1)
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    ids = {(f.id, f.name) for f in lint(path).findings}
    assert {("limit-zero", "joint1"), ("dynamics-not-modelled", "joint1")} <= ids


def test_massless_links_placeholders_ratios_and_missing_geometry(tmp_path):
    root = etree.fromstring(urdf_path("design_arm").read_bytes())
    inertial = root.find("link[@name='link3']/inertial")
    inertial.getparent().remove(inertial)
    for name in ("link1", "link2"):
        inertia = root.find(f"link[@name='{name}']/inertial/inertia")
        for key in ("ixx", "iyy", "izz"):
            inertia.set(key, "0.001")
    root.find("link[@name='link5']/inertial/mass").set("value", "0.005")
    visual = root.find("link[@name='link6']/visual")
    visual.find("geometry")[0].tag = "mesh"
    visual.find("geometry")[0].attrib.clear()
    visual.find("geometry")[0].set("filename", "package://nowhere/link6.stl")
    path = tmp_path / "arm.urdf"
    path.write_bytes(etree.tostring(root))
    found = {(f.id, f.level, f.name) for f in lint(path).findings}
    assert ("massless-moving-link", "warning", "link3") in found
    assert {("placeholder-inertia", "warning", "link1"),
            ("placeholder-inertia", "warning", "link2")} <= found
    assert ("mass-ratio", "warning", "link4") in found  # 1 kg next to 5 g
    assert ("geometry-missing", "info", "link6") in found


def test_pendulum_passes():
    """A bob 0.5 m below a joint at the origin, without geometry, is within reach; its
    documented I = 0.01 on its one link is not a placeholder."""
    report = lint(urdf_path("pendulum"))
    ids = {f.id for f in report.findings}
    assert report.passed and not {"com-beyond-reach", "placeholder-inertia"} & ids, \
        report.table()
    assert main(["lint", str(urdf_path("pendulum"))]) == 0
def test_unknown_ignore_id_with_a_newline_is_one_line():
    """A control character in an --ignore id is escaped in the API's message too."""
    from armdyn.errors import InputError

    with pytest.raises(InputError) as caught:
        lint(urdf_path("pendulum"), ignore=["x\ny"])
    assert "\n" not in str(caught.value) and "x\\ny" in str(caught.value)
