"""An arm far from the URDF's root frame has the dynamics of the same arm at the root.

Translating the whole arm changes none of M, C, g, τ (gravity is uniform), so the model is
built relative to the first joint's origin: its accuracy must not depend on where the arm
stands (world-frame positions would lose ~2e-15·(distance in m)² relative).
"""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from conftest import random_states

# Round-off of the compiled model is ~1e-15 relative; the far arm must reach the same.
FAR_RTOL = 1e-12

# A general two-link arm (axes not aligned with the mount, offsets in every direction), mounted
# on the root by a fixed joint at @XYZ@, tilted so that gravity is not along a joint axis.
ARM = """<?xml version="1.0"?>
<robot name="mounted_2r">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/><child link="base_link"/>
    <origin xyz="@XYZ@" rpy="0.3 -0.2 0.5"/>
  </joint>
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0.05 -0.02 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="50" velocity="5"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0.01 -0.02" rpy="0.1 0 0"/><mass value="1.0"/>
      <inertia ixx="0.004" ixy="0.0001" ixz="0" iyy="0.125" iyz="0" izz="0.125"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="1.0 0.03 0" rpy="0 0.2 0"/>
    <axis xyz="0.6 0.8 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0.01" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0625" iyz="0" izz="0.0625"/>
    </inertial>
  </link>
</robot>
"""


def _arm(tmp_path, xyz: str, base):
    path = tmp_path / f"arm_{xyz.replace(' ', '_')}.urdf"
    path.write_text(ARM.replace("@XYZ@", xyz))
    return armdyn.load_urdf(path, base=base)


@pytest.mark.parametrize("base", [None, "base_link"])
@pytest.mark.parametrize("distance", ["1e4", "1e6"])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_far_arm_equals_arm_at_origin(tmp_path, backend, distance, base):
    """M, C, g and τ of the arm mounted 10 km or 1000 km from the root equal those of the arm
    mounted at the root, to round-off, on both backends; and Pinocchio agrees on both."""
    near = _arm(tmp_path, "0 0 0", base)
    far = _arm(tmp_path, f"0 0 {distance}", base)
    q, dq, ddq = random_states(near, 20, seed=11)
    near_dynamics, far_dynamics = near.dynamics(backend), far.dynamics(backend)
    for name, args in (("M", (q,)), ("g", (q,)), ("C", (q, dq)), ("tau", (q, dq, ddq)),
                       ("tau_derivatives", (q, dq, ddq)), ("ddq_derivatives", (q, dq, ddq)),
                       ("g_derivative", (q,))):
        expected = np.array(getattr(near_dynamics, name)(*args))
        np.testing.assert_allclose(np.array(getattr(far_dynamics, name)(*args)), expected,
                                   rtol=FAR_RTOL, atol=FAR_RTOL * np.abs(expected).max(),
                                   err_msg=f"{name} at {distance} m, backend {backend}")
    # Pinocchio's computeCoriolisMatrix (and its derivatives) work with world placements and
    # would lose ~1e-11 relative at 10 km, ~1e-6 at 1000 km: armdyn's reference translates the
    # arm to the origin.
    assert armdyn.validate(near, backend=backend).passed
    report = armdyn.validate(far, backend=backend)
    assert report.passed, report.table()
