"""A build request's derivation, its artifact (an extension, or NumPy code) and its kernels.

An artifact is what a cache entry keeps: the C extension module, or the generated vectorised
Python of the NumPy backend. LLVM kernels are made in memory (not cached: they build in well
under a second). Loading an artifact gives the kernel set of the request's part, with the
calling convention of :class:`~armdyn.compiled.array_kernels.KernelSet`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from armdyn._version import __version__
from armdyn.compiled.array_kernels import LLVMKernels, NumpyKernels
from armdyn.compiled.c_extension import (
    build_derivative_extension,
    build_energy_extension,
    build_extension,
    build_regressor_extension,
    compiler_command,
    load_extension,
)
from armdyn.compiled.derivative_kernels import ArrayDerivatives
from armdyn.compiled.disk_cache import write_meta
from armdyn.compiled.regressor_kernels import ArrayEnergy, ArrayRegressor
from armdyn.compiled.request import BuildRequest
from armdyn.errors import BackendError


def derivation(request: BuildRequest):
    """The symbolic program the request's kernels are generated from."""
    # deferred: SymEngine's import costs ~65 ms
    from armdyn.symbolic.energy import derive_energy_regressors
    from armdyn.symbolic.equations import derive
    from armdyn.symbolic.regressor import derive_regressor

    if request.part == "energy":
        return derive_energy_regressors(request.chain, split=True)
    if request.part == "regressor":
        return derive_regressor(request.chain, request.columns, request.keep)
    return derive(request.chain, request.method, request.space, request.parameters,
                  joint_terms=request.joint_terms)


def module_name(request: BuildRequest) -> str:
    """The extension module's name: the same for every model.

    Each loads from a file of its own, and the object of its ``wrapper.c`` is shared
    (:data:`~armdyn.compiled.c_extension.SHARED_UNITS`).
    """
    return "armdyn_model"


def _derivative_outputs(program, backend: str) -> dict:
    # SymEngine (65 ms), imported by the derivation: builds only.
    from armdyn.symbolic.derivatives import derivative_outputs

    # C has the kernel of M, the bias and ∂τ in two phases; array code evaluates them apart.
    return derivative_outputs(program, fused=backend == "c")


# The builds of one program each (the derivatives take their kernels too).
_C_BUILDS: dict[str, Callable[[Any, Path, str, list[str]], Path]] = {
    "model": build_extension, "regressor": build_regressor_extension,
    "energy": build_energy_extension}


def build_artifact(request: BuildRequest, program, folder: Path):
    """Generate (and compile) the request's artifact in ``folder``; its kernels.

    ``folder`` gets ``meta.json`` too, what :func:`load_entry` checks.

    Raises:
        CompilationError: the C compiler or linker failed.
    """
    part = request.part
    exprs = _derivative_outputs(program, request.backend) if part == "derivatives" else None
    if request.backend == "c":
        compiler = compiler_command()
        if compiler is None:  # the backend choice found one: it was removed meanwhile
            raise BackendError("no C compiler (cc, gcc, clang) on PATH any more; install one "
                               "or choose backend='llvm'")
        if exprs is not None:
            artifact = build_derivative_extension(program, exprs, folder, module_name(request),
                                                  compiler)
        else:
            artifact = _C_BUILDS[part](program, folder, module_name(request), compiler)
    else:
        from armdyn.codegen.c_source import python_source  # SymEngine: 65 ms, builds only

        artifact = folder / "model.py"
        artifact.write_text(python_source(program, exprs))
    kernels = load_artifact(request, artifact)
    chain = request.chain
    write_meta(folder, artifact, {
        "armdyn": __version__, "backend": request.backend, "part": part, "dof": chain.dof,
        "joint_names": chain.joint_names, "parameters": list(program.parameter_names),
        "source": chain.source})
    return kernels


def entry_matches(request: BuildRequest, meta: dict) -> bool:
    """Whether a cache entry's ``meta.json`` is that of the request's kernels."""
    return (meta.get("backend") == request.backend and meta.get("dof") == request.chain.dof
            and len(meta.get("parameters", ())) == request.parameter_count
            and meta.get("part", "model") == request.part)


def load_artifact(request: BuildRequest, artifact: Path):
    """The kernels of a built artifact (an extension module, or generated NumPy code)."""
    if request.backend == "c":
        return load_extension(artifact, module_name(request))
    numpy = NumpyKernels(artifact.read_text(), request.chain.dof, request.parameter_count)
    return _as_part(numpy, request.part)


def llvm_kernels(request: BuildRequest, program):
    """The LLVM kernels of a derivation, as the part's kernel set."""
    exprs = _derivative_outputs(program, "llvm") if request.part == "derivatives" else None
    return _as_part(LLVMKernels(program, exprs), request.part)


def _as_part(kernels, part: str):
    """Array kernels as the part's kernel set (all but the model's: a wrapper of their own)."""
    wrapper = {"derivatives": ArrayDerivatives, "regressor": ArrayRegressor,
               "energy": ArrayEnergy}.get(part)
    return kernels if wrapper is None else wrapper(kernels)
