"""Frames of a parametric model (armdyn.compiled.frame_parametric): joint origins as
parameters move the frames, masses and centres of mass the centre of mass, all of them the
wrenches' dynamics and the task inertia, checked against Pinocchio on the URDF with the values
written in."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from armdyn.checks.parametric import sample_inputs
from armdyn.checks.reference import frame_id
from armdyn.errors import FrameNotFoundError, InputError, SingularJacobianError
from conftest import arm_of, dynamics_of, edited_reference, pinocchio_fext, pinocchio_frames_at

RTOL = 1e-12  # exact on both sides: round-off relative to the quantity's size
# The task inertia is an inverse of an inverse: its round-off grows with cond(J M⁻¹ Jᵀ).
TASK_RTOL = 1e-9
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def close(actual, expected, what: str, rtol: float = RTOL) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert error <= rtol * scale, f"{what}: error {error:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("robot, parameters, frames", [
    ("ur5", ["*.origin.*"], ["tool0", "wrist_2_link", "shoulder_link"]),
    # the hand, its fingers and the flange merged into panda_link7's body by fixed joints
    ("panda", ["panda_joint1.origin.*", "panda_joint4.origin.*", "panda_hand_joint.origin.*",
               "panda_finger_joint1.origin.*", "panda_joint8.origin.*"],
     ["panda_leftfinger", "panda_hand", "panda_link4"]),
])
def test_joint_origins_move_the_frames_as_pinocchio(robot, parameters, frames):
    """Placement, the Jacobian, velocity, both accelerations and J̇ in the three references
    at random values of joint origins (translations and rpy) equal Pinocchio's on the URDF
    with those values, and differ from the nominal model's."""
    arm = arm_of(robot)
    dyn = arm.dynamics(parameters=parameters)
    rng = np.random.default_rng(7)
    p = sample_inputs(arm, dyn.parameter_map, rng)
    ref = edited_reference(arm, dyn, p)
    model, data = ref.model, ref.data
    q, dq, ddq = rng.uniform(-2, 2, (3, arm.dof))
    pinocchio_frames_at(ref, q, dq, ddq)
    for frame in frames:
        i = frame_id(model, frame)
        close(dyn.placement(q, frame, p), data.oMf[i].homogeneous, f"{frame} placement")
        assert not np.allclose(dyn.placement(q, frame), data.oMf[i].homogeneous)  # nominal
        for name, rf in REFERENCES.items():
            what = f"{frame} {name}"
            J = np.asarray(pin.getFrameJacobian(model, data, i, rf)).reshape(6, -1)
            close(dyn.jacobian(q, frame, name, p), J[:, ref.v_index], f"{what} jacobian")
            close(dyn.velocity(q, dq, frame, name, p),
                  pin.getFrameVelocity(model, data, i, rf).vector, f"{what} velocity")
            close(dyn.acceleration(q, dq, ddq, frame, name, p=p),
                  pin.getFrameClassicalAcceleration(model, data, i, rf).vector,
                  f"{what} classical acceleration")
            close(dyn.acceleration(q, dq, ddq, frame, name, classical=False, p=p),
                  pin.getFrameAcceleration(model, data, i, rf).vector,
                  f"{what} spatial acceleration")
            dJ = np.asarray(pin.getFrameJacobianTimeVariation(model, data, i, rf)).reshape(6, -1)
            close(dyn.jacobian_dot(q, dq, frame, name, p), dJ[:, ref.v_index],
                  f"{what} jacobian_dot")



@pytest.mark.parametrize("robot, parameters, frame", [
    ("ur5", ["*.mass", "forearm_link.com.*", "wrist_2_link.inertia.*", "elbow_joint.origin.*",
             "wrist_3_joint.origin.*"], "tool0"),
    ("panda", ["panda_link7.mass", "panda_hand.com.*", "panda_hand.mass",
               "panda_joint4.origin.*", "panda_hand_joint.origin.*"], "panda_leftfinger"),
])
def test_com_wrenches_and_task_inertia_at_parameters(robot, parameters, frame):
    """The centre of mass and its Jacobian, τ and ddq with a wrench on a frame (in its axes and
    in the world's), the static torque and the task inertia, at the nominal p and at random p
    (masses, centres of mass, inertias, joint origins), equal Pinocchio's on the URDF with p
    written in; the random p's centre of mass differs from the nominal one."""
    arm = arm_of(robot)
    dyn = arm.dynamics(parameters=parameters)
    rng = np.random.default_rng(21)
    Q, DQ, DDQ, TAU = rng.uniform(-2, 2, (4, 2, arm.dof))
    W = rng.uniform(-20, 20, (2, 6))
    coms = {}
    for label, p in (("nominal", dyn.nominal), ("random", sample_inputs(arm, dyn.parameter_map,
                                                                          rng))):
        ref = edited_reference(arm, dyn, p)
        model, data, index = ref.model, ref.data, ref.v_index
        coms[label] = dyn.com(Q, p)
        for s in range(2):
            qp, where = ref.to_q(Q[s]), f"{robot} {label} p, state {s}"
            close(coms[label][s], pin.centerOfMass(model, data, qp), f"com {where}")
            close(dyn.com_jacobian(Q[s], p),
                  np.asarray(pin.jacobianCenterOfMass(model, data, qp))[:, index],
                  f"com_jacobian {where}")
        for wrench_reference in ("local", "local_world_aligned"):
            wrenches = {frame: W}
            tau = dyn.tau(Q, DQ, DDQ, p, wrenches=wrenches, wrench_reference=wrench_reference)
            ddq = dyn.ddq(Q, DQ, TAU, p, wrenches=wrenches, wrench_reference=wrench_reference)
            static = dyn.static_torque(Q, wrenches, wrench_reference, p)
            for s in range(2):
                qp, vp, zero = ref.to_q(Q[s]), ref.to_v(DQ[s]), np.zeros(model.nv)
                fext = pinocchio_fext(ref, Q[s], frame, W[s], wrench_reference != "local")
                where = f"{robot} {label} p, {wrench_reference}, state {s}"
                close(tau[s], pin.rnea(model, data, qp, vp, ref.to_v(DDQ[s]), fext)[index],
                      f"tau {where}")
                close(ddq[s], pin.aba(model, data, qp, vp, ref.to_v(TAU[s]), fext)[index],
                      f"ddq {where}")
                close(static[s], pin.rnea(model, data, qp, zero, zero, fext)[index],
                      f"static {where}")
        for s in range(2):
            qp = ref.to_q(Q[s])
            M = pin.crba(model, data, qp)
            M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(index, index)]
            J = np.asarray(pin.computeFrameJacobian(model, data, qp, frame_id(model, frame),
                                                    pin.LOCAL_WORLD_ALIGNED))[:, index]
            close(dyn.task_inertia(Q[s], frame, p=p), np.linalg.inv(J @ np.linalg.solve(M, J.T)),
                  f"task_inertia {robot} {label} p, state {s}", TASK_RTOL)
    assert not np.allclose(coms["nominal"], coms["random"])


