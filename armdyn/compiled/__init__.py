"""Equations of motion → fast numeric functions: C extension, LLVM or NumPy kernels, cache."""

from armdyn.compiled.array_kernels import KernelSet
from armdyn.compiled.build import (
                                   BACKENDS,
                                   CODEGEN_VERSION,
                                   chain_fingerprint,
                                   compile_dynamics,
                                   set_progress,
)
from armdyn.compiled.c_extension import C_FLAGS, batch_threads, find_c_compiler
from armdyn.compiled.dynamics import (
                                   DERIVATIVE_QUANTITIES,
                                   QUANTITIES,
                                   Dynamics,
                                   ParametricDynamics,
                                   Quantity,
)
from armdyn.methods import METHODS

__all__ = [
    "BACKENDS",
    "CODEGEN_VERSION",
    "C_FLAGS",
    "DERIVATIVE_QUANTITIES",
    "Dynamics",
    "KernelSet",
    "METHODS",
    "ParametricDynamics",
    "QUANTITIES",
    "Quantity",
    "batch_threads",
    "chain_fingerprint",
    "compile_dynamics",
    "find_c_compiler",
    "set_progress",
]
