"""The C frame kernels (armdyn.compiled.frame_c): one per quantity, built on first use,
cached on disk, called through the model's methods as C callables; against Pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.compiled import c_extension, frame_c
from armdyn.compiled import frames as F
from armdyn.errors import FrameNotFoundError, InputError
from conftest import arm_of, pinocchio_frames_at, random_states

RTOL = 1e-12  # exact on both sides: round-off relative to the quantity's size
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}

pytestmark = pytest.mark.skipif(c_extension.find_c_compiler() is None,
                                reason="no C compiler: frames use LLVM")


def fresh(robot: str):
    """A new model object of the arm (its M, C, g from the cache), without frame kernels."""
    arm = arm_of(robot)
    return armdyn.load_urdf_string(arm.urdf_bytes, arm.chain.base, arm.chain.tip).dynamics()


def close(actual, expected, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(np.asarray(actual) - expected)))
    assert error <= RTOL * scale, f"{what}: error {error:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("robot, frame", [("panda", "panda_leftfinger"), ("ur5", "tool0")])
def test_kernels_one_by_one_against_pinocchio(robot, frame):
    """Each quantity's own kernel (built by its first call, not the kernel of every quantity
    test_frames uses) equals Pinocchio's in the three references, through the methods."""
    arm, dyn = arm_of(robot), fresh(robot)
    assert dyn.backend == "c"
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    i = frame_id(model, frame)
    Q, DQ, DDQ = (x[-2:] for x in random_states(arm, 2, 21))
    for s in range(2):
        q, dq, ddq = Q[s], DQ[s], DDQ[s]
        pinocchio_frames_at(ref, q, dq, ddq)
        where = f"{robot} {frame} state {s}"
        close(dyn.placement(q, frame), data.oMf[i].homogeneous, f"placement {where}")
        for name, rf in REFERENCES.items():
            J = np.asarray(pin.getFrameJacobian(model, data, i, rf)).reshape(6, -1)
            close(dyn.jacobian(q, frame, name), J[:, ref.v_index], f"J {name} {where}")
            close(dyn.velocity(q, dq, frame, reference=name),
                  pin.getFrameVelocity(model, data, i, rf).vector, f"v {name} {where}")
            close(dyn.acceleration(q, dq, ddq, frame, name, classical=False),
                  pin.getFrameAcceleration(model, data, i, rf).vector, f"a {name} {where}")
            close(dyn.acceleration(q, dq, ddq, frame, name),
                  pin.getFrameClassicalAcceleration(model, data, i, rf).vector,
                  f"classical {name} {where}")
            dJ = np.asarray(pin.getFrameJacobianTimeVariation(model, data, i, rf))
            close(dyn.jacobian_dot(q, dq, frame, name), dJ.reshape(6, -1)[:, ref.v_index],
                  f"J̇ {name} {where}")
    kinds = {key[1] for key in F.frame_kernels(dyn).timings}
    assert kinds == {"placement", "jacobian", "velocity", "acceleration", "classical",
                     "jacobian_dot"}


def test_call_forms_are_the_methods():
    """Every way of calling a method gives the function's result: positional or keyword
    reference and out, lists (converted), batches, classical=False; a kernel not built yet
    is built by the call."""
    dyn = fresh("ur5")
    q, dq = np.full(6, 0.3), np.linspace(-1, 1, 6)
    J = F.jacobian(dyn, q, "tool0", "world")
    assert type(dyn.__dict__["jacobian"]).__name__ == "Dispatch"
    np.testing.assert_array_equal(dyn.jacobian(q, "tool0", "world"), J)
    np.testing.assert_array_equal(dyn.jacobian(q, "tool0", reference="world"), J)
    np.testing.assert_array_equal(dyn.jacobian(list(q), "tool0", "world"), J)
    out = np.empty((6, 6))
    assert dyn.jacobian(q, "tool0", "world", out) is out
    assert dyn.jacobian(q, "tool0", out=out, reference="world") is out
    np.testing.assert_array_equal(out, J)
    Q = np.stack([q, 2 * q])
    np.testing.assert_array_equal(dyn.jacobian(Q, "tool0", "world")[1],
                                  F.jacobian(dyn, 2 * q, "tool0", "world"))
    spatial = dyn.acceleration(q, dq, 0 * q, "tool0", classical=False)
    np.testing.assert_array_equal(spatial, F.acceleration(dyn, q, dq, 0 * q, "tool0",
                                                          classical=False))
    assert not np.allclose(spatial, dyn.acceleration(q, dq, 0 * q, "tool0"))
    np.testing.assert_array_equal(dyn.placement(q, "world"), np.eye(4))  # fixed to the world


