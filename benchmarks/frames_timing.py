"""Frames: accuracy against Pinocchio and per-call cost, beside issue 27's targets.

Usage: python benchmarks/frames_timing.py [robot frame]   (default panda panda_hand)

One process. Accuracy: the largest error relative to the quantity's size (its largest entry,
or 1) over every frame of the arm, the three references and 20 random states. Speed: medians
of alternating samples (armdyn.bench.timing), from Python, one state as 1-D float64 arrays,
against the Pinocchio calls the issue names; batches of 1000 states per state; the build of
one frame's kernels (the first call of each function), in a fresh model. No assertions.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import pinocchio as pin

import armdyn
from armdyn.bench.timing import compare_batched, compare_per_call, ratio
from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.compiled import frames as F
from armdyn.urdf.example_robots import robot_urdf

TIPS = {"panda": "panda_hand"}
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def accuracy(arm, dyn, ref, states: int = 20) -> dict:
    """The worst relative error of each quantity over every frame and reference."""
    model, data = ref.model, ref.data
    rng = np.random.default_rng(0)
    worst = {}

    def record(name, ours, theirs):
        theirs = np.asarray(theirs)
        scale = max(1.0, float(np.max(np.abs(theirs))))
        error = float(np.max(np.abs(ours - theirs.reshape(ours.shape)))) / scale
        worst[name] = max(worst.get(name, 0.0), error)

    for _ in range(states):
        q, dq, ddq = rng.uniform(-2, 2, (3, arm.dof))
        qp, vp = ref.to_q(q), ref.to_v(dq)
        pin.forwardKinematics(model, data, qp, vp, ref.to_v(ddq))
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, qp)
        pin.computeJointJacobiansTimeVariation(model, data, qp, vp)
        for frame in arm.frames:
            i = frame_id(model, frame)
            record("placement", F.placement(dyn, q, frame), data.oMf[i].homogeneous)
            for name, rf in REFERENCES.items():
                index = ref.v_index
                J = pin.getFrameJacobian(model, data, i, rf)
                record("jacobian", F.jacobian(dyn, q, frame, name),
                       np.asarray(J).reshape(6, -1)[:, index])
                record("velocity", F.velocity(dyn, q, dq, frame, name),
                       pin.getFrameVelocity(model, data, i, rf).vector)
                record("acceleration (spatial)",
                       F.acceleration(dyn, q, dq, ddq, frame, name, classical=False),
                       pin.getFrameAcceleration(model, data, i, rf).vector)
                record("acceleration (classical)", F.acceleration(dyn, q, dq, ddq, frame, name),
                       pin.getFrameClassicalAcceleration(model, data, i, rf).vector)
                dJ = pin.getFrameJacobianTimeVariation(model, data, i, rf)
                record("jacobian_dot", F.jacobian_dot(dyn, q, dq, frame, name),
                       np.asarray(dJ).reshape(6, -1)[:, index])
        record("com", F.com(dyn, q), pin.centerOfMass(model, data, qp))
        record("com_jacobian", F.com_jacobian(dyn, q),
               np.asarray(pin.jacobianCenterOfMass(model, data, qp)).reshape(3, -1)[:, ref.v_index])
    return worst


def main(robot: str = "panda", frame: str = "panda_hand") -> None:
    """Print the accuracy and the timings of one robot and frame."""
    arm = armdyn.load_urdf(robot_urdf(robot), tip=TIPS.get(robot))
    n = arm.dof
    dyn = arm.dynamics()
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    rng = np.random.default_rng(1)
    q, dq, ddq = rng.uniform(-2, 2, (3, n))
    qp, vp, zero = ref.to_q(q), ref.to_v(dq), np.zeros(model.nv)
    i = frame_id(model, frame)
    wrench = rng.uniform(-10, 10, 6)

    start = time.perf_counter()  # the build of one frame's kernels, first use of each
    F.placement(dyn, q, frame)
    F.jacobian(dyn, q, frame)
    F.acceleration(dyn, q, dq, 0 * dq, frame)
    first = time.perf_counter() - start
    for name in REFERENCES:
        F.jacobian(dyn, q, frame, name)
        F.velocity(dyn, q, dq, frame, name)
        F.acceleration(dyn, q, dq, ddq, frame, name)
        F.acceleration(dyn, q, dq, ddq, frame, name, classical=False)
        F.jacobian_dot(dyn, q, dq, frame, name)
    every = time.perf_counter() - start

    def pin_placement():
        pin.framesForwardKinematics(model, data, qp)
        return data.oMf[i].homogeneous

    def pin_drift():
        pin.forwardKinematics(model, data, qp, vp, zero)
        return pin.getFrameClassicalAcceleration(model, data, i, pin.LOCAL_WORLD_ALIGNED)

    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[model.frames[i].parentJoint] = model.frames[i].placement.act(pin.Force(wrench))
    nodq = np.zeros(n)
    rows = [
        ("placement", (F.placement, [(dyn, q, frame)]), (pin_placement, [()]), 0.3),
        ("jacobian (local_world_aligned)", (F.jacobian, [(dyn, q, frame)]),
         (pin.computeFrameJacobian, [(model, data, qp, i, pin.LOCAL_WORLD_ALIGNED)]), 0.3),
        ("acceleration drift (ddq = 0)", (F.acceleration, [(dyn, q, dq, nodq, frame)]),
         (pin_drift, [()]), 0.3),
        ("tau with one wrench", (F.tau_with_wrenches, [(dyn, q, dq, ddq, {frame: wrench})]),
         (pin.rnea, [(model, data, qp, vp, ref.to_v(ddq), fext)]), 0.5),
    ]
    print(f"{robot}, frame {frame}: {len(arm.frames)} frames, {n} joints")
    print(f"build of one frame's kernels: placement + jacobian + drift {first:.2f} s; "
          f"all 16 of the frame {every:.2f} s (target <= 1 s)")
    print(f"{'per call (µs, median)':34s} {'armdyn':>8s} {'pinocchio':>10s} {'ratio':>7s} target")
    for label, ours, theirs, target in rows:
        timing = compare_per_call({"armdyn": ours, "pinocchio": theirs}, calls=5000)
        a, p = timing["armdyn"].median, timing["pinocchio"].median
        print(f"{label:34s} {a:8.2f} {p:10.2f} {ratio(a, p):7.2f} <= {target}")
    states = 1000
    Q = rng.uniform(-2, 2, (states, n))
    QP = [ref.to_q(x) for x in Q]

    def pin_batch():
        for x in QP:
            pin.framesForwardKinematics(model, data, x)

    def pin_jacobian_batch():
        for x in QP:
            pin.computeFrameJacobian(model, data, x, i, pin.LOCAL_WORLD_ALIGNED)

    for label, ours, theirs in (
            ("placement", lambda: F.placement(dyn, Q, frame), pin_batch),
            ("jacobian", lambda: F.jacobian(dyn, Q, frame), pin_jacobian_batch)):
        timing = compare_batched({"armdyn": (ours, ours), "pinocchio": (theirs, theirs)}, states,
                                 repeats=7)
        a, p = timing["armdyn"].median, timing["pinocchio"].median
        print(f"{'batched ' + label + ' per state':34s} {a:8.3f} {p:10.3f} {ratio(a, p):7.2f}"
              " <= 0.1")
    print("accuracy, worst relative error over every frame, 3 references, 20 states "
          "(target <= 1e-12):")
    for name, error in accuracy(arm, dyn, ref).items():
        print(f"  {name:26s} {error:.1e}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
