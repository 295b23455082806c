"""Checks of a model: against Pinocchio (``validate``, ``compare``) and a snapshot (``check``).

Modules: ``reference`` (Pinocchio's model, the only module importing Pinocchio), ``states``
(the states compared), ``comparison`` (the one per-state rule), ``junit`` (JUnit XML),
``validate``, ``user_model`` (a model of your own: the package's ``compare``), ``snapshot``
(the file format) and ``regression`` (a URDF against its snapshot); ``plausibility`` and
``geometry`` (``lint``), ``crosscheck`` with ``engines`` and the adapters ``engine_idyntree``
and ``engine_mujoco`` (imported on first use: optional extras).

``armdyn.checks.PinocchioReference`` is there too, imported on first use (it imports
Pinocchio), so it is not in ``__all__``.
"""

from __future__ import annotations

from armdyn.checks.comparison import Comparison
from armdyn.checks.crosscheck import CrosscheckReport, crosscheck
from armdyn.checks.junit import junit
from armdyn.checks.plausibility import Finding, LintReport, lint
from armdyn.checks.regression import (
    CheckResult,
    ModelChange,
    QuantityCheck,
    check_snapshot,
    check_urdf,
    model_changes,
    rewrite_call,
)
from armdyn.checks.snapshot import (
    Recorded,
    default_snapshot_path,
    find_snapshot,
    load_snapshot,
    make_snapshot,
    read_document,
    snapshot_text,
    snapshot_urdf,
    write_snapshot,
)
from armdyn.checks.states import sample_states
from armdyn.checks.user_model import compare
from armdyn.checks.validate import (  # and PinocchioReference, loaded on first use
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    QuantityResult,
    ValidationReport,
    validate,
)
from armdyn.checks.validate import __getattr__ as __getattr__

__all__ = [
    "CheckResult", "Comparison", "CrosscheckReport", "DEFAULT_ATOL", "DEFAULT_RTOL", "Finding",
    "LintReport", "ModelChange", "QuantityCheck", "QuantityResult", "Recorded", "ValidationReport",
    "check_snapshot", "check_urdf", "compare", "crosscheck", "default_snapshot_path",
    "find_snapshot", "junit", "lint", "load_snapshot", "make_snapshot", "model_changes",
    "read_document", "rewrite_call", "sample_states", "snapshot_text", "snapshot_urdf",
    "validate", "write_snapshot",
]

