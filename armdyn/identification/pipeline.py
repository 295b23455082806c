"""``identify(arm, data, ...)``: measured data → base parameters, full parameters, torque fit.

The steps: the data (a CSV path, :class:`~armdyn.identification.data.Measurements` or arrays) are
checked; the states are prepared (:mod:`armdyn.identification.filtering`: dq and ddq from q where
not measured); a tail of them (or another recording) is held out for validation; the base
regressor Y_b over the rest gives β by least squares with standard deviations
(:mod:`armdyn.identification.estimate`). The full parameters π (what a URDF holds) are then

* ``ols``, ``wls``: the π closest to the URDF's π0 with K π = β (π0 + K⁺ (β − K π0)): the
  data fix the base parameters, the URDF the rest; a body may come out non-physical;
* ``consistent``: the physically consistent fit of the full regressor, weighted by the WLS
  noise levels (:func:`armdyn.identification.consistent.fit_consistent`).
"""

from __future__ import annotations

import dataclasses
import os
import time

import numpy as np

from armdyn.errors import InputError
from armdyn.identification.consistent import fit_consistent, non_physical_bodies
from armdyn.identification.data import Measurements, measurements, read_csv
from armdyn.identification.estimate import least_squares, stacked
from armdyn.identification.filtering import FilterSettings, prepare
from armdyn.identification.result import Identification, TorqueFit
from armdyn.identification.terms import DEFAULT_TERMS, base_of, choice_of, columns_of

__all__ = ["FIT_METHODS", "identify", "load_data"]

FIT_METHODS = ("ols", "wls", "consistent")
DEFAULT_VALIDATION = 0.2


def load_data(data, joint_names, source: str = "<arrays>") -> Measurements:
    """Measurements of a CSV path, a :class:`Measurements`, or a dict of arrays.

    A dict has ``t``, ``q`` and optionally ``dq``, ``ddq``, ``tau`` (shapes as in
    :class:`Measurements`).

    Raises:
        InputError: data of another kind, or data that fail the checks.
    """
    if isinstance(data, Measurements):
        if tuple(data.joint_names) != tuple(joint_names):
            raise InputError(f"{data.source}: measured joints {list(data.joint_names)}; give "
                             f"the chain's, in its order: {list(joint_names)}")
        return data
    if isinstance(data, (str, os.PathLike)):
        return read_csv(data, joint_names)
    if isinstance(data, dict):
        unknown = set(data) - {"t", "q", "dq", "ddq", "tau"}
        if unknown or "t" not in data or "q" not in data:
            raise InputError(f"{source}: keys {sorted(data)}; give t, q and optionally dq, "
                             "ddq, tau")
        return measurements(data["t"], data["q"], data.get("tau"), data.get("dq"),
                            data.get("ddq"), joint_names, source)
    raise InputError(f"data of type {type(data).__name__}; give a CSV path, Measurements or a "
                     "dict of arrays (t, q, tau, optionally dq, ddq)")


def identify(arm, data, joint_terms=DEFAULT_TERMS, method: str = "ols",
             validation=DEFAULT_VALIDATION, filter: FilterSettings | None = None,
             backend: str | None = None) -> Identification:
    """Identify the arm's base and full parameters from measured data.

    Args:
        arm: the :class:`~armdyn.arm.Arm` (its URDF's values are the prior).
        data: a CSV path (format in :mod:`armdyn.identification.data`), Measurements, or a dict
            of arrays ``{"t", "q", "tau", "dq"?, "ddq"?}``.
        joint_terms: joint columns identified beside the bodies (``"armature,viscous,
            coulomb"``, a sequence, or None for the rigid bodies alone); ``offset`` too.
        method: ``"ols"``, ``"wls"`` or ``"consistent"`` (see the module's description).
        validation: the fraction of the samples held out at the end (0: none), or another
            recording (a path, Measurements or dict) to validate on.
        filter: the :class:`~armdyn.identification.filtering.FilterSettings` (None: defaults).
        backend: the compiled regressor's backend.

    Returns:
        an :class:`~armdyn.identification.result.Identification`.

    Raises:
        InputError: bad data or options, too few samples, or data that do not excite every
            base parameter (naming them).
        MissingDependencyError: SciPy (filtering) or CVXPY/Clarabel (``consistent``) missing.
    """
    start = time.perf_counter()
    if method not in FIT_METHODS:
        raise InputError(f"method {method!r}; give one of {', '.join(FIT_METHODS)}")
    columns = columns_of(joint_terms)
    measured = load_data(data, arm.joint_names)
    base = base_of(arm, columns, backend)
    prepared = prepare(measured, filter)
    fitted, held = _split(_Rows.of(prepared, base), validation, arm, base, filter)
    estimate = least_squares(fitted.Yb, fitted.tau, base.names, weighted=method != "ols",
                             source=measured.source)
    terms, offset = choice_of(arm, columns)
    prior, names = arm.inertial_parameters(terms, offset)
    K = base.matrix
    solver = None
    if method == "consistent":
        Y = prepared.rows(base.dynamics.regressor(prepared.q, prepared.dq, prepared.ddq,
                                                  columns=columns))[:len(fitted.t)]
        rows = np.tile(estimate.weights ** 2, len(fitted.t))
        found = fit_consistent(stacked(Y), fitted.tau.reshape(-1), names, prior, weights=rows)
        pi = found.values
        solver = {"name": "clarabel", "status": found.status, "seconds": found.seconds,
                  "objective": found.objective}
    else:
        pi = prior + np.linalg.pinv(K) @ (estimate.values - K @ prior)
    beta = K @ pi
    return Identification(
        method, tuple(arm.joint_names), columns, list(base.names), base.values, estimate, beta,
        list(names), pi, prior, non_physical_bodies(pi, names), fitted.fit(beta),
        None if held is None else held.fit(beta), prepared.settings(), solver, measured.source,
        arm.source, time.perf_counter() - start)


@dataclasses.dataclass(frozen=True)
class _Rows:
    """The kept samples: times, Y_b (N, n, p) and τ (N, n), both filtered alike."""

    t: np.ndarray
    Yb: np.ndarray
    tau: np.ndarray

    @classmethod
    def of(cls, prepared, base):
        Yb = base.regressor(prepared.q, prepared.dq, prepared.ddq)
        return cls(prepared.t[prepared.kept], prepared.rows(Yb), prepared.rows(prepared.tau))

    def part(self, index):
        return _Rows(self.t[index], self.Yb[index], self.tau[index])

    def fit(self, beta) -> TorqueFit:
        return TorqueFit(self.t, self.tau, self.Yb @ beta)


def _split(rows: _Rows, validation, arm, base, settings):
    """(fitted, held out) rows: a tail fraction, or another recording prepared alike."""
    if isinstance(validation, (int, float)) and not isinstance(validation, bool):
        if not 0 <= validation < 1:
            raise InputError(f"validation = {validation!r}; give a fraction in [0, 1) of the "
                             "samples to hold out, or a recording to validate on")
        count = int(round(len(rows.t) * validation))
        if count == 0:
            return rows, None
        cut = len(rows.t) - count
        return rows.part(slice(0, cut)), rows.part(slice(cut, None))
    other = load_data(validation, arm.joint_names, "<validation arrays>")
    return rows, _Rows.of(prepare(other, settings), base)
