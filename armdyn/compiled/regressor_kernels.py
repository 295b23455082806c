"""The regressor Y over array kernels (LLVM or NumPy), as the C module has it."""

from __future__ import annotations

from armdyn.compiled.array_kernels import ArrayKernels


class ArrayRegressor:
    """``Y(q, dq, ddq, out)`` with the calling convention of a KernelSet.

    ``out`` is preallocated, (n·width) or (N, n·width); the status code is that of
    :class:`~armdyn.compiled.array_kernels.KernelSet`.
    """

    def __init__(self, kernels: ArrayKernels):
        self.kernels = kernels
        self.dof = kernels.dof

    def Y(self, q, dq, ddq, out):  # noqa: D102 - the convention above
        checked = self.kernels.checked((q, dq, ddq))
        if checked is None or isinstance(checked, int):
            return checked
        result = self.kernels.evaluate("Y", *checked[0])
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def set_threads(self, count: int) -> None:  # noqa: D102
        pass
