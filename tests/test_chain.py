"""The chain's data (armdyn/chain.py): its JSON form round trip and the Inertia algebra,
against values computed by hand."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from armdyn.chain import Inertia, link_frames, rpy
from armdyn.chain_json import chain_from_dict, chain_to_dict
from conftest import arm_of


def test_round_trip_through_json_is_exact():
    """to_dict -> JSON text -> from_dict gives the same chain, field by field, bit for bit."""
    chain = arm_of("panda").chain
    again = chain_from_dict(json.loads(json.dumps(chain_to_dict(chain))))
    assert chain_to_dict(again) == chain_to_dict(chain)
    assert again.joint_names == chain.joint_names and again.locked_joints == chain.locked_joints
    for new, old in zip(again.joints, chain.joints):
        assert np.array_equal(new.origin_rotation, old.origin_rotation)
        assert (new.lower, new.upper, new.effort, new.velocity) == (
            old.lower, old.upper, old.effort, old.velocity)
    for new, old in zip(again.bodies, chain.bodies):
        assert new.links == old.links and new.inertia.mass == old.inertia.mass
        assert np.array_equal(new.inertia.inertia, old.inertia.inertia)


def test_frames_survive_the_round_trip_and_older_chains_load():
    """links and fixed_parts go through JSON; a chain written before they were kept (no such
    keys: older caches, snapshots) still loads, without the links fixed to the world below
    the root."""
    chain = arm_of("ur5").chain
    again = chain_from_dict(json.loads(json.dumps(chain_to_dict(chain))))
    assert again.links == chain.links and [p.link for p in again.fixed_parts] == [
        "base_link", "base"]  # below the root, "world"
    for new, old in zip(link_frames(again), link_frames(chain)):
        assert (new.name, new.body) == (old.name, old.body)
        assert np.array_equal(new.translation, old.translation)
    older = {k: v for k, v in chain_to_dict(chain).items() if k not in ("links", "fixed_parts")}
    names = [frame.name for frame in link_frames(chain_from_dict(older))]
    assert names[:2] == ["world", "shoulder_link"] and "tool0" in names
    assert "base_link" not in names


def test_union_of_two_point_masses():
    """Two 1 kg points 2 m apart on x: CoM in the middle, Iyy = Izz = 2·1·1² = 2, Ixx = 0."""
    a = Inertia(1.0, np.array([1.0, 0.0, 0.0]))
    b = Inertia(1.0, np.array([-1.0, 0.0, 0.0]))
    both = a + b
    assert both.mass == 2.0 and np.array_equal(both.com, np.zeros(3))
    assert np.allclose(both.inertia, np.diag([0.0, 2.0, 2.0]), rtol=0, atol=1e-15)


def test_union_uses_the_parallel_axis_theorem():
    """3 kg at the origin with I = diag(1, 2, 3) plus 1 kg at (0, 0, 4): CoM z = 4/4 = 1;
    about it, the 3 kg body adds 3·1² to Ixx and Iyy, the point 1·3² = 9: Ixx = 1 + 3 + 9 = 13,
    Iyy = 2 + 3 + 9 = 14, Izz = 3 (both on the z axis)."""
    body = Inertia(3.0, np.zeros(3), np.diag([1.0, 2.0, 3.0]))
    point = Inertia(1.0, np.array([0.0, 0.0, 4.0]))
    both = body + point
    assert both.mass == 4.0 and np.allclose(both.com, [0.0, 0.0, 1.0], rtol=0, atol=1e-15)
    assert np.allclose(both.inertia, np.diag([13.0, 14.0, 3.0]), rtol=0, atol=1e-14)


def test_off_diagonal_products_of_inertia():
    """Points of 1 kg at (1, 1, 0) and (-1, -1, 0): Ixy = -Σ m x y = -2,
    Izz = Σ m (x² + y²) = 4."""
    both = Inertia(1.0, np.array([1.0, 1.0, 0.0])) + Inertia(1.0, np.array([-1.0, -1.0, 0.0]))
    expected = np.array([[2.0, -2.0, 0.0], [-2.0, 2.0, 0.0], [0.0, 0.0, 4.0]])
    assert np.allclose(both.inertia, expected, rtol=0, atol=1e-15)


def test_massless_union_keeps_rotational_inertia():
    both = Inertia(0.0, np.ones(3), np.eye(3)) + Inertia(0.0, np.zeros(3), 2 * np.eye(3))
    assert both.mass == 0.0 and np.array_equal(both.inertia, 3 * np.eye(3))


def test_shifting_and_rotating_the_reference_frame():
    """A rod along x (Iyy = Izz = 1) at CoM (1, 0, 0), seen from a frame rotated 90° about z
    and shifted by (0, 0, 2): CoM (0, 1, 2), the rod along y (Ixx = Izz = 1, Iyy = 0)."""
    rod = Inertia(2.0, np.array([1.0, 0.0, 0.0]), np.diag([0.0, 1.0, 1.0]))
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    seen = rod.transformed(rz, np.array([0.0, 0.0, 2.0]))
    assert seen.mass == 2.0 and np.allclose(seen.com, [0.0, 1.0, 2.0], rtol=0, atol=1e-15)
    assert np.allclose(seen.inertia, np.diag([1.0, 0.0, 1.0]), rtol=0, atol=1e-15)


@pytest.mark.parametrize("angles", [(0.1, -0.2, 0.3), (0.0, math.pi / 2, 0.0), (-3.0, 0.5, 2.0)])
def test_rpy_inverts_the_urdf_rotation(angles):
    """R = Rz(yaw) Ry(pitch) Rx(roll): rpy(R) gives the angles back (or an equal rotation)."""
    pitch = angles[1]

    def rotation(r, p, y):
        cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                                  math.cos(y), math.sin(y))
        rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        rzm = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        return rzm @ ry @ rx

    matrix = rotation(*angles)
    assert np.allclose(rotation(*rpy(matrix)), matrix, rtol=0, atol=1e-12)
    if abs(pitch) < 1.5:
        assert np.allclose(rpy(matrix), angles, rtol=0, atol=1e-12)
