"""Per-call cost of the regressor Y, the base regressor Y_b and batched Y against Pinocchio.

Usage: python benchmarks/regressor_timing.py [robot]   (default ur5)

One process, medians of repeated runs: ``pinocchio.computeJointTorqueRegressor`` from Python,
``dyn.regressor`` and ``base.regressor`` for one state (1-D float64 arrays), and the bare Y
kernel over a batch of 10,000 states on one thread and on the machine's cores, per state.
"""

from __future__ import annotations

import statistics
import sys
import timeit

import numpy as np

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.compiled.c_extension import batch_threads
from armdyn.urdf import robot_urdf


def median_us(function, number: int, repeat: int = 15) -> float:
    """Median seconds per call over ``repeat`` runs of ``number`` calls, in µs."""
    return statistics.median(timeit.repeat(function, number=number, repeat=repeat)) / number * 1e6


def main(robot: str = "ur5") -> None:
    """Print the timings of one robot."""
    arm = armdyn.load_urdf(robot_urdf(robot))
    n, dyn = arm.dof, arm.dynamics()
    base = arm.base_parameters()
    reference = PinocchioReference(arm)
    rng = np.random.default_rng(0)
    q, dq, ddq = rng.normal(size=(3, n))
    args = (reference.model, reference.data, reference.to_q(q), reference.to_v(dq),
            reference.to_v(ddq))
    pin = reference.pin
    pinocchio = median_us(lambda: pin.computeJointTorqueRegressor(*args), 2000)
    rows = [("computeJointTorqueRegressor", pinocchio),
            ("Y, one state", median_us(lambda: dyn.regressor(q, dq, ddq), 2000)),
            (f"Y_b ({base.count} columns), one state",
             median_us(lambda: base.regressor(q, dq, ddq), 2000))]
    kernels, states = dyn.regressor_kernels(()), 10000
    Q, dQ, ddQ = rng.normal(size=(3, states, n))
    out = np.empty((states, n, 10 * n))
    for threads in sorted({1, batch_threads()}):
        kernels.set_threads(threads)
        rows.append((f"Y batched, per state, {threads} thread(s)",
                     median_us(lambda: kernels.Y(Q, dQ, ddQ, out), 3, 9) / states))
    kernels.set_threads(batch_threads())
    for name, value in rows:
        print(f"{name:<40} {value:8.3f} µs  {value / pinocchio:6.3f}×")


if __name__ == "__main__":
    main(*sys.argv[1:2])
