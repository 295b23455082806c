"""Frames: every link's placement, Jacobians, velocity, accelerations, J̇, centre of mass and
external wrenches, against Pinocchio at random states (armdyn.compiled.frames)."""

from __future__ import annotations

import pickle
import warnings
from functools import lru_cache

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

import armdyn
from armdyn.chain import link_frames
from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.compiled import frames as F
from armdyn.errors import FrameNotFoundError, InputError, URDFWarning
from conftest import (
    LOCAL_ARMS,
    REAL_ARMS,
    dynamics_of,
    pinocchio_fext,
    pinocchio_frames_at,
    prismatic_arm,
    random_states,
    urdf_path,
)
from conftest import arm_of as conftest_arm

ARMS = ("design_arm", "pendulum", "planar_2r", "ur5", "panda", "prismatic", "ur5_from_shoulder",
        "anymal_leg")
# Both sides are exact in double precision: round-off of a few dozen operations, relative to
# the size of the quantity (its largest entry, or 1).
RTOL = 1e-12
STATES = 3
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


@lru_cache(maxsize=None)
def arm_of(robot: str):
    """The arms of conftest; ``prismatic``: a generated arm whose even joints are prismatic
    and whose first is continuous; ``ur5_from_shoulder``: UR5 from base shoulder_link (its
    first joint locked above the base, the links below the root fixed to the world);
    ``anymal_leg``: ANYmal's front left leg, whose links share names with joints."""
    if robot == "prismatic":
        return prismatic_arm()
    if robot == "ur5_from_shoulder":
        return armdyn.load_urdf(urdf_path("ur5"), base="shoulder_link")
    if robot == "anymal_leg":  # links named like joints; the other legs locked
        with warnings.catch_warnings():  # about links off the chain (a camera's inertia)
            warnings.simplefilter("ignore", URDFWarning)
            return armdyn.load_urdf(urdf_path("anymal_c"), tip="LF_SHANK")
    return conftest_arm(robot)


@lru_cache(maxsize=None)
def model_of(robot: str):
    """The compiled model of :func:`arm_of`, one per session."""
    if robot in LOCAL_ARMS or robot in REAL_ARMS:
        return dynamics_of(robot)
    return arm_of(robot).dynamics()


def states(arm, count: int, seed: int):
    """``count`` random states (q, dq, ddq), shape (count, n) each (after the hand-picked
    ones of random_states: zero, the limits)."""
    return tuple(x[-count:] for x in random_states(arm, count, seed))


@lru_cache(maxsize=None)
def reference(robot: str):
    """Pinocchio's model of the chain in the root frame (frame placements need it)."""
    return root_frame_reference(arm_of(robot))


def columns(matrix, rows: int, index) -> np.ndarray:
    """A Pinocchio matrix's columns of armdyn's joints (one column comes back 1-D)."""
    return np.asarray(matrix).reshape(rows, -1)[:, index]


