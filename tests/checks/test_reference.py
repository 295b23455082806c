"""armdyn.PinocchioReference: Pinocchio's model of the chain in armdyn's coordinates."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import PinocchioReference
from conftest import REPO, URDF_DIR, arm_of, random_states


def _arm(robot: str):
    """An arm of the tests, or ``tilted_2r``: the planar 2R arm with its first joint moved and
    rotated (gravity no longer in its plane)."""
    if robot != "tilted_2r":
        return arm_of(robot)
    text = (URDF_DIR / "planar_2r.urdf").read_text().replace(
        '<origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>',
        '<origin xyz="0.4 0.1 -0.2" rpy="0.3 -0.2 0.5"/>', 1)
    return armdyn.load_urdf_string(text, source="tilted_2r.urdf")


def test_public_lazy_and_documented():
    """armdyn.PinocchioReference is the class, documented, and `import armdyn` does not load
    Pinocchio until it is asked for."""
    assert armdyn.PinocchioReference is PinocchioReference
    for name in ("to_q", "to_v", "M", "C", "g", "tau", "ddq", "evaluate"):
        assert getattr(PinocchioReference, name).__doc__, name
    assert "first moving joint" in PinocchioReference.__doc__
    code = ("import sys, armdyn; assert 'pinocchio' not in sys.modules; "
            "armdyn.PinocchioReference; assert 'pinocchio' in sys.modules")
    subprocess.run([sys.executable, "-c", code], cwd=REPO, check=True)


@pytest.mark.parametrize("robot", ["ur5", "panda", "double_pendulum_continuous", "design_arm",
                                   "tilted_2r"])
def test_same_values_as_pinocchio_on_the_urdf_as_it_is(robot):
    """On ordinary arms, translating the arm to the origin changes nothing beyond round-off:
    the reference equals Pinocchio's model of the URDF as written, joints mapped by name."""
    arm = _arm(robot)
    reference = PinocchioReference(arm)
    full = pin.buildModelFromXML((arm.urdf_bytes.decode()))
    locked = [full.getJointId(name) for name in arm.chain.locked_joints]
    model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
    data = model.createData()
    index = np.array([model.joints[model.getJointId(name)].idx_v for name in arm.joint_names])
    q, dq, ddq = random_states(arm, 10, seed=3)
    for s in range(q.shape[0]):
        qp, vp, ap = reference.to_q(q[s]), reference.to_v(dq[s]), reference.to_v(ddq[s])
        expected = {
            "M": pin.crba(model, data, qp)[np.ix_(index, index)],
            "C": pin.computeCoriolisMatrix(model, data, qp, vp)[np.ix_(index, index)],
            "g": pin.computeGeneralizedGravity(model, data, qp)[index],
            "tau": pin.rnea(model, data, qp, vp, ap)[index],
        }
        ours = {"M": np.triu(reference.M(q[s])), "C": reference.C(q[s], dq[s]),
                "g": reference.g(q[s]), "tau": reference.tau(q[s], dq[s], ddq[s])}
        expected["M"] = np.triu(expected["M"])
        for name, value in expected.items():
            np.testing.assert_allclose(ours[name], value, rtol=1e-12,
                                       atol=1e-12 * np.abs(value).max(), err_msg=name)
        np.testing.assert_allclose(reference.ddq(q[s], dq[s], ours["tau"]), ddq[s], rtol=1e-9,
                                   atol=1e-9)


def test_continuous_joint_padding_would_be_wrong():
    """to_q maps a continuous joint to (cos θ, sin θ): q padded with zeros is another state."""
    arm = arm_of("double_pendulum_continuous")
    reference = PinocchioReference(arm)
    q, dq, ddq = np.array([0.7, -1.1]), np.array([0.3, 0.2]), np.array([0.5, -0.4])
    padded = np.concatenate([q, np.zeros(reference.model.nq - arm.dof)])
    right = reference.tau(q, dq, ddq)
    wrong = pin.rnea(reference.model, reference.data, padded, reference.to_v(dq),
                     reference.to_v(ddq))[reference.v_index]
    np.testing.assert_allclose(right, arm.dynamics().tau(q, dq, ddq), rtol=1e-12, atol=1e-12)
    assert np.abs(right - wrong).max() > 1e-3


@pytest.mark.parametrize(("robot", "tip"), [("anymal_c", "LF_SHANK"), ("b1_z1", "gripperMover")])
def test_links_named_like_joints_with_locked_joints(robot, tip):
    """ANYmal and Unitree name links after joints ('LF_HAA' is both): with joints locked,
    Pinocchio's buildReducedModel refused the shared name ("Several frames match the
    filter"); the reference now builds, and equals the unreduced model of the same URDF
    (the locked joints at 0 and at rest) on the chain's rows and columns."""
    from conftest import urdf_path

    arm = armdyn.load_urdf(urdf_path(robot), tip=tip)
    assert arm.chain.locked_joints
    reference = PinocchioReference(arm)
    full = pin.buildModelFromXML(arm.urdf_bytes.decode())
    names = [frame.name for frame in full.frames]
    assert len(set(names)) < len(names)  # a link and a joint of one name: what made it fail
    data = full.createData()
    index = np.array([full.joints[full.getJointId(name)].idx_v for name in arm.joint_names])
    square = np.ix_(index, index)
    q, dq, ddq = random_states(arm, 5, seed=4)
    for s in range(q.shape[0]):
        qp, vp, ap = pin.neutral(full), np.zeros(full.nv), np.zeros(full.nv)
        for i, name in enumerate(arm.joint_names):
            qp[full.joints[full.getJointId(name)].idx_q] = q[s, i]
        vp[index], ap[index] = dq[s], ddq[s]
        expected = {"M": pin.crba(full, data, qp)[square],
                    "C": pin.computeCoriolisMatrix(full, data, qp, vp)[square],
                    "g": pin.computeGeneralizedGravity(full, data, qp)[index],
                    "tau": pin.rnea(full, data, qp, vp, ap)[index]}
        ours = {"M": reference.M(q[s]), "C": reference.C(q[s], dq[s]), "g": reference.g(q[s]),
                "tau": reference.tau(q[s], dq[s], ddq[s])}
        expected["M"] = np.triu(expected["M"]) + np.triu(expected["M"], 1).T
        for name, value in expected.items():
            np.testing.assert_allclose(ours[name], value, rtol=1e-12,
                                       atol=1e-12 * np.abs(value).max(), err_msg=name)
