"""Your own model in your own pytest suite: ``armdyn.compare`` against Pinocchio.

Run with ``pytest examples/test_my_model.py``. On a mismatch the assertion's message is the
report's table: which quantity, how far off, at which state.
"""

from __future__ import annotations

from pathlib import Path

from planar_2r import Planar2R, christoffel

import armdyn

ARM = armdyn.load_urdf(Path(__file__).resolve().parents[1] / "urdf" / "planar_2r.urdf")


def my_tau(q, dq, ddq):
    """Inverse dynamics of the planar 2R arm, derived by hand (examples/planar_2r.py)."""
    return christoffel.tau(q, dq, ddq)


def test_my_model():
    """The hand-derived τ matches Pinocchio's RNEA."""
    report = armdyn.compare(ARM, tau=my_tau)
    assert report.passed, report.table()


def test_a_wrong_mass_is_caught():
    """A model with link 2 one percent too heavy fails, naming τ."""
    report = armdyn.compare(ARM, tau=Planar2R(m2=0.505).tau)
    assert not report.passed and report.failed() == ["tau"]
