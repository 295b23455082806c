"""Physically consistent identification: the fit as a semidefinite program.

Each moving body's ten parameters π = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz,
I_zz] (about its joint frame's origin, Pinocchio's order) are those of a real mass
distribution exactly when its **pseudo-inertia** (Wensing, Kim & Slotine, "Linear matrix
inequalities for physically consistent inertial parameter identification", 2017)

    J(π) = [[Σ, h], [hᵀ, m]],    Σ = ½ tr(I) 1 − I  (the second moment ∫ x xᵀ dm),  h = m c,

is positive semidefinite. J is linear in π, so the fit

    minimise  ‖W (Y π − τ)‖² + γ ‖Nᵀ z‖²,    π = π0 + ‖Wτ‖ S z
    subject to  J_b(π) ⪰ ε (per body, scaled),  armature, viscous, Coulomb ≥ 0

is convex. W = diag(√w) are the rows' weights (w = 1/σ², the inverse noise variance of each
row, for weighted least squares; none: 1). The second term pulls towards the prior π0 (the
URDF's values) **only in the directions the data do not see**: N spans the null space of the
column-scaled regressor Y S (S = diag(1/‖W Y_j‖), singular values below 1e-9 of the largest),
so the well-identified combinations (the base parameters) are fitted to the data alone,
unbiased, while the unidentifiable rest stays at the URDF's values unless the constraints
must move it. A ridge ‖π − π0‖² or an entropic divergence would instead pull every direction
a little (by γ/σ², σ a direction's singular value), the well-identified ones included.

The problem does not grow with the samples: W Y and W τ are reduced to the triangular factor R
of their QR decomposition first (‖W(Yπ − τ)‖² = ‖R π − r‖² + a constant), then the parameters
are scaled (z above; a column the data do not see by its body's mass and size instead) so the
solver sees unit columns, and each body's J is scaled by
a congruence (its mass and length scale, which keeps ⪰ 0) before the constraint
J ⪰ ε = 1e-6 (relative to the body's scale), which keeps masses > 0 and the solver's
tolerance on the feasible side. Solved by Clarabel through CVXPY (``pip install
armdyn[identify]``). A solve that is not optimal raises; one Clarabel reports as optimal only
to reduced accuracy comes back with ``status = "optimal_inaccurate"`` and a warning.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import cast

import numpy as np

from armdyn.description import INERTIAL_FIELDS
from armdyn.errors import (
    ArmdynWarning,
    IdentificationError,
    InputError,
    MissingDependencyError,
)

__all__ = ["ConsistentFit", "InaccurateSolveWarning", "body_layout", "fit_consistent",
           "is_physical", "non_physical_bodies", "pseudo_inertia"]

# Joint columns that are non-negative in a physical model (a torque offset has either sign).
NON_NEGATIVE = ("armature", "viscous", "coulomb")
# Singular values of the scaled regressor below this fraction of the largest: unidentifiable.
NULL_TOLERANCE = 1e-9
# Weight γ of the pull towards the prior in the unidentifiable directions, in scaled units
# (the measured torques' norm 1, each seen column's too). Where a constraint forces a move, a
# move z there costs γ z², next to σ² δ² for a fitted direction moved by δ: small enough that
# the fit gives way by a fraction γ/σ² only, large enough to be resolved to ~1e-8.
PRIOR_WEIGHT = 1e-5
# Margin of the scaled pseudo-inertia above 0, so solver tolerance cannot leave it non-physical.
MARGIN = 1e-6
# Mass and length floors of a body's scale (of the largest prior mass; metres).
MASS_FLOOR, LENGTH_FLOOR = 1e-3, 1e-2
STATUS_OK = ("optimal", "optimal_inaccurate")
# Clarabel's tolerances, tighter than its defaults (1e-8): the pull towards the prior is weak
# next to the data, and would otherwise be resolved only to about sqrt(1e-8 / PRIOR_WEIGHT).
SOLVER_SETTINGS = {"tol_gap_abs": 1e-11, "tol_gap_rel": 1e-11, "tol_feas": 1e-10}


class InaccurateSolveWarning(ArmdynWarning):
    """The solver reached the optimum only to reduced accuracy; the result is flagged."""


@dataclass(frozen=True)
class ConsistentFit:
    """The result of :func:`fit_consistent`.

    Attributes:
        values: the parameters, shape (P,), in the order of the names given.
        status: the solver's status, ``"optimal"`` or ``"optimal_inaccurate"``.
        seconds: wall time of the whole fit (factorisation, set-up and solve), s.
        objective: ‖W (Y values − τ)‖², the weighted sum of squared torque residuals.
        solver_seconds: the solver's own time, s.
    """

    values: np.ndarray
    status: str
    seconds: float
    objective: float
    solver_seconds: float = float("nan")

    @property
    def optimal(self) -> bool:
        """Whether the solver reached the optimum to full accuracy."""
        return self.status == "optimal"


def pseudo_inertia(parameters) -> np.ndarray:
    """The 4×4 pseudo-inertia J = [[½ tr(I) 1 − I, h], [hᵀ, m]] of ten parameters.

    Args:
        parameters: [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], the inertia
            about the frame's origin (kg, kg·m, kg·m²).
    """
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = (float(v) for v in parameters)
    inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    second = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    return np.block([[second, np.array([[hx], [hy], [hz]])], [np.array([[hx, hy, hz, m]])]])


def body_layout(names) -> tuple[list[tuple[str, int]], list[int]]:
    """``([(link, first column)], non-negative columns)`` of the regressor's column names.

    Raises:
        InputError: a body's ten columns are not together in :data:`INERTIAL_FIELDS` order.
    """
    names = list(names)
    bodies, non_negative, column = [], [], 0
    while column < len(names):
        owner, _, field = names[column].rpartition(".")
        if field == INERTIAL_FIELDS[0]:
            expected = [f"{owner}.{f}" for f in INERTIAL_FIELDS]
            if names[column:column + 10] != expected:
                raise InputError(f"columns {column}..{column + 9} are "
                                 f"{names[column:column + 10]}; a body's ten columns are "
                                 f"{', '.join(expected)} in that order")
            bodies.append((owner, column))
            column += 10
            continue
        if field in INERTIAL_FIELDS:
            raise InputError(f"column {column} {names[column]!r} is not after its body's "
                             f"'{owner}.m'; a body's ten columns come together, m first")
        if field in NON_NEGATIVE:
            non_negative.append(column)
        column += 1
    return bodies, non_negative


def non_physical_bodies(values, names, tolerance: float = 1e-9) -> list[str]:
    """The bodies whose parameters no mass distribution has (see :func:`is_physical`).

    Args:
        values: the parameters, shape (P,).
        names: their names (:func:`body_layout`).
        tolerance: relative round-off allowed.

    Returns:
        the bodies' names (their first link), in chain order.
    """
    values = np.asarray(values, dtype=float)
    return [link for link, start in body_layout(names)[0]
            if not is_physical(values[start:start + 10], tolerance)]


def is_physical(parameters, tolerance: float = 1e-9) -> bool:
    """Whether ten parameters are a real body's: m > 0 and J(π) ⪰ 0.

    With m > 0, J ⪰ 0 is the same as the second moment about the centre of mass,
    Σ_c = Σ − h hᵀ / m, being ⪰ 0 (the inertia about the centre of mass satisfying the
    triangle inequalities), which is tested: its smallest eigenvalue ≥ −(tolerance · tr Σ_c
    + 1e-12 kg·m²).
    """
    J = pseudo_inertia(parameters)
    m, h = J[3, 3], J[:3, 3]
    if not np.all(np.isfinite(J)) or m <= 0:
        return False
    about_com = J[:3, :3] - np.outer(h, h) / m
    return bool(np.linalg.eigvalsh(about_com)[0] >= -(tolerance * np.trace(about_com) + 1e-12))


def _checked(Y, tau, names, prior, weights):
    Y = np.asarray(Y, dtype=float)
    tau = np.asarray(tau, dtype=float).ravel()
    prior = np.asarray(prior, dtype=float).ravel()
    names = list(names)
    if Y.ndim != 2 or Y.shape[0] != tau.size or Y.shape[1] != len(names):
        raise InputError(f"fit_consistent: Y has shape {Y.shape}, tau {tau.size} entries, "
                         f"names {len(names)}, prior {prior.size}; give Y of shape (rows, P), "
                         "tau (rows,), P names and a prior of P values")
    if prior.size != len(names):
        raise InputError(f"fit_consistent: prior has {prior.size} values for {len(names)} "
                         "columns; give one per column")
    w = np.ones(tau.size) if weights is None else np.asarray(weights, dtype=float).ravel()
    if w.size != tau.size or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InputError(f"fit_consistent: weights have {w.size} entries (finite, >= 0 "
                         f"needed); give one per row of Y ({tau.size}), or None")
    for label, array in (("Y", Y), ("tau", tau), ("prior", prior)):
        if not np.all(np.isfinite(array)):
            raise InputError(f"fit_consistent: {label} has non-finite entries (NaN or inf); "
                             "give finite numbers")
    return Y, tau, names, prior, w


def square_factor(Y, tau, weights) -> tuple[np.ndarray, np.ndarray, float]:
    """``(R, r, rest)`` with ‖W(Y π − τ)‖² = ‖R π − r‖² + rest for every π; R is (P, P).

    From the QR decomposition of [W Y, W τ], so the fit's size does not grow with the rows.
    """
    root = np.sqrt(weights)
    stacked = np.column_stack([Y * root[:, None], tau * root])
    # NumPy's stubs say QRResult for every mode; mode="r" returns R alone
    factor = cast(np.ndarray, np.linalg.qr(stacked, mode="r"))
    width = Y.shape[1]
    full = np.zeros((width + 1, width + 1))
    full[:factor.shape[0]] = factor[:width + 1]
    return full[:width, :width], full[:width, width], float(full[width, width] ** 2)


def _body_scales(prior, bodies) -> list[np.ndarray]:
    """Per body the congruence C = diag(1/L, 1/L, 1/L, 1)/√m_s making its J of order 1."""
    masses = [prior[start] for _, start in bodies]
    heaviest = max([*masses, 0.0]) or 1.0
    scales = []
    for (_, start), mass in zip(bodies, masses):
        m = max(mass, MASS_FLOOR * heaviest)
        second = np.trace(pseudo_inertia(prior[start:start + 10])[:3, :3])
        length = max(np.sqrt(max(second, 0.0) / m), LENGTH_FLOOR)
        scales.append(np.array([1 / length] * 3 + [1.0]) / np.sqrt(m))
    return scales


def _cvxpy():
    try:
        # optional: the armdyn[identify] extra (CVXPY and Clarabel, ~1 s to import)
        import cvxpy
    except ImportError as exc:
        raise MissingDependencyError("the consistent fit (the default method) needs CVXPY and "
                                     "Clarabel: pip install 'armdyn[identify]', or choose "
                                     "method 'ols' or 'wls'") from exc
    if "CLARABEL" not in cvxpy.installed_solvers():
        raise MissingDependencyError("the consistent fit (the default method) needs the Clarabel "
                                     "solver: pip install 'armdyn[identify]', or choose method "
                                     "'ols' or 'wls'")
    return cvxpy


def fit_consistent(Y, tau, names, prior, *, weights=None) -> ConsistentFit:
    """The best fit of τ = Y π with every body physically consistent (see the module).

    Args:
        Y: the stacked full regressor, shape (rows, P): ten columns per body in
            ``dyn.regressor``'s order, then joint columns ``<joint>.armature``, ``.viscous``,
            ``.coulomb``, ``.offset``.
        tau: the measured torques, shape (rows,), N·m or N.
        names: the P column names (:meth:`armdyn.Arm.inertial_parameters`).
        prior: the URDF's values, shape (P,): kept where the data say nothing.
        weights: per row, shape (rows,): 1/σ² for weighted least squares; None: all 1.

    Returns:
        a :class:`ConsistentFit`.

    Raises:
        InputError: shapes, names or numbers that do not fit together.
        MissingDependencyError: CVXPY or Clarabel is not installed (``armdyn[identify]``).
        IdentificationError: the solver failed, found the problem infeasible or unbounded, or left a
            body non-physical.
    """
    start = time.perf_counter()
    Y, tau, names, prior, w = _checked(Y, tau, names, prior, weights)
    bodies, non_negative = body_layout(names)
    cp = _cvxpy()
    R, r, rest = square_factor(Y, tau, w)
    norms = np.linalg.norm(R, axis=0)
    unit = (float(np.sqrt(r @ r + rest)) or 1.0)
    seen = norms > 1e-12 * max(norms.max(), 1e-300)
    # π = prior + step ⊙ z: a column the data see scaled to unit norm (z in units of the
    # measured torques' norm), one they do not to the size of its body's parameters.
    step = np.where(seen, unit / np.where(seen, norms, 1.0),
                    _physical_scale(prior, bodies))
    A = R * step / unit
    c = (r - R @ prior) / unit
    z = cp.Variable(len(names))
    objective = cp.sum_squares(A @ z - c) + PRIOR_WEIGHT * cp.sum_squares(_null_basis(A).T @ z)
    pi = prior + cp.multiply(step, z)
    constraints = [pi[j] >= 0 for j in non_negative]
    for (_, first), congruence in zip(bodies, _body_scales(prior, bodies)):
        J = _pseudo_inertia_expression(cp, pi[first:first + 10])
        scaled = cp.multiply(np.outer(congruence, congruence), J)
        constraints.append(scaled >> MARGIN * np.eye(4))
    problem = cp.Problem(cp.Minimize(objective), constraints)
    status = _solve(cp, problem)
    values = prior + step * np.asarray(z.value, dtype=float)
    bad = non_physical_bodies(values, names)
    if bad:
        raise IdentificationError(f"the consistent fit: Clarabel's {status} solution leaves body "
                          f"'{bad[0]}' non-physical; check the data for outliers")
    residual = float(np.sum(((R @ values) - r) ** 2) + rest)
    return ConsistentFit(values, status, time.perf_counter() - start, residual,
                         float(problem.solver_stats.solve_time or float("nan")))


def _physical_scale(prior, bodies) -> np.ndarray:
    """A scale for columns the data do not see: a body's m, m·L, m·L², else |prior| or 1."""
    scale = np.where(prior != 0, np.abs(prior), 1.0)
    for (_, first), congruence in zip(bodies, _body_scales(prior, bodies)):
        m = 1.0 / congruence[3] ** 2
        length = congruence[3] / congruence[0]
        scale[first:first + 10] = [m] + [m * length] * 3 + [m * length ** 2] * 6
    return scale