def close(actual, expected, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert error <= RTOL * scale, f"{what}: error {error:.3g} (scale {scale:.3g})"


def test_frames_are_every_link_in_urdf_order():
    """arm.frames lists every <link> of the file in its order, merged links (tool0,
    panda_leftfinger) and links fixed to the world included, and Pinocchio has a BODY frame
    for each."""
    for robot in ARMS:
        arm = arm_of(robot)
        names = arm.frames
        assert names == [frame.name for frame in link_frames(arm.chain)]
        document = etree.fromstring(arm.urdf_bytes)
        assert names == [link.get("name") for link in document.iter("link")], robot
        model = reference(robot).model
        for name in names:
            frame_id(model, name)
    assert "tool0" in [f.name for f in link_frames(arm_of("ur5").chain)]
    panda = {f.name: f.body for f in link_frames(arm_of("panda").chain)}
    assert panda["panda_leftfinger"] == panda["panda_hand"] == 6


@pytest.mark.parametrize("robot", ARMS)
def test_every_frame_against_pinocchio(robot):
    """Placement, Jacobian, velocity, spatial and classical acceleration and J̇ in the three
    references, for every frame, equal Pinocchio's to 1e-12 relative at random states (with
    the C backend from one kernel per frame of every quantity, which builds several times
    faster than 16 kernels; test_task_space checks those against it)."""
    arm, dyn, ref = arm_of(robot), model_of(robot), reference(robot)
    F.frame_kernels(dyn).prepare_frames(arm.frames)
    model, data = ref.model, ref.data
    Q, DQ, DDQ = states(arm, STATES, seed=7)
    for s in range(STATES):
        q, dq, ddq = Q[s], DQ[s], DDQ[s]
        qp = pinocchio_frames_at(ref, q, dq, ddq)
        for frame in F.frame_kernels(dyn).frames:
            i = frame_id(model, frame)
            where = f"{robot} {frame} state {s}"
            close(F.placement(dyn, q, frame), data.oMf[i].homogeneous, f"placement {where}")
            for name, rf in REFERENCES.items():
                close(F.jacobian(dyn, q, frame, name),
                      columns(pin.getFrameJacobian(model, data, i, rf), 6, ref.v_index),
                      f"jacobian {name} {where}")
                close(F.velocity(dyn, q, dq, frame, name),
                      pin.getFrameVelocity(model, data, i, rf).vector,
                      f"velocity {name} {where}")
                close(F.acceleration(dyn, q, dq, ddq, frame, name, classical=False),
                      pin.getFrameAcceleration(model, data, i, rf).vector,
                      f"spatial acceleration {name} {where}")
                close(F.acceleration(dyn, q, dq, ddq, frame, name),
                      pin.getFrameClassicalAcceleration(model, data, i, rf).vector,
                      f"classical acceleration {name} {where}")
                close(F.jacobian_dot(dyn, q, dq, frame, name),
                      columns(pin.getFrameJacobianTimeVariation(model, data, i, rf), 6,
                              ref.v_index),
                      f"jacobian_dot {name} {where}")
        close(F.com(dyn, q), pin.centerOfMass(model, data, qp), f"com {robot} state {s}")
        close(F.com_jacobian(dyn, q), columns(pin.jacobianCenterOfMass(model, data, qp), 3,
                                              ref.v_index), f"com_jacobian {robot} state {s}")


def test_drift_is_jacobian_dot_times_dq():
    """With ddq = 0 the classical acceleration in world axes is J̇ dq (the task-space drift)."""
    dyn = model_of("panda")
    q, dq, _ = states(arm_of("panda"), 1, seed=3)
    drift = F.acceleration(dyn, q[0], dq[0], np.zeros(7), "panda_hand")
    close(drift, F.jacobian_dot(dyn, q[0], dq[0], "panda_hand") @ dq[0], "drift")


def test_batches_equal_single_states():
    """A batch (N, n) gives (N, ...) equal to the states one by one, broadcasting one dq, and
    out= is filled and returned."""
    arm, dyn = arm_of("ur5"), model_of("ur5")
    Q, DQ, DDQ = states(arm, 4, seed=11)
    placements = F.placement(dyn, Q, "tool0")
    assert placements.shape == (4, 4, 4)
    jacobians = F.jacobian(dyn, Q, "tool0", "local")
    accelerations = F.acceleration(dyn, Q, DQ[0], DDQ, "tool0", "world")
    for s in range(4):
        np.testing.assert_array_equal(placements[s], F.placement(dyn, Q[s], "tool0"))
        np.testing.assert_array_equal(jacobians[s], F.jacobian(dyn, Q[s], "tool0", "local"))
        np.testing.assert_array_equal(accelerations[s],
                                      F.acceleration(dyn, Q[s], DQ[0], DDQ[s], "tool0", "world"))
    out = np.empty((4, 3, 6))
    assert F.com_jacobian(dyn, Q, out=out) is out
    np.testing.assert_array_equal(out[2], F.com_jacobian(dyn, Q[2]))
    world = F.jacobian(dyn, Q, "world")  # a link fixed to the world does not move
    assert world.shape == (4, 6, 6) and not world.any()



@pytest.mark.parametrize("robot, frame", [("ur5", "tool0"), ("ur5", "wrist_2_link"),
                                          ("panda", "panda_leftfinger"), ("panda", "panda_hand"),
                                          ("design_arm", "link4"), ("planar_2r", "link2")])
@pytest.mark.parametrize("wrench_reference", ["local", "local_world_aligned"])
def test_wrench_against_rnea_with_fext(robot, frame, wrench_reference):
    """τ = RNEA − Jᵀ w equals Pinocchio's rnea with the wrench moved to the joint's frame, for
    a wrench in the frame's axes and one in world axes; ddq with wrenches its aba, the static
    torque g − Jᵀ w its rnea at rest; one state as a batch's."""
    arm, dyn, ref = arm_of(robot), model_of(robot), reference(robot)
    Q, DQ, DDQ = states(arm, STATES, seed=5)
    wrenches = np.random.default_rng(2).uniform(-20, 20, (STATES, 6))
    ours = F.tau_with_wrenches(dyn, Q, DQ, DDQ, {frame: wrenches},
                               wrench_reference=wrench_reference)
    TAU = np.stack([model_of(robot).tau(Q[s], DQ[s], DDQ[s]) for s in range(STATES)])
    forward = F.ddq_with_wrenches(dyn, Q, DQ, TAU, {frame: wrenches},
                                  wrench_reference=wrench_reference)
    static = F.static_torque(dyn, Q, {frame: wrenches}, wrench_reference=wrench_reference)
    model, data, v = ref.model, ref.data, ref.v_index
    for s in range(STATES):
        fext = pinocchio_fext(ref, Q[s], frame, wrenches[s],
                              wrench_reference == "local_world_aligned")
        qp, vp, zero = ref.to_q(Q[s]), ref.to_v(DQ[s]), np.zeros(model.nv)
        where = f"{robot} {frame} {wrench_reference} state {s}"
        close(ours[s], pin.rnea(model, data, qp, vp, ref.to_v(DDQ[s]), fext)[v], f"tau {where}")
        close(forward[s], pin.aba(model, data, qp, vp, ref.to_v(TAU[s]), fext)[v],
              f"ddq {where}")
        close(static[s], pin.rnea(model, data, qp, zero, zero, fext)[v], f"static {where}")
        single = F.tau_with_wrenches(dyn, Q[s], DQ[s], DDQ[s], {frame: wrenches[s]},
                                     wrench_reference=wrench_reference)
        np.testing.assert_allclose(single, ours[s], rtol=0, atol=1e-12 * np.abs(ours).max())


def test_wrench_at_the_joint_is_not_at_the_frame():
    """The trap the test above avoids: fext given at the joint unmoved (tool0 is 0.0823 m
    from wrist_3's joint) differs from the wrench at the frame, so the check can fail."""
    arm, dyn, ref = arm_of("ur5"), model_of("ur5"), reference("ur5")
    q, dq, ddq = (x[0] for x in states(arm, 1, seed=5))
    wrench = np.array([10.0, -5.0, 3.0, 0.5, 0.2, -0.1])
    model = ref.model
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[model.frames[frame_id(model, "tool0")].parentJoint] = pin.Force(wrench)
    naive = pin.rnea(model, ref.data, ref.to_q(q), ref.to_v(dq), ref.to_v(ddq),
                     fext)[ref.v_index]
    ours = F.tau_with_wrenches(dyn, q, dq, ddq, {"tool0": wrench})
    assert np.max(np.abs(ours - naive)) > 0.1


def test_two_wrenches_add():
    """Wrenches on several frames add up: τ(w1, w2) − τ = (τ(w1) − τ) + (τ(w2) − τ)."""
    arm, dyn = arm_of("panda"), model_of("panda")
    q, dq, ddq = (x[0] for x in states(arm, 1, seed=9))
    w1, w2 = np.arange(6.0), np.ones(6)
    base = dyn.tau(q, dq, ddq)
    both = F.tau_with_wrenches(dyn, q, dq, ddq, {"panda_hand": w1, "panda_link4": w2})
    one = F.tau_with_wrenches(dyn, q, dq, ddq, {"panda_hand": w1})
    other = F.tau_with_wrenches(dyn, q, dq, ddq, {"panda_link4": w2})
    close(both - base, (one - base) + (other - base), "superposition")


@pytest.mark.parametrize("call, error, match", [
    (lambda d: F.placement(d, np.zeros(6), "tool"), FrameNotFoundError, "closest: tool0"),
    (lambda d: F.jacobian(d, np.zeros(6), "tool0", "global"), InputError,
     "reference='global'.*'local', 'world', 'local_world_aligned'"),
    (lambda d: F.jacobian(d, np.zeros(5), "tool0"), InputError, r"q: shape \(5,\).*\(6,\)"),
    (lambda d: F.velocity(d, np.zeros(6), [0, 0, np.nan, 0, 0, 0], "tool0"), InputError,
     "dq: nan for joint 'elbow_joint'"),
    (lambda d: F.tau_with_wrenches(d, np.zeros(6), 0, 0, {"tool0": np.zeros(3)}), InputError,
     r"wrenches\['tool0'\]: shape \(3,\); give shape \(6,\)"),
    (lambda d: F.tau_with_wrenches(d, np.zeros(6), 0, 0, {"tool0": [np.inf] + [0] * 5}),
     InputError, r"wrenches\['tool0'\].*not finite"),
    (lambda d: F.tau_with_wrenches(d, np.zeros(6), 0, 0, {"tool0": np.zeros(6)},
                                   wrench_reference="world"), InputError,
     "wrench_reference='world'.*valid: 'local', 'local_world_aligned'"),
    (lambda d: F.tau_with_wrenches(d, np.zeros(6), 0, 0, {"flange": np.zeros(6)}),
     FrameNotFoundError, "frame 'flange' is not a link"),
])
def test_bad_input_is_one_line(call, error, match):
    """An unknown frame lists the closest names; a bad reference, state or wrench names the
    argument and what is valid; each in one line."""
    with pytest.raises(error, match=match) as caught:
        call(model_of("ur5"))
    assert "\n" not in str(caught.value)


def test_frame_not_found_carries_its_data():
    """FrameNotFoundError stores the name, every frame and the closest (an InputError)."""
    with pytest.raises(FrameNotFoundError) as caught:
        F.placement(model_of("panda"), np.zeros(7), "panda_hnd")
    assert caught.value.name == "panda_hnd" and caught.value.closest[0] == "panda_hand"
    assert "panda_leftfinger" in caught.value.frames and isinstance(caught.value, InputError)


def test_mass_and_pickling():
    """arm.mass is Pinocchio's mass of the moving subtree; a model whose frame kernels were
    built pickles (without them) and computes the same placement on the other side."""
    for robot in ("ur5", "panda", "ur5_from_shoulder"):
        ref = reference(robot)
        pin.centerOfMass(ref.model, ref.data, ref.to_q(np.zeros(arm_of(robot).dof)))
        assert abs(arm_of(robot).mass - ref.data.mass[0]) <= 1e-12 * ref.data.mass[0], robot
    dyn = model_of("ur5")
    q = states(arm_of("ur5"), 1, seed=6)[0][0]
    before = F.placement(dyn, q, "tool0")
    again = pickle.loads(pickle.dumps(dyn))
    # the same up to rounding: ``before`` may come from the kernel of every quantity built for
    # this model earlier in the session (-O1), ``again`` from the placement's own (-O2, fused
    # multiply-add: armdyn.compiled.frame_c.frame_flags)
    np.testing.assert_allclose(F.placement(again, q, "tool0"), before, rtol=0, atol=4e-16)


def test_frame_methods_bind_the_functions():
    """A model has the frame functions as methods (dyn.placement(q, frame), dyn.frames)."""
    dyn = model_of("ur5")
    q = states(arm_of("ur5"), 1, seed=4)[0][0]
    np.testing.assert_array_equal(dyn.placement(q, "tool0"), F.placement(dyn, q, "tool0"))
    np.testing.assert_array_equal(dyn.jacobian(q, "tool0", "world"),
                                  F.jacobian(dyn, q, "tool0", "world"))
    assert dyn.frames[-1] == "world" and "tool0" in dyn.frames
