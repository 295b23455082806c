"""Which backend builds the kernels: C when a compiler is found, else LLVM, else NumPy.

Backends (:data:`~armdyn.compiled.request.BACKENDS`):

* ``"c"``: the generated C kernels (:mod:`armdyn.codegen.c_source`) compiled with the
  system C compiler into a small CPython extension that reads the input arrays' buffers
  directly and writes into a preallocated output (no per-call conversion), looping over a
  batch in C without the GIL, split over ``ARMDYN_THREADS`` threads
  (:mod:`armdyn.compiled.c_extension`).
* ``"llvm"``: SymEngine's LLVM ``Lambdify`` of the expanded kernels, the fallback when no C
  compiler is found.
* ``"numpy"``: the same straight-line program as vectorised NumPy code, the last resort
  (slower per call, no compilation).
"""

from __future__ import annotations

import warnings

from armdyn.compiled.array_kernels import have_llvm
from armdyn.compiled.c_extension import compiler_command, find_c_compiler
from armdyn.compiled.request import BACKENDS
from armdyn.errors import BackendError, FallbackWarning
from armdyn.methods import check_method


def _have_llvm() -> bool:
    return have_llvm()


def fallback() -> str:
    """The backend used when C cannot be: LLVM where SymEngine has it, else NumPy."""
    return "llvm" if _have_llvm() else "numpy"


def warn_fallback(problem: str, backend: str, stacklevel: int = 4) -> None:
    """The :class:`FallbackWarning` that ``backend`` is used because of ``problem``."""
    engine = "SymEngine's LLVM" if backend == "llvm" else "NumPy"
    warnings.warn(f"{problem}: using the {backend} backend ({engine}), which is slower per call",
                  FallbackWarning, stacklevel=stacklevel)


def _compiler_problem() -> str | None:
    """Why the C backend cannot be used, or None when it can."""
    try:
        compiler_command()
    except BackendError as exc:
        return str(exc)
    return None if find_c_compiler() else "no C compiler found (set CC, or install gcc)"


def choose_backend(backend: str | None, method: str = "fast") -> str:
    """The backend to use (None: the fastest available, warning when it is not C).

    Raises:
        BackendError: an unknown backend, or no compiler / LLVM for the one asked.
        InputError: an unknown method (as :func:`armdyn.symbolic.equations.derive`).
    """
    check_method(method)  # InputError (exit 2), as derive's
    if backend is None:
        problem = _compiler_problem()
        if problem is None:
            return "c"
        warn_fallback(problem, fallback())
        return fallback()
    if backend not in BACKENDS:
        raise BackendError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "c" and (compiler_command() is None or find_c_compiler() is None):
        raise BackendError("backend 'c' needs a C compiler: set CC or install gcc")
    if backend == "llvm" and not _have_llvm():
        raise BackendError("backend 'llvm' needs a SymEngine built with LLVM")
    return backend
