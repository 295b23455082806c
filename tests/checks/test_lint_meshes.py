"""armdyn lint on meshed URDFs laid out as users have them, and on untrusted mesh files."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from lxml import etree

from armdyn.checks.geometry import MAX_MESH_BYTES, MeshResolver, resolve_mesh
from armdyn.checks.plausibility import ERROR, lint
from armdyn.cli import main
from armdyn.errors import InputError, URDFWarning
from conftest import REAL_ARMS, urdf_path

pytest.importorskip("trimesh")

# robot -> (its description folder under example-robot-data/robots, a link to seed slips on)
COPIED = {"z1": ("z1_description", "gripperStator"), "panda": ("panda_description", "panda_link4"),
          "ur5": ("ur_description", "forearm_link"),
          "kinova": ("kinova_description", "j2s6s200_link_3")}
PREFIX = "package://example-robot-data/robots/"


def _copy_description(robot: str, project: Path) -> Path:
    """The robot's URDF and the meshes it names, copied as ``project/<x>_description/...``.

    Only the description folder is copied (the way a user vendors it): no
    ``example-robot-data`` folder and no package.xml, so ``package://example-robot-data/...``
    resolves only by the tail of its path.
    """
    source = urdf_path(robot)
    folder = COPIED[robot][0]
    share = next(p for p in source.parents if p.name == "example-robot-data") / "robots"
    target = project / folder / source.relative_to(share / folder)
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, target)
    for mesh in etree.fromstring(source.read_bytes()).iter("mesh"):
        name = mesh.get("filename")
        assert name.startswith(PREFIX), name
        relative = name[len(PREFIX):]
        (project / relative).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(share / relative, project / relative)
    return target


@pytest.fixture(scope="module")
def copied(tmp_path_factory):
    """Z1, Panda, UR5 and Kinova copied into one temporary project, each its own folder."""
    project = tmp_path_factory.mktemp("project")
    return {robot: _copy_description(robot, project) for robot in COPIED}


def _lint(path, **kwargs):
    robot = kwargs.pop("robot", None)
    return lint(path, tip=REAL_ARMS.get(robot), **kwargs)


@pytest.mark.parametrize("robot", list(COPIED))
def test_copied_description_finds_every_mesh_and_passes(copied, robot):
    """package://example-robot-data/robots/x_description/... resolves in a copied x_description/."""
    report = _lint(copied[robot], robot=robot)
    ids = [f.id for f in report.findings]
    assert report.passed, report.table()
    assert "geometry-missing" not in ids, report.table()
    found = [f for f in report.findings if f.id == "mesh-found"]
    assert found and all("path tail" in f.message for f in found), report.table()
    assert all(str(copied[robot].parents[2]) in f.message for f in found)


def _edit(path: Path, link: str, slip: str, out: Path) -> Path:
    root = etree.fromstring(path.read_bytes())
    inertial = root.find(f"link[@name='{link}']/inertial")
    if slip == "mass x 1000":
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * 1000))
    elif slip == "inertia x 1e6":
        inertia = inertial.find("inertia")
        for key, value in inertia.attrib.items():
            inertia.set(key, repr(float(value) * 1e6))
    elif slip == "com moved 10 m":
        origin = inertial.find("origin")
        xyz = [float(v) for v in origin.get("xyz").split()]
        origin.set("xyz", f"{xyz[0] + 10.0} {xyz[1]} {xyz[2]}")
    else:  # a mesh exported in mm, read as m
        for mesh in root.findall(f"link[@name='{link}']/collision/geometry/mesh") or \
                root.findall(f"link[@name='{link}']/visual/geometry/mesh"):
            mesh.set("scale", "1000 1000 1000")
    out.write_bytes(etree.tostring(root))
    return out


@pytest.mark.parametrize("slip", ["mass x 1000", "inertia x 1e6", "com moved 10 m",
                                  "mesh scaled 1000"])
@pytest.mark.parametrize("robot", list(COPIED))
def test_seeded_slip_in_copied_layout_is_an_error_naming_the_link(copied, robot, slip):
    link = COPIED[robot][1]
    path = _edit(copied[robot], link, slip,
                 copied[robot].with_name(f"slip-{slip.replace(' ', '-')}.urdf"))
    report = _lint(path, robot=robot)
    errors = [f for f in report.findings if f.level == ERROR]
    assert errors and all(f.name == link for f in errors), report.table()
    args = ["lint", str(path)] + (["--tip", REAL_ARMS[robot]] if REAL_ARMS.get(robot) else [])
    assert main(args) == 1


def _box_stl(path: Path, size=(0.1, 0.1, 0.1), open_top: bool = False) -> Path:
    """A binary STL of a box centred at the origin (its top face left out with ``open_top``)."""
    import trimesh

    mesh = trimesh.creation.box(extents=size)
    if open_top:
        mesh.update_faces(mesh.face_normals[:, 2] < 0.5)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(mesh.export(file_type="stl"))
    return path


