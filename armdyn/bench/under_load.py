"""Batches on the threads against one thread, on a quiet machine and under load.

Under load, one busy-loop process per core competes for the cores (started here, stopped
at the end): a batch split over threads must then be no slower per state than the same
batch on one thread, since a worker that gets no core must cost nothing. Both are
measured in one process, repeats alternating, for τ and M at each N.
"""

from __future__ import annotations

import contextlib
import functools
import os
import subprocess
import sys
import time

from armdyn.bench.timing import compare_batched, ratio
from armdyn.compiled.c_extension import batch_threads

LOAD_QUANTITIES = ("tau", "M")
# Seconds the competitors run before the timing starts, so that the scheduler sees them.
SETTLE_S = 0.3
# Repeats of a batch of N states: at least this / N.
REPEAT_STATES = 100000


@contextlib.contextmanager
def competitors(count: int | None = None):
    """``count`` busy-loop processes (default: one per core) for the block."""
    processes = [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                                  stdin=subprocess.DEVNULL)
                 for _ in range(count or os.cpu_count() or 1)]
    try:
        time.sleep(SETTLE_S)
        yield processes
    finally:
        for process in processes:
            process.kill()
        for process in processes:
            process.wait()


def _threads_against_one(workload, sizes, repeats: int) -> dict:
    """``{quantity: [{N, threads, one_thread, ratio}]}``, µs per state.

    ``ratio``: threads / one thread of the trimmed mean times
    (:class:`armdyn.bench.timing.Timing`: the slowest tenth left out), the expected cost of
    a batch without the rare preemptions of many milliseconds that hit either (under load
    the times are bimodal, preempted or not, and a median may land on either mode);
    ``median_ratio`` of the medians. Smaller batches get more repeats (``REPEAT_STATES`` / N
    at least).
    """
    dynamics = workload.dynamics
    threads = batch_threads()

    def run(count, function, arrays):
        dynamics.set_threads(count)
        function(*arrays)

    results = {}
    for quantity in LOAD_QUANTITIES:
        function = getattr(dynamics, quantity)
        rows = []
        for size in sizes:
            arrays = workload.armdyn_arrays(quantity, size)
            many = functools.partial(run, threads, function, arrays)
            one = functools.partial(run, 1, function, arrays)
            timed = compare_batched({"threads": (many, many), "one_thread": (one, one)},
                                    states=size, repeats=max(repeats, REPEAT_STATES // size))
            rows.append({"N": int(size), "threads": timed["threads"],
                         "one_thread": timed["one_thread"],
                         "ratio": ratio(timed["threads"].trimmed_mean,
                                        timed["one_thread"].trimmed_mean),
                         "median_ratio": ratio(timed["threads"].median,
                                               timed["one_thread"].median)})
        results[quantity] = rows
    dynamics.set_threads(threads)
    return results


def threads_under_load(workload, sizes, repeats: int) -> dict:
    """Threads against one thread per state, quiet and with one competitor per core.

    Returns ``{"threads": batch threads, "competitors": processes, "quiet": {...},
    "under_load": {...}, "pool": {...}}``; the first two as :func:`_threads_against_one`,
    ``pool``: how many batches of the loaded run went over the pool and how many ran on
    the calling thread alone (the C extension's ``pool_stats``, None for other backends).
    """
    quiet = _threads_against_one(workload, sizes, repeats)
    before = workload.dynamics.pool_stats()
    count = os.cpu_count() or 1
    with competitors(count):
        loaded = _threads_against_one(workload, sizes, repeats)
    after = workload.dynamics.pool_stats()
    pool = None if before is None else {key: after[key] - before[key]
                                        for key in ("pooled", "alone", "waited")}
    return {"threads": batch_threads(), "competitors": count, "quiet": quiet,
            "under_load": loaded, "pool": pool}
