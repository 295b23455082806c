"""Least squares for the base parameters: OLS, WLS, their standard deviations, the rank check.

With W the base regressor Y_b stacked over the samples (N n rows, p columns) and τ stacked
the same way, the ordinary least-squares estimate is β = W⁺ τ. Its covariance allows each
joint its own noise level: σ_j² = Σ r_ij² / (N − p / n) from the residuals r of joint j, and
cov β = W⁺ diag(σ²) W⁺ᵀ (the sandwich form, which equals σ² (WᵀW)⁻¹ when every joint has
the same noise). Weighted least squares divides each joint's rows by its σ_j (from the OLS
residuals) and solves again, three times, each with the σ_j of the last residuals:
cov β = s² (WᵀΣ⁻¹W)⁻¹, s² the weighted residual's variance (about 1). The relative standard
deviation of β_k is σ_k / |β_k|; above
:data:`POORLY_IDENTIFIED` (10 %) a base parameter is reported as poorly identified.

Before solving, the columns of W, each scaled to unit norm, must have full rank: data that do
not excite a base parameter (a joint that never moves, too few samples) are refused with the
base parameters that are not excited, rather than given an arbitrary value.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armdyn.errors import InputError

__all__ = ["POORLY_IDENTIFIED", "RANK_TOLERANCE", "Estimate", "least_squares", "stacked"]

POORLY_IDENTIFIED = 0.1
# Relative singular value of the column-scaled regressor below which a direction is not
# excited (round-off of Y is about 1e-15 relative; noise does not make a column vanish).
RANK_TOLERANCE = 1e-9
# WLS solves again with the weights of the last residuals this many times (the first weights,
# from OLS, overstate a small joint's noise: OLS trades its fit for the large joints').
REWEIGHTINGS = 3


@dataclasses.dataclass(frozen=True)
class Estimate:
    """A least-squares estimate of the base parameters.

    Attributes:
        values: β, shape (p,).
        covariance: shape (p, p).
        std: standard deviations, shape (p,); relative_std: std / |β| (inf where β = 0).
        noise: the residual's standard deviation per joint, shape (n,), N·m or N.
        weights: the row weight of each joint (1 / σ_j for WLS, ones for OLS), shape (n,).
        condition_number: of the stacked base regressor W (2-norm, unscaled).
        residual: τ − Y_b β per sample and joint, shape (N, n).
    """

    values: np.ndarray
    covariance: np.ndarray
    std: np.ndarray
    relative_std: np.ndarray
    noise: np.ndarray
    weights: np.ndarray
    condition_number: float
    residual: np.ndarray

    def poorly_identified(self, names) -> list[str]:
        """Names of the base parameters whose relative standard deviation exceeds 10 %."""
        return [name for name, value in zip(names, self.relative_std)
                if not value <= POORLY_IDENTIFIED]


def stacked(Yb: np.ndarray) -> np.ndarray:
    """Y_b of shape (N, n, p) as the (N n, p) matrix W, joint rows of a sample together."""
    return Yb.reshape(-1, Yb.shape[-1])


def least_squares(Yb: np.ndarray, tau: np.ndarray, names, weighted: bool = False,
                  source: str = "the data") -> Estimate:
    """OLS (or WLS, ``weighted``) estimate of β from Y_b (N, n, p) and τ (N, n).

    Raises:
        InputError: fewer equations than base parameters, or data that do not excite them
            all (rank deficient), naming those not excited.
    """
    samples, dof, count = Yb.shape
    W, rhs = stacked(Yb), tau.reshape(-1)
    U, singular, Vt, scale = scaled_svd(W, names, samples, dof, source)
    # W = U S Vᵀ D⁻¹ with D = diag(1 / scale): W⁺ = D V S⁻¹ Uᵀ.
    right = Vt.T / singular / scale[:, None]
    beta = right @ (U.T @ rhs)
    residual = (rhs - W @ beta).reshape(samples, dof)
    freedom = max(samples - count / dof, 1.0)
    noise = np.sqrt((residual ** 2).sum(axis=0) / freedom)
    weights = np.ones(dof)
    if weighted:
        beta, covariance, weights, noise, residual = _weighted(Yb, tau, noise, freedom, scale)
    else:
        middle = (U * np.tile(noise ** 2, samples)[:, None]).T @ U
        covariance = right @ middle @ right.T
    std = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(beta != 0, std / np.abs(beta), np.inf)
    # W's singular values are those of the p × p S Vᵀ D⁻¹ (U has orthonormal columns).
    condition = np.linalg.svd(singular[:, None] * Vt * scale, compute_uv=False)
    return Estimate(beta, covariance, std, relative, noise, weights,
                    float(condition[0] / condition[-1]), residual)


def _weighted(Yb: np.ndarray, tau: np.ndarray, noise: np.ndarray, freedom: float,
              scale: np.ndarray):
    """WLS from the OLS noise, reweighted :data:`REWEIGHTINGS` times.

    Each solve uses the joints' Gram matrices G_j = W_jᵀ W_j (columns scaled to unit norm),
    so reweighting costs a p × p solve, not a pass over the rows.
    """
    samples, dof, count = Yb.shape
    by_joint = (Yb / scale).transpose(1, 0, 2)  # (n, N, p)
    gram = np.matmul(by_joint.transpose(0, 2, 1), by_joint)
    moment = np.matmul(by_joint.transpose(0, 2, 1), tau.T[:, :, None])[:, :, 0]
    for _ in range(REWEIGHTINGS):
        weights = 1.0 / np.where(noise > 0, noise, max(noise.max(), 1e-300))
        normal = np.einsum("j,jpq->pq", weights ** 2, gram)
        beta = np.linalg.solve(normal, moment.T @ weights ** 2) / scale
        residual = tau - Yb @ beta
        noise = np.sqrt((residual ** 2).sum(axis=0) / freedom)
    s2 = float(((residual * weights) ** 2).sum()) / max(samples * dof - count, 1)
    covariance = s2 * np.linalg.inv(normal) / np.outer(scale, scale)
    return beta, covariance, weights, noise, residual


def scaled_svd(W: np.ndarray, names, samples: int, dof: int, source: str):
    """``(U, S, Vᵀ, column norms)`` of W with unit columns.

    Raises:
        InputError: too few equations, or W rank-deficient (see the module's description).
    """
    rows, count = W.shape
    if rows < count:
        raise InputError(f"{source}: {samples} samples give {rows} equations ({dof} joints "
                         f"each) for {count} base parameters; give at least "
                         f"{-(-count // dof)} samples (many more, for a good estimate)")
    scale = np.linalg.norm(W, axis=0)
    dead = [name for name, value in zip(names, scale) if value == 0]
    scale = np.where(scale > 0, scale, 1.0)
    U, singular, vt = np.linalg.svd(W / scale, full_matrices=False)
    small = singular <= RANK_TOLERANCE * singular[0] if singular[0] > 0 else singular >= 0
    if dead or small.any():
        null = np.abs(vt[small]).max(axis=0) if small.any() else np.zeros(count)
        found = dead + [name for name, weight in zip(names, null)
                        if weight > 0.1 and name not in dead]
        rank = count - int(small.sum())
        raise InputError(f"{source}: the data do not excite every base parameter: rank {rank} "
                         f"of {count}; not excited: {', '.join(found[:8])}"
                         f"{' ...' if len(found) > 8 else ''}; record a richer trajectory "
                         "(armdyn excite) in which every joint moves")
    return U, singular, vt, scale
