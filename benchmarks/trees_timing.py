"""Kinematic trees: build time with an empty cache, and per-call cost against Pinocchio.

Usage: python benchmarks/trees_timing.py [robot ...]   (default solo12 baxter talos)

One process. For each robot of example-robot-data, loaded with no options (the whole tree,
fixed base): the time to load, derive and compile M, C, g, τ and ddq (the first call of
``arm.dynamics()``) in an empty model cache, then medians of alternating samples
(armdyn.bench.timing) of one call from Python, one state as 1-D float64 arrays, of armdyn's
M, τ, ddq against Pinocchio's crba, rnea, aba on the same tree. No assertions.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np
import pinocchio as pin

import armdyn
from armdyn.bench.timing import compare_per_call, ratio
from armdyn.checks.reference import PinocchioReference
from armdyn.urdf.example_robots import robot_urdf


def measure(name: str) -> None:
    """Print the build time and the per-call table of one robot."""
    os.environ["ARMDYN_CACHE_DIR"] = tempfile.mkdtemp(prefix="armdyn-trees-")
    start = time.perf_counter()
    arm = armdyn.load_urdf(robot_urdf(name))
    dyn = arm.dynamics()
    q = np.full(arm.dof, 0.1)
    dyn.M(q)
    build = time.perf_counter() - start
    depth = max(len(arm.chain.supports(i)) for i in range(arm.dof))
    print(f"{name}: {arm.dof} joints, depth {depth}, {len(arm.chain.tips)} ends; "
          f"build (empty cache) {build:.1f} s")
    ref = PinocchioReference(arm)
    model, data = ref.model, ref.data
    rng = np.random.default_rng(0)
    states = [tuple(rng.uniform(-1, 1, arm.dof) for _ in range(3)) for _ in range(16)]
    ours = [(q, dq, ddq) for q, dq, ddq in states]
    theirs = [(ref.to_q(q), ref.to_v(dq), ref.to_v(ddq)) for q, dq, ddq in states]
    taus = [(q, dq, dyn.tau(q, dq, ddq)) for q, dq, ddq in states]
    their_taus = [(ref.to_q(q), ref.to_v(dq), ref.to_v(t)) for q, dq, t in taus]
    pairs = {
        "M / crba": ((dyn.M, [(s[0],) for s in ours]),
                     (lambda q: pin.crba(model, data, q), [(s[0],) for s in theirs])),
        "tau / rnea": ((dyn.tau, ours), (lambda q, v, a: pin.rnea(model, data, q, v, a), theirs)),
        "ddq / aba": ((dyn.ddq, taus),
                      (lambda q, v, t: pin.aba(model, data, q, v, t), their_taus)),
    }
    print_pairs(pairs)


def print_pairs(pairs: dict) -> None:
    """Per-call medians and their ratio, one line per quantity (alternating timers).

    ``pairs``: ``{label: ((armdyn's function, arguments), (Pinocchio's, arguments))}``.
    """
    print(f"  {'quantity':<12} {'armdyn µs':>10} {'Pinocchio µs':>13} {'ratio':>6}")
    for label, (mine, other) in pairs.items():
        timing = compare_per_call({"armdyn": mine, "pinocchio": other}, calls=3000)
        a, p = timing["armdyn"].median, timing["pinocchio"].median
        print(f"  {label:<12} {a:>10.2f} {p:>13.2f} {ratio(a, p):>6.2f}")


def main(names: list[str]) -> None:
    """Measure each robot named (default solo12, baxter, talos)."""
    print(f"armdyn {armdyn.__version__}, Pinocchio {pin.__version__}")
    for name in names or ["solo12", "baxter", "talos"]:
        measure(name)


if __name__ == "__main__":
    main(sys.argv[1:])
