"""Equations of motion → fast numeric functions: C extension, LLVM or NumPy kernels, cache."""

from armdyn.compiled.array_kernels import KernelSet
from armdyn.compiled.build import compile_dynamics, open_regressors
from armdyn.compiled.c_extension import C_FLAGS, batch_threads, find_c_compiler
from armdyn.compiled.dynamics import (
                                   DERIVATIVE_QUANTITIES,
                                   QUANTITIES,
                                   Dynamics,
                                   ParametricDynamics,
                                   Quantity,
)
from armdyn.compiled.floating import FloatingDynamics, PlanarDynamics
from armdyn.compiled.progress import set_progress
from armdyn.compiled.regressors import Regressors
from armdyn.compiled.request import (
    BACKENDS,
    CODEGEN_VERSION,
    BuildRequest,
    chain_fingerprint,
)
from armdyn.methods import METHODS

__all__ = [
    "BACKENDS",
    "BuildRequest",
    "CODEGEN_VERSION",
    "C_FLAGS",
    "DERIVATIVE_QUANTITIES",
    "Dynamics",
    "FloatingDynamics",
    "KernelSet",
    "METHODS",
    "ParametricDynamics",
    "PlanarDynamics",
    "QUANTITIES",
    "Quantity",
    "Regressors",
    "batch_threads",
    "chain_fingerprint",
    "compile_dynamics",
    "find_c_compiler",
    "open_regressors",
    "set_progress",
]
