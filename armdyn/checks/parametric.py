"""Reference models of a parametric arm: Pinocchio on the URDF with sampled values written in.

Each set of parameter values (:func:`armdyn.urdf.parameters.sample_values`: masses and
inertias drawn again until physical, lengths within ±50 %) becomes a URDF of its own, with the
values written into its ``<inertial>`` and ``<origin>`` elements; Pinocchio reads it like any other
(gravity and the positions of locked joints are set on Pinocchio's model, as they are not
URDF numbers). The parametric kernels at those values must match it as the plain model
matches Pinocchio on the original URDF.
"""

from __future__ import annotations

import warnings

import numpy as np

from armdyn.description import ParameterMap
from armdyn.errors import InputError, NonPhysicalWarning, one_line
from armdyn.loading import load_urdf_string
from armdyn.urdf.parameters import sample_values, urdf_with_values

__all__ = ["DEFAULT_PARAMETER_SETS", "parameter_references", "reference_at", "sample_inputs"]

# Parameter sets a validation samples (the states are spread over them in turn).
DEFAULT_PARAMETER_SETS = 4
# Draws of a parameter set before its ranges are halved, and the halvings before giving up.
DRAWS_PER_SPREAD = 8
SPREAD_HALVINGS = 8


def reference_at(arm, values: dict):
    """Pinocchio's model of ``arm`` with URDF parameters at ``values`` (``{name: value}``).

    Raises:
        InputError: the values make a link non-physical (the message names it).
    """
    from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

    problem = _non_physical(arm, values)
    if problem:
        raise InputError(f"{arm.source}: {problem}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPhysicalWarning)  # said when the arm was loaded
        edited = load_urdf_string(urdf_with_values(arm.urdf_bytes, values, arm.source),
                                  arm.chain.base, source=arm.source,
                                  allow_nonphysical=arm.allow_nonphysical, **arm.chain.selection)
    gravity = [values.get(f"gravity.{axis}", value) for axis, value in zip("xyz",
                                                                            arm.chain.gravity)]
    locked = {name[:-2]: value for name, value in values.items() if name.endswith(".q")}
    return PinocchioReference(edited, gravity=gravity, locked=locked)


def sample_inputs(arm, parameters: ParameterMap, rng) -> np.ndarray:
    """Random values of a model's inputs ``p`` that keep every body physical.

    URDF parameters as :func:`~armdyn.urdf.parameters.sample_values`; a parameter file's
    symbols each scaled by a factor in [0.5, 1.5]. A draw that makes a body non-physical (one
    inertia number scaled alone can break the triangle inequality of its principal moments)
    is drawn again, DRAWS_PER_SPREAD times, then with ranges half as wide, SPREAD_HALVINGS
    times.

    Raises:
        InputError: no draw close to the nominal values is physical (the parameters named).
    """
    spread, problem = 1.0, None
    for _ in range(SPREAD_HALVINGS + 1):
        for _ in range(DRAWS_PER_SPREAD):
            if parameters.expressions:
                row = np.array(parameters.nominal) * (
                    1.0 + spread * (rng.uniform(0.5, 1.5, len(parameters.inputs)) - 1.0))
            else:
                row = sample_values(arm.parameter_space, parameters.inputs, rng, spread)
            problem = _non_physical(arm, parameters.urdf_values(row))
            if problem is None:
                return row
        spread /= 2
    raise InputError(one_line(
        f"{_parameters_named(arm, parameters)}: no random values within "
        f"{100 * 2 * spread:.2g} % of the nominal ones keep every body physical ({problem}); "
        "parameterise all six inertia numbers of the link, or the moments together"))


def _non_physical(arm, values: dict) -> str | None:
    """Why ``values`` make a body non-physical, or ``None``.

    Always ``None`` for an arm loaded with ``allow_nonphysical=True``: its bodies are
    modelled as given, whatever the values.
    """
    if getattr(arm, "allow_nonphysical", False):
        return None
    return arm.parameter_space.non_physical(values)


def _parameters_named(arm, parameters: ParameterMap) -> str:
    """``file (parameters a, b, c)``: where a parametric model's inputs come from, for messages."""
    names = ", ".join(parameters.inputs)
    return f"{parameters.source or arm.source} (parameters {names})"


def parameter_references(arm, parameters, sets: int = DEFAULT_PARAMETER_SETS, seed: int = 0):
    """``(references, values)``: Pinocchio's model for each of ``sets`` random input sets.

    ``parameters`` is what ``arm.dynamics(parameters=...)`` takes; ``values`` has shape
    (sets, k), the first set the nominal one.

    Raises:
        InputError: the nominal values, or every draw near them, make a body non-physical.
    """
    chosen = arm.parameter_map(parameters)
    problem = _non_physical(arm, chosen.urdf_values(chosen.nominal))
    if problem:
        raise InputError(one_line(f"{_parameters_named(arm, chosen)}: the nominal values make "
                                  f"a body non-physical: {problem}"))
    rng = np.random.default_rng(seed)
    values = [np.array(chosen.nominal)] + [sample_inputs(arm, chosen, rng)
                                           for _ in range(max(sets, 1) - 1)]
    return [reference_at(arm, chosen.urdf_values(row)) for row in values], np.array(values)
