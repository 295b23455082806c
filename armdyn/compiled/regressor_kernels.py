"""The regressor Y and the energy regressors over array kernels (LLVM or NumPy), as in C."""

from __future__ import annotations

from armdyn.compiled.array_kernels import ArrayKernels


class _ArrayFunctions:
    """Kernels of a program's own outputs with the calling convention of a KernelSet.

    ``out`` is preallocated, (width) or (N, width); the status code is that of
    :class:`~armdyn.compiled.array_kernels.KernelSet`.
    """

    def __init__(self, kernels: ArrayKernels):
        self.kernels = kernels
        self.dof = kernels.dof

    def _call(self, name: str, inputs: tuple, out):
        checked = self.kernels.checked(inputs)
        if checked is None or isinstance(checked, int):
            return checked
        states = checked[0]
        q = states[0]
        result = self.kernels.evaluate(name, q, *(states[1:] + [q, q])[:2])
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def set_threads(self, count: int) -> None:  # noqa: D102 - the convention above
        pass


class ArrayRegressor(_ArrayFunctions):
    """``Y(q, dq, ddq, out)``: out (n·width) or (N, n·width)."""

    def Y(self, q, dq, ddq, out):  # noqa: D102 - the convention above
        return self._call("Y", (q, dq, ddq), out)


class ArrayEnergy(_ArrayFunctions):
    """``T(q, dq, out)`` and ``V(q, out)``: out (10 n) or (N, 10 n) each."""

    def T(self, q, dq, out):  # noqa: D102 - the convention above
        return self._call("T", (q, dq), out)

    def V(self, q, out):  # noqa: D102
        return self._call("V", (q,), out)