ONE_LINK = """<robot name="probe">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="body"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <link name="body">
    <inertial><mass value="{mass}"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
    <collision><geometry><mesh filename="{filename}"{scale}/></geometry></collision>
  </link>
  <joint name="j2" type="revolute"><parent link="body"/><child link="tip"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <link name="tip">
    <inertial><mass value="{tip_mass}"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="2e-3" iyz="0" izz="1.5e-3"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.2"/></geometry></collision>
  </link>
</robot>
"""


def _probe(path: Path, filename: str, mass: float = 2.7, scale: str = "",
           tip_mass: float = 0.5) -> Path:
    """A two-link arm whose link 'body' is a 10 cm box mesh of aluminium (2.7 kg/dm³)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(ONE_LINK.format(mass=mass, filename=filename, tip_mass=tip_mass,
                                    scale=f' scale="{scale}"' if scale else ""))
    return path


def _found(report) -> list:
    return [f.message for f in report.findings if f.id == "mesh-found"]


def test_gripper_in_a_sibling_package_is_found_by_its_package_xml(tmp_path):
    """package://my_gripper/... in src/gripper/ (package.xml names my_gripper) next to src/arm/."""
    _box_stl(tmp_path / "src" / "gripper" / "meshes" / "body.stl")
    (tmp_path / "src" / "gripper" / "package.xml").write_text(
        "<package format='3'><name>my_gripper</name></package>")
    urdf = _probe(tmp_path / "src" / "arm" / "urdf" / "arm.urdf",
                  "package://my_gripper/meshes/body.stl")
    report = lint(urdf)
    assert report.passed, report.table()
    assert any("by package.xml" in m and str(tmp_path / "src" / "gripper") in m
               for m in _found(report)), report.table()
    assert "geometry-missing" not in {f.id for f in report.findings}


def test_ros_and_ament_paths_and_package_paths(tmp_path, monkeypatch):
    """ROS_PACKAGE_PATH, AMENT_PREFIX_PATH (share/NAME) and package_paths= each find a package."""
    _box_stl(tmp_path / "ws" / "src" / "repo" / "parts" / "meshes" / "body.stl")  # 2 deep
    _box_stl(tmp_path / "install" / "share" / "parts" / "meshes" / "body.stl")
    _box_stl(tmp_path / "mine" / "meshes" / "body.stl")
    # four levels down: the folders above that are searched do not reach tmp_path's others
    urdf = _probe(tmp_path / "p" / "q" / "r" / "s" / "arm.urdf",
                  "package://parts/meshes/body.stl")
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    missing = [f for f in lint(urdf).findings if f.id == "geometry-missing"]
    assert len(missing) == 1 and "package_paths={'parts': FOLDER}" in missing[0].message
    assert "ROS_PACKAGE_PATH (unset)" in missing[0].message
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path / "ws" / "src"))
    assert any("by ROS_PACKAGE_PATH" in m for m in _found(lint(urdf)))
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "install"))
    assert any("by AMENT_PREFIX_PATH" in m for m in _found(lint(urdf)))
    report = lint(urdf, package_paths={"parts": tmp_path / "mine"})
    assert any("by package_paths" in m and str(tmp_path / "mine") in m
               for m in _found(report)), report.table()


def test_cli_package_path_and_the_not_found_line(tmp_path, monkeypatch, capsys):
    """The not-found line names --package-path on the command line; the option then finds it."""
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    _box_stl(tmp_path / "elsewhere" / "meshes" / "body.stl")
    # four levels down: the folders above that are searched do not reach tmp_path's others
    urdf = _probe(tmp_path / "p" / "q" / "r" / "s" / "arm.urdf",
                  "package://parts/meshes/body.stl")
    assert main(["lint", str(urdf)]) == 0
    out = capsys.readouterr().out
    assert "not found" in out and "--package-path parts=FOLDER" in out, out
    assert "package_paths" not in out
    assert main(["lint", str(urdf), "--package-path",
                 f"parts={tmp_path / 'elsewhere'}"]) == 0
    assert "by package_paths" in capsys.readouterr().out
    assert main(["lint", str(urdf), "--package-path", "parts"]) == 2
    assert main(["lint", str(urdf), "--package-path", f"parts={tmp_path / 'none'}"]) == 2
    with pytest.raises(InputError, match="package_paths= 'parts'"):
        lint(urdf, package_paths={"parts": tmp_path / "none"})


