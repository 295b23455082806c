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
    """

    def M(self, q, out) -> int | None: ...  # noqa: D102 - the convention above

    def g(self, q, out) -> int | None: ...  # noqa: D102

    def C(self, q, dq, out) -> int | None: ...  # noqa: D102

    def tau(self, q, dq, ddq, out) -> int | None: ...  # noqa: D102

    def ddq(self, q, dq, tau, out) -> int | None: ...  # noqa: D102

    def set_threads(self, count: int) -> None: ...  # noqa: D102


def have_llvm() -> bool:
    """Whether SymEngine was built with LLVM (needed by the ``"llvm"`` backend)."""
    import symengine  # deferred: about 65 ms to import, needed only to build

    return bool(getattr(symengine, "have_llvm", False))


class ArrayKernels:
    """A :class:`KernelSet` evaluated by array code.

    Subclasses give ``_kernel(name, q, dq, ddq) -> (N, width)`` for M, g, C (and τ if
    derived).
    """

    def _tau(self, q, dq, ddq):
        if "tau" in self.functions:
            return self._kernel("tau", q, dq, ddq)
        states, n = q.shape
        M = self._kernel("M", q, dq, ddq).reshape(states, n, n)
        C = self._kernel("C", q, dq, ddq).reshape(states, n, n)
        return (np.einsum("sij,sj->si", M, ddq) + np.einsum("sij,sj->si", C, dq)
                + self._kernel("g", q, dq, ddq))

    def evaluate(self, name, q, dq, ddq):
        """The kernel ``name`` at (N, n) inputs, shape (N, width)."""
        return self._kernel(name, q, dq, ddq)

    def checked(self, inputs):
        """The inputs as (N, n) arrays, or the status code: None (wrong buffers), 1 + s."""
        n = self.dof
        if any(a.dtype != np.float64 or a.shape[-1:] != (n,) or a.shape != inputs[0].shape
               for a in inputs):
            return None
        arrays = [np.atleast_2d(a) for a in inputs]
        finite = np.all(np.isfinite(np.stack(arrays)), axis=(0, 2))
        if not finite.all():
            return int(np.argmin(finite)) + 1
        return arrays

    def _call(self, name, inputs, out):
        n = self.dof
        arrays = self.checked(inputs)
        if arrays is None or isinstance(arrays, int):
            return arrays
        q2 = arrays[0]
        dq2 = arrays[1] if len(arrays) > 1 else q2
        ddq2 = arrays[2] if len(arrays) > 2 else q2
        states = q2.shape[0]
        if name in ("M", "C"):
            result = self._kernel(name, q2, dq2, ddq2).reshape(states, n, n)
        elif name == "g":
            result = self._kernel("g", q2, dq2, ddq2)
        elif name == "tau":
            result = self._tau(q2, dq2, ddq2)
        else:
            M = self._kernel("M", q2, dq2, ddq2).reshape(states, n, n)
            bias = self._tau(q2, dq2, np.zeros_like(q2))
            try:
                result = np.linalg.solve(M, (ddq2 - bias)[..., None])[..., 0]
            except np.linalg.LinAlgError:
                return -1
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def M(self, q, out):  # noqa: D102 - KernelSet
        return self._call("M", (q,), out)

    def g(self, q, out):  # noqa: D102
        return self._call("g", (q,), out)

    def C(self, q, dq, out):  # noqa: D102
        return self._call("C", (q, dq), out)

    def tau(self, q, dq, ddq, out):  # noqa: D102
        return self._call("tau", (q, dq, ddq), out)

    def ddq(self, q, dq, tau, out):  # noqa: D102
        return self._call("ddq", (q, dq, tau), out)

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

        from armdyn.compiled.c_source import outputs

        inputs = list(derivation.q) + list(derivation.dq) + list(derivation.ddq)
        self.functions = {}
        for name, exprs in (kernels or outputs(derivation)).items():
            exprs = [derivation.program.expand(e) for e in exprs]
            self.functions[name] = se.Lambdify(inputs, exprs, backend="llvm", cse=True)
        self.dof = derivation.chain.dof

    def _kernel(self, name, q, dq, ddq):
        values = self.functions[name](np.concatenate([q, dq, ddq], axis=1))
        return np.asarray(values, dtype=float).reshape(q.shape[0], -1)


class NumpyKernels(ArrayKernels):
    """Runs the generated vectorised Python; same calling convention as the C module."""

    def __init__(self, source: str, dof: int):
        namespace: dict = {}
        exec(compile(source, "<armdyn generated>", "exec"), namespace)
        self.functions = {name: namespace[name] for name in ("M", "g", "C", "tau", "dtau", "dg")
                          if name in namespace}
        self.dof = dof

    def _kernel(self, name, q, dq, ddq):
        columns = self.functions[name](q.T, dq.T, ddq.T)
        states = q.shape[0]
        return np.stack([np.broadcast_to(np.asarray(c, dtype=float), (states,)) for c in columns],
                        axis=-1)
