"""Joint terms outside URDF's rigid-body model: armature, viscous and Coulomb friction.

Geared arms are dominated by what the rigid bodies leave out: the rotor inertia reflected
through the gearbox (armature Ia, no URDF tag), viscous friction fv (``<dynamics damping>``)
and Coulomb friction fc (``<dynamics friction>``). With them the equations of motion are

    τ = (M(q) + diag(Ia)) ddq + C(q, dq) dq + g(q) + fv·dq + fc·sign(dq),

with sign(0) = 0 (a joint at rest has no Coulomb term: what holds it is static friction,
which no model here describes). :class:`JointTerms` says which of the three a model has and
their values per joint; :func:`joint_terms` reads a user's choice, taking the URDF's
``<dynamics>`` values where asked.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armdyn.chain import Chain
from armdyn.description import KINDS, REGRESSOR_COLUMNS, JointTerms, regressor_columns
from armdyn.errors import InputError
from armdyn.urdf._xml import floats, parse_xml

__all__ = ["KINDS", "REGRESSOR_COLUMNS", "JointTerms", "joint_terms", "left_out_note",
           "regressor_columns", "urdf_joint_dynamics"]

# Where the URDF gives each kind: <dynamics damping="..." friction="..."/>.
URDF_ATTRIBUTES = {"viscous": "damping", "coulomb": "friction"}


def urdf_joint_dynamics(chain: Chain, urdf_bytes: bytes,
                        document: Any = None) -> dict[str, dict[str, float]]:
    """``{joint: {"viscous": fv, "coulomb": fc}}``: the chain joints' ``<dynamics>`` values.

    Joints without a ``<dynamics>`` element, or with both values zero, are left out.
    ``document``: the URDF already parsed (:func:`armdyn.urdf.build.chain_and_document`),
    read instead of parsing ``urdf_bytes`` again.
    """
    root = document if document is not None else parse_xml(urdf_bytes, chain.source)
    chain_joints = set(chain.joint_names)
    found = {}
    for joint in root.iter("joint"):
        name = joint.get("name")
        element = joint.find("dynamics")
        if name not in chain_joints or element is None:
            continue
        # The numbers the URDF checks passed when the chain was read (urdf/checks.py).
        values = {kind: floats(chain.source, "joint", name, element, attribute, 1, [0.0])[0]
                  for kind, attribute in URDF_ATTRIBUTES.items()}
        if any(values.values()):
            found[name] = values
    return found


def joint_terms(chain: Chain, urdf_bytes: bytes, choice, files=None,
                document: Any = None) -> JointTerms:
    """The :class:`JointTerms` of a user's choice.

    Args:
        chain: the chain (joint names and order).
        urdf_bytes: the URDF, for ``<dynamics>`` values.
        choice: None or empty (rigid bodies only); a :class:`JointTerms`; kind names (a list,
            or one comma-separated string, ``"viscous,coulomb"``) taking the URDF's values;
            or ``{kind: values}`` with values ``"urdf"``, one number for every joint, a
            sequence in joint order, or ``{joint: value}`` (joints left out: 0).
        files: ``{kind: values}`` of a joint-terms file loaded with the URDF
            (:mod:`armdyn.urdf.joint_terms_file`): where armature is asked "from the URDF".
        document: the URDF already parsed, as for :func:`urdf_joint_dynamics`.

    Raises:
        InputError: an unknown kind or joint, a wrong count of values, or armature asked
            from the URDF (which has no tag for it).
    """
    if not choice:
        return JointTerms()
    if isinstance(choice, JointTerms):
        return choice
    if isinstance(choice, str):
        choice = [part.strip() for part in choice.split(",") if part.strip()]
    if not isinstance(choice, dict):
        choice = {kind: "urdf" for kind in choice}
    unknown = [kind for kind in choice if kind not in KINDS]
    if unknown:
        raise InputError(f"unknown joint term {unknown[0]!r}; valid: {', '.join(KINDS)}")
    urdf = None
    values = {}
    for kind, given in choice.items():
        if isinstance(given, str) and given == "urdf" and kind in (files or {}):
            given = files[kind]
        elif isinstance(given, str) and given == "urdf":
            if kind == "armature":
                raise InputError("armature has no URDF tag: give its values, e.g. "
                                 "joint_terms={'armature': [0.1, ...]} (kg·m² per joint), or "
                                 "load the URDF with joint_terms_file=")
            urdf = urdf if urdf is not None else urdf_joint_dynamics(chain, urdf_bytes,
                                                                         document)
            given = {joint: entry[kind] for joint, entry in urdf.items()}
        values[kind] = _per_joint(chain, kind, given)
    return JointTerms(**values)


def _per_joint(chain: Chain, kind: str, given) -> tuple[float, ...]:
    """``given`` (a number, a sequence in joint order, or {joint: value}) as n floats."""
    names = chain.joint_names
    if isinstance(given, dict):
        unknown = [name for name in given if name not in names]
        if unknown:
            raise InputError(f"joint_terms[{kind!r}]: unknown joint {unknown[0]!r}; the chain's "
                             f"joints are {', '.join(names)}")
        given = [given.get(name, 0.0) for name in names]
    try:
        array = np.asarray(given, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"joint_terms[{kind!r}] = {given!r}: give numbers (one per joint, "
                         "or one for all), or 'urdf'") from None
    values = tuple(float(v) for v in (np.full(chain.dof, array) if array.ndim == 0
                                      else array.ravel()))
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"joint_terms[{kind!r}] = {list(values)}: give finite numbers")
    if len(values) != chain.dof:
        raise InputError(f"joint_terms[{kind!r}] has {len(values)} values; give {chain.dof}, "
                         f"one per joint ({', '.join(names)}), or one number for all")
    return values


def left_out_note(chain: Chain, urdf_bytes: bytes, terms: JointTerms | None = None,
                  how: str = 'arm.dynamics(joint_terms="viscous,coulomb")',
                  document: Any = None) -> str | None:
    """One line naming the URDF's ``<dynamics>`` values that a model leaves out, or None.

    Args:
        chain: the chain.
        urdf_bytes: the URDF.
        terms: the model's joint terms (None: rigid bodies only, the default model).
        how: how to add them, said at the end (the command line's option, say).
        document: the URDF already parsed, as for :func:`urdf_joint_dynamics`.
    """
    found = urdf_joint_dynamics(chain, urdf_bytes, document)
    left = []
    for kind, attribute in URDF_ATTRIBUTES.items():
        if terms is not None and getattr(terms, kind) is not None:
            continue
        joints = [joint for joint, values in found.items() if values[kind]]
        if joints:
            left.append(f"{attribute} on {', '.join(joints)}")
    if not left:
        return None
    return (f"note: the URDF's <dynamics> ({'; '.join(left)}) is not in this rigid-body model; "
            f"add it with {how}")
