"""Task space: dyn.tau and dyn.ddq with wrenches=, the task inertia (J M⁻¹ Jᵀ)⁻¹ and
arm.with_payload, against Pinocchio at random states."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pinocchio as pin
import pytest

from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.errors import FrameNotFoundError, InputError, SingularJacobianError
from conftest import arm_of, dynamics_of, pinocchio_fext, random_states

# Both sides are exact in double precision: round-off of a few dozen operations, relative to
# the size of the quantity (its largest entry, or 1).
RTOL = 1e-12
# The task inertia is an inverse of an inverse: its round-off grows with cond(J M⁻¹ Jᵀ),
# up to ~1e4 at these states.
TASK_RTOL = 1e-9
STATES = 3


@lru_cache(maxsize=None)
def reference(robot: str):
    return root_frame_reference(arm_of(robot))


def states(robot: str, seed: int):
    return tuple(x[-STATES:] for x in random_states(arm_of(robot), STATES, seed))


def close(actual, expected, what: str, rtol: float = RTOL) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert error <= rtol * scale, f"{what}: error {error:.3g} (scale {scale:.3g})"



@pytest.mark.parametrize("robot, frame", [("ur5", "tool0"), ("panda", "panda_leftfinger"),
                                          ("design_arm", "link4")])
@pytest.mark.parametrize("wrench_reference", ["local", "local_world_aligned"])
def test_tau_and_ddq_take_wrenches(robot, frame, wrench_reference):
    """dyn.tau(..., wrenches=) is Pinocchio's rnea with the wrench moved to the joint's frame
    and dyn.ddq(..., wrenches=) its aba, for one state and a batch; without wrenches the
    methods are unchanged."""
    dyn, ref = dynamics_of(robot), reference(robot)
    Q, DQ, DDQ = states(robot, seed=11)
    W = np.random.default_rng(3).uniform(-30, 30, (STATES, 6))
    TAU = dyn.tau(Q, DQ, DDQ)
    batch = dyn.tau(Q, DQ, DDQ, wrenches={frame: W}, wrench_reference=wrench_reference)
    forward = dyn.ddq(Q, DQ, TAU, wrenches={frame: W}, wrench_reference=wrench_reference)
    model, data, v = ref.model, ref.data, ref.v_index
    for s in range(STATES):
        forces = pinocchio_fext(ref, Q[s], frame, W[s], wrench_reference == "local_world_aligned")
        qp, vp = ref.to_q(Q[s]), ref.to_v(DQ[s])
        where = f"{robot} {frame} {wrench_reference} state {s}"
        expected = pin.rnea(model, data, qp, vp, ref.to_v(DDQ[s]), forces)[v]
        close(batch[s], expected, f"tau {where}")
        close(dyn.tau(Q[s], DQ[s], DDQ[s], wrenches={frame: W[s]},
                      wrench_reference=wrench_reference), expected, f"tau one {where}")
        close(forward[s], pin.aba(model, data, qp, vp, ref.to_v(TAU[s]), forces)[v],
              f"ddq {where}")
        out = np.empty(arm_of(robot).dof)
        assert dyn.ddq(Q[s], DQ[s], TAU[s], out, wrenches={frame: W[s]},
                       wrench_reference=wrench_reference) is out
        close(out, forward[s], f"ddq out {where}")
    assert np.max(np.abs(batch - TAU)) > 0.1  # the wrench is felt
    np.testing.assert_array_equal(dyn.tau(Q, DQ, DDQ, wrenches={}), TAU)


def test_tau_wrench_errors_are_one_line():
    """A bad wrench or reference through dyn.tau is the function's one-line InputError."""
    dyn = dynamics_of("ur5")
    with pytest.raises(InputError, match=r"wrenches\['tool0'\]: shape \(2,\)"):
        dyn.tau(np.zeros(6), np.zeros(6), np.zeros(6), wrenches={"tool0": [1.0, 2.0]})
    with pytest.raises(FrameNotFoundError, match="closest: tool0"):
        dyn.ddq(np.zeros(6), np.zeros(6), np.zeros(6), wrenches={"tool": np.zeros(6)})
    with pytest.raises(InputError, match="wrench_reference='world'"):
        dyn.tau(np.zeros(6), np.zeros(6), np.zeros(6), wrenches={"tool0": np.zeros(6)},
                wrench_reference="world")


def pinocchio_task_inertia(ref, q, frame, rows: int, reference=pin.LOCAL_WORLD_ALIGNED):
    model, data = ref.model, ref.data
    qp = ref.to_q(q)
    M = pin.crba(model, data, qp)
    M = np.triu(M) + np.triu(M, 1).T
    J = pin.computeFrameJacobian(model, data, qp, frame_id(model, frame), reference)
    J = np.asarray(J).reshape(6, -1)[:rows]
    Minv = pin.computeMinverse(model, data, qp)
    Minv = np.triu(Minv) + np.triu(Minv, 1).T
    return np.linalg.inv(J @ Minv @ J.T), J, M


@pytest.mark.parametrize("robot, frame, linear", [("ur5", "tool0", False),
                                                  ("ur5", "tool0", True),
                                                  ("panda", "panda_hand", False),
                                                  ("design_arm", "link6", True)])