def test_resolution_never_leaves_its_folders(tmp_path):
    """'..' out of a package or out of the folders above the URDF is not followed."""
    _box_stl(tmp_path / "secret" / "body.stl")
    _box_stl(tmp_path / "a" / "b" / "c" / "d" / "e" / "f" / "pkg" / "meshes" / "ok.stl")
    urdf_dir = tmp_path / "a" / "b" / "c" / "d" / "e" / "f" / "pkg" / "urdf"
    urdf_dir.mkdir(parents=True)
    resolver = MeshResolver(urdf_dir, {"pkg": urdf_dir.parent})
    assert resolver.locate("package://pkg/meshes/ok.stl").path is not None
    assert resolver.locate("../meshes/ok.stl").path is not None
    assert resolver.locate("package://pkg/../../../../../../../secret/body.stl").path is None
    assert resolver.locate("../../../../../../../../secret/body.stl").path is None
    assert resolve_mesh("package://other/../../secret/body.stl", urdf_dir) is None


def test_robot_uses_example_robot_datas_own_folder(capsys):
    assert main(["lint", "--robot", "z1"]) == 0
    out = capsys.readouterr().out
    assert "by package_paths" in out and "geometry-missing" not in out, out


def _without_geometry(robot: str, out: Path, link: str | None = None, slip: str = "") -> Path:
    """The robot's URDF with every <visual> and <collision> removed, one slip on ``link``."""
    root = etree.fromstring(urdf_path(robot).read_bytes())
    for node in list(root.iter("visual", "collision")):
        node.getparent().remove(node)
    if slip == "inertia x 1e9":  # g·mm² typed as kg·m²
        inertia = root.find(f"link[@name='{link}']/inertial/inertia")
        for key, value in inertia.attrib.items():
            inertia.set(key, repr(float(value) * 1e9))
    elif slip == "com x 10":
        origin = root.find(f"link[@name='{link}']/inertial/origin")
        origin.set("xyz", " ".join(repr(float(v) * 10) for v in origin.get("xyz").split()))
    out.write_bytes(etree.tostring(root))
    return out


@pytest.mark.parametrize("robot, link", [("ur5", "forearm_link"), ("design_arm", "link3"),
                                         ("ur5", "upper_arm_link")])
@pytest.mark.parametrize("slip, finding", [("inertia x 1e9", "radius-of-gyration"),
                                           ("com x 10", "com-beyond-reach")])
def test_slips_without_any_geometry_are_errors_naming_the_link(tmp_path, robot, link, slip,
                                                                finding):
    """No mesh, no primitive: a 6-DoF arm's inertia in g·mm² or CoM 10× too far still fails."""
    clean = lint(_without_geometry(robot, tmp_path / "clean.urdf"))
    assert clean.passed, clean.table()
    report = lint(_without_geometry(robot, tmp_path / "slip.urdf", link, slip))
    errors = [f for f in report.findings if f.level == ERROR]
    assert errors and all(f.name == link for f in errors), report.table()
    assert finding in {f.id for f in errors}, report.table()
    hint = {"radius-of-gyration": "g·mm²", "com-beyond-reach": "10 times"}[finding]
    assert hint in next(f.message for f in errors if f.id == finding)


@pytest.mark.parametrize("robot", ["allegro_left_hand", "alex_psyonic_hands"])
def test_inertias_armdyn_refuses_fail_the_lint_without_a_tip(robot):
    """No tip, the whole tree refused by the import: a tensor no rigid body has is an error on
    its link."""
    import armdyn
    from armdyn.errors import URDFInertiaError

    report = lint(urdf_path(robot))
    bad = [f for f in report.findings if f.id == "inertia-invalid"]
    assert not report.passed and bad and all(f.level == ERROR for f in bad), report.table()
    tip = bad[0].name
    with pytest.raises(URDFInertiaError):  # the import refuses that link's chain
        armdyn.load_urdf(urdf_path(robot), tip=tip)
    assert main(["lint", str(urdf_path(robot))]) == 1


def test_an_invalid_inertia_on_the_fixed_root_is_a_warning(tmp_path):
    """Panda's root link (fixed, not part of any moving body) breaking the triangle inequality
    is a warning there, with or without a tip, as the import (which warns and ignores it) has it."""
    root = etree.fromstring(urdf_path("panda").read_bytes())
    inertia = root.find("link[@name='panda_link0']/inertial/inertia")
    inertia.set("izz", repr(10 * (float(inertia.get("ixx")) + float(inertia.get("iyy")))))
    path = tmp_path / "panda.urdf"
    path.write_bytes(etree.tostring(root))
    with pytest.warns(URDFWarning, match="panda_link0"):  # the import's, on the chain
        reports = [lint(path, tip="panda_hand")]
    reports.append(lint(path))  # several actuated paths: link by link, no import warning
    for report in reports:
        found = {(f.name, f.level) for f in report.findings if f.id == "inertia-invalid"}
        assert found == {("panda_link0", "warning")}, report.table()


