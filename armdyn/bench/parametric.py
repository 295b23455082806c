"""A parametric model (``p`` at its nominal values) timed beside the plain model of one arm.

Per call and batched, τ and M of the :class:`~armdyn.compiled.dynamics.ParametricDynamics`
called with ``p`` = its nominal values, against the plain model's on the same states; samples
of the two alternate. Ratios are ``parametric / plain`` times (above 1: the parameters cost
time). Figures only: the goals are :mod:`armdyn.bench.targets`'.
"""

from __future__ import annotations

import functools
import time

import numpy as np

from armdyn.bench.timing import compare_batched, compare_per_call, ratio
from armdyn.bench.workload import BATCH_REPEAT_STATES, PER_CALL_STATES
from armdyn.compiled.build import compile_dynamics

__all__ = ["PARAMETRIC_QUANTITIES", "build_parametric", "parametric_figures"]

# quantity -> the state arrays it takes (before p).
PARAMETRIC_QUANTITIES = {"tau": ("q", "dq", "ddq"), "M": ("q",)}


def build_parametric(arm, parameters, backend: str):
    """``(model, seconds)``: the parametric model of ``parameters`` and its build time.

    Built in this process with the cache in use (empty in a benchmark's scratch cache).
    """
    chosen = arm.parameter_map(parameters)
    start = time.perf_counter()
    model = compile_dynamics(arm.chain, backend=backend, space=arm.parameter_space,
                             parameters=chosen)
    return model, time.perf_counter() - start


def _arrays(workload, quantity: str, count: int) -> tuple:
    return tuple(getattr(workload, name)[:count] for name in PARAMETRIC_QUANTITIES[quantity])


def parametric_figures(workload, parametric, calls: int, warmup: int, sizes,
                       repeats: int) -> dict:
    """Per-call and batched τ and M of ``parametric`` (p nominal) and ``workload.dynamics``.

    Returns:
        ``{"parameters", "count", "per_call": {quantity: {plain, parametric, ratio}},
        "batched": {quantity: [{N, plain, parametric, ratio}, ...]}}``, times as
        :class:`~armdyn.bench.timing.Timing` (µs per call, or per state).
    """
    plain = workload.dynamics
    p = np.array(parametric.nominal)
    per_call, batched = {}, {}
    for quantity in PARAMETRIC_QUANTITIES:
        ours, theirs = getattr(plain, quantity), getattr(parametric, quantity)
        rows = [tuple(np.array(x) for x in row)
                for row in zip(*_arrays(workload, quantity, PER_CALL_STATES))]
        timed = compare_per_call({"plain": (ours, rows),
                                  "parametric": (theirs, [row + (p,) for row in rows])},
                                 calls=calls, warmup=warmup)
        per_call[quantity] = {**timed, "ratio": ratio(timed["parametric"].median,
                                                      timed["plain"].median)}
        batched[quantity] = []
        for size in sizes:
            arrays = _arrays(workload, quantity, size)
            run_plain = functools.partial(ours, *arrays)
            run_parametric = functools.partial(theirs, *arrays, p)
            count = min(repeats * max(1, BATCH_REPEAT_STATES // size), 5 * repeats)
            timed = compare_batched({"plain": (run_plain, run_plain),
                                     "parametric": (run_parametric, run_parametric)},
                                    states=size, repeats=count)
            batched[quantity].append({"N": int(size), **timed, "ratio": ratio(
                timed["parametric"].median, timed["plain"].median)})
    return {"parameters": list(parametric.parameters), "count": len(parametric.parameters),
            "p": "nominal", "per_call": per_call, "batched": batched}
