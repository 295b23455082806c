"""The result of an identification: base parameters with their uncertainty, full parameters, fit.

:class:`Identification` holds what :func:`armdyn.identify` found; its JSON form (schema
``armdyn.identify/1``) and its table are in :mod:`armdyn.identification.report`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armdyn.identification import report
from armdyn.identification.estimate import Estimate

__all__ = ["Identification", "Recording", "TorqueFit"]


@dataclasses.dataclass(frozen=True)
class TorqueFit:
    """Measured and predicted torques over a set of samples.

    Attributes:
        t: times, shape (N,), s; measured, predicted: τ, shape (N, n), N·m or N.
    """

    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray

    @property
    def samples(self) -> int:
        """N."""
        return len(self.t)

    @property
    def rms(self) -> np.ndarray:
        """RMS of measured − predicted per joint, shape (n,)."""
        return np.sqrt(np.mean((self.measured - self.predicted) ** 2, axis=0))

    @property
    def relative_rms(self) -> np.ndarray:
        """:attr:`rms` divided by the RMS of the measured torque, per joint."""
        scale = np.sqrt(np.mean(self.measured ** 2, axis=0))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(scale > 0, self.rms / scale, np.inf)

    @property
    def relative_error(self) -> float:
        """‖measured − predicted‖ / ‖measured‖ over all joints and samples."""
        scale = float(np.linalg.norm(self.measured))
        return float(np.linalg.norm(self.measured - self.predicted)) / scale if scale else \
            float("inf")


@dataclasses.dataclass(frozen=True)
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


@dataclasses.dataclass(frozen=True)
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
    def condition_number(self) -> float:
        """Condition number of the stacked base regressor of the fitted samples."""
        return self.estimate.condition_number

    def to_json(self) -> dict:
        """The result as JSON (schema ``armdyn.identify/1``, docs/reference/formats.md)."""
        return report.to_json(self)

    def table(self) -> str:
        """The result as a table for people."""
        return report.table(self)
