"""Timers: per-call and batched, samples of the candidates alternating, no GC while timing.

Samples of the candidates alternate so that drift of a noisy machine hits all of them
alike; figures are medians over samples with quartiles, minimum and maximum.
"""

from __future__ import annotations

import contextlib
import gc
import math
import time
from dataclasses import asdict, dataclass

import numpy as np

# A per-call sample loops over enough calls to last about this long, so that the
# clock's resolution and the overhead of reading it stay below 1 %.
SAMPLE_SECONDS = 100e-6
MIN_SAMPLES = 5


@dataclass(frozen=True)
class Timing:
    """Spread of one measured time, in µs (per call or per state).

    Attributes:
        median, p25, p75, min, max: over the samples.
        trimmed_mean: the mean of the samples without the slowest tenth (rare stalls of a
            busy machine, which hit any candidate, weigh nothing; a slowdown of more
            than a tenth of the samples still shows).
        samples: number of timed samples.
        per_sample: calls (or states) in each sample.
    """

    median: float
    p25: float
    p75: float
    min: float
    max: float
    samples: int
    per_sample: int
    trimmed_mean: float = math.nan

    @staticmethod
    def of(seconds_per_unit, per_sample: int) -> Timing:
        """The spread of ``seconds_per_unit`` (one value per sample, in seconds), in µs."""
        us = np.asarray(seconds_per_unit, dtype=float) * 1e6
        p25, median, p75 = np.percentile(us, (25, 50, 75))
        return Timing(float(median), float(p25), float(p75), float(us.min()), float(us.max()),
                      int(us.size), int(per_sample), float(_trimmed_mean(us)))

    def to_json(self) -> dict:
        """The fields as a dict, times under ``<name>_us``."""
        return {f"{key}_us" if key not in ("samples", "per_sample") else key: value
                for key, value in asdict(self).items()}


def _trimmed_mean(values: np.ndarray) -> float:
    """The mean without the largest tenth of ``values`` (rounded down)."""
    ordered = np.sort(values)
    return float(ordered[:ordered.size - ordered.size // 10].mean())


@contextlib.contextmanager
def no_gc():
    """Disable the garbage collector for the block (restored after if it was enabled)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def loop_seconds(function, arguments: list) -> float:
    """Seconds of calling ``function(*args)`` for each ``args`` of ``arguments``."""
    start = time.perf_counter()
    for args in arguments:
        function(*args)
    return time.perf_counter() - start


def compare_per_call(candidates: dict, calls: int = 10000, warmup: int = 500) -> dict:
    """Per-call time of each candidate, with samples of the candidates alternating.

    Args:
        candidates: ``{label: (function, argument_tuples)}``; each sample calls
            ``function(*args)`` cycling through ``argument_tuples``.
        calls: timed calls per candidate (at least ``MIN_SAMPLES`` samples are taken).
        warmup: untimed calls per candidate first (they also size the samples).

    Returns:
        ``{label: Timing}``, µs per call.
    """
    warmup = max(warmup, 1)
    estimates = {}
    with no_gc():
        for label, (function, arguments) in candidates.items():
            cycle = [arguments[i % len(arguments)] for i in range(warmup)]
            estimates[label] = loop_seconds(function, cycle) / warmup
    fastest = max(min(estimates.values()), 1e-9)
    per_sample = max(1, min(calls, math.ceil(SAMPLE_SECONDS / fastest)))
    samples = max(MIN_SAMPLES, math.ceil(calls / per_sample))
    loops = {label: [arguments[i % len(arguments)] for i in range(per_sample)]
             for label, (_, arguments) in candidates.items()}
    seconds: dict[str, list[float]] = {label: [] for label in candidates}
    with no_gc():
        for _ in range(samples):
            for label, (function, _) in candidates.items():
                seconds[label].append(loop_seconds(function, loops[label]) / per_sample)
    return {label: Timing.of(values, per_sample) for label, values in seconds.items()}


def compare_batched(candidates: dict, states: int, repeats: int = 3) -> dict:
    """Time per state of whole-batch callables, repeats of the candidates alternating.

    Args:
        candidates: ``{label: (run, warm_up)}``: ``run()`` processes ``states`` states;
            ``warm_up()`` (or None) is called once, untimed, before.
        states: number of states one ``run()`` processes.
        repeats: timed runs per candidate.

    Returns:
        ``{label: Timing}``, µs per state.
    """
    for _, warm_up in candidates.values():
        if warm_up is not None:
            warm_up()
    seconds: dict[str, list[float]] = {label: [] for label in candidates}
    with no_gc():
        for _ in range(max(repeats, 1)):
            for label, (run, _) in candidates.items():
                start = time.perf_counter()
                run()
                seconds[label].append((time.perf_counter() - start) / states)
    return {label: Timing.of(values, states) for label, values in seconds.items()}


def ratio(armdyn_time: float, pinocchio_time: float) -> float:
    """``armdyn / Pinocchio`` (below 1: armdyn is faster); inf when Pinocchio took no time."""
    return armdyn_time / pinocchio_time if pinocchio_time > 0 else math.inf
