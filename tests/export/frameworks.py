"""JAX, PyTorch and CasADi for the export tests, imported by the first test that runs, not at
collection (:class:`conftest.LazyModule`); JAX in float64, as the accuracy targets are.

A test file takes ``pytestmark = MARKS`` (its skip when a framework is missing) and imports
the autouse fixture :func:`frameworks_loaded` with the modules.
"""

from __future__ import annotations

import pytest

from conftest import LazyModule, needs

MARKS = [needs("jax", "the JAX export's tests need jax (armdyn[jax])"),
         needs("casadi", "the CasADi export's tests need casadi"),
         needs("torch", "the PyTorch export's tests need torch")]
jax = LazyModule("jax", lambda jax: jax.config.update("jax_enable_x64", True))
ca = LazyModule("casadi")
torch = LazyModule("torch")


@pytest.fixture(autouse=True)
def frameworks_loaded():
    """JAX (in float64), CasADi and PyTorch imported before a test runs exported code."""
    for module in (jax, ca, torch):
        module.load()


def function_arguments(name, q, dq, ddq, tau):
    """The inputs of the model function ``name`` among the state's arrays."""
    return {"M": (q,), "C": (q, dq), "g": (q,), "tau": (q, dq, ddq), "ddq": (q, dq, tau),
            "Minv": (q,), "tau_derivatives": (q, dq, ddq), "ddq_derivatives": (q, dq, tau),
            "g_derivative": (q,), "regressor": (q, dq, ddq)}[name]


def result_blocks(value) -> tuple:
    """A function's result as a tuple of blocks (one block: a tuple of one)."""
    return tuple(value) if isinstance(value, (tuple, list)) else (value,)
