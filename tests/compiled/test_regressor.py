"""The regressor Y(q, dq, ddq): Y @ π = τ, column by column against Pinocchio's.

Pinocchio's ``computeJointTorqueRegressor`` of the reduced model has 10 columns per joint of
that model, in its joint order; they are mapped to armdyn's by joint name.
"""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from armdyn.bench.generated import general_arm
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.errors import InputError
from armdyn.symbolic.regressor import body_parameters
from conftest import LOCAL_ARMS, REAL_ARMS, REPO, arm_of, random_states

MIXED = REPO / "tests" / "data" / "mixed_joints.urdf"


def mixed_arm():
    return armdyn.load_urdf(MIXED, tip="l4")


def pinocchio_regressor(reference: PinocchioReference, arm, q, dq, ddq) -> np.ndarray:
    """Pinocchio's Y at one state, rows and 10-column blocks in armdyn's joint order."""
    pin = reference.pin
    full = pin.computeJointTorqueRegressor(reference.model, reference.data, reference.to_q(q),
                                           reference.to_v(dq), reference.to_v(ddq))
    full = np.atleast_2d(full)[reference.v_index]
    blocks = []
    for name in arm.joint_names:
        index = joint_id(reference.model, name, arm.source) - 1
        blocks.append(full[:, 10 * index:10 * index + 10])
    return np.hstack(blocks)


def _assert_matches_pinocchio(arm, dyn, count=6):
    reference = PinocchioReference(arm)
    pi, _ = arm.inertial_parameters()
    Q, dQ, ddQ = random_states(arm, count, seed=3)
    count = len(Q)
    batch = dyn.regressor(Q, dQ, ddQ)
    assert batch.shape == (count, arm.dof, 10 * arm.dof)
    for s in range(count):
        expected = pinocchio_regressor(reference, arm, Q[s], dQ[s], ddQ[s])
        Y = dyn.regressor(Q[s], dQ[s], ddQ[s])
        scale = max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(Y, expected, rtol=0, atol=1e-12 * scale)
        np.testing.assert_array_equal(batch[s], Y)
        tau = dyn.tau(Q[s], dQ[s], ddQ[s])
        np.testing.assert_allclose(Y @ pi, tau, rtol=0, atol=1e-12 * max(1.0, np.abs(tau).max()))


@pytest.mark.parametrize("name", [*LOCAL_ARMS, *REAL_ARMS])
def test_regressor_equals_pinocchio(name):
    arm = arm_of(name)
    _assert_matches_pinocchio(arm, arm.dynamics())


def test_regressor_of_general_arms():
    """Prismatic and continuous joints, rotated inertial frames, fixed and locked branches."""
    _assert_matches_pinocchio(mixed_arm(), mixed_arm().dynamics(backend="numpy"))
    arm = general_arm(5, seed=2)
    _assert_matches_pinocchio(arm, arm.dynamics(backend="numpy"), count=3)


@pytest.mark.parametrize("backend", ["numpy", "llvm"])
def test_array_backends_match_c(backend):
    if backend == "llvm" and not armdyn.compiled.array_kernels.have_llvm():
        pytest.skip("SymEngine without LLVM")
    arm = mixed_arm()
    Q, dQ, ddQ = random_states(arm, 4, seed=5)
    expected = arm.dynamics(backend="c").regressor(Q, dQ, ddQ, columns="coulomb,offset")
    got = arm.dynamics(backend=backend).regressor(Q, dQ, ddQ, columns="coulomb,offset")
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)


def test_parameters_are_pinocchios_about_the_joint_frame():
    """π per body is Pinocchio's Inertia.toDynamicParameters (inertia about the origin)."""
    arm = mixed_arm()
    reference = PinocchioReference(arm)
    pi, names = arm.inertial_parameters()
    assert names[:10] == ["l1.m", "l1.mx", "l1.my", "l1.mz", "l1.Ixx", "l1.Ixy", "l1.Iyy",
                          "l1.Ixz", "l1.Iyz", "l1.Izz"]
    for i, name in enumerate(arm.joint_names):
        inertia = reference.model.inertias[joint_id(reference.model, name, arm.source)]
        np.testing.assert_allclose(pi[10 * i:10 * i + 10], inertia.toDynamicParameters(),
                                   rtol=0, atol=1e-14)
        np.testing.assert_allclose(body_parameters(arm.chain.bodies[i].inertia),
                                   pi[10 * i:10 * i + 10])


def test_joint_columns():
    """ddq_j, dq_j, sign(dq_j) (0 at rest) and 1, one column per joint each, named."""
    arm = mixed_arm()
    dyn = arm.dynamics()
    n = arm.dof
    q, dq, ddq = np.full(n, 0.3), np.array([0.5, 0.0, -2.0, 1.0]), np.array([1.0, 2, 3, 4])
    Y = dyn.regressor(q, dq, ddq, columns=["offset", "armature", "viscous", "coulomb"])
    assert Y.shape == (n, 14 * n)
    np.testing.assert_array_equal(Y[:, :10 * n], dyn.regressor(q, dq, ddq))
    extra = Y[:, 10 * n:].reshape(n, 4, n)
    for block, values in zip(range(4), (ddq, dq, np.sign(dq), np.ones(n))):
        np.testing.assert_array_equal(extra[:, block], np.diag(values))
    assert extra[1, 2, 1] == 0.0  # sign(0) = 0
    _, names = arm.inertial_parameters({"viscous": "urdf"}, offset=True)
    assert names[10 * n:] == [f"{j}.viscous" for j in arm.joint_names] + [
        f"{j}.offset" for j in arm.joint_names]


def test_regressor_inputs_are_checked():
    dyn = mixed_arm().dynamics()
    n = dyn.dof
    with pytest.raises(InputError, match="shape"):
        dyn.regressor(np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1))
    with pytest.raises(InputError, match="not finite"):
        dyn.regressor([0.0, np.nan, 0, 0], 0, 0)
    with pytest.raises(InputError, match="unknown regressor column"):
        dyn.regressor(np.zeros(n), np.zeros(n), np.zeros(n), columns="damping")
    out = np.empty((2, n, 10 * n))
    assert dyn.regressor(np.zeros((2, n)), 0.0, 1.0, out=out) is out
    with pytest.raises(InputError, match="out"):
        dyn.regressor(np.zeros(n), np.zeros(n), np.zeros(n), out=np.empty((n, n)))
    # Lists, broadcasting and a number for every joint, like the other functions.
    np.testing.assert_array_equal(dyn.regressor([0.1] * n, 0.0, [1.0] * n)[None],
                                  dyn.regressor(np.full((1, n), 0.1), np.zeros(n), 1.0))
