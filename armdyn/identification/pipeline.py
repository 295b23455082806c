"""``identify(arm, data, ...)``: measured data → base parameters, full parameters, torque fit.

The steps: the data (a CSV path, :class:`~armdyn.identification.data.Measurements` or arrays,
or a list of them: several recordings) are checked, bad rows refused or dropped; motor
currents become torques (:mod:`armdyn.identification.drives`); each recording's states are
prepared on its own (:mod:`armdyn.identification.sampling`: time stamps made uniform, gaps
split; :mod:`armdyn.identification.filtering`: dq and ddq from q where not measured); a tail
of each (or other recordings) is held out for validation; the base regressor Y_b over the
rest, all recordings stacked, gives β by least squares with standard deviations
(:mod:`armdyn.identification.estimate`). The full parameters π (what a URDF holds) are then

* ``ols``, ``wls``: the π closest to the URDF's π0 with K π = β (π0 + K⁺ (β − K π0)): the
  data fix the base parameters, the URDF the rest; a body may come out non-physical;
* ``consistent`` (the default, so that the result can always be written as a URDF): the
  physically consistent fit of the full regressor, weighted by the WLS noise levels
  (:func:`armdyn.identification.consistent.fit_consistent`).

With a known payload in a recording of currents (``payload``), the drive gains are unknowns
too: each recording's rows get gain columns (:mod:`armdyn.identification.payload`).
The torques are compared with those of the URDF as given (its β) on the same rows.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

import numpy as np

from armdyn.chain import refuse_floating, refuse_mimic
from armdyn.errors import InputError, one_line
from armdyn.identification.consistent import fit_consistent, non_physical_bodies
from armdyn.identification.data import Measurements, measurements, read_csv
from armdyn.identification.drives import drive_gains_of, with_drive_gains
from armdyn.identification.estimate import least_squares, stacked
from armdyn.identification.filtering import FilterSettings, prepare
from armdyn.identification.payload import (
    GAIN_KIND,
    body_links,
    check_gain_data,
    payload_parameters,
    payloads_of,
)
from armdyn.identification.result import Identification, Recording, TorqueFit
from armdyn.identification.terms import DEFAULT_TERMS, base_of, columns_of, prior_of

__all__ = ["DEFAULT_METHOD", "FIT_METHODS", "identify", "load_data"]

FIT_METHODS = ("ols", "wls", "consistent")
# The default writes a URDF: every body physical (OLS's and WLS's unidentifiable parts need
# not be), and on held-out data about as good as least squares (see the README).
DEFAULT_METHOD = "consistent"
DEFAULT_VALIDATION = 0.2


def load_data(data, joint_names, source: str = "<arrays>", drop_bad_rows: bool = False
              ) -> Measurements:
    """Measurements of a CSV path, a :class:`Measurements`, or a dict of arrays.

    A dict has ``t``, ``q`` and optionally ``dq``, ``ddq``, ``tau``, ``current`` (shapes as
    in :class:`Measurements`). ``drop_bad_rows`` skips rows with a value that is not a number,
    not finite or absurd (saying how many) instead of refusing the first.

    Raises:
        InputError: data of another kind, or data that fail the checks.
    """
    if isinstance(data, Measurements):
        if tuple(data.joint_names) != tuple(joint_names):
            raise InputError(f"{data.source}: measured joints {list(data.joint_names)}; give "
                             f"the chain's, in its order: {list(joint_names)}")
        return data
    if isinstance(data, (str, os.PathLike)):
        return read_csv(data, joint_names, drop_bad_rows)
    if isinstance(data, dict):
        unknown = set(data) - {"t", "q", "dq", "ddq", "tau", "current"}
        if unknown or "t" not in data or "q" not in data:
            raise InputError(f"{source}: keys {sorted(data)}; give t, q and optionally dq, "
                             "ddq, tau or current")
        return measurements(data["t"], data["q"], data.get("tau"), data.get("dq"),
                            data.get("ddq"), joint_names, source, data.get("current"),
                            drop_bad_rows)
    raise InputError(f"data of type {type(data).__name__}; give a CSV path, Measurements or a "
                     "dict of arrays (t, q, tau, optionally dq, ddq)")


def identify(arm, data, joint_terms=DEFAULT_TERMS, method: str = DEFAULT_METHOD,
             validation=DEFAULT_VALIDATION, filter: FilterSettings | None = None,
             backend: str | None = None, *, drop_bad_rows: bool = False,
             drive_gains=None, payload=None) -> Identification:
    """Identify the arm's base and full parameters from measured data.

    Args:
        arm: the :class:`~armdyn.arm.Arm` (its URDF's values are the prior).
        data: a CSV path (format in :mod:`armdyn.identification.data`), Measurements, or a dict
            of arrays ``{"t", "q", "tau" | "current", "dq"?, "ddq"?}``; or a list of these,
            several recordings fitted together, each prepared (resampled, split at its gaps,
            filtered) on its own.
        joint_terms: joint columns identified beside the bodies (``"armature,viscous,
            coulomb"``, a sequence, or None for the rigid bodies alone); ``offset`` too.
        method: ``"consistent"`` (the default: every body physical, so the result can be
            written as a URDF), ``"ols"`` or ``"wls"`` (see the module's description).
        validation: the fraction of each recording's samples held out at its end (0: none),
            or other recordings (a path, Measurements or dict, or a list of them) to validate
            on.
        filter: the :class:`~armdyn.identification.filtering.FilterSettings` (None: defaults).
        backend: the compiled regressor's backend.
        drop_bad_rows: skip rows with a value that is not a number, not finite or absurd, or
            the wrong number of fields (saying how many, in a
            :class:`~armdyn.errors.DataWarning`) instead of refusing the first.
        drive_gains: τ = gain × current for recordings of motor currents
            (``current.<joint>``): ``"joint=N·m/A,..."``, a TOML file or a dict
            (:mod:`armdyn.identification.drives`); with ``payload``, only the prior of the
            gains identified.
        payload: a known payload added in a recording, ``"link=kg[,x,y,z]"`` (a list, one
            per recording, None where none): the drive gains of the recordings of currents
            are then identified with the other parameters (:mod:`armdyn.identification.payload`:
            two recordings that differ in their payload, or a torque recording, are needed).

    Returns:
        an :class:`~armdyn.identification.result.Identification`.

    Raises:
        InputError: bad data or options, too few samples, or data that do not excite every
            base parameter (naming them).
        MissingDependencyError: SciPy (filtering) or CVXPY/Clarabel (``consistent``) missing.
    """
    refuse_floating(arm.chain, "identify")
    refuse_mimic(arm.chain, "identify")
    start = time.perf_counter()
    fraction = _check_options(method, validation)
    columns = columns_of(joint_terms)
    gains = drive_gains_of(drive_gains, arm.joint_names)
    measured = _load_all(data, arm, "", drop_bad_rows)
    others = [] if fraction else _load_all(validation, arm, "validation ", drop_bad_rows)
    _check_gains(gains, measured + others)
    payloads = payloads_of(payload, len(measured), body_links(arm))
    identifying = any(p is not None for p in payloads)
    if identifying:
        check_gain_data(measured, payloads)
    # gains identified: the rows get the currents themselves (a gain of 1), and gain columns
    convert = dict.fromkeys(arm.joint_names, 1.0) if identifying else gains
    base = base_of(arm, columns, backend)
    prior, names = prior_of(arm, columns)
    prepared, rows = _prepared(arm, measured, payloads if identifying else None, convert,
                               filter, base, names)
    held_prepared, held_rows = _prepared(arm, others, [None] * len(others) if identifying
                                         else None, convert, filter, base, names)
    parts = [_split(r, validation if fraction else 0) for r in rows]
    fitted = _Rows.joined([fit for fit, _ in parts])
    held = [h for _, h in parts if h is not None] + held_rows
    held = _Rows.joined(held) if held else None
    source = ", ".join(m.source for m in measured)
    _check_equations(fitted, base, measured, prepared, parts, arm.dof)
    gain_names = [f"{joint}.{GAIN_KIND}" for joint in arm.joint_names] if identifying else []
    estimate = least_squares(fitted.Yb, fitted.tau, list(base.names) + gain_names,
                             weighted=method != "ols", source=source)
    # the gains' prior: those given, else the least-squares estimate's (both seen by the data)
    prior = np.concatenate([prior, [(gains or {}).get(joint, value) for joint, value
                                    in zip(arm.joint_names, estimate.values[base.count:])]])
    names = list(names) + gain_names
    pi, solver = _parameters(method, estimate, fitted, prepared, parts, base, columns, prior,
                             names)
    standard = len(names) - len(gain_names)  # the gains come after the standard parameters
    beta = np.concatenate([base.matrix @ pi[:standard], pi[standard:]])
    urdf = np.concatenate([base.matrix @ prior[:standard], prior[standard:]])
    recordings = (_recordings(measured, prepared, parts, beta, urdf)
                  + _held_recordings(others, held_prepared, held_rows, beta, urdf))
    return Identification(
        method=method, joint_names=tuple(arm.joint_names), columns=columns,
        base_names=list(base.names) + gain_names, base_urdf=urdf, estimate=estimate,
        base_values=beta, parameter_names=names, parameters=pi, parameters_urdf=prior,
        non_physical=non_physical_bodies(pi, names), fit=fitted.fit(beta, urdf),
        validation=None if held is None else held.fit(beta, urdf),
        filter=prepared[0].settings(), solver=solver, source=source, urdf=arm.source,
        seconds=time.perf_counter() - start, recordings=recordings)


def _check_options(method: str, validation: Any) -> bool:
    """Refuse an unknown method or a bad held-out fraction; whether ``validation`` is one."""
    if method not in FIT_METHODS:
        raise InputError(f"method {method!r}; give one of {', '.join(FIT_METHODS)}")
    fraction = isinstance(validation, (int, float)) and not isinstance(validation, bool)
    if fraction and not 0 <= validation < 1:
        raise InputError(f"validation = {validation!r}; give a fraction in [0, 1) of the "
                         "samples to hold out, or a recording to validate on")
    return fraction


def _recordings(measured, prepared, parts, beta, urdf) -> tuple[Recording, ...]:
    """The fitted recordings: their fit, and that of their held-out tail (if any)."""
    return tuple(
        Recording(source=m.source, role="fitted", preparation=p.settings(),
                  fit=fit.fit(beta, urdf), validation=None if part is None
                  else part.fit(beta, urdf))
        for m, p, (fit, part) in zip(measured, prepared, parts))


def _held_recordings(others, prepared, rows, beta, urdf) -> tuple[Recording, ...]:
    """The recordings given for validation alone, each with its fit."""
    return tuple(
        Recording(source=m.source, role="validation", preparation=p.settings(), fit=None,
                  validation=r.fit(beta, urdf))
        for m, p, r in zip(others, prepared, rows))


def _prepared(arm, recordings, payloads, gains, settings, base, names):
    """Each recording prepared, and its rows (with gain columns where ``payloads``)."""
    prepared = [prepare(with_drive_gains(m, gains), settings) for m in recordings]
    rows = [_Rows.of(p, base) for p in prepared]
    if payloads is not None:
        rows = [r.with_gains(base.matrix @ payload_parameters(arm, load, names),
                             m.current is not None)
                for r, load, m in zip(rows, payloads, recordings)]
    return prepared, rows


def _parameters(method, estimate, fitted, prepared, parts, base, columns, prior, names):
    """``(π, solver)``: the full parameters (and identified gains, after them) of a method.

    ``consistent`` fits the full regressor of the fitted rows (with their gain columns) by
    :func:`fit_consistent`; ``ols``/``wls`` take the π closest to the prior with K π = β.
    """
    count, gains = base.count, len(names) - len(base.standard_names)
    if method != "consistent":
        K, standard = base.matrix, prior[:len(prior) - gains]
        pi = standard + np.linalg.pinv(K) @ (estimate.values[:count] - K @ standard)
        return np.concatenate([pi, estimate.values[count:]]), None
    Y = np.concatenate([
        p.rows(base.dynamics.regressor(p.q, p.dq, p.ddq, columns=columns))[:len(fit.t)]
        for p, (fit, _) in zip(prepared, parts)])
    Y = np.concatenate([Y, fitted.Yb[..., count:]], axis=2)
    weights = np.tile(estimate.weights ** 2, len(fitted.t))
    found = fit_consistent(stacked(Y), fitted.tau.reshape(-1), names, prior, weights=weights)
    return found.values, {"name": "clarabel", "status": found.status,
                          "seconds": found.seconds, "objective": found.objective}


def _load_all(data, arm, role: str, drop_bad_rows: bool) -> list[Measurements]:
    """Measurements of one recording or a list of them (arrays named by their place)."""
    several = isinstance(data, (list, tuple))
    items = list(data) if several else [data]
    if not items:
        raise InputError(f"no {role}recordings; give at least one (a CSV path, Measurements "
                         "or a dict of arrays)")
    return [load_data(item, arm.joint_names,
                      f"<{role}arrays{f' {i + 1}' if several else ''}>", drop_bad_rows)
            for i, item in enumerate(items)]


def _check_gains(gains, recordings) -> None:
    if gains is not None and all(m.current is None for m in recordings):
        raise InputError(one_line(
            f"drive gains given ({', '.join(gains)}) but no recording has current.<joint> "
            f"columns ({', '.join(m.source for m in recordings)} give tau); give the gains "
            "only for recordings of motor currents"))


def _check_equations(fitted, base, measured, prepared, parts, dof: int) -> None:
    """Refuse too few samples, saying where each recording's rows went.

    The margins, the decimation, the held-out tail: "299 rows: 240 dropped at the filter
    margins, decimated by 10 → 6 samples give 12 equations".
    """
    samples = len(fitted.t)
    if samples * dof >= base.count:
        return
    held = sum(0 if part is None else len(part.t) for _, part in parts)
    where = "; ".join(f"{m.source}: {p.accounting()}" for m, p in zip(measured, prepared))
    raise InputError(one_line(
        f"{where}{f', {held} held out for validation' if held else ''} → {samples} "
        f"sample{'s' * (samples != 1)} give {samples * dof} equations ({dof} joints each) for "
        f"{base.count} base parameters; give at least {-(-base.count // dof)} samples (many "
        "more, for a good estimate): a longer recording, a higher cut-off (smaller margins) or "
        "less decimation"))


@dataclasses.dataclass(frozen=True)
class _Rows:
    """The kept samples: times, Y_b (N, n, p) and τ (N, n), both filtered alike.

    With drive gains identified (:meth:`with_gains`), Y_b has n gain columns more (−current
    on its joint's rows, of a recording of currents), τ is the right-hand side (−τ of the
    payload, or τ − τ of the payload), and ``known`` holds the payload's τ.
    """

    t: np.ndarray
    Yb: np.ndarray
    tau: np.ndarray
    known: np.ndarray | None = None
    gains: int = 0

    @classmethod
    def of(cls, prepared, base):
        Yb = base.regressor(prepared.q, prepared.dq, prepared.ddq)
        return cls(prepared.t[prepared.kept], prepared.rows(Yb), prepared.rows(prepared.tau))

    @classmethod
    def joined(cls, parts):
        known = None if parts[0].known is None else np.concatenate([p.known for p in parts])
        return cls(*(np.concatenate([getattr(part, name) for part in parts])
                     for name in ("t", "Yb", "tau")), known, parts[0].gains)

    def part(self, index):
        return _Rows(self.t[index], self.Yb[index], self.tau[index],
                     None if self.known is None else self.known[index], self.gains)

    def with_gains(self, payload_beta, current: bool):
        """The rows with gain columns (see the class): [Y_b, −diag(i)] [β; k] = −Y_b K π_p."""
        known = self.Yb @ payload_beta
        dof = self.tau.shape[1]
        columns = np.zeros(self.tau.shape + (dof,))
        if current:
            joints = np.arange(dof)
            columns[:, joints, joints] = -self.tau
        rhs = -known if current else self.tau - known
        return _Rows(self.t, np.concatenate([self.Yb, columns], axis=2), rhs, known, dof)

    def fit(self, beta, beta_urdf) -> TorqueFit:
        """Measured τ against the prediction of β and of the URDF's β.

        With gains identified, the measured τ is the identified gain × current, and both
        predictions include the payload's τ.
        """
        if not self.gains:
            return TorqueFit(t=self.t, measured=self.tau, predicted=self.Yb @ beta,
                             urdf=self.Yb @ beta_urdf)
        count = self.Yb.shape[-1] - self.gains
        rigid, columns = self.Yb[..., :count], self.Yb[..., count:]
        return TorqueFit(t=self.t, measured=self.tau - columns @ beta[count:] + self.known,
                         predicted=rigid @ beta[:count] + self.known,
                         urdf=rigid @ beta_urdf[:count] + self.known)


def _split(rows: _Rows, fraction: float):
    """(fitted, held out or None) rows: the tail ``fraction`` held out."""
    count = int(round(len(rows.t) * fraction))
    if count == 0:
        return rows, None
    cut = len(rows.t) - count
    return rows.part(slice(0, cut)), rows.part(slice(cut, None))
