"""A compiled model's kernels on NumPy arrays of any batch shape, refusing nothing.

What ``dyn.to_jax(values="compiled")`` and ``dyn.to_torch(values="compiled")`` call on the
host (:mod:`armdyn.compiled.host_values`): the model's bare kernels
(:meth:`~armdyn.compiled.model.CompiledModel.unchecked`), one call per batch, whatever the
leading batch shape, with the results the frameworks' own programs give where the kernels
refuse a state: NaN for a state with a non-finite input, and M⁻¹ by LU (NumPy's) where the
model finds M not positive definite (NaN where it is singular).
"""

from __future__ import annotations

import math

import numpy as np

from armdyn.compiled.quantities import DERIVATIVE_QUANTITIES, QUANTITIES
from armdyn.errors import BackendError

# name -> its Quantity (state inputs, result shape)
_FUNCTIONS = {quantity.name: quantity for quantity in (*QUANTITIES, *DERIVATIVE_QUANTITIES)}
# The functions whose kernels refuse a state whose M is not positive definite.
_SOLVING = ("ddq", "Minv", "ddq_derivatives")


class HostKernels:
    """The kernels of one compiled model, on arrays of any batch shape.

    Args:
        model: a :class:`~armdyn.compiled.dynamics.Dynamics` or
            :class:`~armdyn.compiled.dynamics.ParametricDynamics` (any backend).

    Attributes:
        dof: n; count: the parameters k (0 without).
        names: the functions it evaluates: M, C, g, tau, ddq, Minv, tau_derivatives,
            ddq_derivatives, g_derivative, and regressor for a model without parameters.
    """

    def __init__(self, model):
        self._model = model
        self.dof = model.dof
        self.count = len(model.parameters) if model.takes_parameters else 0
        self.names = tuple(_FUNCTIONS) + (() if self.count else ("regressor",))
        self._kernels: dict = {}

    def inputs(self, name: str) -> tuple[str, ...]:
        """The state arguments of function ``name`` (without ``p``)."""
        return ("q", "dq", "ddq") if name == "regressor" else _FUNCTIONS[name].inputs

    def shape(self, name: str) -> tuple[int, ...]:
        """The result's shape for one state ((3, n, n) for a function of three blocks)."""
        if name == "regressor":
            return (self.dof, self._model.regressor_width())
        return _FUNCTIONS[name].shape(self.dof)

    def blocks(self, name: str) -> bool:
        """Whether the function returns three (n, n) blocks (its result's axis -3)."""
        return name != "regressor" and _FUNCTIONS[name].blocks == 3

    def kernel(self, name: str):
        """The bare kernel ``name``, loaded (built, or read from the cache) on first use.

        Raises:
            CompilationError: the C compiler failed on the derivative or regressor kernels.
        """
        kernel = self._kernels.get(name)
        if kernel is None:
            kernel = (self._model.regressor_kernels().Y if name == "regressor"
                      else self._model.unchecked(name))
            self._kernels[name] = kernel
        return kernel

    def evaluate(self, name: str, dtype, *arrays, out: np.ndarray | None = None) -> np.ndarray:
        """Function ``name`` at the states (and ``p`` last), shape batch + :meth:`shape`.

        Args:
            dtype: the result's dtype (computed in float64, then cast).
            arrays: the states, each of shape batch + (n,), and for a parametric model ``p``
                of shape batch + (k,); any of the batch axes may be 1 (broadcast like
                NumPy), ``p``'s batch all ones for one set for every state.
            out: a writable array of the result's shape and ``dtype`` to write it into (a
                C-contiguous float64 one: the kernel writes there, nothing copied).
        """
        batch, flat, extra = self._flat(arrays)
        shape = self.shape(name)
        count = math.prod(batch)
        if (out is not None and out.dtype == np.float64 and out.flags.c_contiguous
                and out.shape == batch + shape):
            result, direct = out.reshape((count, *shape)), True
        else:
            result, direct = np.empty((count, *shape)), False
        if count:
            kernel = self.kernel(name)
            code = kernel(*flat, *extra, result)
            if code is None:  # pragma: no cover - the buffers were made right above
                raise BackendError(f"internal error: kernel {name} refused its buffers")
            if code:
                self._refused(name, flat, extra, result)
        return _result(result.reshape(batch + shape), dtype, out, direct)

    def evaluate_frame(self, kind: str, frame: str | None, reference, shape: tuple, dtype, *arrays,
                       out: np.ndarray | None = None) -> np.ndarray:
        """Frame quantity ``kind`` of ``frame``: the model's method on the states' rows.

        Args:
            kind: ``"placement"``, ``"jacobian"``, ``"velocity"``, ``"acceleration"``
                (spatial), ``"classical"``, ``"jacobian_dot"``, ``"com"``, ``"com_jacobian"``.
            frame, reference: as the model's methods take them (None where they take none).
            shape: the result's shape for one state.
            dtype, arrays, out: as for :meth:`evaluate`. A state with a non-finite input gives
                NaN (the method would refuse the batch).
        """
        batch, flat, extra = self._flat(arrays)
        count = math.prod(batch)
        result = np.full((count, *shape), np.nan)
        if count:
            finite = _finite_states(flat, extra)
            per_state = bool(extra) and extra[0].ndim == 2
            rows = slice(None) if finite.all() else np.flatnonzero(finite)
            method = "acceleration" if kind == "classical" else kind
            named = ({"classical": kind == "classical"}
                     if kind in ("acceleration", "classical") else {})
            if extra:
                named["p"] = extra[0][rows] if per_state else extra[0]
            static = [x for x in (frame, reference) if x is not None]
            if np.any(finite):
                result[rows] = getattr(self._model, method)(*(a[rows] for a in flat), *static,
                                                            **named)
        return _result(result.reshape(batch + shape), dtype, out, False)

    def _flat(self, arrays) -> tuple[tuple, list, tuple]:
        """(batch, the states as (N, n) rows, (p as (k,) or (N, k),) or ()) of ``arrays``."""
        n = self.dof
        states = [np.asarray(a) for a in (arrays[:-1] if self.count else arrays)]
        p = np.asarray(arrays[-1]) if self.count else None
        shapes = [a.shape[:-1] for a in states] + ([] if p is None else [p.shape[:-1]])
        batch = (shapes[0] if all(shape == shapes[0] for shape in shapes)
                 else np.broadcast_shapes(*shapes))
        flat = [_rows(a, batch, n) for a in states]
        extra = () if p is None else (
            np.ascontiguousarray(p.reshape(self.count), dtype=np.float64)
            if p.size == self.count else _rows(p, batch, self.count),)
        return batch, flat, extra

    def _refused(self, name: str, flat: list, extra: tuple, out: np.ndarray) -> None:
        """The states the kernel refused, as the frameworks' programs give them.

        NaN for a state with a non-finite input (or parameter); where M is not positive
        definite (``ddq``, ``Minv``, ``ddq_derivatives``), M⁻¹ by NumPy's LU.
        """
        finite = _finite_states(flat, extra)
        per_state = bool(extra) and extra[0].ndim == 2
        out[~finite] = np.nan
        rows = np.flatnonzero(finite)
        if not rows.size:
            return
        states = [a[rows] for a in flat]
        p = extra[0][rows] if per_state else extra[0] if extra else None
        part = np.empty((rows.size, *out.shape[1:]))
        kernel, start = self.kernel(name), 0
        while start < rows.size:  # a refused state s: the states before it are done
            code = kernel(*(a[start:] for a in states),
                          *(() if p is None else (p[start:] if per_state else p,)),
                          part[start:])
            if not code:
                break
            state = start + abs(code) - 1
            part[state] = (self._indefinite(name, [a[state] for a in states],
                                            None if p is None else p[state] if per_state else p)
                           if code < 0 and name in _SOLVING else np.nan)
            start = state + 1
        out[rows] = part

    def _one(self, name: str, states: list, p) -> np.ndarray:
        """Function ``name`` at one state (kernels that refuse no finite state)."""
        out = np.empty((1, *self.shape(name)))
        extra = () if p is None else (p,)
        code = self.kernel(name)(*(np.ascontiguousarray(s[None]) for s in states), *extra, out)
        if code:  # pragma: no cover - M, tau and tau_derivatives refuse only non-finite input
            out[...] = np.nan
        return out[0]

    def _indefinite(self, name: str, state: list, p) -> np.ndarray:
        """ddq, M⁻¹ or the ddq derivatives at a state whose M is not positive definite.

        As the programs compute them (an LU factorisation, no definiteness asked); NaN where M
        is singular.
        """
        mass = self._one("M", state[:1], p)
        try:
            inverse = np.linalg.inv(mass)
            if name == "Minv":
                return inverse
            q, dq, tau = state
            bias = self._one("tau", [q, dq, np.zeros_like(q)], p)
            ddq = np.linalg.solve(mass, tau - bias)
        except np.linalg.LinAlgError:
            return np.full(self.shape(name), np.nan)
        if name == "ddq":
            return ddq
        d = self._one("tau_derivatives", [q, dq, ddq], p)
        return np.stack([-inverse @ d[0], -inverse @ d[1], inverse])


def _result(result: np.ndarray, dtype, out: np.ndarray | None, written: bool) -> np.ndarray:
    """``result`` in ``dtype``, or written into ``out`` (unless it is there already)."""
    if out is not None:
        if not written:
            out[...] = result
        return out
    return result if np.dtype(dtype) == np.float64 else result.astype(dtype)


def _rows(array: np.ndarray, batch: tuple, width: int) -> np.ndarray:
    """``array`` broadcast to batch + (width,), as C-contiguous float64 rows (N, width)."""
    if array.shape[:-1] != batch:
        array = np.broadcast_to(array, batch + (width,))
    return np.ascontiguousarray(array, dtype=np.float64).reshape(-1, width)


__all__ = ["HostKernels"]


def _finite_states(flat: list, extra: tuple) -> np.ndarray:
    """Per state (row of ``flat``), whether its inputs and its parameters are all finite."""
    finite = np.all(np.isfinite(np.stack(flat)), axis=(0, 2))
    if extra and extra[0].ndim == 2:  # a set of parameters per state
        finite &= np.all(np.isfinite(extra[0]), axis=1)
    elif extra and not np.all(np.isfinite(extra[0])):
        finite[:] = False
    return finite
