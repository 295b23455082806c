"""Identification of an arm's parameters from measured joint data.

:mod:`armdyn.identify.consistent` fits every body physically consistent (a semidefinite
program, the ``armdyn[identify]`` extra); :mod:`armdyn.identify.write_back` writes the result
into a copy of the URDF and the armature into a joint-terms file beside it.
"""

from armdyn.identify.consistent import ConsistentFit, fit_consistent, non_physical_bodies
from armdyn.identify.write_back import write_identified

__all__ = [
    "ConsistentFit",
    "fit_consistent",
    "non_physical_bodies",
    "write_identified",
]
