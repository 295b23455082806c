"""Identification of an arm's parameters from measured joint data.

:func:`excite` designs an excitation trajectory (:mod:`armdyn.identify.excitation`);
:func:`identify` reads the measured data (:mod:`armdyn.identify.data`), prepares the states
(:mod:`armdyn.identify.filtering`), estimates the base parameters with their standard
deviations (:mod:`armdyn.identify.estimate`), or fits every body physically consistent (a
semidefinite program, :mod:`armdyn.identify.consistent`, the ``armdyn[identify]`` extra), and
returns an :class:`Identification` (:mod:`armdyn.identify.result`, JSON in
:mod:`armdyn.identify.report`, plots in :mod:`armdyn.identify.plots`);
:mod:`armdyn.identify.write_back` writes the result into a copy of the URDF and the armature
into a joint-terms file beside it.

``armdyn.identify`` is this package and also callable: ``armdyn.identify(arm, data, ...)`` is
:func:`identify` (the package's modules stay reachable as ``armdyn.identify.<module>``).
"""

import sys
import types

from armdyn.identify.consistent import ConsistentFit, fit_consistent, non_physical_bodies
from armdyn.identify.data import Measurements, measurements, read_csv
from armdyn.identify.estimate import Estimate, least_squares
from armdyn.identify.excitation import Excitation, excite
from armdyn.identify.filtering import FilterSettings, prepare
from armdyn.identify.pipeline import METHODS, identify
from armdyn.identify.result import Identification, TorqueFit
from armdyn.identify.write_back import write_identified


class _CallablePackage(types.ModuleType):
    """A package that, called, runs :func:`identify`."""

    def __call__(self, arm, data, *args, **kwargs):
        """:func:`armdyn.identify.identify` (see there)."""
        return identify(arm, data, *args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage

__all__ = [
    "ConsistentFit",
    "Estimate",
    "Excitation",
    "FilterSettings",
    "Identification",
    "METHODS",
    "Measurements",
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