BOMB = b"""<?xml version="1.0"?>
<!DOCTYPE lolz [<!ENTITY lol "lollollollollollollollollollol">
<!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">
<!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;">
<!ENTITY lol9 "&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;&lol3;">]>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><contributor><author>&lol9;</author></contributor></asset></COLLADA>
"""
EXTERNAL = b"""<?xml version="1.0"?>
<!DOCTYPE c [<!ENTITY secret SYSTEM "file://{secret}">]>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><contributor><author>&secret;</author></contributor></asset></COLLADA>
"""


def _bad_mesh(kind: str, folder: Path) -> tuple[str, str]:
    """(file name, scale) of a mesh that is bad in the way ``kind`` says."""
    if kind == "corrupt STL":
        (folder / "body.stl").write_bytes(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 1")
        return "body.stl", ""
    if kind == "unsupported format":
        (folder / "body.blend").write_bytes(b"BLENDER-v293" + bytes(100))
        return "body.blend", ""
    if kind == "entity bomb":
        (folder / "body.dae").write_bytes(BOMB)
        return "body.dae", ""
    if kind == "external entity":
        (folder / "secret.txt").write_text("do not read")
        (folder / "body.dae").write_bytes(EXTERNAL.replace(b"{secret}",
                                                           str(folder / "secret.txt").encode()))
        return "body.dae", ""
    if kind == "no filename":
        return "", ""
    if kind == "multi-GB STL":
        with open(folder / "body.stl", "wb") as handle:  # sparse: no disk used
            handle.truncate(3 * 2 ** 30)
        return "body.stl", ""
    _box_stl(folder / "body.stl")
    return "body.stl", "0 0 0"


@pytest.mark.parametrize("kind, level, key, words", [
    ("corrupt STL", "warning", "mesh-unreadable", "cannot be read|holds no triangles"),
    ("unsupported format", "info", "mesh-unreadable", "is not read"),
    ("entity bomb", "warning", "mesh-unreadable", "DTD or entity"),
    ("external entity", "warning", "mesh-unreadable", "DTD or entity"),
    ("multi-GB STL", "warning", "mesh-unreadable", "3 GB, over the 256 MB"),
    ("zero scale", "warning", "mesh-scale", "three non-zero numbers"),
    ("no filename", "warning", "mesh-unreadable", "without a filename"),
])
def test_a_bad_mesh_is_one_line_naming_file_and_link_and_the_rest_is_checked(
        tmp_path, kind, level, key, words):
    filename, scale = _bad_mesh(kind, tmp_path)
    # the other link's mass x 1000: still found while the bad mesh is skipped
    urdf = _probe(tmp_path / "arm.urdf", filename, scale=scale, tip_mass=500.0)
    report = lint(urdf)
    about = [f for f in report.findings if f.name == "body"]
    assert len(about) == 1, report.table()
    (line,) = about
    assert (line.level, line.id) == (level, key), report.table()
    assert re.search(words, line.message)
    assert not filename or str(tmp_path / filename) in line.message
    assert "link 'body'" in line.message and "\n" not in line.message
    assert "density" in [f.id for f in report.findings if f.name == "tip" and f.level == ERROR], \
        report.table()
    assert main(["lint", str(urdf)]) == 1


def test_mesh_size_cap_is_the_documented_one():
    assert MAX_MESH_BYTES == 256 * 2 ** 20


def test_open_and_mirrored_meshes_are_measured_and_said(tmp_path):
    """An open mesh: its convex hull's volume (said); a negative scale: mirrored (said)."""
    _box_stl(tmp_path / "open.stl", open_top=True)
    report = lint(_probe(tmp_path / "arm.urdf", "open.stl"))
    (line,) = [f for f in report.findings if f.name == "body"]
    assert line.id == "mesh-not-closed" and "convex hull's volume 0.001 m³" in line.message
    assert report.passed  # 2.7 kg in the 1 dm³ hull: aluminium
    _box_stl(tmp_path / "box.stl")
    report = lint(_probe(tmp_path / "arm.urdf", "box.stl", scale="-1 1 1", mass=2700.0))
    ids = {(f.id, f.level) for f in report.findings if f.name == "body"}
    assert ("mesh-scale", "info") in ids and ("density", ERROR) in ids, report.table()


def test_mesh_scaled_from_mm_is_a_density_error(tmp_path):
    _box_stl(tmp_path / "box.stl")
    assert lint(_probe(tmp_path / "arm.urdf", "box.stl")).passed
    report = lint(_probe(tmp_path / "arm.urdf", "box.stl", scale="1000 1000 1000"))
    assert {f.id for f in report.findings if f.level == ERROR} >= {"density"}, report.table()