def test_task_inertia_against_pinocchio(robot, frame, linear):
    """Λ = (J M⁻¹ Jᵀ)⁻¹ from Pinocchio's crba, computeMinverse and computeFrameJacobian, at
    random states, one at a time and as a batch, in two references; Λ is symmetric and
    Λ⁻¹ Λ = I."""
    dyn, ref = dynamics_of(robot), reference(robot)
    Q = states(robot, seed=13)[0]
    rows = 3 if linear else 6
    batch = dyn.task_inertia(Q, frame, linear=linear)
    assert batch.shape == (STATES, rows, rows)
    for s in range(STATES):
        expected, J, M = pinocchio_task_inertia(ref, Q[s], frame, rows)
        one = dyn.task_inertia(Q[s], frame, linear=linear)
        close(one, expected, f"{robot} {frame} state {s}", TASK_RTOL)
        np.testing.assert_array_equal(one, one.T)
        close(one @ (J @ np.linalg.solve(M, J.T)), np.eye(rows), "Λ Λ⁻¹", TASK_RTOL)
        np.testing.assert_allclose(batch[s], one, rtol=1e-12, atol=1e-12 * np.abs(one).max())
    local = dyn.task_inertia(Q[0], frame, linear=linear, reference="local")
    close(local, pinocchio_task_inertia(ref, Q[0], frame, rows, pin.LOCAL)[0], "local",
          TASK_RTOL)


def test_task_inertia_singular():
    """A Jacobian of less than full row rank is one line naming the frame, the rank and the
    state: UR5 stretched out at q = 0 (a wrist singularity), planar 2R's link2 always (its
    origin on joint 2, moved by joint 1 alone)."""
    dyn = dynamics_of("ur5")
    Q = np.zeros((2, 6))
    Q[0] = states("ur5", seed=1)[0][0]
    with pytest.raises(SingularJacobianError, match=r"frame 'tool0': Jacobian of rank 5 < 6 "
                                                    r"at state 1 \(q = \[0, 0, 0, 0, 0, 0\]\)"
                       ) as caught:
        dyn.task_inertia(Q, "tool0")
    assert (caught.value.frame, caught.value.rank, caught.value.state) == ("tool0", 5, 1)
    assert isinstance(caught.value, InputError) and "\n" not in str(caught.value)
    with pytest.raises(SingularJacobianError, match="rank 1 < 3 at state 0"):
        dynamics_of("planar_2r").task_inertia(np.array([0.3, 0.4]), "link2", linear=True)


PAYLOAD = {"mass": 2.0, "com": (0.01, -0.02, 0.08),
           "inertia": [[0.011, 0.001, -0.002], [0.001, 0.013, 0.0005], [-0.002, 0.0005, 0.009]]}


@pytest.mark.parametrize("robot, frame", [("ur5", "tool0"), ("design_arm", "link4")])
def test_with_payload_against_append_body_to_joint(robot, frame):
    """arm.with_payload is Pinocchio's appendBodyToJoint with the payload's inertia placed at
    the frame: M, τ (rnea) and g at random states, the mass, and the payload as a frame."""
    arm = arm_of(robot)
    held = arm.with_payload(frame, **PAYLOAD)
    assert held.mass == pytest.approx(arm.mass + 2.0, rel=1e-15)
    assert f"{frame}_payload" in held.frames and held.joint_names == arm.joint_names
    ref = root_frame_reference(arm)
    model = ref.model
    i = frame_id(model, frame)
    inertia = pin.Inertia(PAYLOAD["mass"], np.array(PAYLOAD["com"]), np.array(PAYLOAD["inertia"]))
    model.appendBodyToJoint(model.frames[i].parentJoint, inertia, model.frames[i].placement)
    data = model.createData()
    dyn = held.dynamics()
    Q, DQ, DDQ = states(robot, seed=17)
    for s in range(STATES):
        qp, vp, ap = ref.to_q(Q[s]), ref.to_v(DQ[s]), ref.to_v(DDQ[s])
        where = f"{robot} {frame} state {s}"
        close(dyn.tau(Q[s], DQ[s], DDQ[s]), pin.rnea(model, data, qp, vp, ap)[ref.v_index],
              f"tau {where}")
        M = pin.crba(model, data, qp)
        M = (np.triu(M) + np.triu(M, 1).T)[np.ix_(ref.v_index, ref.v_index)]
        close(dyn.M(Q[s]), M, f"M {where}")
        close(dyn.com(Q[s]), pin.centerOfMass(model, data, qp), f"com {where}")
    close(dyn.placement(Q[0], f"{frame}_payload"), dyn.placement(Q[0], frame), "placement")
    # the payload changes the model: the check can fail
    assert np.max(np.abs(dyn.g(Q[0]) - dynamics_of(robot).g(Q[0]))) > 0.1


@pytest.mark.parametrize("kwargs, error, match", [
    ({"frame": "tool", "mass": 1.0}, FrameNotFoundError, "closest: tool0"),
    ({"frame": "tool0", "mass": -1.0}, InputError, r"mass=-1.0: give a finite mass > 0"),
    ({"frame": "tool0", "mass": 1.0, "com": (0, 0)}, InputError, r"com=\(0, 0\)"),
    ({"frame": "tool0", "mass": 1.0, "inertia": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]},
     InputError, "symmetric positive semi-definite"),
    ({"frame": "tool0", "mass": 1.0, "name": "wrist_3_link"}, InputError,
     "name='wrist_3_link': the URDF has that link"),
])
def test_with_payload_bad_input(kwargs, error, match):
    """A bad frame, mass, centre of mass, inertia or name is one line naming the argument."""
    with pytest.raises(error, match=match) as caught:
        arm_of("ur5").with_payload(**kwargs)
    assert "\n" not in str(caught.value)
