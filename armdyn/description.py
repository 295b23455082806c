"""What a model is made of besides its chain: joint terms, parameters, inertial parameters.

Data of the model description, shared by every stage after the URDF's (no XML, no SymEngine):

* :class:`JointTerms`: armature, viscous and Coulomb friction per joint (read from a user's
  choice and the URDF's ``<dynamics>`` by :mod:`armdyn.urdf.joint_terms`);
* :class:`ParameterSpace`: every URDF number that enters the dynamics, by name, with its
  value (built by :func:`armdyn.urdf.parameters.parameter_space`);
* :class:`ParameterMap`: what a parametric model's inputs ``p`` stand for (by name, or from a
  parameter file, :func:`armdyn.urdf.parameter_map.read_parameter_file`);
* the ten inertial parameters of a body (:func:`body_parameters`) and the regressor's column
  names (:func:`parameter_names`).
"""

from __future__ import annotations

import ast
import difflib
import fnmatch
import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from armdyn.chain import Chain, Inertia
from armdyn.errors import InputError, one_line

__all__ = ["CONSTANTS", "FUNCTIONS", "INERTIAL_ENTRIES", "INERTIAL_FIELDS", "INERTIA_FIELDS",
           "INERTIA_INDEX",
           "KINDS", "LockedJoint", "ORIGIN_FIELDS", "REGRESSOR_COLUMNS", "JointTerms",
           "ParameterMap", "ParameterSpace", "body_parameters", "parameter_names",
           "regressor_columns"]

# The kinds of joint term, in the order of their regressor columns.
KINDS = ("armature", "viscous", "coulomb")
# The regressor's joint columns: one per joint for each kind, and a torque offset.
REGRESSOR_COLUMNS = (*KINDS, "offset")

@dataclass(frozen=True)
class JointTerms:
    """Which joint terms a model has, with one value per chain joint.

    Attributes:
        armature: Ia per joint (kg·m² or kg), or None: not in the model.
        viscous: fv per joint (N·m·s/rad or N·s/m), or None.
        coulomb: fc per joint (N·m or N), or None.
    """

    armature: tuple[float, ...] | None = None
    viscous: tuple[float, ...] | None = None
    coulomb: tuple[float, ...] | None = None

    @property
    def kinds(self) -> tuple[str, ...]:
        """The kinds in the model, in :data:`KINDS` order."""
        return tuple(kind for kind in KINDS if getattr(self, kind) is not None)

    def __bool__(self) -> bool:
        return bool(self.kinds)


def regressor_columns(columns: str | Iterable[str]) -> tuple[str, ...]:
    """Joint columns (names, or one comma-separated string) in :data:`REGRESSOR_COLUMNS` order.

    Raises:
        InputError: an unknown column.
    """
    if isinstance(columns, str):
        columns = [part.strip() for part in columns.split(",") if part.strip()]
    unknown = [kind for kind in columns if kind not in REGRESSOR_COLUMNS]
    if unknown:
        raise InputError(f"unknown regressor column {unknown[0]!r}; valid: "
                         f"{', '.join(REGRESSOR_COLUMNS)}")
    return tuple(kind for kind in REGRESSOR_COLUMNS if kind in columns)


ORIGIN_FIELDS = ("x", "y", "z", "roll", "pitch", "yaw")
INERTIA_FIELDS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
# (row, column) of each inertia field in the 3 × 3 tensor.
INERTIA_INDEX = {"ixx": (0, 0), "ixy": (0, 1), "ixz": (0, 2), "iyy": (1, 1), "iyz": (1, 2),
                 "izz": (2, 2)}


@dataclass(frozen=True)
class LockedJoint:
    """An actuated joint off the chain, locked at 0 (its ``q`` may be a parameter).

    Attributes:
        type: URDF joint type; axis: unit axis in the joint frame.
    """

    type: str
    axis: np.ndarray


