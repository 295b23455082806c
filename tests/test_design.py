"""The arm of the design (urdf/design_arm.toml → urdf/design_arm.urdf) is what it claims."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import tomllib

from conftest import URDF_DIR, arm_of


def test_generated_urdf_is_up_to_date():
    """design_arm.urdf is exactly what generate.py writes from design_arm.toml."""
    done = subprocess.run([sys.executable, str(URDF_DIR / "generate.py"), "--check"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_design_axes_and_cuboid_inertias():
    """Axes z, y, y, z, x, z (the fifth joint about x: Rx(q5)) and cuboid inertias."""
    chain = arm_of("design_arm").chain
    axes = ["xyz"[int(np.argmax(np.abs(joint.axis)))] for joint in chain.joints]
    assert axes == ["z", "y", "y", "z", "x", "z"]
    parameters = tomllib.loads((URDF_DIR / "design_arm.toml").read_text())
    links = parameters["links"]
    for body, link in zip(chain.bodies, links):
        a, b, c = link["size"]
        mass = link["mass"]
        expected = mass / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        assert body.inertia.mass == mass
        np.testing.assert_allclose(body.inertia.inertia, expected, rtol=1e-15)
        np.testing.assert_array_equal(body.inertia.com, link["lc"])
    assert 10 <= chain.total_mass <= 20
