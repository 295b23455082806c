"""armdyn lint on meshed URDFs laid out as users have them, and on untrusted mesh files."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from lxml import etree

from armdyn.checks.geometry import MeshResolver, resolve_mesh
from armdyn.checks.plausibility import ERROR, lint
from armdyn.cli import main
from armdyn.errors import InputError
from conftest import REAL_ARMS, urdf_path

pytest.importorskip("trimesh")

# robot -> (its description folder under example-robot-data/robots, a link to seed slips on)
COPIED = {"z1": ("z1_description", "gripperStator"), "panda": ("panda_description", "panda_link4"),
          "ur5": ("ur_description", "forearm_link")}
PREFIX = "package://example-robot-data/robots/"


def _copy_description(robot: str, project: Path) -> Path:
    """The robot's URDF and the meshes it names, copied as ``project/<x>_description/...``.

    Only the description folder is copied (the way a user vendors it): no
    ``example-robot-data`` folder and no package.xml, so ``package://example-robot-data/...``
    resolves only by the tail of its path.
    """
    source = urdf_path(robot)
    folder = COPIED[robot][0]
    share = next(p for p in source.parents if p.name == "robots")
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
    """Z1, Panda and UR5 copied into one temporary project, each its own folder."""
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
    <inertial><mass value="0.5"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="2e-3" iyz="0" izz="1.5e-3"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.2"/></geometry></collision>
  </link>
</robot>
"""


def _probe(path: Path, filename: str, mass: float = 2.7, scale: str = "") -> Path:
    """A two-link arm whose link 'body' is a 10 cm box mesh of aluminium (2.7 kg/dm³)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(ONE_LINK.format(mass=mass, filename=filename,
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
    _box_stl(tmp_path / "ws" / "src" / "parts" / "meshes" / "body.stl")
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
