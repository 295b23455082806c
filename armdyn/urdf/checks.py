"""Pass 2 of the URDF import: every element and number armdyn uses, checked on the raw XML.

Nothing is filled in by a library default (yourdfpy would invent ``ixx = 1`` for a missing
attribute), and every message can name the element.
"""

from __future__ import annotations

import contextlib
import contextvars
import warnings
from collections.abc import Iterator

import numpy as np

from armdyn.chain import ACTUATED_TYPES
from armdyn.errors import (
    NonPhysicalWarning,
    UnsupportedJointError,
    URDFAxisError,
    URDFInertiaError,
    URDFStructureError,
    URDFValueError,
    one_line,
)
from armdyn.urdf._xml import floats

__all__ = ["INERTIA_ATOL", "INERTIA_KEYS", "INERTIA_RTOL", "KNOWN_JOINT_TYPES", "LIMITED_TYPES",
           "NONPHYSICAL_HINT", "UNSUPPORTED_JOINT_TYPES", "allowing_nonphysical", "check_raw",
           "unsupported_joint"]

KNOWN_JOINT_TYPES = ACTUATED_TYPES + ("fixed",)
UNSUPPORTED_JOINT_TYPES = ("floating", "planar")
# What a URDF's joints may be; a floating or planar base is the root joint, not a URDF joint.
JOINTS_MODELLED = ("armdyn models a URDF's revolute, continuous, prismatic and fixed joints, "
                   "and a floating or planar base as root_joint= on the URDF's root link")
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
LIMITED_TYPES = ("revolute", "prismatic")
_EFFORT_VELOCITY = "effort=... velocity=..."

# Inertia checks compare eigenvalues with round-off in mind: URDFs print 6-9
# digits, so a tensor valid to that precision must pass. Relative to the trace.
INERTIA_RTOL = 1e-6
# ... plus an absolute floor, kg·m², for tensors of round-off alone (icub's head: ixz = 2.4e-35
# and every other entry 0).
INERTIA_ATOL = 1e-12

# The way out a refused mass or inertia names (Pinocchio computes with any tensor).
NONPHYSICAL_HINT = "or load with allow_nonphysical=True to model it as given, as Pinocchio does"

# Set by :func:`allowing_nonphysical` around one load (armdyn.loading.load_urdf): pass 2 then
# warns about a mass or inertia no rigid body has instead of deferring it as an error. A
# context variable, so that pass 3 (urdf/build.py) need not pass the option along.
_ALLOW_NONPHYSICAL = contextvars.ContextVar("armdyn_allow_nonphysical", default=False)

_HOW_TO_NAME = {"link": "write <link name=\"...\">",
                "joint": "write <joint name=\"...\" type=\"...\">"}


@contextlib.contextmanager
def allowing_nonphysical(allow: bool = True) -> Iterator[None]:
    """Within the block, :func:`check_raw` models non-physical masses and inertias (a warning each).

    ``allow=False`` is the default behaviour (refused where the chain moves); the previous
    setting is restored on exit.
    """
    token = _ALLOW_NONPHYSICAL.set(bool(allow))
    try:
        yield
    finally:
        _ALLOW_NONPHYSICAL.reset(token)


def check_raw(root, source: str) -> list:
    """Every element and number armdyn uses is present, finite and in range.

    Returns the problems that matter only where the chain moves, as ``(link, error)`` pairs:
    mass properties no rigid body can have (negative mass, an inertia that is not positive
    semi-definite or breaks the triangle inequality) and a floating or planar joint (the
    link is its child). Each is an error once the chain shows the link moves with it, else
    a warning. Inside :func:`allowing_nonphysical`, a mass property problem is not returned
    but warned about (:class:`~armdyn.errors.NonPhysicalWarning`, one per link): the link is
    modelled with the numbers as given.

    Raises:
        URDFError: (a subclass of it) for the first element that is wrong.
    """
    deferred = []
    allow = _ALLOW_NONPHYSICAL.get()
    link_names = _unique_names(root, "link", source)
    for link in root.findall("link"):
        problem = _check_link(link, source)
        if problem is not None and allow:
            text = f"{problem.path}: link '{problem.name}': {problem.problem}"
            warnings.warn(one_line(f"{text} (modelled as given: allow_nonphysical=True)"),
                          NonPhysicalWarning, stacklevel=2)
        elif problem is not None:
            deferred.append((link.get("name"), problem))
    _unique_names(root, "joint", source)
    for joint in root.findall("joint"):
        problem = _check_joint(joint, source, link_names)
        if problem is not None:
            deferred.append((joint.find("child").get("link"), problem))
    return deferred


