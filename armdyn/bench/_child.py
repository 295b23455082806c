"""What a fresh process of the build and cached-load figures runs (see :mod:`armdyn.bench.builds`).

Run as a file, ``python .../armdyn/bench/_child.py '[path, base, tip, mode]'``, not with
``-m``: ``-m armdyn.bench._child`` would import armdyn before this code runs, and
``import armdyn`` is one of the figures. Prints one JSON line of seconds, peak memory
(KiB) and the model's backend; ``mode`` is ``"build"`` (empty cache) or ``"load"``.
Only the standard library is imported before the clock starts.
"""

import json
import os
import resource
import sys
import time


def peak_kib() -> int:
    """This process's own peak RSS (``VmHWM``) in KiB.

    Not ``ru_maxrss``: after exec that also holds the peak of the parent's memory the
    process was spawned from (vfork shares it).
    """
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def codegen_seconds(arm, dynamics) -> float:
    """Code generation of the C sources alone, redone warm: compile time minus the compiler."""
    # Deferred: this process must not import more than a build does before it is timed (cost).
    from armdyn.codegen.c_source import CTarget, c_program_source
    from armdyn.symbolic.equations import derive  # (the same cost reason)

    derivation = derive(arm.chain, dynamics.method)  # the method the model was built with
    again = time.perf_counter()
    c_program_source(derivation, CTarget(vector=True))
    return time.perf_counter() - again


def main(argument: str) -> dict:
    """Import armdyn, load the URDF, build or load its dynamics; the figures as a dict."""
    start = time.perf_counter()
    # Importing armdyn.arm runs the package's __init__ first: this times `import armdyn`.
    from armdyn.loading import load_urdf  # deferred: its import cost is one of the figures

    imported = time.perf_counter()
    memory_imported = peak_kib()
    path, base, tip, mode, *allow = json.loads(argument)
    if mode == "build":
        # A first load parses the URDF with yourdfpy (a cached load never imports it): the
        # import is timed apart to show its cost.
        import yourdfpy  # noqa: F401
    parser_imported = time.perf_counter()
    arm = load_urdf(path, base=base, tip=tip, allow_nonphysical=bool(allow))
    loaded = time.perf_counter()
    memory_loaded = peak_kib()
    dynamics = arm.dynamics()
    built = time.perf_counter()
    out = {"import_s": imported - start, "urdf_parser_import_s": parser_imported - imported,
           "load_urdf_s": loaded - imported, "dynamics_s": built - loaded,
           "from_cache": dynamics.from_cache, "backend": dynamics.backend, "dof": dynamics.dof,
           "timings": dynamics.timings, "maxrss_imported_kb": memory_imported,
           "maxrss_loaded_kb": memory_loaded, "maxrss_self_kb": peak_kib(),
           "maxrss_children_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}
    if mode == "build" and dynamics.backend == "c":
        out["codegen_s"] = codegen_seconds(arm, dynamics)
    return out


if __name__ == "__main__":
    # Run as a file, sys.path[0] is this folder: import armdyn from the folder that holds
    # it instead (os.path: pathlib is not imported yet and would count as armdyn's import).
    sys.path[0] = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    print(json.dumps(main(sys.argv[1])))
