"""armdyn: Euler-Lagrange dynamics of robots from URDF, validated against Pinocchio.

The pipeline, one subpackage per stage, each importing only the earlier ones:
:mod:`armdyn.urdf` (URDF → :class:`~armdyn.chain.Chain`) → :mod:`armdyn.symbolic` (the
equations of motion as one straight-line program) → :mod:`armdyn.compiled` (fast numeric
functions, :class:`Dynamics`, cache, C export) → :mod:`armdyn.arm` (:class:`Arm`) and
:mod:`armdyn.loading` (:func:`load_urdf`) →
:mod:`armdyn.checks` (against Pinocchio, your own model, snapshots) → :mod:`armdyn.identification`
(parameters from measured data: :func:`excite`, :func:`identify`) → :mod:`armdyn.bench` →
:mod:`armdyn.cli`.
Every exception is an :class:`ArmdynError`; the classes are in :mod:`armdyn.errors`.

``armdyn.PinocchioReference`` (:class:`armdyn.checks.reference.PinocchioReference`) is imported
on first use, since it imports Pinocchio; it is not in ``__all__`` for that reason.
"""

from __future__ import annotations

from armdyn._version import __version__
from armdyn.arm import Arm
from armdyn.checks.regression import CheckResult, check_urdf
from armdyn.checks.snapshot import make_snapshot
from armdyn.checks.user_model import compare
from armdyn.checks.validate import ValidationReport, validate
from armdyn.compiled import Dynamics, FloatingDynamics, ParametricDynamics, PlanarDynamics
from armdyn.compiled.export import export_c
from armdyn.errors import (
    ArmdynError,
    ArmdynWarning,
    BackendError,
    CompilationError,
    FallbackWarning,
    IdentificationError,
    InputError,
    MissingDependencyError,
    NonPhysicalWarning,
    ParameterWarning,
    PinocchioMismatchError,
    SingularMassMatrixError,
    SnapshotError,
    URDFError,
    URDFWarning,
    UsageError,
)
from armdyn.identification import Identification, excite, identify
from armdyn.loading import load_urdf, load_urdf_string

__all__ = [
    "Arm",
    "ArmdynError",
    "ArmdynWarning",
    "BackendError",
    "CheckResult",
    "CompilationError",
    "Dynamics",
    "FallbackWarning",
    "FloatingDynamics",
    "Identification",
    "IdentificationError",
    "InputError",
    "MissingDependencyError",
    "NonPhysicalWarning",
    "ParameterWarning",
    "ParametricDynamics",
    "PinocchioMismatchError",
    "PlanarDynamics",
    "SingularMassMatrixError",
    "SnapshotError",
    "URDFError",
    "URDFWarning",
    "UsageError",
    "ValidationReport",
    "__version__",
    "check_urdf",
    "compare",
    "excite",
    "export_c",
    "identify",
    "load_urdf",
    "load_urdf_string",
    "make_snapshot",
    "validate",
]


def __getattr__(name: str) -> type:
    # PinocchioReference is imported on first use: Pinocchio's import costs ~0.2 s, which
    # ``import armdyn`` does not pay.
    if name == "PinocchioReference":
        from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.2 s)

        return PinocchioReference
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
