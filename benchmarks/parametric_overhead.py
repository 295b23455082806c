"""Per-call cost of a parametric model's τ and M against the plain model's, in one process.

Usage: python benchmarks/parametric_overhead.py [robot] [baseline .so of another build]
       [parameters, comma-separated; default every inertial parameter]

Times, per call (median of repeated runs): the plain model, the parametric model with every
inertial parameter (``*.mass``, ``*.com.*``, ``*.inertia.*``) called without p and with p,
for one state and a batch of 1000; and optionally a plain model built by another checkout
(``baseline``: the extension module file of its cache entry) through the same Dynamics class.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import armdyn
from armdyn.compiled.build import LOADER
from armdyn.compiled.c_extension import load_extension
from armdyn.compiled.dynamics import Dynamics
from armdyn.compiled.request import BuildRequest
from armdyn.urdf import robot_urdf

INERTIAL = ["*.mass", "*.com.*", "*.inertia.*"]


def per_call(function, *args, repeat: int = 7, number: int = 20000) -> float:
    """Median seconds per call of ``function(*args)``."""
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            function(*args)
        runs.append((time.perf_counter() - start) / number)
    return statistics.median(runs)


def main(robot: str = "ur5", baseline: str | None = None, parameters: str = "") -> None:
    """Print the per-call figures of the plain and the parametric model (and a baseline)."""
    arm = armdyn.load_urdf(robot_urdf(robot))
    plain = arm.dynamics("c")
    start = time.perf_counter()
    parametric = arm.dynamics("c", parameters=parameters.split(",") if parameters else INERTIAL)
    built = time.perf_counter() - start
    n, k = arm.dof, len(parametric.parameters)
    rng = np.random.default_rng(0)
    q, dq, ddq = rng.normal(size=(3, n))
    Q, DQ, DDQ = rng.normal(size=(3, 1000, n))
    p = parametric.nominal.copy()
    rows = {"plain": plain}
    if baseline and baseline != "-":
        module = Path(baseline).name.split(".")[0]
        rows["baseline"] = Dynamics(BuildRequest(arm.chain, "c"),
                                    load_extension(Path(baseline), module), LOADER, {}, True)
    print(f"{robot}: {k} parameters; parametric build {built:.2f} s "
          f"(plain timings {plain.timings})")
    for name, dyn in rows.items():
        print(f"{name:<22} tau {per_call(dyn.tau, q, dq, ddq) * 1e6:6.2f} us   "
              f"M {per_call(dyn.M, q) * 1e6:6.2f} us   "
              f"tau x1000 {per_call(dyn.tau, Q, DQ, DDQ, number=200) * 1e6:8.1f} us")
    for label, extra in (("parametric, no p", ()), ("parametric, p", (p,))):
        print(f"{label:<22} tau {per_call(parametric.tau, q, dq, ddq, *extra) * 1e6:6.2f} us   "
              f"M {per_call(parametric.M, q, *extra) * 1e6:6.2f} us   "
              f"tau x1000 {per_call(parametric.tau, Q, DQ, DDQ, *extra, number=200) * 1e6:8.1f}"
              " us")


if __name__ == "__main__":
    if "ARMDYN_CACHE_DIR" not in __import__("os").environ:
        __import__("os").environ["ARMDYN_CACHE_DIR"] = tempfile.mkdtemp()
    main(*sys.argv[1:])
