"""armdyn lint --plot / --html: the robot at q = 0, each link's shape, inertia box and CoM."""

from __future__ import annotations

import numpy as np
import pytest
from lxml import etree

from armdyn.checks.pictures import equivalent_box, scene, zero_pose
from armdyn.checks.plausibility import lint
from armdyn.cli import main
from conftest import urdf_path

pytest.importorskip("trimesh")
pytest.importorskip("matplotlib")


def test_equivalent_box_of_a_box_is_that_box():
    """The uniform box with a box's mass and inertia has its extents, along its axes."""
    mass, (x, y, z) = 2.0, (0.3, 0.2, 0.1)
    tensor = mass / 12 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
    rotation = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    extents, axes = equivalent_box(mass, rotation @ tensor @ rotation.T)
    rotated = np.abs(axes.T @ rotation)  # which principal axis each box axis went to
    np.testing.assert_allclose(np.sort(extents), [z, y, x], rtol=1e-12)
    np.testing.assert_allclose(rotated @ [x, y, z], extents, rtol=1e-12)
    assert equivalent_box(0.0, tensor) is None


def test_zero_pose_composes_joint_origins():
    root = etree.fromstring(urdf_path("design_arm").read_bytes())
    poses = zero_pose(root)
    origins = {j.find("child").get("link"): j.find("origin").get("xyz")
               for j in root.findall("joint")}
    height = sum(float(origins[name].split()[2]) for name in origins)
    assert poses["base_link"][2, 3] == 0.0
    tip = max(poses, key=lambda name: poses[name][2, 3])
    assert poses[tip][2, 3] == pytest.approx(height)


def test_plot_and_html_are_written_and_show_the_slip(tmp_path, capsys):
    root = etree.fromstring(urdf_path("design_arm").read_bytes())
    mass = root.find("link[@name='link2']/inertial/mass")
    mass.set("value", repr(float(mass.get("value")) * 1000))
    path = tmp_path / "arm.urdf"
    path.write_bytes(etree.tostring(root))
    html = tmp_path / "view.html"
    assert main(["lint", str(path), "--plot", str(tmp_path / "pics"), "--html", str(html)]) == 1
    png = tmp_path / "pics" / "design_arm.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "three" in html.read_text()
    report = lint(path)
    view = scene(path, report)
    assert {"link2 inertia box", "link2 CoM", "link1 shape 0"} <= set(view.geometry)
    red = view.geometry["link2 CoM"].visual.face_colors[0][:3]
    blue = view.geometry["link1 CoM"].visual.face_colors[0][:3]
    assert red[0] > 200 > red[2] and blue[2] > 150 > blue[0], (red, blue)
    assert main(["lint", str(path), "--html", str(tmp_path)]) == 2  # a folder, refused first
