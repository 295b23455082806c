"""The result of an identification: base parameters with their uncertainty, full parameters, fit.

:class:`Identification` holds what :func:`armdyn.identify` found; its JSON form (schema
``armdyn.identify/2``) and its table are in :mod:`armdyn.identification.report`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armdyn.identification import report
from armdyn.identification.estimate import Estimate

# The joint columns of the full parameters (``<joint>.<kind>``), in the regressor's order.
JOINT_KINDS = ("armature", "viscous", "coulomb", "offset", "drive_gain")

__all__ = ["Identification", "Recording", "TorqueFit", "relative_error"]


def relative_error(measured: np.ndarray, predicted: np.ndarray) -> float:
    """‖τ − τ̂‖ / ‖τ‖ over every sample and joint (Frobenius norms); inf where τ = 0."""
    scale = float(np.linalg.norm(measured))
    return float(np.linalg.norm(measured - predicted)) / scale if scale > 0 else float("inf")


def _rms(measured: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    return np.sqrt(np.mean((measured - predicted) ** 2, axis=0))


def _relative_rms(measured: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    scale = np.sqrt(np.mean(measured ** 2, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(scale > 0, _rms(measured, predicted) / scale, np.inf)


@dataclasses.dataclass(frozen=True, kw_only=True)
class TorqueFit:
    """Measured torques over a set of samples, predicted by the identified model and the URDF.

    Attributes:
        t: times, shape (N,), s.
        measured: τ, shape (N, n), N·m or N (filtered as the regressor's rows are).
        predicted: τ of the identified parameters, shape (N, n).
        urdf: τ of the URDF as given (its inertials, its ``<dynamics>`` friction, the armature
            of its joint-terms file, no offset), shape (N, n); None: not computed.
    """

    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    urdf: np.ndarray | None = None

    @property
    def samples(self) -> int:
        """N."""
        return len(self.t)

    @property
    def rms(self) -> np.ndarray:
        """RMS of measured − predicted per joint, shape (n,)."""
        return _rms(self.measured, self.predicted)

    @property
    def relative_rms(self) -> np.ndarray:
        """:attr:`rms` divided by the RMS of the measured torque, per joint: ‖τ_j − τ̂_j‖ / ‖τ_j‖."""
        return _relative_rms(self.measured, self.predicted)

    @property
    def relative_error(self) -> float:
        """‖τ − τ̂‖ / ‖τ‖ over all joints (:func:`relative_error`)."""
        return relative_error(self.measured, self.predicted)

    @property
    def mean_residual(self) -> np.ndarray:
        """The mean of measured − predicted per joint, shape (n,): a sensor's bias shows here."""
        return np.mean(self.measured - self.predicted, axis=0)

    @property
    def urdf_rms(self) -> np.ndarray | None:
        """:attr:`rms` of the URDF's prediction."""
        return None if self.urdf is None else _rms(self.measured, self.urdf)

    @property
    def urdf_relative_rms(self) -> np.ndarray | None:
        """:attr:`relative_rms` of the URDF's prediction."""
        return None if self.urdf is None else _relative_rms(self.measured, self.urdf)

    @property
    def urdf_relative_error(self) -> float | None:
        """:attr:`relative_error` of the URDF's prediction."""
        return None if self.urdf is None else relative_error(self.measured, self.urdf)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Recording:
    """One recording's part in an identification.

    Attributes:
        source: its file (or ``"<arrays>"``, ``"<arrays 2>"``, ...).
        role: ``"fitted"`` (its tail held out when ``validation`` is a fraction) or
            ``"validation"`` (another recording, held out whole).
        preparation: how it was prepared
            (:meth:`~armdyn.identification.filtering.Prepared.settings`).
        fit: :class:`TorqueFit` on its fitted samples (None for a validation recording);
            validation: on its held-out samples (None when none).
    """

    source: str
    role: str
    preparation: dict
    fit: TorqueFit | None
    validation: TorqueFit | None


@dataclasses.dataclass(frozen=True, kw_only=True)
class Identification:
    """What identification found (:func:`armdyn.identify`).

    Attributes:
        method: ``"ols"``, ``"wls"`` or ``"consistent"``.
        joint_names: the chain's joints; columns: the joint columns identified.
        base_names: names of the base parameters β; base_urdf: β of the URDF's values.
        estimate: the least-squares :class:`~armdyn.identification.estimate.Estimate` of β (OLS, or
            WLS for ``wls`` and ``consistent``).
        base_values: β of the result (the estimate's, or K π of the consistent π).
        parameter_names: the full parameters π (10 per body, then the joint columns);
            parameters: their identified values; parameters_urdf: the URDF's.
        non_physical: bodies whose identified parameters no rigid body can have.
        fit, validation: :class:`TorqueFit` on the samples fitted and on held-out ones
            (None when nothing was held out).
        filter: how the states were made
            (:meth:`~armdyn.identification.filtering.Prepared.settings`).
        solver: ``{"name", "status", "seconds", "objective"}`` of the consistent fit, or None.
        source: the data's file (or ``"<arrays>"``; several joined by ", "); urdf: the arm's
            source.
        seconds: the identification's wall time.
        recordings: each recording's :class:`Recording` (fitted ones first), with figures
            per file; ``fit`` and ``validation`` are over all of them.
    """

    method: str
    joint_names: tuple
    columns: tuple
    base_names: list
    base_urdf: np.ndarray
    estimate: Estimate
    base_values: np.ndarray
    parameter_names: list
    parameters: np.ndarray
    parameters_urdf: np.ndarray
    non_physical: list
    fit: TorqueFit
    validation: TorqueFit | None
    filter: dict
    solver: dict | None
    source: str
    urdf: str
    seconds: float = 0.0
    recordings: tuple = ()

    @property
    def poorly_identified(self) -> list[str]:
        """Base parameters whose relative standard deviation exceeds 10 %."""
        return self.estimate.poorly_identified(self.base_names)

    @property
    def joint_parameters(self) -> dict[str, dict[str, float]]:
        """The identified joint terms per joint, ``{joint: {kind: value}}`` (chain order)."""
        found: dict[str, dict[str, float]] = {joint: {} for joint in self.joint_names}
        for name, value in zip(self.parameter_names, self.parameters):
            joint, _, kind = name.rpartition(".")
            if joint in found and kind in JOINT_KINDS:
                found[joint][kind] = float(value)
        return {joint: terms for joint, terms in found.items() if terms}

    @property
    def condition_number(self) -> float:
        """Condition number of the stacked base regressor of the fitted samples."""
        return self.estimate.condition_number

    def to_json(self) -> dict:
        """The result as JSON (schema ``armdyn.identify/2``, docs/reference/formats.md)."""
        return report.to_json(self)

    def table(self) -> str:
        """The result as a table for people."""
        return report.table(self)
