"""Floating bases: build time with an empty cache, and per-call cost against Pinocchio.

Usage: python benchmarks/floating_timing.py [robot ...]   (default solo12)

One process. For each robot of example-robot-data on a free flyer
(``root_joint="free-flyer"``, Pinocchio's ``JointModelFreeFlyer``): the time to load, derive
and compile M, C, g, τ and ddq (the first call of ``arm.dynamics()``) in an empty model
cache, then medians of alternating samples (armdyn.bench.timing) of one call from Python,
one state as 1-D float64 arrays (random unit quaternions), of armdyn's M, g, nle, τ and ddq
against Pinocchio's crba, computeGeneralizedGravity, nonLinearEffects, rnea and aba. No
assertions.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin
from trees_timing import print_pairs  # the sibling script: python benchmarks/floating_timing.py

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.urdf.example_robots import robot_urdf


def _states(arm, count: int, seed: int = 0) -> list:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        quaternion = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion),
                            rng.uniform(-1, 1, arm.dof)])
        out.append((q, rng.uniform(-1, 1, arm.nv), rng.uniform(-1, 1, arm.nv)))
    return out


def measure(name: str) -> None:
    """Print the build time and the per-call table of one robot on a free flyer."""
    os.environ["ARMDYN_CACHE_DIR"] = tempfile.mkdtemp(prefix="armdyn-floating-")
    start = time.perf_counter()
    arm = armdyn.load_urdf(robot_urdf(name), root_joint="free-flyer")
    dyn = arm.dynamics()
    dyn.M(dyn.neutral())
    build = time.perf_counter() - start
    print(f"{name}: {arm.dof} joints on a free flyer (nq {arm.nq}, nv {arm.nv}); "
          f"build (empty cache) {build:.1f} s")
    ref = PinocchioReference(arm)
    model, data = ref.model, ref.data
    states = _states(arm, 16)
    ours = list(states)
    theirs = [(ref.to_q(q), ref.to_v(v), ref.to_v(a)) for q, v, a in states]
    taus = [(q, v, dyn.tau(q, v, a)) for q, v, a in states]
    their_taus = [(ref.to_q(q), ref.to_v(v), ref.to_v(t)) for q, v, t in taus]
    pairs = {
        "M / crba": ((dyn.M, [(s[0],) for s in ours]),
                     (lambda q: pin.crba(model, data, q), [(s[0],) for s in theirs])),
        "g / gravity": ((dyn.g, [(s[0],) for s in ours]),
                        (lambda q: pin.computeGeneralizedGravity(model, data, q),
                         [(s[0],) for s in theirs])),
        "nle / nle": ((dyn.nle, [s[:2] for s in ours]),
                      (lambda q, v: pin.nonLinearEffects(model, data, q, v),
                       [s[:2] for s in theirs])),
        "tau / rnea": ((dyn.tau, ours), (lambda q, v, a: pin.rnea(model, data, q, v, a), theirs)),
        "ddq / aba": ((dyn.ddq, taus),
                      (lambda q, v, t: pin.aba(model, data, q, v, t), their_taus)),
    }
    print_pairs(pairs)


def main(names: list[str]) -> None:
    """Measure each robot named (default solo12)."""
    print(f"armdyn {armdyn.__version__}, Pinocchio {pin.__version__}")
    for name in names or ["solo12"]:
        measure(name)


if __name__ == "__main__":
    main(sys.argv[1:])
