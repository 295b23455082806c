"""Frames: accuracy against Pinocchio and per-call cost, beside issue 27's targets.

Usage: python benchmarks/frames_timing.py [ROBOT FRAME ...]   (default panda panda_hand ur5
tool0); writes benchmarks/results/frames.json and frames.md (--out DIR elsewhere), the targets
of issue 27 beside the figures.

One process. Accuracy: the largest error relative to the quantity's size (its largest entry,
or 1) over every frame of the arm, the three references and 20 random states. Speed: medians
of alternating samples (armdyn.bench.timing), from Python, one state as 1-D float64 arrays,
against the Pinocchio calls the issue names, through the model's methods (dyn.placement, ...);
batches of 1000 states per state; the build of one frame's kernels (the first call of each
function) in a fresh model with an empty frame cache. No assertions.
"""

from __future__ import annotations

import argparse
import datetime
import functools
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import armdyn
from armdyn.bench.suite import machine_info
from armdyn.bench.timing import compare_batched, compare_per_call, ratio
from armdyn.checks.reference import frame_id, frames_at, root_frame_reference
from armdyn.compiled import frame_c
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
        qp = frames_at(ref, q, dq, ddq)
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


ROBOTS = (("panda", "panda_hand"), ("ur5", "tool0"))
RESULTS = Path(__file__).resolve().parent / "results"


def build_seconds(arm, frame: str) -> dict:
    """Seconds (wall) to build a frame's kernels in a fresh model with an empty frame cache.

    Placement + Jacobian + drift, their first calls; then every other of the 16 quantities.
    """
    # a new Arm: a new model object (its M, C, g from memory), without frame kernels
    dyn = armdyn.load_urdf_string(arm.urdf_bytes, arm.chain.base, arm.chain.tip).dynamics()
    q, dq = np.full(arm.dof, 0.3), np.ones(arm.dof)
    with tempfile.TemporaryDirectory() as folder:
        saved = frame_c.frames_folder
        frame_c.frames_folder = lambda: Path(folder)  # nothing cached
        try:
            start = time.perf_counter()
            dyn.placement(q, frame)
            dyn.jacobian(q, frame)
            dyn.acceleration(q, dq, 0 * dq, frame)
            first = time.perf_counter() - start
            for name in REFERENCES:
                dyn.jacobian(q, frame, name)
                dyn.velocity(q, dq, frame, name)
                dyn.acceleration(q, dq, dq, frame, name)
                dyn.acceleration(q, dq, dq, frame, name, classical=False)
                dyn.jacobian_dot(q, dq, frame, name)
            every = time.perf_counter() - start
        finally:
            frame_c.frames_folder = saved
    return {"placement_jacobian_drift_s": first, "all_16_s": every}


def measure(robot: str, frame: str) -> dict:
    """The figures of one robot and frame: per call, batched, build, accuracy."""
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
    build = build_seconds(arm, frame)

    def pin_placement():
        pin.framesForwardKinematics(model, data, qp)
        return data.oMf[i].homogeneous

    def pin_drift():
        pin.forwardKinematics(model, data, qp, vp, zero)
        return pin.getFrameClassicalAcceleration(model, data, i, pin.LOCAL_WORLD_ALIGNED)

    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[model.frames[i].parentJoint] = model.frames[i].placement.act(pin.Force(wrench))
    nodq = np.zeros(n)
    wrenches = {frame: wrench}
    rows = [
        ("placement", "dyn.placement(q, frame)", "framesForwardKinematics + oMf",
         (dyn.placement, [(q, frame)]), (pin_placement, [()]), 0.3),
        ("jacobian", "dyn.jacobian(q, frame)", "computeFrameJacobian (LOCAL_WORLD_ALIGNED)",
         (dyn.jacobian, [(q, frame)]),
         (pin.computeFrameJacobian, [(model, data, qp, i, pin.LOCAL_WORLD_ALIGNED)]), 0.3),
        ("drift", "dyn.acceleration(q, dq, 0, frame)",
         "forwardKinematics(q, v, 0) + getFrameClassicalAcceleration",
         (dyn.acceleration, [(q, dq, nodq, frame)]), (pin_drift, [()]), 0.3),
        ("tau_one_wrench", "dyn.tau(q, dq, ddq, wrenches={frame: w})", "rnea with fext",
         (functools.partial(dyn.tau, wrenches=wrenches), [(q, dq, ddq)]),
         (pin.rnea, [(model, data, qp, vp, ref.to_v(ddq), fext)]), 0.5),
    ]
    per_call = []
    for key, ours_text, theirs_text, ours, theirs, target in rows:
        ours[0](*ours[1][0])  # built before timing
        timing = compare_per_call({"armdyn": ours, "pinocchio": theirs}, calls=5000)
        a, p = timing["armdyn"].median, timing["pinocchio"].median
        per_call.append({"quantity": key, "armdyn_call": ours_text, "pinocchio_call": theirs_text,
                         "armdyn_us": a, "pinocchio_us": p, "ratio": ratio(a, p),
                         "target": target})
    states = 1000
    Q = rng.uniform(-2, 2, (states, n))
    QP = [ref.to_q(x) for x in Q]

    def pin_batch():
        for x in QP:
            pin.framesForwardKinematics(model, data, x)

    def pin_jacobian_batch():
        for x in QP:
            pin.computeFrameJacobian(model, data, x, i, pin.LOCAL_WORLD_ALIGNED)

    batched = []
    for key, ours, theirs in (("placement", lambda: dyn.placement(Q, frame), pin_batch),
                              ("jacobian", lambda: dyn.jacobian(Q, frame), pin_jacobian_batch)):
        timing = compare_batched({"armdyn": (ours, ours), "pinocchio": (theirs, theirs)}, states,
                                 repeats=7)
        a, p = timing["armdyn"].median, timing["pinocchio"].median
        batched.append({"quantity": key, "states": states, "armdyn_us_per_state": a,
                        "pinocchio_us_per_state": p, "ratio": ratio(a, p), "target": 0.1})
    return {"robot": robot, "frame": frame, "dof": n, "frames": len(arm.frames),
            "backend": dyn.backend, "build": {**build, "target_s": 1.0},
            "per_call": per_call, "batched": batched,
            "accuracy": {"states": 20, "target": 1e-12, "worst": accuracy(arm, dyn, ref)}}


