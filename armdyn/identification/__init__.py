"""Identification of an arm's parameters from measured joint data.

:func:`excite` designs an excitation trajectory (:mod:`~armdyn.identification.excitation`);
:func:`identify` reads the measured data (:mod:`~armdyn.identification.data`; motor currents
through :mod:`~armdyn.identification.drives`), makes their time stamps uniform
(:mod:`~armdyn.identification.sampling`), prepares the states
(:mod:`~armdyn.identification.filtering`), estimates the base parameters with their
standard deviations (:mod:`~armdyn.identification.estimate`), or fits every body physically
consistent (a semidefinite program, :mod:`~armdyn.identification.consistent`, the
``armdyn[identify]`` extra), and returns an :class:`Identification`
(:mod:`~armdyn.identification.result`, JSON in :mod:`~armdyn.identification.report`, plots in
:mod:`~armdyn.identification.plots`); :mod:`~armdyn.identification.write_back` writes the
result into a copy of the URDF and the armature into a joint-terms file beside it.

The package is ``armdyn.identification`` and the function ``armdyn.identify``: with one name
for both, the function would shadow the package (``import armdyn.identify.plots`` and dotted
paths to patch would break).
"""

from armdyn.identification.consistent import ConsistentFit, fit_consistent, non_physical_bodies
from armdyn.identification.data import Measurements, measurements, read_csv
from armdyn.identification.estimate import Estimate, least_squares
from armdyn.identification.excitation import Excitation, excite
from armdyn.identification.filtering import FilterSettings, prepare
from armdyn.identification.pipeline import FIT_METHODS, identify
from armdyn.identification.result import Identification, Recording, TorqueFit
from armdyn.identification.write_back import write_identified

__all__ = [
    "ConsistentFit",
    "Estimate",
    "Excitation",
    "FIT_METHODS",
    "FilterSettings",
    "Identification",
    "Measurements",
    "Recording",
    "TorqueFit",
    "excite",
    "fit_consistent",
    "identify",
    "least_squares",
    "measurements",
    "non_physical_bodies",
    "prepare",
    "read_csv",
    "write_identified",
]