@pytest.mark.parametrize("call, error, match", [
    (lambda d: d.jacobian(np.zeros(6), "tool"), FrameNotFoundError, "closest: tool0"),
    (lambda d: d.jacobian(np.zeros(6), "tool0", reference="global"), InputError,
     "reference='global'"),
    (lambda d: d.placement(np.full(6, np.nan), "tool0"), InputError, "q: nan for joint"),
    (lambda d: d.velocity(np.zeros(6), np.zeros(5), "tool0"), InputError, r"dq: shape \(5,\)"),
    (lambda d: d.jacobian(np.zeros(6), "tool0", out=np.empty((6, 5))), InputError,
     r"out: float64 array of shape \(6, 5\)"),
    (lambda d: d.acceleration(np.zeros(6), 0, 0, "tool0", classical="yes"), InputError,
     "classical='yes'"),
])
def test_errors_are_the_methods(call, error, match):
    """What the C callables do not take reaches the method, whose one-line error it is."""
    dyn = fresh("ur5")
    F.frame_kernels(dyn).prepare([("tool0", kind, reference) for kind in F.C_KINDS
                                  for reference in ((None,) if kind == "placement"
                                                    else F.REFERENCES)])
    with pytest.raises(error, match=match) as caught:
        call(dyn)
    assert "\n" not in str(caught.value)


def test_kernels_come_from_the_disk_cache(monkeypatch):
    """A kernel built once is loaded by a new model without running the compiler."""
    q = np.full(6, 0.2)
    first = fresh("ur5").jacobian_dot(q, q, "wrist_2_link", "local")

    def no_compiler(*args, **kwargs):
        raise AssertionError("the compiler ran")

    monkeypatch.setattr(frame_c, "_run_all", no_compiler)
    np.testing.assert_array_equal(fresh("ur5").jacobian_dot(q, q, "wrist_2_link", "local"),
                                  first)


def test_wrench_kernel_against_rnea():
    """τ with a wrench through the C kernel x − Jᵀ w equals Pinocchio's rnea with fext."""
    arm, dyn = arm_of("panda"), fresh("panda")
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    q, dq, ddq = (x[-1] for x in random_states(arm, 1, 23))
    w = np.array([5.0, -3.0, 12.0, 0.4, -0.2, 0.7])
    i = frame_id(model, "panda_hand")
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[model.frames[i].parentJoint] = model.frames[i].placement.act(pin.Force(w))
    expected = pin.rnea(model, data, ref.to_q(q), ref.to_v(dq), ref.to_v(ddq), fext)[ref.v_index]
    for _ in range(2):  # the first call builds the kernel, the second takes it
        close(dyn.tau(q, dq, ddq, wrenches={"panda_hand": w}), expected, "tau")
    assert "panda_hand" in F.frame_kernels(dyn).fast["wrench"]["local"]


def test_drift_by_recursion_on_prismatic_and_continuous_joints():
    """The drift kernel (the O(n) recursion of armdyn.symbolic.frame_drift) equals Pinocchio's
    classical acceleration in world axes for every frame of a generated arm whose even joints
    are prismatic and whose first is continuous, with ddq ≠ 0."""
    from conftest import prismatic_arm

    arm = prismatic_arm()
    dyn = arm.dynamics()
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    Q, DQ, DDQ = (x[-2:] for x in random_states(arm, 2, 29))
    for s in range(2):
        pin.forwardKinematics(model, data, ref.to_q(Q[s]), ref.to_v(DQ[s]), ref.to_v(DDQ[s]))
        for frame in arm.frames:
            expected = pin.getFrameClassicalAcceleration(model, data, frame_id(model, frame),
                                                         pin.LOCAL_WORLD_ALIGNED).vector
            close(dyn.acceleration(Q[s], DQ[s], DDQ[s], frame), expected,
                  f"{frame} state {s}")