def markdown(document: dict) -> str:
    """The tables of ``frames.json``, targets beside the figures."""
    lines = ["Per call from Python, one state as 1-D float64 arrays, medians (µs); batched: "
             "1000 states in one call, per state; build: a frame's kernels from nothing "
             "(no cache), wall seconds.", ""]
    for result in document["results"]:
        lines += [f"**{result['robot']}**, frame `{result['frame']}` ({result['dof']} joints, "
                  f"backend {result['backend']})", "",
                  "| quantity | armdyn | Pinocchio | µs armdyn | µs Pinocchio | ratio | target |",
                  "|---|---|---|---|---|---|---|"]
        for row in result["per_call"]:
            mark = "" if row["ratio"] <= row["target"] else " (missed)"
            lines.append(f"| {row['quantity']} | `{row['armdyn_call']}` | "
                         f"`{row['pinocchio_call']}` | {row['armdyn_us']:.2f} | "
                         f"{row['pinocchio_us']:.2f} | {row['ratio']:.2f}{mark} | "
                         f"≤ {row['target']} |")
        for row in result["batched"]:
            mark = "" if row["ratio"] <= row["target"] else " (missed)"
            lines.append(f"| {row['quantity']}, batched per state | | | "
                         f"{row['armdyn_us_per_state']:.3f} | {row['pinocchio_us_per_state']:.3f}"
                         f" | {row['ratio']:.2f}{mark} | ≤ {row['target']} |")
        build = result["build"]
        lines += ["", f"Build of the frame's kernels: placement + Jacobian + drift "
                  f"{build['placement_jacobian_drift_s']:.2f} s (target ≤ {build['target_s']} s),"
                  f" all 16 quantities {build['all_16_s']:.2f} s. Worst error against Pinocchio "
                  "over every frame, the three references and 20 states, relative to the "
                  f"quantity's size (target ≤ {result['accuracy']['target']:g}): "
                  + ", ".join(f"{name} {error:.1e}" for name, error in
                              result["accuracy"]["worst"].items()) + ".", ""]
    machine, versions = document["machine"], document["versions"]
    lines.append(f"Measured by `python benchmarks/frames_timing.py` on {document['created'][:10]}"
                 f" ({machine['cpu']}, {machine['cores']} cores, load average "
                 f"{document['load_average']:.1f} at the start; armdyn {versions['armdyn']}, "
                 f"Pinocchio {versions['pinocchio']}, Python {machine['python']}). Source: "
                 "`benchmarks/results/frames.json`.")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Measure the robots and frames given (default :data:`ROBOTS`), write the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pairs", nargs="*", metavar="ROBOT FRAME",
                        help="robots and frames (default: panda panda_hand ur5 tool0)")
    parser.add_argument("--out", default=str(RESULTS), help="folder of frames.json, frames.md")
    args = parser.parse_args(argv)
    pairs = (list(zip(args.pairs[::2], args.pairs[1::2])) if args.pairs else list(ROBOTS))
    load = os.getloadavg()[0]
    results = [measure(robot, frame) for robot, frame in pairs]
    document = {"created": datetime.datetime.now(datetime.timezone.utc).isoformat(
                    timespec="seconds"),
                "machine": machine_info(), "load_average": load,
                "versions": {"armdyn": armdyn.__version__, "pinocchio": pin.__version__,
                             "numpy": np.__version__},
                "results": results}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "frames.json").write_text(json.dumps(document, indent=1) + "\n")
    (out / "frames.md").write_text(markdown(document))
    print(markdown(document))
    return 0


if __name__ == "__main__":
    sys.exit(main())
