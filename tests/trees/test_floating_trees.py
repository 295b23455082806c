"""Random trees on a floating base against Pinocchio's ``JointModelFreeFlyer`` (and planar).

The trees of :mod:`random_trees` (branching 1–4, revolute, continuous and prismatic joints,
rotated origins and inertial frames, fixed joints between) with a mass on their base link (a
massless base makes M singular: turning the base about a joint's axis on it moves the same
bodies as the joint), every quantity and derivative of ``armdyn.validate`` to 1e-12 relative.
The NumPy backend keeps the builds cheap; the C backend evaluates the same programs.
"""

from __future__ import annotations

import pytest
from random_trees import random_tree

import armdyn

# Both sides are exact in double precision (as for the fixed-base trees).
RTOL = 1e-12
BASE = ('<link name="base"><inertial><origin xyz="0.02 -0.01 0.03" rpy="0.4 -0.2 0.7"/>'
        '<mass value="2.5"/><inertia ixx="0.02" ixy="0.002" ixz="-0.001" iyy="0.03" '
        'iyz="0.001" izz="0.04"/></inertial></link>')


@pytest.mark.parametrize("joints, branching, seed, root_joint", [
    (3, 3, 0, "free-flyer"), (6, 2, 1, "free-flyer"), (9, 4, 2, "free-flyer"),
    (5, 1, 3, "free-flyer"), (4, 2, 4, "planar"), (7, 3, 5, "planar")])
def test_random_trees_on_a_floating_base_match_pinocchio(joints, branching, seed, root_joint):
    """M, C, C·v, g, τ, ddq and the tangent-space derivatives of each tree on a free flyer
    (or a planar base, Pinocchio's JointModelPlanar)."""
    text = random_tree(joints, branching, seed)
    assert '<link name="base"/>' in text
    arm = armdyn.load_urdf_string(text.replace('<link name="base"/>', BASE),
                                  root_joint=root_joint)
    extra = {"free-flyer": (7, 6), "planar": (4, 3)}[root_joint]
    assert (arm.nq, arm.nv) == (joints + extra[0], joints + extra[1])
    report = armdyn.validate(arm, samples=4, rtol=RTOL, atol=RTOL,
                             dynamics=arm.dynamics(backend="numpy"))
    assert report.passed, report.table()
