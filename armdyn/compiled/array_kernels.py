"""Kernels evaluated by array code (SymEngine's LLVM, or NumPy), and the calling convention.

Every kernel set follows that calling convention, the C extension's included.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np


class KernelSet(Protocol):
    """The compiled functions behind a :class:`~armdyn.compiled.dynamics.Dynamics`.

    Each function takes its inputs (float64, C-contiguous, shape (n,) or (N, n), all the same
    shape) and a preallocated float64 output (shape (width,) or (N, width) with width n·n for
    M and C, n otherwise), writes the result into the output and returns a status code:

    * ``0``: done;
    * ``1 + s``: an input of state ``s`` is not finite (nothing is guaranteed written);
    * ``-(1 + s)``: M is not positive definite at state ``s`` (``ddq`` only);
    * ``None``: the buffers are not of that form; the caller checks them itself and says
      what is wrong.

    ``set_threads(count)`` sets the threads a large batch is split over (a no-op for the
    array kernels, which NumPy vectorises).

    A parametric model's functions take its parameters ``p`` after the states and before
    ``out``: shape (k,) (one set for every state) or (N, k).
    """

    def M(self, q, out) -> int | None: ...  # noqa: D102 - the convention above

    def g(self, q, out) -> int | None: ...  # noqa: D102

    def C(self, q, dq, out) -> int | None: ...  # noqa: D102

    def tau(self, q, dq, ddq, out) -> int | None: ...  # noqa: D102

    def ddq(self, q, dq, tau, out) -> int | None: ...  # noqa: D102

    def set_threads(self, count: int) -> None: ...  # noqa: D102


def _no_fast_entry(*arguments):
    """A kernel set without fast entries: always the checked path."""
    return None


class FastEntries:
    """The fast single-call entries of a kernel set, one attribute per function.

    ``entries.M(q, out)`` (inputs, p for a parametric model, then out or None) is the kernel
    set's ``M_fast``: the result, allocated unless ``out`` is given (for the functions of
    three blocks, ``tau_derivatives`` and ``ddq_derivatives``, the tuple of the three blocks'
    views), or None when the
    arguments or a state need the caller's checked path (the C extension has them,
    ``wrapper.c``); a kernel set without them answers None always.
    """

    def __init__(self, kernels, names):
        for name in names:
            setattr(self, name, getattr(kernels, f"{name}_fast", _no_fast_entry))


def have_llvm() -> bool:
    """Whether SymEngine was built with LLVM (needed by the ``"llvm"`` backend)."""
    import symengine  # deferred: about 65 ms to import, needed only to build

    return bool(getattr(symengine, "have_llvm", False))


class ArrayKernels:
    """A :class:`KernelSet` evaluated by array code.

    Subclasses give ``_kernel(name, q, dq, ddq, p) -> (N, width)`` for M, g, C (and τ if
    derived), and ``count``, the number of parameters (0: not a parametric model).
    """

    count = 0
    dof: int  # joints, set by the subclass

    def _tau(self, q, dq, ddq, p):
        if "tau" in self.functions:
            return self._kernel("tau", q, dq, ddq, p)
        states, n = q.shape
        M = self._kernel("M", q, dq, ddq, p).reshape(states, n, n)
        C = self._kernel("C", q, dq, ddq, p).reshape(states, n, n)
        return (np.einsum("sij,sj->si", M, ddq) + np.einsum("sij,sj->si", C, dq)
                + self._kernel("g", q, dq, ddq, p))

    def _parameters(self, inputs):
        """(states, p as (N, k) or None, the state inputs); (…, False, …) for a bad p."""
        if not self.count:
            return inputs, None
        *inputs, p = inputs
        k, states = self.count, np.atleast_2d(inputs[0]).shape[0]
        if p.dtype != np.float64 or p.shape not in ((k,), (states, k)):
            return inputs, False
        return inputs, np.broadcast_to(np.atleast_2d(p), (states, k))

    def evaluate(self, name, q, dq, ddq, p=None):
        """The kernel ``name`` at (N, n) inputs (and (N, k) parameters), shape (N, width)."""
        return self._kernel(name, q, dq, ddq, p)

    def checked(self, inputs):
        """(the states as (N, n) arrays, p as (N, k) or None), or the status code.

        The status code is None (wrong buffers) or 1 + s (not finite at state s).
        """
        n = self.dof
        inputs, p = self._parameters(inputs)
        if p is False or any(a.dtype != np.float64 or a.shape[-1:] != (n,)
                             or a.shape != inputs[0].shape for a in inputs):
            return None
        arrays = [np.atleast_2d(a) for a in inputs]
        finite = np.all(np.isfinite(np.stack(arrays)), axis=(0, 2))
        if p is not None:
            finite &= np.all(np.isfinite(p), axis=1)
        if not finite.all():
            return int(np.argmin(finite)) + 1
        return arrays, p

    def _call(self, name, inputs, out):
        n = self.dof
        checked = self.checked(inputs)
        if checked is None or isinstance(checked, int):
            return checked
        arrays, p = checked
        q2 = arrays[0]
        dq2 = arrays[1] if len(arrays) > 1 else q2
        ddq2 = arrays[2] if len(arrays) > 2 else q2
        states = q2.shape[0]
        if name in ("M", "C"):
            result = self._kernel(name, q2, dq2, ddq2, p).reshape(states, n, n)
        elif name == "g":
            result = self._kernel("g", q2, dq2, ddq2, p)
        elif name == "tau":
            result = self._tau(q2, dq2, ddq2, p)
        else:
            M = self._kernel("M", q2, dq2, ddq2, p).reshape(states, n, n)
            bias = self._tau(q2, dq2, np.zeros_like(q2), p)
            try:
                result = np.linalg.solve(M, (ddq2 - bias)[..., None])[..., 0]
            except np.linalg.LinAlgError:
                return -1
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def M(self, q, *out):  # noqa: D102 - KernelSet (out, or p and out)
        return self._call("M", (q, *out[:-1]), out[-1])

    def g(self, q, *out):  # noqa: D102
        return self._call("g", (q, *out[:-1]), out[-1])

    def C(self, q, dq, *out):  # noqa: D102
        return self._call("C", (q, dq, *out[:-1]), out[-1])

    def tau(self, q, dq, ddq, *out):  # noqa: D102
        return self._call("tau", (q, dq, ddq, *out[:-1]), out[-1])

    def ddq(self, q, dq, tau, *out):  # noqa: D102
        return self._call("ddq", (q, dq, tau, *out[:-1]), out[-1])

    def set_threads(self, count: int) -> None:  # noqa: D102
        pass


class LLVMKernels(ArrayKernels):
    """SymEngine's LLVM ``Lambdify`` of the fully expanded kernels (no C compiler needed).

    Same calling convention as the C module; not cached on disk (it builds in well under
    a second for 6-7 joints). ``kernels``: ``{name: expressions}`` instead of the model's.
    """

    def __init__(self, derivation, kernels: dict | None = None):
        # Deferred: SymEngine (imported by both) costs about 65 ms, needed only to build.
        import symengine as se

        from armdyn.codegen.c_source import outputs

        inputs = (list(derivation.q) + list(derivation.dq) + list(derivation.ddq)
                  + list(derivation.parameters))
        # Lambdify takes symbols only: a coordinate fixed to a number (a floating base's
        # virtual joints, at 0) gets a placeholder, which no expression holds.
        inputs = [x if isinstance(x, se.Symbol) else se.Symbol(f"_unused{i}")
                  for i, x in enumerate(inputs)]
        self.functions = {}
        for name, exprs in (kernels or outputs(derivation)).items():
            exprs = [derivation.program.expand(e) for e in exprs]
            self.functions[name] = se.Lambdify(inputs, exprs, backend="llvm", cse=True)
        self.dof = derivation.chain.dof
        self.count = len(derivation.parameters)

    def _kernel(self, name, q, dq, ddq, p):
        columns = [q, dq, ddq] if p is None else [q, dq, ddq, p]
        values = self.functions[name](np.concatenate(columns, axis=1))
        return np.asarray(values, dtype=float).reshape(q.shape[0], -1)


class NumpyKernels(ArrayKernels):
    """Runs the generated vectorised Python; same calling convention as the C module."""

    def __init__(self, source: str, dof: int, count: int = 0):
        namespace: dict = {}
        exec(compile(source, "<armdyn generated>", "exec"), namespace)
        self.functions = {name: namespace[name]
                          for name in ("M", "g", "C", "tau", "dtauM", "Mb", "dtau", "dg", "Y",
                                       "T", "V")
                          if name in namespace}
        self.dof = dof
        self.count = count

    def _kernel(self, name, q, dq, ddq, p):
        arguments = (q.T, dq.T, ddq.T) if p is None else (q.T, dq.T, ddq.T, p.T)
        columns = self.functions[name](*arguments)
        states = q.shape[0]
        return np.stack([np.broadcast_to(np.asarray(c, dtype=float), (states,)) for c in columns],
                        axis=-1)