def test_drift_on_a_tree():
    """On Panda as a tree (both fingers prismatic joints on the hand) the drift recursion walks
    each frame's branch: every frame's classical acceleration and Jacobian equal Pinocchio's;
    with_payload keeps the tree."""
    import warnings

    from armdyn.urdf.example_robots import robot_urdf

    pytest.importorskip("example_robot_data")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = armdyn.load_urdf(robot_urdf("panda"))
    assert arm.chain.tips == ("panda_leftfinger", "panda_rightfinger")
    dyn = arm.dynamics()
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    q, dq, ddq = np.random.default_rng(0).uniform(-1, 1, (3, arm.dof))
    for frame in arm.frames:
        i = frame_id(model, frame)
        pin.forwardKinematics(model, data, ref.to_q(q), ref.to_v(dq), ref.to_v(ddq))
        close(dyn.acceleration(q, dq, ddq, frame),
              pin.getFrameClassicalAcceleration(model, data, i, pin.LOCAL_WORLD_ALIGNED).vector,
              f"drift {frame}")
        J = pin.computeFrameJacobian(model, data, ref.to_q(q), i, pin.LOCAL_WORLD_ALIGNED)
        close(dyn.jacobian(q, frame), np.asarray(J)[:, ref.v_index], f"J {frame}")
    assert arm.with_payload("panda_hand", 1.0).chain.tips == arm.chain.tips


def test_results_held_are_never_reused():
    """A result the caller still holds (by name, through a view, a weak reference or a
    buffer) keeps its values when later calls reuse the arrays of dropped results."""
    import weakref

    dyn = fresh("ur5")
    states = np.random.default_rng(5).uniform(-2, 2, (9, 6))
    kept = dyn.jacobian(states[0], "tool0")
    weak_result = dyn.jacobian(states[1], "tool0")  # the kernel's two spares: these two
    weak, weak_copy = weakref.ref(weak_result), weak_result.copy()
    del weak_result
    dyn.jacobian(states[2], "tool0")  # neither spare is free: a new array
    assert weak() is not None
    np.testing.assert_array_equal(weak(), weak_copy)
    view = dyn.jacobian(states[3], "tool0")[0]
    buffer = memoryview(dyn.jacobian(states[4], "tool0"))
    reshaped = dyn.jacobian(states[5], "tool0")
    reshaped.shape = (36,)
    del reshaped
    for state in states[6:]:  # dropped at once: these may reuse arrays
        dyn.jacobian(state, "tool0")
    expected = [F.jacobian(dyn, x.tolist(), "tool0") for x in states]  # the checked path
    np.testing.assert_array_equal(kept, expected[0])
    np.testing.assert_array_equal(weak_copy, expected[1])
    np.testing.assert_array_equal(view, expected[3][0])
    np.testing.assert_array_equal(np.asarray(buffer), expected[4])
    for state, values in zip(states, expected):  # every new result: its state's, its shape
        result = dyn.jacobian(state, "tool0")
        np.testing.assert_array_equal(result, values)
        assert result.shape == (6, 6)


def test_joint_cosines_and_sines_to_libm():
    """The kernels' own cos and sin of the joint angles (frame_trig.c, four at a time) are
    libm's to 2 ulp: random angles, multiples of pi/2 and angles just beside them, tiny and
    signed zeros, and beyond 2^19 (where libm's are called)."""
    dyn = armdyn.load_urdf("urdf/pendulum.urdf").dynamics()  # R(q) = Ry(q) for link1
    rng = np.random.default_rng(11)
    k = np.arange(-400, 401)
    angles = np.concatenate([rng.uniform(-100, 100, 4000), rng.uniform(-4, 4, 4000),
                             k * (np.pi / 2), k * (np.pi / 2) + rng.uniform(-1e-9, 1e-9, k.size),
                             [0.0, -0.0, 1e-300, -5e-324, 2.0 ** 19 - 1, 2.0 ** 19, 1e7, -3e9]])
    R = dyn.placement(angles[:, None], "link1")[:, :3, :3]
    for got, expected in ((R[:, 0, 0], np.cos(angles)), (R[:, 0, 2], np.sin(angles))):
        error = np.abs(got - expected) / np.spacing(np.abs(expected))
        assert error.max() <= 2, f"angle {angles[error.argmax()]!r}: {error.max():.2f} ulp"
    one = [dyn.placement(np.array([x]), "link1") for x in angles[:50]]  # the one-state entry
    np.testing.assert_array_equal(np.array(one), dyn.placement(angles[:50, None], "link1"))
