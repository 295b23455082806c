"""Every robot of example-robot-data, whole (no options, fixed base), validated against Pinocchio.

Usage: python benchmarks/trees_sweep.py [robot ...]   (default: every robot armdyn robots lists)

One line per robot: PASS/FAIL (with the table of a failure), REFUSED (the import's or the
validation's one-line reason) or CRASH, its joints and the time to load, build (NumPy
backend: cheap builds; the C backend evaluates the same programs) and compare M, C, g, τ and
ddq at 2 random and the hand-picked states. No assertions.
"""

from __future__ import annotations

import sys
import time
import warnings

import armdyn
from armdyn.errors import ArmdynError
from armdyn.urdf.example_robots import robot_names, robot_urdf


def sweep(names: list[str]) -> None:
    """Print one line per robot."""
    counts: dict[str, int] = {}
    for name in names:
        start = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                arm = armdyn.load_urdf(robot_urdf(name))
                report = armdyn.validate(arm, samples=2, seed=0, backend="numpy",
                                         derivatives=False)
            verdict = "PASS" if report.passed else "FAIL"
            print(f"{name:<28} {verdict:<7} {arm.dof:>4} joints "
                  f"{time.perf_counter() - start:6.1f} s", flush=True)
            if not report.passed:
                print(report.table(), flush=True)
        except ArmdynError as exc:
            verdict = "REFUSED"
            reason = str(exc).split(": ", 1)[-1]
            print(f"{name:<28} {verdict:<7} {reason[:150]}", flush=True)
        except Exception as exc:  # noqa: BLE001 - a sweep reports every robot
            verdict = "CRASH"
            print(f"{name:<28} {verdict:<7} {type(exc).__name__}: {str(exc)[:150]}", flush=True)
        counts[verdict] = counts.get(verdict, 0) + 1
    print(", ".join(f"{count} {verdict}" for verdict, count in counts.items()))


if __name__ == "__main__":
    sweep(sys.argv[1:] or robot_names())
