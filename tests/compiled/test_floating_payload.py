"""``arm.with_payload`` on a floating base against Pinocchio's ``appendBodyToJoint``.

solo12 on a free flyer (``buildModelFromUrdf(path, JointModelFreeFlyer())``), a payload on the
base link (it joins the base body, Pinocchio's joint 1) and on a foot, at random states with
unit quaternions: M, τ, g of the held robot are Pinocchio's with the payload appended.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import PinocchioReference
from conftest import urdf_path

RTOL = 1e-12
PAYLOAD = {"mass": 1.5, "com": (0.03, -0.02, 0.05),
           "inertia": [[0.011, 0.001, -0.002], [0.001, 0.013, 0.0005], [-0.002, 0.0005, 0.009]]}


def _close(actual, expected, what):
    scale = max(float(np.abs(expected).max()), 1.0)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=RTOL * scale, err_msg=what)


@pytest.mark.parametrize("frame", ["base_link", "FL_FOOT"])
def test_a_floating_robot_holds_a_payload(frame):
    """The held robot floats as the original (nq, nv, root joint), weighs 1.5 kg more, and
    its M, τ and g are Pinocchio's after appendBodyToJoint at the frame."""
    arm = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    held = arm.with_payload(frame, **PAYLOAD)
    assert held.chain.root_joint == "free-flyer" and (held.nq, held.nv) == (arm.nq, arm.nv)
    assert held.mass == pytest.approx(arm.mass + 1.5, rel=1e-15)
    model = pin.buildModelFromUrdf(str(urdf_path("solo12")), pin.JointModelFreeFlyer())
    i = model.getFrameId(frame)
    inertia = pin.Inertia(PAYLOAD["mass"], np.array(PAYLOAD["com"]), np.array(PAYLOAD["inertia"]))
    model.appendBodyToJoint(model.frames[i].parentJoint, inertia, model.frames[i].placement)
    data = model.createData()
    reference = PinocchioReference(arm)
    # the held model on the NumPy backend: what is checked is the payload's body (the C build
    # of solo12 is the plain model's, shared with the other floating tests), ~6 s less each
    dyn, plain = held.dynamics(backend="numpy"), arm.dynamics()
    rng = np.random.default_rng(3)
    for s in range(4):
        quaternion = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion),
                            rng.uniform(-2, 2, arm.dof)])
        v, a = rng.normal(size=arm.nv), rng.normal(size=arm.nv)
        qp = reference.to_q(q)
        _close(dyn.tau(q, v, a), pin.rnea(model, data, qp, v, a), f"tau {frame} {s}")
        M = np.triu(pin.crba(model, data, qp))
        _close(dyn.M(q), M + np.triu(M, 1).T, f"M {frame} {s}")
        _close(dyn.g(q), pin.computeGeneralizedGravity(model, data, qp), f"g {frame} {s}")
    # the payload changes the model: the check can fail
    assert np.abs(dyn.g(q) - plain.g(q)).max() > 1.0
