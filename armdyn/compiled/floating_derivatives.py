"""The derivatives of a floating base's dynamics, in the tangent space (Pinocchio's).

A mixin of :class:`armdyn.compiled.floating.FloatingDynamics` (and so of the planar model):
it uses the model's input checks (``_states``), state map (``_configuration``), base
acceleration (``_base_acceleration``) and the virtual chain's compiled ``model``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armdyn.errors import SingularMassMatrixError

__all__ = ["FloatingDerivatives", "inverse"]


class FloatingDerivatives:
    """∂τ, ∂ddq, ∂g/∂q and M⁻¹ of a floating base, as ``computeRNEADerivatives`` and co."""

    model: Any
    nv: int
    _KV: int

    def tau_derivatives(self, q, v, ddq):
        """(∂τ/∂q, ∂τ/∂v, M), each (nv, nv) or (N, nv, nv), as ``computeRNEADerivatives``.

        ∂/∂q is in the tangent space: column k is the derivative along integrate(q, ε e_k)
        (the base's columns: a translation or rotation in the base frame).
        """
        (q, v, ddq), batch = self._states([("q", q), ("v", v), ("ddq", ddq)])
        return tuple(x.reshape(batch + x.shape[1:]) for x in self._tau_derivatives(q, v, ddq))

    def _tau_derivatives(self, q, v, ddq):
        virtual, gravity = self._configuration(q)
        k = self._KV
        shifted = ddq.copy()
        shifted[:, :k] -= self._base_acceleration(gravity, v)
        d_q, d_v, M = (np.array(x) for x in self.model.tau_derivatives(virtual, v, shifted))
        # The base's pose enters only through gravity in the base frame (a free flyer:
        # g_B = Rᵀ g, R exp(δ) giving g_B + [g_B]× δ, and τ takes −g_B as the base's
        # acceleration, ∂τ/∂ddq = M); the virtual joints' own columns do not apply.
        d_q[:, :, :k] = self._base_q_derivative(M, gravity)
        d_v[:, :, :k] -= M[:, :, :k] @ self._velocity_product_jacobian(v[:, :k])
        return d_q, d_v, M

    def ddq_derivatives(self, q, v, tau):
        """(∂ddq/∂q, ∂ddq/∂v, M⁻¹), each (nv, nv) or (N, nv, nv), as ``computeABADerivatives``.

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        (q, v, tau), batch = self._states([("q", q), ("v", v), ("tau", tau)])
        virtual, gravity = self._configuration(q)
        ddq = self.model.ddq(virtual, v, tau)
        ddq[:, :self._KV] += self._base_acceleration(gravity, v)
        d_q, d_v, M = self._tau_derivatives(q, v, ddq)
        Minv = inverse(M)
        return tuple(x.reshape(batch + x.shape[1:]) for x in (-Minv @ d_q, -Minv @ d_v, Minv))

    def g_derivative(self, q):
        """∂g/∂q in the tangent space, (nv, nv) or (N, nv, nv) (as Pinocchio's)."""
        (q,), batch = self._states([("q", q)])
        zero = np.zeros((q.shape[0], self.nv))
        d_q = self._tau_derivatives(q, zero, zero)[0]
        return d_q.reshape(batch + d_q.shape[1:])

    def Minv(self, q):
        """M(q)⁻¹, (nv, nv) or (N, nv, nv).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        (q,), batch = self._states([("q", q)])
        result = inverse(self.model.M(self._configuration(q)[0]))
        return result.reshape(batch + result.shape[1:])


def inverse(M: np.ndarray) -> np.ndarray:
    """M⁻¹ of positive definite matrices (…, n, n) by Cholesky, or SingularMassMatrixError."""
    try:
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise SingularMassMatrixError("M(q) is not positive definite: forward dynamics "
                                      "undefined (is a body massless?)") from None
    eye = np.broadcast_to(np.eye(M.shape[-1]), M.shape)
    inverse_L = np.linalg.solve(L, eye)
    return np.swapaxes(inverse_L, -1, -2) @ inverse_L
