"""Frames of a robot on a floating base (armdyn.compiled.frame_floating): placements, Jacobians
with the base's columns, velocities, accelerations, J̇, the centre of mass, wrenches and the task
inertia, against Pinocchio's JointModelFreeFlyer (and JointModelPlanar)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.compiled import frames as F
from armdyn.compiled.frame_floating import prepare_floating_frames
from armdyn.errors import FrameNotFoundError, InputError, SingularJacobianError
from conftest import pinocchio_fext, pinocchio_frames_at, urdf_path
from trees.random_trees import random_tree

RTOL = 1e-12  # exact on both sides: round-off relative to the quantity's size
# The task inertia is an inverse of an inverse: its round-off grows with cond(J M⁻¹ Jᵀ).
TASK_RTOL = 1e-9
# A mass on the random trees' base link (a massless base makes M singular).
TREE_BASE = ('<link name="base"><inertial><origin xyz="0.02 -0.01 0.03" rpy="0.4 -0.2 0.7"/>'
             '<mass value="2.5"/><inertia ixx="0.02" ixy="0.002" ixz="-0.001" iyy="0.03" '
             'iyz="0.001" izz="0.04"/></inertial></link>')
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def random_configurations(dyn, count: int, seed: int) -> np.ndarray:
    """q = [x, y, z, unit quaternion, joints] at random, (count, nq); a planar base's
    [x, y, cos θ, sin θ, joints]."""
    rng = np.random.default_rng(seed)
    q = np.zeros((count, dyn.nq))
    if dyn.chain.root_joint == "planar":
        q[:, :2] = rng.uniform(-2, 2, (count, 2))
        angle = rng.uniform(-np.pi, np.pi, count)
        q[:, 2], q[:, 3] = np.cos(angle), np.sin(angle)
        q[:, 4:] = rng.uniform(-2, 2, (count, dyn.dof))
        return q
    q[:, :3] = rng.uniform(-2, 2, (count, 3))
    quaternions = rng.normal(size=(count, 4))
    q[:, 3:7] = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
    q[:, 7:] = rng.uniform(-2, 2, (count, dyn.dof))
    return q


def close(actual, expected, what: str, rtol: float = RTOL) -> None:
    expected = np.asarray(expected)
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert error <= rtol * scale, f"{what}: error {error:.3g} (scale {scale:.3g})"


def floating_arm(robot: str, root_joint: str):
    """A robot of urdf/ or example-robot-data, or ``tree<seed>``: a random tree (branching 3,
    5 joints) with a mass on its base, on a floating base."""
    if robot.startswith("tree"):
        text = random_tree(5, 3, int(robot[4:])).replace('<link name="base"/>', TREE_BASE)
        return armdyn.load_urdf_string(text, root_joint=root_joint)
    return armdyn.load_urdf(urdf_path(robot), root_joint=root_joint)



@pytest.mark.parametrize("robot, root_joint, backend", [
    # Panda on NumPy (~10 s of CPU: every frame's program derived and run in NumPy) is slow,
    # run by .ci/run's own step; the random tree checks the same free flyer on NumPy here.
    ("solo12", "free-flyer", "c"),
    pytest.param("panda", "free-flyer", "numpy", marks=pytest.mark.slow),
    ("tree0", "free-flyer", "numpy"), ("tree1", "planar", "numpy"),
    ("design_arm", "planar", "numpy")])
def test_every_frame_quantity_against_pinocchio(robot, root_joint, backend):
    """Every link's placement, Jacobian, velocity, spatial and classical acceleration and J̇ in
    the three references, the centre of mass, its Jacobian and the mass, at random base poses,
    velocities and accelerations, equal Pinocchio's free flyer's (planar joint's) to 1e-12
    relative; one state as a batch's."""
    arm = floating_arm(robot, root_joint)
    dyn = arm.dynamics(backend=backend)
    prepare_floating_frames(dyn, arm.frames)  # one C kernel per frame (nothing for NumPy)
    ref = root_frame_reference(arm)
    model, data, index = ref.model, ref.data, ref.v_index
    rng = np.random.default_rng(5)
    Q = random_configurations(dyn, 2, seed=6)
    V, A = rng.uniform(-2, 2, (2, dyn.nv)), rng.uniform(-2, 2, (2, dyn.nv))
    for s in range(2):
        q, v, a = Q[s], V[s], A[s]
        qp = pinocchio_frames_at(ref, q, v, a)
        for frame in arm.frames:
            i = frame_id(model, frame)
            where = f"{robot} {frame} state {s}"
            close(dyn.placement(q, frame), data.oMf[i].homogeneous, f"placement {where}")
            for name, rf in REFERENCES.items():
                close(dyn.jacobian(q, frame, name),
                      np.asarray(pin.getFrameJacobian(model, data, i, rf))[:, index],
                      f"jacobian {name} {where}")
                close(dyn.velocity(q, v, frame, name),
                      pin.getFrameVelocity(model, data, i, rf).vector, f"velocity {name} {where}")
                close(dyn.acceleration(q, v, a, frame, name, classical=False),
                      pin.getFrameAcceleration(model, data, i, rf).vector,
                      f"spatial acceleration {name} {where}")
                close(dyn.acceleration(q, v, a, frame, name),
                      pin.getFrameClassicalAcceleration(model, data, i, rf).vector,
                      f"classical acceleration {name} {where}")
                close(dyn.jacobian_dot(q, v, frame, name),
                      np.asarray(pin.getFrameJacobianTimeVariation(model, data, i, rf))[:, index],
                      f"jacobian_dot {name} {where}")
        close(dyn.com(q), pin.centerOfMass(model, data, qp), f"com {robot} state {s}")
        close(dyn.com_jacobian(q), np.asarray(pin.jacobianCenterOfMass(model, data, qp))[:, index],
              f"com_jacobian {robot} state {s}")
    close(arm.mass, pin.computeTotalMass(model), f"mass {robot}")
    frame = arm.frames[-1]
    for call, shape in ((lambda x: dyn.velocity(*x[:2], frame), (6,)),
                        (lambda x: dyn.acceleration(*x, frame, "world", False), (6,)),
                        (lambda x: dyn.jacobian_dot(*x[:2], frame, "local"), (6, dyn.nv)),
                        (lambda x: dyn.com(x[0]), (3,)),
                        (lambda x: dyn.com_jacobian(x[0]), (3, dyn.nv))):
        batch = call((Q, V, A))
        assert batch.shape == (2, *shape)
        np.testing.assert_array_equal(batch[1], call((Q[1], V[1], A[1])))


@pytest.mark.parametrize("robot, root_joint, frames", [
    ("solo12", "free-flyer", ("FL_FOOT", "HR_FOOT")), ("tree2", "free-flyer", None),
    ("tree3", "planar", None)])
@pytest.mark.parametrize("wrench_reference", ["local", "local_world_aligned"])
def test_wrenches_against_rnea_and_aba_with_fext(robot, root_joint, frames, wrench_reference):
    """τ with wrenches on frames (the base's six rows included) equals Pinocchio's rnea with
    each wrench moved to its joint's frame, ddq its aba, the static torque g − Σ Jᵀ w its rnea
    at rest; a batch as its states."""
    arm = floating_arm(robot, root_joint)
    dyn = arm.dynamics(backend="numpy")
    frames = frames or arm.frames[-2:]
    ref = root_frame_reference(arm)
    model, data, index = ref.model, ref.data, ref.v_index
    rng = np.random.default_rng(8)
    Q = random_configurations(dyn, 2, seed=9)
    V, A, T = (rng.uniform(-2, 2, (2, dyn.nv)) for _ in range(3))
    W = {frame: rng.uniform(-20, 20, (2, 6)) for frame in frames}
    tau = dyn.tau(Q, V, A, wrenches=W, wrench_reference=wrench_reference)
    ddq = dyn.ddq(Q, V, T, wrenches=W, wrench_reference=wrench_reference)
    static = dyn.static_torque(Q, W, wrench_reference=wrench_reference)
    assert tau.shape == ddq.shape == static.shape == (2, dyn.nv)
    for s in range(2):
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        for frame, w in W.items():
            for joint, force in enumerate(pinocchio_fext(ref, Q[s], frame, w[s],
                                                  wrench_reference != "local")):
                fext[joint] = fext[joint] + force
        qp, vp, zero = ref.to_q(Q[s]), ref.to_v(V[s]), np.zeros(model.nv)
        where = f"{robot} {wrench_reference} state {s}"
        close(tau[s], pin.rnea(model, data, qp, vp, ref.to_v(A[s]), fext)[index], f"tau {where}")
        close(ddq[s], pin.aba(model, data, qp, vp, ref.to_v(T[s]), fext)[index], f"ddq {where}")
        close(static[s], pin.rnea(model, data, qp, zero, zero, fext)[index], f"static {where}")
        one = {frame: w[s] for frame, w in W.items()}
        np.testing.assert_allclose(dyn.tau(Q[s], V[s], A[s], wrenches=one,
                                           wrench_reference=wrench_reference), tau[s],
                                   rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(F.tau_with_wrenches(dyn, Q, V, A, W, wrench_reference), tau,
                               rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("robot, root_joint, frame", [
    ("solo12", "free-flyer", "FL_FOOT"), ("panda", "free-flyer", "panda_hand"),
    ("tree1", "planar", "j03_link")])
@pytest.mark.parametrize("linear", [False, True])
def test_task_inertia_against_pinocchio(robot, root_joint, frame, linear):
    """Λ = (J M⁻¹ Jᵀ)⁻¹ with the base's rows and columns, from Pinocchio's crba,
    computeMinverse and getFrameJacobian, in two references, one state and a batch."""
    arm = floating_arm(robot, root_joint)
    dyn = arm.dynamics(backend="numpy")
    ref = root_frame_reference(arm)
    model, data, index = ref.model, ref.data, ref.v_index
    rows = 3 if linear else 6
    Q = random_configurations(dyn, 2, seed=11)
    if rows == 6 and root_joint == "planar":  # a planar base moves in 3 of the 6 directions
        with pytest.raises(SingularJacobianError, match=f"frame '{frame}'"):
            dyn.task_inertia(Q[0], frame, linear=linear)
        return
    batch = dyn.task_inertia(Q, frame, linear=linear)
    assert batch.shape == (2, rows, rows)
    for s in range(2):
        qp = ref.to_q(Q[s])
        pin.computeJointJacobians(model, data, qp)
        pin.framesForwardKinematics(model, data, qp)
        Minv = pin.computeMinverse(model, data, qp)
        Minv = (np.triu(Minv) + np.triu(Minv, 1).T)[np.ix_(index, index)]
        for name, rf in (("local_world_aligned", pin.LOCAL_WORLD_ALIGNED), ("local", pin.LOCAL)):
            J = np.asarray(pin.getFrameJacobian(model, data, frame_id(model, frame), rf))
            J = J[:rows][:, index]
            close(dyn.task_inertia(Q[s], frame, linear=linear, reference=name),
                  np.linalg.inv(J @ Minv @ J.T), f"{robot} {frame} {name} state {s}", TASK_RTOL)
        np.testing.assert_allclose(batch[s], dyn.task_inertia(Q[s], frame, linear=linear),
                                   rtol=1e-12, atol=1e-12 * np.abs(batch[s]).max())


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
    (lambda d, q: F.velocity(d, q, np.zeros(d.nv - 1), "FL_FOOT"), InputError,
     r"v has shape \(17,\)"),
    (lambda d, q: F.acceleration(d, q, np.zeros(d.nv), np.zeros(d.nv), "FL_FOOT",
                                 classical=1), InputError, "classical=1"),
    (lambda d, q: F.jacobian_dot(d, q, np.full(d.nv, np.inf), "FL_FOOT"), InputError,
     "v: inf at entry 0"),
    (lambda d, q: d.tau(q, np.zeros(d.nv), np.zeros(d.nv), wrenches={"FL_FOOT": np.ones(5)}),
     InputError, r"wrenches\['FL_FOOT'\]: shape \(5,\)"),
    (lambda d, q: d.static_torque(q, {"FL_FOOT": np.ones(6)}, wrench_reference="world"),
     InputError, "wrench_reference='world'"),
    (lambda d, q: d.ddq(q, np.zeros(d.nv), np.zeros(d.nv), wrenches={"FL_FOT": np.ones(6)}),
     FrameNotFoundError, "FL_FOOT"),
    (lambda d, q: d.task_inertia(q, "FL_FOOT", linear="yes"), InputError, "linear='yes'"),
])
def test_bad_input(call, error, match):
    """One line each, naming the argument, the value and what is valid."""
    arm = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    dyn = arm.dynamics()
    with pytest.raises(error, match=match) as caught:
        call(dyn, random_configurations(dyn, 1, seed=1)[0])
    assert "\n" not in str(caught.value)


def test_the_model_has_the_frame_methods():
    """dyn.placement / dyn.jacobian on the floating model are the functions above; dyn.frames
    lists every link; at a = 0 the spatial acceleration (the classical one in world axes) is the
    drift J̇ v."""
    arm = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    dyn = arm.dynamics()
    assert dyn.frames == arm.frames
    q = random_configurations(dyn, 2, seed=3)
    np.testing.assert_array_equal(dyn.placement(q, "FL_FOOT"), F.placement(dyn, q, "FL_FOOT"))
    np.testing.assert_array_equal(dyn.jacobian(q[0], "FL_FOOT", "local"),
                                  F.jacobian(dyn, q[0], "FL_FOOT", "local"))
    v = np.random.default_rng(2).uniform(-1, 1, dyn.nv)
    for reference in REFERENCES:
        drift = dyn.acceleration(q[0], v, np.zeros(dyn.nv), "FL_FOOT", reference,
                                 classical=reference == "local_world_aligned")
        close(drift, dyn.jacobian_dot(q[0], v, "FL_FOOT", reference) @ v, f"drift {reference}")
