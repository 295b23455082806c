"""The derivative functions over array kernels (LLVM or NumPy), as the C module has them.

The straight-line kernels ``dtauM`` (∂τ/∂q, ∂τ/∂dq, M), ``Mb`` (M, τ(q, dq, 0)), ``dtau``
(∂τ/∂q, ∂τ/∂dq) and ``dg`` (∂g/∂q) are evaluated by an
:class:`~armdyn.compiled.array_kernels.ArrayKernels`; M⁻¹ and
∂ddq/∂x = −M⁻¹ ∂τ/∂x at ddq = M⁻¹ (τ − τ(q, dq, 0)) by NumPy's linear algebra.
"""

from __future__ import annotations

import numpy as np

from armdyn.compiled.array_kernels import ArrayKernels


class ArrayDerivatives:
    """The derivative functions with the calling convention of a KernelSet.

    Each writes into a preallocated output, (3 n²) or (N, 3 n²) for ``tau_derivatives`` and
    ``ddq_derivatives``, (n²) or (N, n²) for ``g_derivative`` and ``Minv``, and returns the
    status code of :class:`~armdyn.compiled.array_kernels.KernelSet`.
    """

    def __init__(self, kernels: ArrayKernels):
        self.kernels = kernels
        self.dof = kernels.dof

    # A parametric model's take p after the inputs: the last argument is always out.

    def tau_derivatives(self, q, dq, ddq, *out):  # noqa: D102 - the convention above
        return self._call(self._tau_derivatives, (q, dq, ddq, *out[:-1]), out[-1])

    def ddq_derivatives(self, q, dq, tau, *out):  # noqa: D102
        return self._call(self._ddq_derivatives, (q, dq, tau, *out[:-1]), out[-1])

    def g_derivative(self, q, *out):  # noqa: D102
        return self._call(lambda q, p: self.kernels.evaluate("dg", q, q, q, p), (q, *out[:-1]),
                          out[-1])

    def Minv(self, q, *out):  # noqa: D102
        return self._call(self._inverse_mass, (q, *out[:-1]), out[-1])

    def set_threads(self, count: int) -> None:  # noqa: D102
        pass

    def _call(self, function, inputs, out):
        checked = self.kernels.checked(inputs)
        if checked is None or isinstance(checked, int):
            return checked
        try:
            result = function(*checked[0], checked[1])
        except np.linalg.LinAlgError as exc:
            return -(1 + exc.args[0])
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def _tau_derivatives(self, q, dq, ddq, p):
        return self.kernels.evaluate("dtauM", q, dq, ddq, p)

    def _mass_and_bias(self, q, dq, p):
        """M and τ(q, dq, 0) at every state.

        Raises LinAlgError(s) at the first state s whose M is not positive definite.
        """
        n = self.dof
        values = self.kernels.evaluate("Mb", q, dq, dq, p)
        M = values[:, :n * n].reshape(-1, n, n)
        if not _positive_definite(M):
            raise np.linalg.LinAlgError(next(s for s in range(M.shape[0])
                                             if not _positive_definite(M[s])))
        return M, values[:, n * n:]

    def _inverse_mass(self, q, p):
        return np.linalg.inv(self._mass_and_bias(q, np.zeros_like(q), p)[0])

    def _ddq_derivatives(self, q, dq, tau, p):
        n = self.dof
        M, bias = self._mass_and_bias(q, dq, p)
        ddq = np.linalg.solve(M, (tau - bias)[..., None])[..., 0]
        d = self.kernels.evaluate("dtau", q, dq, ddq, p).reshape(-1, 2, n, n)
        inverse = np.linalg.inv(M)
        return np.stack([-inverse @ d[:, 0], -inverse @ d[:, 1], inverse], axis=1)


def _positive_definite(matrix: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(matrix)
    except np.linalg.LinAlgError:
        return False
    return True