def _null_basis(A) -> np.ndarray:
    """An orthonormal basis (P, k) of the directions in which A is (numerically) zero."""
    _, singular, right = np.linalg.svd(A)
    top = singular[0] if singular.size else 0.0
    return right[singular <= NULL_TOLERANCE * top].T if top > 0 else np.eye(A.shape[1])


def _pseudo_inertia_expression(cp, p):
    """J(π) of a body's ten CVXPY entries, as a symmetric 4×4 expression."""
    m, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = (p[k] for k in range(10))
    half = (ixx + iyy + izz) / 2
    return cp.bmat([[half - ixx, -ixy, -ixz, hx],
                    [-ixy, half - iyy, -iyz, hy],
                    [-ixz, -iyz, half - izz, hz],
                    [hx, hy, hz, m]])


def _solve(cp, problem) -> str:
    """Clarabel's status; an :class:`IdentificationError` unless (perhaps inaccurately) optimal."""
    try:
        problem.solve(solver="CLARABEL", **SOLVER_SETTINGS)
    except cp.error.SolverError as exc:
        raise IdentificationError(f"the consistent fit: Clarabel failed ({exc}); check the data "
                                  "for outliers and that the trajectory excites the arm") from exc
    status = problem.status
    if status not in STATUS_OK:
        raise IdentificationError(f"the consistent fit: Clarabel's status is {status!r}, not "
                                  "optimal; check the data for outliers and that the trajectory "
                                  "excites the arm")
    if status != "optimal":
        warnings.warn(f"the consistent fit: Clarabel's status is {status!r}: the parameters "
                      "are optimal only to reduced accuracy", InaccurateSolveWarning,
                      stacklevel=3)
    return status
