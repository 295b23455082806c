"""Frames of a robot on a free flyer (armdyn.compiled.frame_floating): the placement in the
world and Jacobians with the base's six columns, against Pinocchio's JointModelFreeFlyer."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.compiled import frames as F
from armdyn.errors import FrameNotFoundError, InputError
from conftest import urdf_path

RTOL = 1e-12  # exact on both sides: round-off relative to the quantity's size
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def random_configurations(dyn, count: int, seed: int) -> np.ndarray:
    """q = [x, y, z, unit quaternion, joints] at random, (count, nq)."""
    rng = np.random.default_rng(seed)
    q = np.zeros((count, dyn.nq))
    q[:, :3] = rng.uniform(-2, 2, (count, 3))
    quaternions = rng.normal(size=(count, 4))
    q[:, 3:7] = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
    q[:, 7:] = rng.uniform(-2, 2, (count, dyn.dof))
    return q


@pytest.mark.parametrize("robot", ["solo12", "design_arm"])
def test_every_frame_against_pinocchio(robot):
    """Every link's placement and Jacobian in the three references, at random base poses
    and joints, one state and a batch (solo12: a tree, its feet; the design arm: serial)."""
    arm = armdyn.load_urdf(urdf_path(robot), root_joint="free-flyer")
    dyn = arm.dynamics()
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    Q = random_configurations(dyn, 3, seed=4)
    for s, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, ref.to_q(q))
        pin.computeJointJacobians(model, data, ref.to_q(q))
        for frame in arm.frames:
            i = frame_id(model, frame)
            expected = data.oMf[i].homogeneous
            np.testing.assert_allclose(F.placement(dyn, q, frame), expected, rtol=0,
                                       atol=RTOL * max(1.0, np.abs(expected).max()),
                                       err_msg=f"{frame} placement, state {s}")
            for name, rf in REFERENCES.items():
                J = np.asarray(pin.getFrameJacobian(model, data, i, rf)).reshape(6, -1)
                J = J[:, ref.v_index]
                ours = F.jacobian(dyn, q, frame, name)
                assert ours.shape == (6, dyn.nv)
                np.testing.assert_allclose(ours, J, rtol=0,
                                           atol=RTOL * max(1.0, np.abs(J).max()),
                                           err_msg=f"{frame} {name} jacobian, state {s}")
    frame = arm.frames[-1]
    batch = F.jacobian(dyn, Q, frame, "world")
    assert batch.shape == (3, 6, dyn.nv)
    np.testing.assert_array_equal(batch[1], F.jacobian(dyn, Q[1], frame, "world"))
    assert F.placement(dyn, Q, frame).shape == (3, 4, 4)


def test_the_base_moves_its_frames():
    """The base link's placement is the base pose itself; its Jacobian the identity."""
    arm = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    dyn = arm.dynamics()
    q = random_configurations(dyn, 1, seed=9)[0]
    root = arm.chain.root
    placement = F.placement(dyn, q, root)
    np.testing.assert_allclose(placement[:3, 3], q[:3], atol=1e-15)
    x, y, z, w = q[3:7]
    np.testing.assert_allclose(placement[:3, :3],
                               pin.Quaternion(w, x, y, z).toRotationMatrix(), atol=1e-15)
    J = F.jacobian(dyn, q, root, "local")
    np.testing.assert_allclose(J[:, :6], np.eye(6), atol=1e-15)
    assert not J[:, 6:].any()


@pytest.mark.parametrize("call, error, match", [
    (lambda d, q: F.placement(d, q, "FL_FOOTT"), FrameNotFoundError, "FL_FOOT"),
    (lambda d, q: F.placement(d, q[:-1], "FL_FOOT"), InputError, r"q has shape \(18,\)"),
    (lambda d, q: F.jacobian(d, np.concatenate([q[:3], 2 * q[3:7], q[7:]]), "FL_FOOT"),
     InputError, "base quaternion .* not 1"),
    (lambda d, q: F.jacobian(d, q, "FL_FOOT", "global"), InputError, "reference='global'"),
    (lambda d, q: F.placement(d, np.full_like(q, np.nan), "FL_FOOT"), InputError,
     "q: nan at entry 0"),
    (lambda d, q: F.velocity(d, q, np.zeros(d.nv), "FL_FOOT"), InputError,
     "frames: not modelled for a floating base yet"),
])
def test_bad_input_and_what_is_not_modelled(call, error, match):
    """One line each; velocity (and the other frame quantities) still refused, saying so."""
    arm = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    dyn = arm.dynamics()
    with pytest.raises(error, match=match) as caught:
        call(dyn, random_configurations(dyn, 1, seed=1)[0])
    assert "\n" not in str(caught.value)


def test_the_model_has_the_frame_methods():
    """dyn.placement / dyn.jacobian on the floating model are the functions above; dyn.frames
    lists every link; the quantities not modelled yet refuse in one line, not AttributeError."""
    arm = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    dyn = arm.dynamics()
    assert dyn.frames == arm.frames
    q = random_configurations(dyn, 2, seed=3)
    np.testing.assert_array_equal(dyn.placement(q, "FL_FOOT"), F.placement(dyn, q, "FL_FOOT"))
    np.testing.assert_array_equal(dyn.jacobian(q[0], "FL_FOOT", "local"),
                                  F.jacobian(dyn, q[0], "FL_FOOT", "local"))
    for call in (lambda: dyn.velocity(q[0], np.zeros(dyn.nv), "FL_FOOT"),
                 lambda: dyn.acceleration(q[0], np.zeros(dyn.nv), np.zeros(dyn.nv), "FL_FOOT"),
                 lambda: dyn.jacobian_dot(q[0], np.zeros(dyn.nv), "FL_FOOT")):
        with pytest.raises(InputError, match="not modelled for a floating base yet") as caught:
            call()
        assert "\n" not in str(caught.value)