def _unique_names(root, tag: str, source: str) -> set:
    """The names of the ``<tag>`` elements, each present and given once."""
    names = set()
    for node in root.findall(tag):
        name = node.get("name")
        if not name:
            raise URDFStructureError(source, tag, None, "has no name attribute", _HOW_TO_NAME[tag])
        if name in names:
            raise URDFStructureError(source, tag, name, "is defined twice",
                                     f"give every {tag} a unique name")
        names.add(name)
    return names


def _check_origin(source, element, name, parent):
    origin = parent.find("origin")
    if origin is not None:
        floats(source, element, name, origin, "xyz", 3)
        floats(source, element, name, origin, "rpy", 3)


def _check_link(link, source: str):
    """The link's inertial numbers; returns its mass problem (an error, not raised) or None."""
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return None
    _check_origin(source, "link", name, inertial)
    mass_node = inertial.find("mass")
    if mass_node is None:
        raise URDFValueError(source, "link", name, "<inertial> has no <mass>",
                             "give <mass value=\"...\"/> (kg), or drop <inertial> for a "
                             "massless link")
    (mass,) = floats(source, "link", name, mass_node, "value", 1, required=True)
    problem = None
    if mass < 0:
        problem = URDFInertiaError(source, "link", name, f"mass {mass} is negative",
                                   f"a mass is >= 0 kg ({NONPHYSICAL_HINT})")
    inertia_node = inertial.find("inertia")
    if inertia_node is None:
        raise URDFValueError(source, "link", name, "<inertial> has no <inertia>",
                             "give <inertia ixx ixy ixz iyy iyz izz/> (kg m^2)")
    values = {key: floats(source, "link", name, inertia_node, key, 1, required=True)[0]
              for key in INERTIA_KEYS}
    try:
        _check_inertia_tensor(source, name, values)
    except URDFInertiaError as inertia_problem:
        problem = problem or inertia_problem
    return problem


def unsupported_joint(source: str, name: str, kind: str,
                      below: str | None = None, note: str = "") -> UnsupportedJointError:
    """The error for a floating or planar joint where the chain moves.

    ``below``: the link below the joint when no actuated joint is above it on the chain (a
    mobile or floating base): starting the chain there is the fix, and the message says so.
    ``note``: appended to the problem (why this joint).
    """
    valid = JOINTS_MODELLED
    if below is not None:
        root = "free-flyer" if kind == "floating" else "planar"
        valid = (f"{valid}; for the robot on its {kind} base, make '{below}' the URDF's root "
                 f"link (remove the joint and the links above it) and give "
                 f"root_joint='{root}'; for it fixed where the joint puts it, start the chain "
                 f"below the joint: base='{below}'")
    return UnsupportedJointError(source, "joint", name, f"type '{kind}' is not supported{note}",
                                 valid)


