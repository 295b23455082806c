"""The user-facing arm: a chain plus lazily derived and compiled dynamics.

:class:`Arm` is built by :func:`armdyn.loading.load_urdf` / :func:`~armdyn.loading.load_urdf_string`
(also importable from here and from ``armdyn``).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Mapping, Sequence
from typing import Any, Union

import numpy as np

from armdyn.chain import PLANAR_BASE, Chain, link_frames
from armdyn.compiled.base_parameters import BaseParameters, base_parameters
from armdyn.compiled.build import compile_dynamics, open_regressors
from armdyn.compiled.dynamics import Dynamics, ParametricDynamics
from armdyn.compiled.floating import FloatingDynamics, floating_dynamics, virtual_chain
from armdyn.compiled.floating_regressors import (
    FloatingRegressors,
    floating_parameters,
    refuse_joint_columns,
)
from armdyn.compiled.mimic import MimicDynamics
from armdyn.compiled.regressors import Regressors
from armdyn.description import (
    JointTerms,
    ParameterMap,
    ParameterSpace,
    body_parameters,
    parameter_names,
)
from armdyn.errors import InputError, one_line
from armdyn.methods import check_method
from armdyn.urdf import parse_xml
from armdyn.urdf.joint_terms import joint_terms, left_out_note
from armdyn.urdf.parameter_map import read_parameter_file
from armdyn.urdf.parameters import parameter_space
from armdyn.urdf.payload import payload_urdf

# What ``parameters=`` takes: a map, a TOML file, or names and globs (one comma-separated str).
Parameters = Union[ParameterMap, str, "os.PathLike[str]", Sequence[str], None]
# What ``joint_terms=`` takes: JointTerms, kind names (``"viscous,coulomb"``), or
# ``{kind: values or "urdf"}``.
JointTermsChoice = Union[JointTerms, str, Sequence[str], Mapping[str, Any], None]
# What ``dynamics()`` returns: the plain model, or one whose functions take ``p``.
Model = Union[Dynamics, ParametricDynamics, FloatingDynamics, MimicDynamics]


class ChainViews:
    """The numbers and names of an arm that are views of its chain (``chain``) and bytes."""

    chain: Chain
    urdf_bytes: bytes

    @property
    def joint_names(self) -> list[str]:
        """Coordinate order: one per actuated chain joint, base to tip."""
        return self.chain.joint_names

    @property
    def dof(self) -> int:
        """Number of actuated chain joints (a fixed base: the coordinates of q)."""
        return self.chain.dof

    @property
    def root_joint(self) -> str:
        """``"fixed"`` or ``"free-flyer"`` (the base floats: see :attr:`nq`, :attr:`nv`)."""
        return self.chain.root_joint

    @property
    def nq(self) -> int:
        """Entries of q: n (fixed base), n + 7 for a free flyer ([x, y, z, qx, qy, qz, qw, …])."""
        return self.chain.nq

    @property
    def nv(self) -> int:
        """Entries of v, τ, ddq: n (fixed base), n + 6 for a free flyer ([linear, angular, …])."""
        return self.chain.nv

    @property
    def frames(self) -> list[str]:
        """Every link of the URDF, in the file's order: the names frame functions take.

        Links merged into a moving body (by fixed joints, or behind joints off the chain locked
        at 0: ``tool0``, a gripper's fingers) and links fixed to the world are frames too.
        """
        return [frame.name for frame in link_frames(self.chain)]

    @property
    def mass(self) -> float:
        """The mass that moves with the chain, kg (links fixed to the world do not count)."""
        return self.chain.total_mass

    @property
    def source(self) -> str:
        """The URDF file the chain was read from (the chain's ``source``)."""
        return self.chain.source

    @property
    def urdf_sha256(self) -> str:
        """SHA-256 of ``urdf_bytes``, as a hex string."""
        return hashlib.sha256(self.urdf_bytes).hexdigest()


class Arm(ChainViews):
    """A robot loaded from URDF: a serial arm or a kinematic tree, on a fixed or floating base.

    Attributes:
        chain: the kinematic chain (:class:`armdyn.chain.Chain`).
        urdf_bytes: the URDF exactly as read (used for cache keys and reports).
        file_joint_terms: ``{"armature": values}`` of the joint-terms file loaded with it
            (empty: none), used where a model asks for armature.
        allow_nonphysical: whether it was loaded with ``allow_nonphysical=True`` (its URDF
            is read again that way wherever armdyn edits and reloads it).
    """

    def __init__(self, chain: Chain, urdf_bytes: bytes,
                 file_joint_terms: dict[str, Any] | None = None, document: Any = None,
                 allow_nonphysical: bool = False) -> None:
        self.chain = chain
        self.urdf_bytes = urdf_bytes
        self.file_joint_terms = file_joint_terms or {}
        self._document = document
        self.allow_nonphysical = allow_nonphysical
        self._dynamics: dict[tuple, Model] = {}
        self._regressors: dict[str | None, Regressors | FloatingRegressors] = {}
        self._space: ParameterSpace | None = None

    def __getstate__(self) -> dict[str, Any]:
        # lxml's tree does not pickle: a copy parses the bytes again when it is first read.
        return {**self.__dict__, "_document": None}

    @property
    def urdf_document(self) -> Any:
        """The URDF as parsed (safely), once for every reader of this arm; not to be modified.

        The parse of the import when the chain was read now, else parsed on first use (a
        chain from the cache was not).
        """
        if self._document is None:
            self._document = parse_xml(self.urdf_bytes, self.source)
        return self._document

    def dynamics(self, backend: str | None = None, method: str = "fast",
                 parameters: Parameters = None,
                 joint_terms: JointTermsChoice = None) -> Model:
        """Compiled M, C, g, tau and forward dynamics (derived on first use, cached on disk).

        Args:
            backend: ``"c"`` (compiled with the system C compiler), ``"llvm"`` (SymEngine's
                LLVM), ``"numpy"``, or ``None`` for the fastest available.
            method: ``"fast"`` or ``"christoffel"`` (see
                :func:`armdyn.compiled.build.compile_dynamics`; both give the same M, C, g, τ).
            parameters: names or glob patterns of URDF numbers kept as symbols
                (``["*.mass", "gravity.*", "joint3.origin.z"]``, see
                :mod:`armdyn.urdf.parameters`), or a TOML parameter file (see
                :meth:`parameter_map`): the result is a
                :class:`~armdyn.compiled.dynamics.ParametricDynamics` whose functions take
                their values as ``p``. None or empty: every number is the URDF's.
            joint_terms: armature, viscous and Coulomb friction in the model (default none,
                rigid bodies only, like Pinocchio's ``rnea``): M + diag(Ia) and
                τ + Ia ddq + fv dq + fc sign(dq), sign(0) = 0. Kind names
                (``"viscous,coulomb"``) take the URDF's ``<dynamics damping friction>``;
                ``{kind: values}`` gives them (``{"armature": [0.1] * 6, "viscous": "urdf"}``,
                see :func:`armdyn.urdf.joint_terms.joint_terms`); ``"armature"`` takes the
                joint-terms file given to :func:`load_urdf`.

        Raises:
            InputError: a name or pattern matches no parameter (with the closest names), or a
                bad joint term.
        """
        if self.chain.floating:
            return self._floating_dynamics(backend, method, parameters, joint_terms)
        empty = parameters is None or (not parameters and isinstance(
            parameters, (str, list, tuple, set, frozenset)))  # not 0 or False: refused below
        chosen = None if empty else self.parameter_map(parameters)
        terms = self.joint_terms(joint_terms) or None
        key = (backend, method, chosen, terms)
        if key not in self._dynamics:
            self._dynamics[key] = compile_dynamics(
                self.chain, backend=backend, method=method,
                space=self.parameter_space if chosen else None, parameters=chosen,
                joint_terms=terms)
        return self._dynamics[key]

    def _floating_dynamics(self, backend: str | None, method: str, parameters: Parameters,
                           joint_terms: JointTermsChoice) -> Model:
        """The free-flyer model (:mod:`armdyn.compiled.floating`) on the virtual chain's."""
        if method == "christoffel":
            raise InputError("method='christoffel' with a floating base: Christoffel symbols "
                             "do not apply to the base's velocities (quasi-velocities in its own "
                             "frame); use method='fast' (the recursive algorithms)")
        check_method(method)
        if parameters or joint_terms:
            raise InputError("a floating base (root_joint='free-flyer') has no parametric model "
                             "and no joint terms yet; load the arm with root_joint='fixed' for "
                             "parameters= or joint_terms=")
        if self.chain.root_joint == PLANAR_BASE and np.any(self.chain.gravity[:2]):
            raise InputError(f"root_joint='planar' with gravity {self.chain.gravity.tolist()}: "
                             "a planar base moves in the x-y plane, so gravity must be along z")
        key = ("floating", backend, method)
        if key not in self._dynamics:
            inner = compile_dynamics(virtual_chain(self.chain), backend=backend, method=method)
            self._dynamics[key] = floating_dynamics(self.chain, inner)
        return self._dynamics[key]

    def with_payload(self, frame: str, mass: float, com: Sequence[float] = (0.0, 0.0, 0.0),
                     inertia: Any = None, name: str | None = None) -> Arm:
        """A new arm holding a payload rigidly at a frame (a gripper holding a part).

        The payload becomes a link of the URDF (``name``, default ``"<frame>_payload"``) on a
        fixed joint ``"<name>_joint"`` at the frame, merged into the frame's body as every
        fixed link is, so it is a frame itself, its numbers are parameters
        (``"<name>.mass"``) and the new arm's ``urdf_bytes`` say what it holds. As
        Pinocchio's ``appendBodyToJoint`` with the payload placed at the frame.

        Args:
            frame: a link name (:attr:`frames`).
            mass: kg, finite and > 0.
            com: the payload's centre of mass in the frame's axes, from its origin, m.
            inertia: its rotational inertia about ``com`` in the frame's axes, kg·m²: a
                symmetric positive semi-definite (3, 3), or (ixx, iyy, izz); None: a point
                mass.
            name: the payload link's name.

        On a floating base the new arm floats the same way (its ``root_joint``); a payload on
        the root link joins the base body.

        Raises:
            FrameNotFoundError: an unknown frame; InputError: a bad mass, com, inertia or a
                name the URDF already has.
        """
        data, link = payload_urdf(self.urdf_bytes, self.source, self.frames, self.joint_names,
                                  frame, mass, com, inertia, name)
        chain = self.chain  # the same joints again: a tree's end links, else the chain's tip
        tip, tips = (None, list(chain.tips)) if chain.tips else (chain.tip, None)
        # deferred: armdyn.loading imports this module (a cycle)
        from armdyn.loading import load_urdf_string

        # on the same root joint: a payload on a floating base's root link joins the base body
        arm = load_urdf_string(data, chain.base, tip, f"{self.source} + {link}", tips,
                               root_joint=chain.root_joint,
                               allow_nonphysical=self.allow_nonphysical, mimic=chain.mimic)
        arm.file_joint_terms = self.file_joint_terms
        return arm

    def joint_terms(self, choice: JointTermsChoice) -> JointTerms:
        """The :class:`~armdyn.urdf.joint_terms.JointTerms` of a choice (see :meth:`dynamics`)."""
        if not choice or isinstance(choice, JointTerms):
            return joint_terms(self.chain, self.urdf_bytes, choice)
        return joint_terms(self.chain, self.urdf_bytes, choice, self.file_joint_terms,
                           self.urdf_document)

    def left_out_note(self, terms: JointTerms | None = None,
                      how: str = 'arm.dynamics(joint_terms="viscous,coulomb")') -> str | None:
        """The line naming the URDF's ``<dynamics>`` values a model leaves out, or None.

        ``terms``: the model's joint terms (None: rigid bodies only); the line ends with
        ``how`` to add them (see :func:`armdyn.urdf.joint_terms.left_out_note`).
        """
        return left_out_note(self.chain, self.urdf_bytes, terms, how, self.urdf_document)

    def inertial_parameters(self, joint_terms: JointTermsChoice = None,
                            offset: bool = False) -> tuple[np.ndarray, list[str]]:
        """The parameters π of the regressor, with Y @ π = τ, and their names.

        Args:
            joint_terms: as for :meth:`dynamics`: their values follow the bodies' (armature,
                viscous, Coulomb, in that order, one per joint each).
            offset: append a zero torque offset per joint (the regressor's ``"offset"``).

        Returns:
            (π of shape (10 n + …,), names): per body, about its joint frame's origin,
            ``<link>.m, .mx, .my, .mz`` (m c), ``.Ixx, .Ixy, .Iyy, .Ixz, .Iyz, .Izz`` (the
            inertia about the origin, Pinocchio's order); then ``<joint>.armature`` … . A
            floating base's body first (10 (n + 1) parameters: the root link's, about its
            origin, as Pinocchio's free-flyer joint 1); no joint terms for it yet.
        """
        if self.chain.floating:
            refuse_joint_columns(joint_terms or offset, "inertial_parameters")
            return floating_parameters(self.chain)
        terms = self.joint_terms(joint_terms)
        values = [body_parameters(body.inertia) for body in self.chain.bodies]
        values += [np.asarray(getattr(terms, kind), dtype=float) for kind in terms.kinds]
        columns = (*terms.kinds, "offset") if offset else terms.kinds
        if offset:
            values.append(np.zeros(self.dof))
        return np.concatenate(values), parameter_names(self.chain, columns)

    def base_parameters(self, joint_terms: JointTermsChoice = None, offset: bool = False,
                        backend: str | None = None) -> BaseParameters:
        """The base parameters β = K π, the identifiable combinations of the inertial ones.

        Args:
            joint_terms: as for :meth:`dynamics`: their columns (and values) join the bodies'.
            offset: a torque-offset column per joint too.
            backend: the regressor's backend (None: the fastest available). Only the
                regressor is compiled, not the model's M, C, g and τ.

        Returns:
            a :class:`~armdyn.compiled.base_parameters.BaseParameters`: ``.names``, ``.count``,
            ``.matrix`` (K), ``.relations`` (SymPy), ``.regressor(q, dq, ddq)`` (Y_b),
            ``.no_effect``, ``.values`` (β).
        """
        if self.chain.floating:  # on the virtual chain's regressors
            refuse_joint_columns(joint_terms or offset, "base_parameters")
            if backend not in self._regressors:
                self._regressors[backend] = FloatingRegressors(
                    self.chain, open_regressors(virtual_chain(self.chain), backend))
            return base_parameters(self._regressors[backend], *floating_parameters(self.chain))
        terms = self.joint_terms(joint_terms)
        pi, names = self.inertial_parameters(terms, offset)
        columns = (*terms.kinds, "offset") if offset else terms.kinds
        if backend not in self._regressors:
            self._regressors[backend] = open_regressors(self.chain, backend)
        return base_parameters(self._regressors[backend], pi, names, columns)

    def parameter_map(self, parameters: Parameters) -> ParameterMap:
        """What ``parameters`` chooses: names and globs, a TOML parameter file, or a map.

        Args:
            parameters: a :class:`~armdyn.urdf.parameter_map.ParameterMap`; a path (``str`` or
                ``os.PathLike``) of a ``.toml`` parameter file; or names and glob patterns of
                URDF parameters (a list, or one string, comma-separated).

        Raises:
            InputError: an unknown name (with the closest names), or a bad parameter file.
        """
        if isinstance(parameters, ParameterMap):
            return parameters
        if isinstance(parameters, os.PathLike) or (isinstance(parameters, str) and (
                parameters.strip().endswith(".toml") or os.path.isfile(parameters))):
            return read_parameter_file(parameters, self.parameter_space)
        if isinstance(parameters, str):
            parameters = [part for part in parameters.split(",") if part.strip()]
        if not isinstance(parameters, (list, tuple, set, frozenset)) or not all(
                isinstance(name, str) for name in parameters):
            raise InputError(one_line(
                f"parameters={parameters!r:.60}: give names or glob patterns of URDF parameters "
                "(a list of str, or one comma-separated str), the path of a .toml parameter "
                "file, or a ParameterMap"))
        return ParameterMap.of_names(self.parameter_space, self.parameter_space.select(parameters))

    @property
    def parameter_space(self) -> ParameterSpace:
        """Every number of the URDF that enters the dynamics, by name, with its value."""
        if self._space is None:
            self._space = parameter_space(self.chain, self.urdf_bytes, self.urdf_document)
        return self._space

    def __repr__(self) -> str:
        return (f"Arm({self.chain.robot_name!r}, {self.dof} dof, base={self.chain.base!r}, "
                f"tip={self.chain.tip!r})")


def __getattr__(name: str) -> Any:
    """``armdyn.arm.load_urdf`` and the other names of :mod:`armdyn.loading`, as before."""
    if name in ("CHAIN_FORMAT", "ROOT_JOINTS", "load_urdf", "load_urdf_string"):
        # deferred: armdyn.loading imports this module (a cycle)
        import armdyn.loading

        return getattr(armdyn.loading, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
