"""The generated C kernels as a CPython extension: compiler discovery, parallel build, loading.

The kernels (scalar and two-state vector versions, :mod:`armdyn.compiled.c_source`) and the
Python wrapper (``wrapper.c``, package data) are separate translation units compiled in
parallel, then linked into one extension module. Batches are split over
``ARMDYN_THREADS`` threads (default: the machine's cores).
"""

from __future__ import annotations

import importlib.machinery
import importlib.resources
import importlib.util
import os
import shutil
import subprocess
import sysconfig
from pathlib import Path

from armdyn.errors import CompilationError, InputError

# gcc optimisation level, chosen by measurement (benchmarks/): on Panda's C kernel -O1
# compiles in about half the time of -O2 and runs within a few per cent of it; -O0 runs
# several times slower. No -ffast-math: it would reorder sums and cost accuracy.
C_FLAGS = ("-O1", "-fPIC", "-std=gnu11", "-fno-math-errno", "-pthread")
LINK_FLAGS = ("-shared", "-pthread")


def find_c_compiler() -> str | None:
    """``$CC``, else Python's configured compiler, else ``cc``/``gcc``/``clang`` on PATH."""
    candidates = [os.environ.get("CC"), (sysconfig.get_config_var("CC") or "").split(" ")[0],
                  "cc", "gcc", "clang"]
    for candidate in candidates:
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


def batch_threads() -> int:
    """Threads for large batches: ``ARMDYN_THREADS``, default the machine's cores.

    Raises:
        InputError: ``ARMDYN_THREADS`` is not a whole number.
    """
    value = os.environ.get("ARMDYN_THREADS", "")
    try:
        return max(1, int(value)) if value.strip() else max(1, os.cpu_count() or 1)
    except ValueError:
        raise InputError(f"ARMDYN_THREADS={value!r}: give a whole number >= 1") from None


def wrapper_source(derivation, module: str, paired: list[str]) -> str:
    """``wrapper.c`` for this model: its size, module name, kernel prototypes and the kernels
    that have a two-state vector version (``paired``)."""
    from armdyn.compiled.c_source import KERNELS

    wrapper = importlib.resources.files("armdyn.compiled").joinpath("wrapper.c").read_text()
    wrapper = wrapper.replace("@N@", str(derivation.chain.dof)).replace("@MODULE@", module)
    wrapper = wrapper.replace("@X2@", ", ".join(paired) or "none")
    wrapper = wrapper.replace("@PAIRS@", "\n".join(f"PAIR({name})" for name in paired))
    for name in ("M", "g", "C", "tau"):
        wrapper = wrapper.replace(f"@{name}2@", f"{name}_k2" if name in paired else "NULL")
    signature = "(const double *q, const double *dq, const double *ddq, double *out);"
    prototypes = [f"void armdyn_{name}{signature}" for name in (*KERNELS, "tau")]
    prototypes += [f"void armdyn_{name}_x2{signature}" for name in paired]
    prototypes.append("int armdyn_ddq(const double *q, const double *dq, const double *tau, "
                      "double *out);")
    return wrapper.replace("#include <Python.h>\n", "#include <Python.h>\n#include <math.h>\n"
                           + "\n".join(prototypes) + "\n", 1)


def build_extension(derivation, folder: Path, module: str, compiler: str) -> Path:
    """Compile the kernels into the extension ``module`` in ``folder``; returns its path.

    Scalar kernels, two-state vector kernels and the wrapper are compiled in parallel, then
    linked.

    Raises:
        CompilationError: the compiler or the linker failed.
    """
    from armdyn.compiled.c_source import c_sources, outputs

    paired = list(outputs(derivation))
    scalar, vector = c_sources(derivation, vector=True)
    units = {"kernels.c": scalar, "wrapper.c": wrapper_source(derivation, module, paired),
             "kernels_x2.c": vector}
    include = sysconfig.get_paths()["include"]
    jobs = []
    for name, text in units.items():
        source = folder / name
        source.write_text(text)
        command = [compiler, *C_FLAGS, f"-I{include}", "-c", str(source), "-o",
                   str(source.with_suffix(".o"))]
        jobs.append((command, subprocess.Popen(command, stdout=subprocess.PIPE,
                                               stderr=subprocess.PIPE, text=True)))
    target = folder / f"{module}{importlib.machinery.EXTENSION_SUFFIXES[0]}"
    link = [compiler, *LINK_FLAGS, *(str((folder / n).with_suffix(".o")) for n in units),
            "-o", str(target), "-lm"]
    for command, process in jobs:
        _, errors = process.communicate()
        if process.returncode != 0:
            raise CompilationError(f"C compilation failed ({' '.join(command)}):\n"
                                   f"{errors[-2000:]}")
    done = subprocess.run(link, capture_output=True, text=True)
    if done.returncode != 0:
        raise CompilationError(f"linking failed ({' '.join(link)}):\n{done.stderr[-2000:]}")
    return target


def load_extension(path: Path, module: str):
    """Import the built extension at ``path`` and set its batch threads."""
    spec = importlib.util.spec_from_file_location(module, path)
    extension = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(extension)
    extension.set_threads(batch_threads())
    return extension
