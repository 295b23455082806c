"""The regressor Y over array kernels (LLVM or NumPy), as the C module has it."""

from __future__ import annotations

import numpy as np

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
        inputs = (q, dq, ddq)
        if any(type(a) is not np.ndarray or a.dtype != np.float64 or a.shape[-1:] != (self.dof,)
               or a.shape != q.shape for a in inputs):
            return None
        arrays = [np.atleast_2d(a) for a in inputs]
        finite = np.all(np.isfinite(np.stack(arrays)), axis=(0, 2))
        if not finite.all():
            return int(np.argmin(finite)) + 1
        result = self.kernels.evaluate("Y", *arrays)
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def set_threads(self, count: int) -> None:  # noqa: D102
        pass
