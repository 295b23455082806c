"""The joint columns identified beside the bodies' inertial parameters, and their base parameters.

Identification estimates armature Ia, viscous fv and Coulomb fc friction per joint (and a
torque offset, when asked) beside the 10 inertial parameters of each body. The URDF's
values are the prior (what the consistent method stays close to where the data say nothing):
``<dynamics damping friction>`` for fv and fc, the armature of the joint-terms file the arm
was loaded with (URDF has no tag for it; none: 0), the offset of that file (none: 0).

A torque offset (``"offset"``) is the bias of a joint-torque sensor: a constant per joint
added to every measured torque (the Panda's sensors have one of ~0.1 N·m). Identify it when
the residuals of a fit without it have a clear mean (the report then suggests it); the
bodies' parameters otherwise absorb the bias where they can (gravity terms) and the fit
suffers where they cannot.
"""

from __future__ import annotations

from functools import lru_cache

from armdyn.urdf.joint_terms import regressor_columns

__all__ = ["DEFAULT_TERMS", "base_of", "columns_of", "prior_of"]

DEFAULT_TERMS = ("armature", "viscous", "coulomb")


def columns_of(kinds) -> tuple:
    """The joint columns of a choice, in the regressor's order.

    Args:
        kinds: ``"armature,viscous"``, a sequence of kinds, or None (none).

    Raises:
        InputError: a kind that is not a joint column.
    """
    return () if kinds is None else regressor_columns(kinds)


def choice_of(arm, columns: tuple):
    """``(joint_terms, offset)`` of columns, as :meth:`armdyn.Arm.base_parameters` takes them.

    The armature is the arm's joint-terms file's, when it was loaded with one, else 0.
    """
    armature = "urdf" if "armature" in arm.file_joint_terms else 0.0
    terms = {kind: (armature if kind == "armature" else "urdf") for kind in columns
             if kind != "offset"}
    return terms, "offset" in columns


def prior_of(arm, columns: tuple):
    """``(π0, names)``: the URDF's parameters with these joint columns (see the module)."""
    terms, offset = choice_of(arm, columns)
    prior, names = arm.inertial_parameters(terms, offset)
    if offset and "offset" in arm.file_joint_terms:
        prior[-arm.dof:] = arm.file_joint_terms["offset"]
    return prior, names


@lru_cache(maxsize=16)
def _base(arm, columns: tuple, backend):
    terms, offset = choice_of(arm, columns)
    return arm.base_parameters(terms, offset=offset, backend=backend)


def base_of(arm, kinds=DEFAULT_TERMS, backend=None):
    """The arm's base parameters with these joint columns, kept for the session.

    Finding them stacks a few hundred states; the result is a
    :class:`~armdyn.compiled.base_parameters.BaseParameters`.
    """
    return _base(arm, columns_of(kinds), backend)
