"""armdyn: Euler-Lagrange dynamics of serial arms from URDF, validated against Pinocchio.

Pipeline, one module per step: ``urdf`` (URDF → chain) → ``chain`` (data) →
``derive`` (symbolic M, C, g) → ``compile`` (fast numeric functions, cache) →
``validate`` (report against Pinocchio) → ``cli``.
"""

from __future__ import annotations

__version__ = "0.1.0"

from armdyn.arm import Arm, load_urdf
from armdyn.errors import ArmdynError, ArmdynWarning, URDFError
from armdyn.checks.validate import ValidationReport, validate  # noqa: E402  (the function shadows the module)

__all__ = ["Arm", "ArmdynError", "ArmdynWarning", "URDFError", "ValidationReport", "__version__",
           "load_urdf", "validate"]
