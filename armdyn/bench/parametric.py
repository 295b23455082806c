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

__all__ = ["PARAMETRIC_QUANTITIES", "build_joint_terms", "build_parametric",
           "joint_terms_figures", "parametric_figures"]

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


def build_joint_terms(arm, joint_terms, backend: str):
    """``(model, seconds)``: the model with ``joint_terms`` (armature, friction) and its build.

    Built in this process with the cache in use, as :func:`build_parametric`.
    """
    terms = arm.joint_terms(joint_terms)
    start = time.perf_counter()
    model = compile_dynamics(arm.chain, backend=backend, joint_terms=terms)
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
    p = np.array(parametric.nominal)
    return {"parameters": list(parametric.parameters), "count": len(parametric.parameters),
            "p": "nominal", **_beside_plain(workload, parametric, (p,), "parametric", calls,
                                             warmup, sizes, repeats)}


def joint_terms_figures(workload, model, calls: int, warmup: int, sizes, repeats: int) -> dict:
    """Per-call and batched τ and M of ``model`` (with joint terms) and ``workload.dynamics``.

    Returns:
        ``{"kinds", "per_call": {quantity: {plain, joint_terms, ratio}}, "batched": ...}``
        as :func:`parametric_figures` (ratio = with joint terms / plain).
    """
    return {"kinds": list(model.joint_terms.kinds),
            **_beside_plain(workload, model, (), "joint_terms", calls, warmup, sizes, repeats)}


def _beside_plain(workload, other, extra: tuple, label: str, calls: int, warmup: int, sizes,
                  repeats: int) -> dict:
    """τ and M of ``other`` (called with ``extra`` after the states) and of the plain model."""
    plain = workload.dynamics
    per_call: dict[str, dict] = {}
    batched: dict[str, list] = {}
    for quantity in PARAMETRIC_QUANTITIES:
        ours, theirs = getattr(plain, quantity), getattr(other, quantity)
        rows = [tuple(np.array(x) for x in row)
                for row in zip(*_arrays(workload, quantity, PER_CALL_STATES))]
        timed = compare_per_call({"plain": (ours, rows),
                                  label: (theirs, [row + extra for row in rows])},
                                 calls=calls, warmup=warmup)
        per_call[quantity] = {**timed, "ratio": ratio(timed[label].median,
                                                      timed["plain"].median)}
        batched[quantity] = []
        for size in sizes:
            arrays = _arrays(workload, quantity, size)
            run_plain = functools.partial(ours, *arrays)
            run_other = functools.partial(theirs, *arrays, *extra)
            count = min(repeats * max(1, BATCH_REPEAT_STATES // size), 5 * repeats)
            timed = compare_batched({"plain": (run_plain, run_plain),
                                     label: (run_other, run_other)},
                                    states=size, repeats=count)
            batched[quantity].append({"N": int(size), **timed, "ratio": ratio(
                timed[label].median, timed["plain"].median)})
    return {"per_call": per_call, "batched": batched}
