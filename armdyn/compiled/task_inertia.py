"""The operational-space (task) inertia Λ = (J M⁻¹ Jᵀ)⁻¹ of Jacobians and mass matrices.

Shared by the fixed-base, floating and parametric frame functions (each computes its J and M).
"""

from __future__ import annotations

import numpy as np

from armdyn.errors import InputError, SingularJacobianError, SingularMassMatrixError

__all__ = ["check_linear", "operational_inertia"]


def check_linear(linear) -> int:
    """The rows of J that ``linear`` keeps (3 or 6).

    Raises:
        InputError: ``linear`` is not a bool.
    """
    if not isinstance(linear, (bool, np.bool_)):
        raise InputError(f"linear={linear!r}: give True (3 linear rows) or False (all 6 rows)")
    return 3 if linear else 6


def operational_inertia(J: np.ndarray, M: np.ndarray, frame: str, Q: np.ndarray) -> np.ndarray:
    """Λ (N, rows, rows) of J (N, rows, nv) and M (N, nv, nv) at the states Q (N, nq).

    Raises:
        SingularJacobianError: J is of less than full row rank at a state (naming the frame,
            the rank and the state); SingularMassMatrixError: M is not positive definite.
    """
    rows = J.shape[1]
    # The rank from the singular values, with NumPy's tolerance (σ_max · max(shape) · eps).
    ranks = np.linalg.matrix_rank(J)
    for state in np.flatnonzero(ranks < rows)[:1]:
        raise SingularJacobianError(frame, int(ranks[state]), rows, int(state), Q[state])
    try:  # M = L Lᵀ: J M⁻¹ Jᵀ = (L⁻¹ Jᵀ)ᵀ (L⁻¹ Jᵀ), symmetric by construction
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise SingularMassMatrixError("M(q) is not positive definite at a state: task_inertia "
                                      "undefined (is a body massless?)") from None
    X = np.linalg.solve(L, np.swapaxes(J, 1, 2))
    result = np.linalg.inv(np.swapaxes(X, 1, 2) @ X)
    return 0.5 * (result + np.swapaxes(result, 1, 2))
