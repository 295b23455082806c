"""armdyn inertia: inertials from meshes, exact on STL boxes and cylinders, written in place."""

from __future__ import annotations

import difflib
import math
import re

import numpy as np
import pytest

import armdyn
from armdyn.cli import main
from armdyn.errors import InputError, URDFValueError
from armdyn.identification.mesh_inertials import mesh_inertials, write_inertials

trimesh = pytest.importorskip("trimesh")

# Exact integrals over a mesh whose vertices are written in full (ASCII STL with 17 digits):
# what is left is round-off of sums over a few hundred triangles.
RTOL = 1e-9
SIDES = 64  # the cylinder is a prism over a regular 64-gon


def _ascii_stl(mesh, path):
    """An ASCII STL holding each vertex to 17 significant digits (binary STL rounds to float32)."""
    lines = ["solid part"]
    for triangle, normal in zip(mesh.triangles, mesh.face_normals):
        lines.append("facet normal " + " ".join(f"{v:.17g}" for v in normal))
        lines.append("outer loop")
        lines += ["vertex " + " ".join(f"{v:.17g}" for v in vertex) for vertex in triangle]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid part")
    path.write_text("\n".join(lines) + "\n")


def _prism_moments(radius, length, mass):
    """Principal moments about the centroid of a right prism over a regular SIDES-gon
    (circumradius ``radius``, axis z): Izz = m R² (1 + 2 cos²(π/n)) / 6, Ixx = Izz / 2 + m L²/12."""
    polar = mass * radius ** 2 * (1 + 2 * math.cos(math.pi / SIDES) ** 2) / 6
    return np.array([polar / 2 + mass * length ** 2 / 12] * 2 + [polar])


ARM = """<?xml version="1.0"?>
<!-- a two-link arm whose links are STL meshes; this comment must survive -->
<robot name="meshed">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>  <child link="box"/>
    <origin xyz="0 0 0.1"/> <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="box">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0.3"/>
      <mass   value="1"/>   <!-- placeholder -->
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
    <collision><origin xyz="0.1 0.2 0.3"/>
      <geometry><mesh filename="box.stl"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="box"/> <child link="rod"/>
    <origin xyz="0 0 0.3"/> <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/>
  </joint>
  <link name="rod">
    <visual><origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/>
      <geometry><mesh filename="meshes/rod.stl"/></geometry></visual>
  </link>
</robot>
"""
BOX = (0.5, 0.25, 0.125)
ROD = (0.03, 0.4)  # radius, length


@pytest.fixture
def arm(tmp_path):
    _ascii_stl(trimesh.creation.box(extents=BOX), tmp_path / "box.stl")
    (tmp_path / "meshes").mkdir()
    _ascii_stl(trimesh.creation.cylinder(radius=ROD[0], height=ROD[1], sections=SIDES),
               tmp_path / "meshes" / "rod.stl")
    path = tmp_path / "arm.urdf"
    path.write_text(ARM)
    return path


def test_stl_box_and_cylinder_reproduce_the_analytic_inertia(arm):
    result = mesh_inertials(arm, masses={"box": 3.0}, density=2700.0)
    shapes = {shape.link: shape for shape in result.links}
    assert set(shapes) == {"box", "rod"}
    box = shapes["box"].new
    x, y, z = BOX
    assert box.mass == pytest.approx(3.0, rel=RTOL)
    np.testing.assert_allclose(box.com, [0.1, 0.2, 0.3], rtol=RTOL)
    np.testing.assert_allclose(box.inertia, np.diag([y * y + z * z, x * x + z * z,
                                                     x * x + y * y]) * 3.0 / 12,
                               rtol=RTOL, atol=RTOL * 3.0 * x * x)
    rod = shapes["rod"].new
    radius, length = ROD
    area = SIDES / 2 * radius ** 2 * math.sin(2 * math.pi / SIDES)
    mass = 2700.0 * area * length
    assert rod.mass == pytest.approx(mass, rel=RTOL)
    np.testing.assert_allclose(rod.com, [0, 0, 0.2], atol=RTOL * length)
    # rpy (pi/2, 0, 0) turns the prism's axis from z to -y
    ixx, _, izz = _prism_moments(radius, length, mass)
    np.testing.assert_allclose(rod.inertia, np.diag([ixx, izz, ixx]), rtol=RTOL,
                               atol=RTOL * ixx)


def test_written_urdf_keeps_every_other_byte_and_validates(arm, tmp_path):
    out = write_inertials(mesh_inertials(arm, masses={"box": 3.0, "rod": 0.5}),
                          tmp_path / "out.urdf")
    text = out.read_text()
    # read back: each written inertial (rotated into its rpy frame) is the computed one
    for shape in mesh_inertials(out, masses={"box": 3.0, "rod": 0.5}).links:
        assert shape.old.mass == pytest.approx(shape.new.mass, rel=1e-12)
        np.testing.assert_allclose(shape.old.com, shape.new.com, atol=1e-15)
        np.testing.assert_allclose(shape.old.inertia, shape.new.inertia, rtol=1e-12,
                                   atol=1e-15)
    changed = [line for line in difflib.ndiff(ARM.splitlines(), text.splitlines())
               if line[:2] in ("- ", "+ ")]
    assert "<!-- placeholder -->" in text and "this comment must survive" in text
    assert changed and all(re.search(r"<(mass|inertia|origin|/?inertial)\b", line)
                           for line in changed), changed
    removed = [line for line in changed if line.startswith("- ")]
    assert len(removed) == 3, removed  # the box's origin, mass and inertia lines
    assert 'rpy="0 0 0.3"' in text  # the user's inertial frame is kept, the tensor rotated
    loaded = armdyn.load_urdf(out)
    bodies = {body.links[0]: body.inertia for body in loaded.chain.bodies}
    assert bodies["box"].mass == pytest.approx(3.0) and bodies["rod"].mass == pytest.approx(0.5)
    report = armdyn.validate(loaded, samples=5, seed=0)
    assert report.passed, report.table()


def test_cli_inertia(arm, tmp_path, capsys):
    out = tmp_path / "cli.urdf"
    assert main(["inertia", str(arm), "--density", "1000", "-o", str(out)]) == 0
    table = capsys.readouterr().out
    assert "box | 1 -> 15.62" in table and "rod | - ->" in table, table
    assert main(["lint", str(out)]) == 0
    assert main(["inertia", str(arm), "-o", str(out)]) == 2
    assert main(["inertia", str(arm), "--mass", "box", "-o", str(out)]) == 2
    assert main(["inertia", str(arm), "--mass", "nolink=2", "-o", str(out)]) == 2


def test_bad_arguments_name_what_is_wrong(arm):
    with pytest.raises(InputError, match="masses= names link"):
        mesh_inertials(arm, masses={"nolink": 1.0})
    with pytest.raises(InputError, match="density="):
        mesh_inertials(arm, density=-1.0)
    with pytest.raises(URDFValueError, match="link 'base'.*cannot be measured"):
        mesh_inertials(arm, masses={"base": 1.0})
