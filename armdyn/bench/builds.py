"""Build and cached-load figures, each from a fresh Python process (:mod:`armdyn.bench._child`).

* **Build**: with an empty temporary cache, the time of ``load_urdf`` (including the lazy
  import of the URDF parser), derivation and compilation (code generation plus the C
  compiler), and the peak resident memory of the process and of its largest child (the
  compiler).
* **Cached load**: in another fresh process with the cache just filled,
  ``load_urdf(...).dynamics()`` timed with ``perf_counter`` (``import armdyn`` apart).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

from armdyn.errors import BenchmarkError

CHILD = Path(__file__).resolve().with_name("_child.py")


def run_child(path: Path, base, tip, cache: Path, mode: str,
              allow_nonphysical: bool = False) -> dict:
    """Run :mod:`armdyn.bench._child` in a fresh interpreter with ``ARMDYN_CACHE_DIR=cache``.

    ``allow_nonphysical``: load the URDF so (:func:`armdyn.load_urdf`).
    """
    environment = dict(os.environ, ARMDYN_CACHE_DIR=str(cache))
    started = time.perf_counter()
    argument = [str(path), base, tip, mode] + [True] * bool(allow_nonphysical)
    done = subprocess.run([sys.executable, str(CHILD), json.dumps(argument)],
                          capture_output=True, text=True, env=environment, check=False)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise BenchmarkError(f"{path}: benchmark child process failed ({mode}):\n"
                             f"{done.stderr[-2000:]}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["process_wall_s"] = wall
    return result


def _memory(child: dict) -> dict:
    mb = 1 / 1024  # VmHWM and ru_maxrss are in KiB
    return {
        "method": "Python: VmHWM of the build process; compiler: getrusage RUSAGE_CHILDREN "
                  "ru_maxrss (max of the compiler's peak and the Python process it was "
                  "spawned from); bound: their sum",
        "python_after_import_mb": child["maxrss_imported_kb"] * mb,
        "python_after_load_urdf_mb": child["maxrss_loaded_kb"] * mb,
        "python_peak_mb": child["maxrss_self_kb"] * mb,
        "compiler_peak_mb": child["maxrss_children_kb"] * mb,
        "peak_bound_mb": (child["maxrss_self_kb"] + child["maxrss_children_kb"]) * mb,
    }


def measure_build(path: Path, base: str | None, tip: str | None, cache: Path,
                  allow_nonphysical: bool = False) -> dict:
    """URDF → compiled functions in a fresh process with the empty cache folder ``cache``.

    Returns seconds of ``import armdyn``, ``load_urdf`` (of which the import of the URDF
    parser, yourdfpy, is also given apart), derivation, compilation (code generation and
    the C compiler; ``codegen`` alone, measured again after), and the total from URDF to
    compiled functions (``load_urdf`` + ``dynamics()``).

    Memory, in MB: the peak resident set of the Python process (``VmHWM``: interpreter
    and imports included; also after ``import armdyn`` and after ``load_urdf``), and
    ``ru_maxrss`` of its largest child process (``RUSAGE_CHILDREN``), which is the
    larger of the compiler's peak and the Python process's size when it started the
    compiler (the kernel counts the memory a child is spawned from). The two overlap
    in time, so their sum bounds the peak of derivation and compilation from above.
    """
    if cache.exists() and any(cache.iterdir()):
        raise BenchmarkError(f"{cache}: the build cache must be empty")
    child = run_child(path, base, tip, cache, "build", allow_nonphysical)
    if child["from_cache"]:
        raise BenchmarkError(f"{path}: the build came from a cache that should be empty")
    timings = child["timings"]
    build = {
        "import_armdyn_s": child["import_s"],
        "load_urdf_s": child["load_urdf_s"],
        "urdf_parser_import_s": child["urdf_parser_import_s"],
        "derive_s": timings["derive"],
        "compile_s": timings["compile"],
        "codegen_s": child.get("codegen_s"),
        "other_s": child["dynamics_s"] - timings["derive"] - timings["compile"],
        "total_s": child["load_urdf_s"] + child["dynamics_s"],
        "process_wall_s": child["process_wall_s"],
        "backend": child["backend"],
        "memory": _memory(child),
    }
    if build["codegen_s"] is not None:
        build["c_compiler_s"] = max(build["compile_s"] - build["codegen_s"], 0.0)
    return build


def measure_cached_load(path: Path, base: str | None, tip: str | None, cache: Path,
                        allow_nonphysical: bool = False) -> dict:
    """``load_urdf(...).dynamics()`` in a fresh process whose cache holds the model."""
    child = run_child(path, base, tip, cache, "load", allow_nonphysical)
    if not child["from_cache"]:
        raise BenchmarkError(f"{path}: the cached load rebuilt the model (did armdyn's source "
                             "change since the build? its cache key includes the code version)")
    return {"import_armdyn_s": child["import_s"], "load_urdf_s": child["load_urdf_s"],
            "urdf_parser_import_s": child["urdf_parser_import_s"],
            "dynamics_s": child["dynamics_s"],
            "total_s": child["load_urdf_s"] + child["dynamics_s"],
            "process_wall_s": child["process_wall_s"]}


@contextlib.contextmanager
def cache_at(folder: Path):
    """Point armdyn's cache at ``folder`` for the block."""
    saved = os.environ.get("ARMDYN_CACHE_DIR")
    os.environ["ARMDYN_CACHE_DIR"] = str(folder)
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop("ARMDYN_CACHE_DIR", None)
        else:
            os.environ["ARMDYN_CACHE_DIR"] = saved


def pinocchio_model_seconds(arm) -> float:
    """Best of three: Pinocchio's model of the same chain (parse, reduce, create data)."""
    # Deferred: Pinocchio's import costs ~0.2 s, which `armdyn bench --help` need not pay.
    from armdyn.checks.validate import PinocchioReference

    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        PinocchioReference(arm)
        best = min(best, time.perf_counter() - start)
    return best


def measure_derivative_build(dynamics) -> dict:
    """The derivative functions' build on first use, and every kernel's operation count.

    Returns ``build_s`` (wall time of the first ``derivative_kernels()``, from a cache that
    holds the model but not its derivatives; 0 when they were already loaded) and
    ``operations``: arithmetic operations after common-subexpression elimination of each C
    kernel (:func:`armdyn.compiled.derivative_source.operation_counts`), counted on a
    derivation of its own.
    """
    # Deferred: SymEngine (65 ms) and the derivation, which only this figure needs.
    from armdyn.compiled.derivative_source import operation_counts
    from armdyn.symbolic.derivatives import derivative_outputs
    from armdyn.symbolic.equations import derive

    start = time.perf_counter()
    dynamics.derivative_kernels()
    build_s = time.perf_counter() - start
    derivation = derive(dynamics.chain, dynamics.method)
    operations = operation_counts(derivation, derivative_outputs(derivation, fused=True))
    return {"build_s": build_s, "timings_s": dynamics.timings.get("derivatives", 0.0),
            "operations": operations}