@dataclass(frozen=True)
class ParameterSpace:
    """Every parameter of a chain with its URDF (nominal) value.

    Attributes:
        chain: the chain the names refer to.
        nominal: ``{name: value}`` in a fixed order (links, joints, gravity).
        inertial_rotations: ``{link: R}`` of each link's ``<inertial>`` origin rpy (absent:
            the identity).
        locked: ``{joint: LockedJoint}`` of the locked joints inside moving bodies.
    """

    chain: Chain
    nominal: dict
    inertial_rotations: dict = field(default_factory=dict)
    locked: dict = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        """Every parameter name, in order."""
        return list(self.nominal)

    def select(self, patterns: str | Iterable[str]) -> tuple[str, ...]:
        """The names matching ``patterns`` (names or globs such as ``*.mass``), in order.

        Raises:
            InputError: a pattern matches no parameter (with the closest names).
        """
        if isinstance(patterns, str):
            patterns = [patterns]
        chosen = set()
        for pattern in patterns:
            pattern = str(pattern).strip()
            matched = [name for name in self.nominal if fnmatch.fnmatchcase(name, pattern)]
            if not matched:
                raise InputError(self.unknown_message(pattern, self.names))
            chosen.update(matched)
        return tuple(name for name in self.nominal if name in chosen)

    def unknown_message(self, pattern: str, names: Iterable[str],
                        where: str | None = None) -> str:
        """One line saying that ``pattern`` matches none of ``names``, with the closest.

        ``where`` opens the line (default: the URDF file).
        """
        names = list(names)
        close = difflib.get_close_matches(pattern, names, n=3, cutoff=0.5)
        hint = (f"closest: {', '.join(close)}" if close else
                f"names look like {', '.join(names[:3])}, ..., {names[-1]}")
        where = self.chain.source if where is None else where
        return one_line(f"{where}: parameter '{pattern}' matches no number of the "
                        f"model ({self.chain.span}); {hint}")

    def non_physical(self, values: dict) -> str | None:
        """Why ``values`` (``{name: value}``, the rest nominal) make a link non-physical, or None.

        A link is physical when its mass is ≥ 0 and its inertia tensor is positive
        semi-definite with principal moments satisfying the triangle inequality
        (each ≤ the sum of the other two), within 1e-12 of the tensor's scale.
        """
        links = [part.link for body in self.chain.bodies for part in body.parts]
        for link in links:
            def value(name: str, link: str = link) -> float:
                key = f"{link}.{name}"
                return float(values.get(key, self.nominal[key]))

            mass = value("mass")
            if not mass >= 0.0:
                return f"link '{link}': mass {mass:g} kg is negative; give a mass >= 0"
            tensor = np.zeros((3, 3))
            for name, (r, c) in INERTIA_INDEX.items():
                tensor[r, c] = tensor[c, r] = value(f"inertia.{name}")
            moments = np.linalg.eigvalsh(tensor)
            slack = 1e-12 * max(float(np.abs(moments).max()), 1e-300)
            if moments[0] < -slack:
                return (f"link '{link}': inertia tensor is not positive semi-definite "
                        f"(principal moments {_moments(moments)}); give ixx..izz of a real body")
            if moments[2] > moments[0] + moments[1] + slack:
                return (f"link '{link}': principal moments {_moments(moments)} fail the triangle "
                        "inequality (the largest exceeds the sum of the others); give ixx..izz "
                        "of a real body")
        return None

    def values(self, names: Iterable[str]) -> np.ndarray:
        """The nominal values of ``names``, as a float64 array."""
        return np.array([self.nominal[name] for name in names], dtype=float)


def _moments(moments: np.ndarray) -> str:
    return ", ".join(f"{m:.6g}" for m in moments)


# Functions and constants an expression may use (their names in SymEngine are the same).
FUNCTIONS = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan}
CONSTANTS = {"pi": math.pi}

@dataclass(frozen=True)
class ParameterMap:
    """The inputs of a parametric model and the URDF numbers they set.

    Attributes:
        inputs: names of the entries of ``p``, in order.
        nominal: their nominal values.
        expressions: ``((URDF parameter, expression in the inputs), ...)``; empty when every
            input is itself a URDF parameter.
        source: the parameter file, or ``""``.
    """

    inputs: tuple
    nominal: tuple
    expressions: tuple = ()
    source: str = ""

    @classmethod
    def of_names(cls, space: ParameterSpace, names: Iterable[str]) -> ParameterMap:
        """Each of ``names`` (URDF parameters of ``space``) an input of its own."""
        names = tuple(names)
        return cls(names, tuple(float(v) for v in space.values(names)))

    @classmethod
    def chosen(cls, names: ParameterMap | Iterable[str], space: ParameterSpace | None,
               argument: str) -> tuple[ParameterMap, ParameterSpace]:
        """``names`` as a map (a map as it is; names each an input), and the space they are in.

        Args:
            names: a map, or names of URDF parameters of ``space``.
            space: the chain's parameters; None is refused, naming ``argument``
                (``"derive: names="``), since no names can be read without it.
        """
        if space is None:
            raise InputError(f"{argument} needs the chain's parameters as space= "
                             "(arm.parameter_space, or armdyn.urdf.parameter_space(chain, urdf))")
        return (names if isinstance(names, ParameterMap) else cls.of_names(space, names)), space

    @property
    def urdf_names(self) -> tuple:
        """The URDF parameters the inputs set."""
        return tuple(name for name, _ in self.expressions) if self.expressions else self.inputs

    def urdf_values(self, p: ArrayLike) -> dict[str, float]:
        """``{URDF parameter: value}`` at input values ``p`` (shape (k,))."""
        values = [float(v) for v in np.asarray(p, dtype=float).reshape(-1)]
        if not self.expressions:
            return dict(zip(self.inputs, values))
        scope = {**FUNCTIONS, **CONSTANTS, **dict(zip(self.inputs, values))}
        return {name: float(eval(compile(ast.parse(text, mode="eval"), name, "eval"),  # noqa: S307
                                 {"__builtins__": {}}, scope))
                for name, text in self.expressions}


# The ten inertial parameters of a body, Pinocchio's order.
INERTIAL_FIELDS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
# (row, column) of each rotational-inertia parameter (the 5th to the 10th).
INERTIAL_ENTRIES = ((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2))


def body_parameters(inertia: Inertia) -> np.ndarray:
    """A body's ten parameters :data:`INERTIAL_FIELDS` about its frame's origin (shape (10,))."""
    m, c = float(inertia.mass), np.asarray(inertia.com, dtype=float)
    about_origin = np.asarray(inertia.inertia, dtype=float) + m * (np.dot(c, c) * np.eye(3)
                                                                   - np.outer(c, c))
    return np.array([m, *(m * c), *(about_origin[r, k] for r, k in INERTIAL_ENTRIES)])


def parameter_names(chain: Chain, joint_columns: str | Iterable[str] = ()) -> list[str]:
    """Names of the columns: ``<link>.<field>`` per body, then ``<joint>.<kind>`` per kind."""
    names = [f"{body.links[0]}.{name}" for body in chain.bodies for name in INERTIAL_FIELDS]
    return names + [f"{joint}.{kind}" for kind in regressor_columns(joint_columns)
                    for joint in chain.joint_names]