def _check_joint(joint, source: str, link_names: set):
    """Check the joint's type, links, origin, axis, limits, dynamics and mimic numbers.

    Returns the error of a floating or planar joint (not raised: it matters only if the joint
    moves) or None.
    """
    name = joint.get("name")
    kind = joint.get("type")
    if kind not in KNOWN_JOINT_TYPES + UNSUPPORTED_JOINT_TYPES:
        raise URDFValueError(source, "joint", name, f"unknown type '{kind}'",
                             "valid types: " + ", ".join(KNOWN_JOINT_TYPES))
    for end in ("parent", "child"):
        node = joint.find(end)
        if node is None or not node.get("link"):
            raise URDFStructureError(source, "joint", name, f"has no <{end} link=...>",
                                     f"name the {end} link")
        if node.get("link") not in link_names:
            raise URDFStructureError(source, "joint", name,
                                     f"{end} link '{node.get('link')}' is not defined",
                                     "add that <link> or fix the name")
    _check_origin(source, "joint", name, joint)
    axis_node = joint.find("axis")
    if axis_node is not None and kind != "fixed":
        axis = floats(source, "joint", name, axis_node, "xyz", 3, required=True)
        if max(map(abs, axis)) == 0.0:  # not the norm: it underflows to 0 below ~1e-162
            raise URDFAxisError(source, "joint", name, f"axis xyz=\"{axis_node.get('xyz')}\""
                                " has zero length", "give a non-zero axis, e.g. \"0 0 1\"")
    _check_limit(joint, source, name, kind)
    dynamics = joint.find("dynamics")  # damping and friction: joint terms (urdf/joint_terms.py)
    for attribute in ("damping", "friction"):
        floats(source, "joint", name, dynamics, attribute, 1)
    mimic = joint.find("mimic")
    if mimic is not None:
        floats(source, "joint", name, mimic, "multiplier", 1)
        floats(source, "joint", name, mimic, "offset", 1)
    return unsupported_joint(source, name, kind) if kind in UNSUPPORTED_JOINT_TYPES else None


def _check_limit(joint, source: str, name: str, kind: str) -> None:
    """Check a joint's <limit> by urdfdom's rules (hence Pinocchio's).

    Revolute and prismatic joints have a <limit>, and every <limit> gives effort and velocity;
    lower <= upper.
    """
    limit = joint.find("limit")
    if limit is None:
        if kind in LIMITED_TYPES:
            raise URDFValueError(source, "joint", name, f"type '{kind}' has no <limit>",
                                 f"give <limit lower=... upper=... {_EFFORT_VELOCITY}/> "
                                 "(URDF requires it for revolute and prismatic joints)")
        return
    lower, upper, effort, velocity = [(floats(source, "joint", name, limit, key, 1) or [None])[0]
                                      for key in ("lower", "upper", "effort", "velocity")]
    for key, value in (("effort", effort), ("velocity", velocity)):
        if value is None:
            raise URDFValueError(source, "joint", name, f"<limit> has no '{key}' attribute",
                                 f"give {_EFFORT_VELOCITY} in every <limit> (URDF requires both)")
    if lower is not None and upper is not None and lower > upper:
        raise URDFValueError(source, "joint", name,
                             f"<limit lower=\"{lower}\" upper=\"{upper}\">: lower > upper",
                             "lower <= upper")


def _check_inertia_tensor(source, link, values):
    """Positive semi-definite, and principal moments obey the triangle inequality."""
    tensor = np.array([
        [values["ixx"], values["ixy"], values["ixz"]],
        [values["ixy"], values["iyy"], values["iyz"]],
        [values["ixz"], values["iyz"], values["izz"]],
    ])
    text = " ".join(f"{key}={values[key]:g}" for key in INERTIA_KEYS)
    # In units of the largest entry, so that entries near 1e308 neither overflow the trace
    # nor the eigenvalue solver (the entries are finite: pass 1 refused the others).
    peak = float(np.max(np.abs(tensor)))
    if peak == 0.0:
        return
    unit = np.sort(np.linalg.eigvalsh(tensor / peak))
    floor = INERTIA_RTOL * np.trace(np.abs(tensor / peak)) + INERTIA_ATOL / peak
    with np.errstate(over="ignore"):
        moments = unit * peak  # for the message only
    if unit[0] < -floor:
        raise URDFInertiaError(
            source, "link", link,
            f"inertia ({text}) is not positive semi-definite (principal moment {moments[0]:.3g})",
            f"a rigid body's principal moments are >= 0 ({NONPHYSICAL_HINT})")
    if unit[0] + unit[1] < unit[2] - floor:
        raise URDFInertiaError(
            source, "link", link,
            f"inertia ({text}) breaks the triangle inequality: principal moments "
            f"{moments[0]:.4g} + {moments[1]:.4g} < {moments[2]:.4g}",
            f"each principal moment is at most the sum of the other two ({NONPHYSICAL_HINT})")
