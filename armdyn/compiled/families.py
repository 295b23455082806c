"""Families of kernels: each owns one kernel set, its fast entries and its checked path.

A model is composed of them (:mod:`armdyn.compiled.dynamics`): its functions M, C, g, τ and
ddq (:class:`ModelFunctions`), their derivatives (:class:`Derivatives`), and the energy
regressors (:class:`EnergyRegressors`); the regressor Y is
:class:`~armdyn.compiled.regressors.Regressors`. A family other than the model's functions
loads its kernels when first asked for, through the loader the model was given (the build's
:func:`~armdyn.compiled.build.load_part`), so M, C, g and τ users pay nothing for them.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Protocol, cast

from armdyn.compiled.array_kernels import FastEntries
from armdyn.compiled.inputs import Inputs
from armdyn.compiled.quantities import DERIVATIVE_QUANTITIES, QUANTITIES, Quantity
from armdyn.compiled.request import BuildRequest


class Loader(Protocol):
    """How a model loads the kernels of its families (:data:`armdyn.compiled.build.LOADER`)."""

    def __call__(self, request: BuildRequest) -> tuple:
        """(kernels, seconds to build them) of a request: memo, cache or build."""

    def model(self, request: BuildRequest):
        """The compiled model of a request (part ``"model"``): how a model unpickles."""


class KernelFamily:
    """One kernel set (loaded on first use unless given), its fast entries, its checked path.

    Args:
        inputs: the model's argument checks.
        request: what the kernels are (for the loader).
        loader: loads them.
        kernels: the kernel set, when already loaded.
        loaded: called with the seconds the load took, once it is done.
    """

    quantities: tuple[Quantity, ...] = ()

    def __init__(self, inputs: Inputs, request: BuildRequest, loader: Loader, kernels=None,
                 loaded: Callable[[float], None] | None = None):
        self._inputs = inputs
        self._request = request
        self._loader = loader
        self._loaded = loaded
        self._kernels = kernels
        self._by_name = {quantity.name: quantity for quantity in self.quantities}
        self.fast = None if kernels is None else FastEntries(kernels, self._by_name)

    @property
    def kernels(self):
        """The kernel set (built, or loaded from the cache, on first use)."""
        if self._kernels is None:
            kernels, seconds = self._loader(self._request)
            self.fast = FastEntries(kernels, self._by_name)
            self._kernels = kernels
            if self._loaded is not None:
                self._loaded(seconds)
        return self._kernels

    def entries(self) -> FastEntries:
        """The fast entries (:class:`~armdyn.compiled.array_kernels.FastEntries`), loaded."""
        if self.fast is None:
            _ = self.kernels  # loads them, and with them the fast entries
        return cast(FastEntries, self.fast)

    def shape(self, quantity: Quantity) -> tuple[int, ...]:
        """The result's shape for one state."""
        return quantity.shape(self._inputs.dof)

    def checked(self, name: str, values: tuple, out=None, p=None):
        """The checked path of function ``name`` (the blocks, for a function of three)."""
        quantity = self._by_name[name]
        result = self._inputs.run(self.kernels, name, self.shape(quantity), quantity.inputs,
                                  values, out, p)
        return blocks(result) if quantity.blocks == 3 else result

    def bind(self, host) -> None:
        """``host``'s methods of these quantities as the extension's C callables, if it has them.

        Each answers from the fast entry when it takes the arguments, which saves the Python
        call around it (≈ 70 ns, a quarter of a 6-joint M); arguments it refuses go to the
        checked path, other call forms to the class's method (bound to ``host``), so results
        and errors are the method's.
        """
        bind = getattr(self.kernels, "bind", None)
        if bind is None:
            return
        for quantity in self.quantities:
            method = getattr(type(host), quantity.name).__get__(host)
            callable_ = bind(quantity.name, method, functools.partial(self.checked,
                                                                      quantity.name))
            if callable_ is not None:
                setattr(host, quantity.name, callable_)

    def unchecked(self, name: str):
        """The bare kernel ``name``: ``kernel(*inputs, out) -> status``."""
        return getattr(self.kernels, name)


class ModelFunctions(KernelFamily):
    """M, C, g, τ and ddq (:data:`~armdyn.compiled.quantities.QUANTITIES`)."""

    quantities = QUANTITIES


class Derivatives(KernelFamily):
    """∂τ, ∂ddq, ∂g/∂q and M⁻¹ (:data:`~armdyn.compiled.quantities.DERIVATIVE_QUANTITIES`)."""

    quantities = DERIVATIVE_QUANTITIES


class EnergyRegressors(KernelFamily):
    """y_T(q, dq) and y_V(q), 10 n numbers each per state, kernels ``T`` and ``V`` of their own."""

    quantities = (
        Quantity("T", ("q", "dq"), False, "y_T(q, dq) with y_T π = T = ½ dqᵀ M dq"),
        Quantity("V", ("q",), False, "y_V(q) with y_V π = V"),
    )

    def shape(self, quantity: Quantity) -> tuple[int, ...]:  # noqa: D102 - (10 n,)
        return (10 * self._inputs.dof,)


def blocks(result):
    """The three blocks of a (3, n, n) or (N, 3, n, n) result, as views (a tuple: already)."""
    if isinstance(result, tuple):  # from the extension's fast entry
        return result
    return result[..., 0, :, :], result[..., 1, :, :], result[..., 2, :, :]


__all__ = ["Derivatives", "EnergyRegressors", "KernelFamily", "ModelFunctions", "blocks"]
