"""Identification of a 6-DoF arm from 10⁴ samples: seconds of OLS, WLS and the consistent fit.

Usage: python benchmarks/identification.py [robot] [--samples N] [--repeat R]
(default ur5, 10,000 samples, 3 repeats; needs armdyn[identify] and armdyn[robots])

The data: an excitation trajectory of the robot (``armdyn.excite``, 100 Hz), moved by the
"true" arm of examples/identify_design_arm.py (Pinocchio, every body changed, armature and
friction added, noise on q and τ). Two inputs of the same N samples:

* q and τ only: filtered, differentiated, decimated (``armdyn identify``'s defaults), then
  the regression on what is left;
* q, dq, ddq and τ: every one of the N samples in the regression (N·n rows).

Each figure is the median wall time of ``armdyn.identify`` over the repeats, after a first
call that derives and compiles the model and finds its base parameters (timed apart). The
goal: every method ≤ 10 s. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import armdyn
from armdyn._provenance import cpu_model, versions
from armdyn.identification import FIT_METHODS, excite, identify
from armdyn.identification.terms import base_of
from armdyn.urdf import robot_urdf

REPO = Path(__file__).resolve().parents[1]
GOAL = 10.0  # s


def _median_seconds(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None) -> str:
    """Measure, print and return the markdown table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robot", nargs="?", default="ur5")
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    arm = armdyn.load_urdf(robot_urdf(args.robot))
    start = time.perf_counter()
    base = base_of(arm)
    arm.dynamics().regressor_kernels(("armature", "viscous", "coulomb"))
    setup = time.perf_counter() - start
    start = time.perf_counter()
    trajectory = excite(arm, duration=args.samples / 100.0, rate=100.0, iterations=20)
    excitation = time.perf_counter() - start
    sys.path.insert(0, str(REPO / "examples"))  # the simulated arm is an example script
    import identify_design_arm as example

    truth = example.Truth(arm, seed=0)
    inputs = {"q, τ (filtered)": example.simulate(truth, trajectory.measurements()),
              "q, dq, ddq, τ": example.simulate(truth, trajectory.measurements(),
                                                keep_derivatives=True)}
    lines = [f"{args.robot}: {arm.dof} joints, {base.count} base parameters (armature, viscous, "
             f"Coulomb), {args.samples:,} samples; median of {args.repeat} runs",
             "", "| method | " + " | ".join(inputs) + " | goal |",
             "|---|" + "---|" * len(inputs) + "---|"]
    for method in FIT_METHODS:
        cells = []
        for data in inputs.values():
            identify(arm, data, method=method)  # warm-up (CVXPY's import, first solve)
            seconds = _median_seconds(lambda: identify(arm, data, method=method), args.repeat)
            cells.append(f"{seconds:.2f} s")
        worst = max(float(cell.split()[0]) for cell in cells)
        lines.append(f"| {method} | " + " | ".join(cells)
                     + f" | ≤ {GOAL:g} s{'' if worst <= GOAL else ' (missed)'} |")
    lines += ["", f"Not in the figures: derivation, compilation and base parameters "
              f"{setup:.1f} s (once per arm, then cached); the excitation's optimisation "
              f"{excitation:.1f} s. CPU: {cpu_model()}; "
              + ", ".join(f"{k} {v}" for k, v in versions(("scipy", "cvxpy", "clarabel")).items())]
    text = "\n".join(lines)
    print(text)
    return text


if __name__ == "__main__":
    main()