def test_nominal_values_and_batches():
    """p=None is the URDF's values (the model without parameters'); a batch of p gives each
    state its own set, a single state broadcasts against the sets."""
    arm = arm_of("ur5")
    dyn = arm.dynamics(parameters=["wrist_1_joint.origin.z", "elbow_joint.origin.pitch"])
    plain = dynamics_of("ur5")
    rng = np.random.default_rng(2)
    Q = rng.uniform(-2, 2, (4, arm.dof))
    close(dyn.placement(Q, "tool0"), plain.placement(Q, "tool0"), "nominal placement")
    close(dyn.jacobian(Q[0], "tool0", "world"), plain.jacobian(Q[0], "tool0", "world"),
          "nominal jacobian")
    P = dyn.nominal + rng.uniform(-0.1, 0.1, (4, 2))
    batch = dyn.jacobian(Q, "tool0", p=P)
    assert batch.shape == (4, 6, 6)
    for s in range(4):
        np.testing.assert_allclose(batch[s], dyn.jacobian(Q[s], "tool0", p=P[s]), atol=1e-15)
    spread = dyn.placement(Q[0], "tool0", P)  # one state, four sets
    assert spread.shape == (4, 4, 4) and not np.allclose(spread[0], spread[1])
    out = np.empty((4, 4))
    assert dyn.placement(Q[0], "tool0", P[1], out=out) is out
    np.testing.assert_array_equal(out, spread[1])
    np.testing.assert_array_equal(dyn.placement(Q, "world"), np.broadcast_to(np.eye(4), (4, 4, 4)))
    assert dyn.frames == plain.frames


@pytest.mark.parametrize("call, error, match", [
    (lambda d: d.placement(np.zeros(6), "tool"), FrameNotFoundError, "closest: tool0"),
    (lambda d: d.jacobian(np.zeros(6), "tool0", "global"), InputError, "reference='global'"),
    (lambda d: d.placement(np.zeros(6), "tool0", [0.1, 0.2, 0.3]), InputError,
     r"p has shape \(3,\); expected \(2,\)"),
    (lambda d: d.placement(np.zeros(6), "tool0", [0.1, np.nan]), InputError,
     "p: nan for parameter 'wrist_1_joint.origin.z'"),  # p in the URDF's order
    (lambda d: d.placement(np.zeros((3, 6)), "tool0", np.zeros((2, 2))), InputError,
     "p has 2 sets but the states have 3"),
    (lambda d: d.velocity(np.zeros(6), np.zeros(5), "tool0"), InputError, r"dq: shape \(5,\)"),
    (lambda d: d.acceleration(np.zeros(6), 0, 0, "tool0", classical="yes"), InputError,
     "classical='yes'"),
    (lambda d: d.tau(np.zeros(6), 0, 0, wrenches={"tool0": np.ones(3)}), InputError,
     r"wrenches\['tool0'\]: shape \(3,\)"),
    (lambda d: d.ddq(np.zeros(6), 0, 0, wrenches={"tool": np.ones(6)}), FrameNotFoundError,
     "closest: tool0"),
    (lambda d: d.static_torque(np.zeros(6), {"tool0": np.ones(6)}, "world"), InputError,
     "wrench_reference='world'"),
    (lambda d: d.static_torque(np.zeros(6), [np.ones(6)]), InputError, "wrenches: list"),
    (lambda d: d.com(np.zeros((3, 6)), np.zeros((2, 2))), InputError,
     "p has 2 sets but the states have 3"),
    (lambda d: d.task_inertia(np.zeros(6), "tool0", linear=1), InputError, "linear=1"),
    (lambda d: d.task_inertia(np.zeros(6), "tool0"), SingularJacobianError,
     "frame 'tool0': Jacobian of rank"),
])
def test_bad_input(call, error, match):
    """Each bad argument: one line naming it and what is valid."""
    dyn = arm_of("ur5").dynamics(parameters=["wrist_1_joint.origin.z",
                                             "elbow_joint.origin.pitch"])
    with pytest.raises(error, match=match) as caught:
        call(dyn)
    assert "\n" not in str(caught.value)
