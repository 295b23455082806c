"""The user-facing arm: a chain plus lazily derived and compiled dynamics."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any, Union

import numpy as np

from armdyn import errors
from armdyn._files import atomic_write, cache_dir, cache_writable
from armdyn._version import __version__
from armdyn.chain import (
    PLANAR_BASE,
    Chain,
    chain_from_dict,
    chain_to_dict,
    link_frames,
    refuse_floating,
)
from armdyn.chain import ROOT_JOINTS as CHAIN_ROOT_JOINTS
from armdyn.compiled.base_parameters import BaseParameters, base_parameters
from armdyn.compiled.build import compile_dynamics, open_regressors
from armdyn.compiled.dynamics import Dynamics, ParametricDynamics
from armdyn.compiled.floating import FloatingDynamics, floating_dynamics, virtual_chain
from armdyn.compiled.regressors import Regressors
from armdyn.description import (
    JointTerms,
    ParameterMap,
    ParameterSpace,
    body_parameters,
    parameter_names,
)
from armdyn.errors import ArmdynWarning, FrameNotFoundError, InputError, URDFError, one_line
from armdyn.methods import check_method
from armdyn.urdf import blame_argument, chain_and_document, parse_xml, read_urdf_bytes
from armdyn.urdf.build import check_root_joint
from armdyn.urdf.checks import allowing_nonphysical
from armdyn.urdf.joint_terms import joint_terms, left_out_note
from armdyn.urdf.joint_terms_file import read_joint_terms_file
from armdyn.urdf.parameter_map import read_parameter_file
from armdyn.urdf.parameters import parameter_space

# What ``parameters=`` takes: a map, a TOML file, or names and globs (one comma-separated str).
Parameters = Union[ParameterMap, str, "os.PathLike[str]", Sequence[str], None]
# What ``joint_terms=`` takes: JointTerms, kind names (``"viscous,coulomb"``), or
# ``{kind: values or "urdf"}``.
JointTermsChoice = Union[JointTerms, str, Sequence[str], Mapping[str, Any], None]
# What ``dynamics()`` returns: the plain model, or one whose functions take ``p``.
Model = Union[Dynamics, ParametricDynamics, FloatingDynamics]

# The ``root_joint`` names load_urdf takes: how the base link is attached to the world.
# How the base link is attached to the world: held still, or floating as Pinocchio's
# JointModelFreeFlyer / JointModelPlanar.
ROOT_JOINTS = tuple(CHAIN_ROOT_JOINTS)

# Bump when the chain's JSON form or the URDF import changes, so cached chains are re-read.
CHAIN_FORMAT = 5  # 4: kinematic trees (parents, tips; whole tree by default); 5: root_joint


class Arm:
    """A serial arm loaded from URDF.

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
        self._regressors: dict[str | None, Regressors] = {}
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

        Raises:
            FrameNotFoundError: an unknown frame; InputError: a bad mass, com, inertia or a
                name the URDF already has.
        """
        if not isinstance(frame, str) or frame not in self.frames:
            raise FrameNotFoundError(frame, self.frames)
        link = f"{frame}_payload" if name is None else name
        joint = f"{link}_joint"
        if not isinstance(link, str) or not link.strip() or link in self.frames or (
                joint in self.joint_names):
            raise InputError(one_line(f"with_payload: name={link!r}: the URDF has that link "
                                      "(or its joint); give another name"))
        try:
            mass_value = float(mass)
            centre = np.asarray(com, dtype=float)
            tensor = (np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float))
        except (TypeError, ValueError) as exc:
            raise InputError(one_line(f"with_payload: {exc}; give numbers (mass kg, com m, "
                                      "inertia kg·m²)")) from None
        if not (math.isfinite(mass_value) and mass_value > 0):
            raise InputError(f"with_payload: mass={mass!r}: give a finite mass > 0 kg")
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise InputError(one_line(f"with_payload: com={com!r:.60}: give (x, y, z), finite, "
                                      "m in the frame's axes"))
        if tensor.shape == (3,):
            tensor = np.diag(tensor)
        if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)) or not np.array_equal(
                tensor, tensor.T) or np.linalg.eigvalsh(tensor).min() < -1e-12 * max(
                1.0, float(np.abs(tensor).max())):
            raise InputError(one_line(f"with_payload: inertia={inertia!r:.80}: give a finite "
                                      "symmetric positive semi-definite (3, 3) about the "
                                      "centre of mass, or (ixx, iyy, izz), kg·m²"))
        number = repr
        xyz = " ".join(number(float(x)) for x in centre)
        moments = " ".join(f'{key}="{number(float(tensor[i, j]))}"' for key, i, j in (
            ("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
            ("izz", 2, 2)))
        text = (f'  <link name="{link}">\n    <inertial>\n      <origin xyz="{xyz}" rpy="0 0 0"/>'
                f'\n      <mass value="{number(mass_value)}"/>\n      <inertia {moments}/>\n'
                f'    </inertial>\n  </link>\n  <joint name="{joint}" type="fixed">\n'
                f'    <parent link="{frame}"/>\n    <child link="{link}"/>\n'
                '    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n')
        end = self.urdf_bytes.rfind(b"</robot>")
        if end < 0:  # pragma: no cover - every URDF read has its </robot>
            raise InputError(f"{self.source}: no </robot> to add the payload before")
        data = self.urdf_bytes[:end] + text.encode() + self.urdf_bytes[end:]
        source = f"{self.source} + {link}"
        chain = self.chain  # the same joints again: a tree's end links, else the chain's tip
        tip, tips = (None, list(chain.tips)) if chain.tips else (chain.tip, None)
        refuse_floating(chain, "with_payload")
        parsed = _chain(data, chain.base, tip, source, tips, self.allow_nonphysical)
        return Arm(parsed[0], data, self.file_joint_terms, parsed[3],
                   allow_nonphysical=self.allow_nonphysical)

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
            inertia about the origin, Pinocchio's order); then ``<joint>.armature`` … .
        """
        refuse_floating(self.chain, "inertial_parameters")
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
        refuse_floating(self.chain, "base_parameters")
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


def load_urdf(path: str | os.PathLike | IO, base: str | None = None, tip: str | None = None,
              xacro_args: dict[str, str] | None = None,
              joint_terms_file: str | os.PathLike[str] | None = None,
              tips: Sequence[str] | None = None, *,
              root_joint: str = "fixed", allow_nonphysical: bool = False) -> Arm:
    """Load the robot of a URDF (or ``.xacro``) file below ``base`` (default: root).

    Args:
        path: the URDF or ``.xacro`` file, or an open file object (text or binary) of a URDF.
            URDF text itself goes to :func:`load_urdf_string`.
        base: link whose frame is fixed; default the URDF's root link.
        tip: last link of one chain, every actuated joint off it locked at 0; default: every
            actuated joint below ``base`` (the whole kinematic tree).
        tips: end links of several chains, their union modelled (the rest locked at 0); not
            together with ``tip``.
        xacro_args: ``{name: value}`` arguments of a ``.xacro`` file.
        joint_terms_file: a joint-terms file (TOML, :mod:`armdyn.urdf.joint_terms_file`) with
            the armature URDF has no tag for, as ``armdyn identify`` writes beside its URDF.
        root_joint: ``"fixed"`` (default: the base does not move) or ``"free-flyer"``: the
            URDF's root link floats, with Pinocchio's conventions (``JointModelFreeFlyer``):
            q = [x, y, z, qx, qy, qz, qw, joints…] (nq = n + 7), v = [linear, angular
            velocity of the base in the base frame, dq] (nv = n + 6), M of nv × nv, τ and
            ddq of nv entries (the base's wrench and acceleration first); ``"planar"``: it
            moves in the x-y plane (``JointModelPlanar``: q = [x, y, cos θ, sin θ, …],
            v = [vx, vy, ω, …]).
        allow_nonphysical: model a link whose mass is negative or whose inertia is not
            positive semi-definite or breaks the triangle inequality, with the numbers as
            given (a :class:`~armdyn.errors.NonPhysicalWarning` per link), as Pinocchio
            does; by default such a link is refused where the chain moves.

    Raises:
        armdyn.errors.URDFError: for any URDF that would not give a correct model.
        armdyn.errors.InputError: ``path`` is URDF text, not a path; a bad joint-terms file;
            an unknown ``root_joint``, or a floating base with a ``base`` not the root link.
    """
    check_root_joint(root_joint)
    if joint_terms_file is not None:
        arm = load_urdf(path, base, tip, xacro_args, tips=tips, root_joint=root_joint,
                        allow_nonphysical=allow_nonphysical)
        arm.file_joint_terms = read_joint_terms_file(joint_terms_file, arm.chain)
        return arm
    if hasattr(path, "read"):
        return load_urdf_string(path.read(), base, tip, source=str(getattr(path, "name",
                                                                           "<file>")),
                                tips=tips, root_joint=root_joint,
                                allow_nonphysical=allow_nonphysical)
    if not isinstance(path, (str, bytes, bytearray, os.PathLike)):
        raise InputError(one_line(f"load_urdf: got {type(path).__name__} ({path!r:.40}); give "
                                  "the path (str or os.PathLike) of a URDF or .xacro file, or "
                                  "an open file (URDF text: armdyn.load_urdf_string)"))
    _refuse_text(path)
    data = read_urdf_bytes(path, xacro_args)
    source = str(Path(path))
    try:
        return Arm(*_chain(data, base, tip, source, tips, allow_nonphysical, root_joint),
                   allow_nonphysical=allow_nonphysical)
    except URDFError as exc:
        blamed = blame_argument(exc, xacro_args) if source.endswith(".xacro") else None
        if blamed is None:
            raise
        raise blamed from exc


def load_urdf_string(text: str | bytes, base: str | None = None, tip: str | None = None,
                     source: str = "<string>", tips: Sequence[str] | None = None, *,
                     root_joint: str = "fixed", allow_nonphysical: bool = False) -> Arm:
    """Load the robot of a URDF given as text or bytes (not a path), below ``base``.

    The arguments and errors are those of :func:`armdyn.urdf.chain_from_string`; ``source``
    names the URDF in messages and reports (default ``"<string>"``); ``root_joint`` and
    ``allow_nonphysical`` are those of :func:`load_urdf`.
    """
    check_root_joint(root_joint)
    if not isinstance(text, (str, bytes, bytearray, memoryview)):
        raise InputError(one_line(f"load_urdf_string: got {type(text).__name__} "
                                  f"({text!r:.40}); give the URDF as str or bytes (a path: "
                                  "armdyn.load_urdf)"))
    data = text.encode() if isinstance(text, str) else bytes(text)
    return Arm(*_chain(data, base, tip, source, tips, allow_nonphysical, root_joint),
               allow_nonphysical=allow_nonphysical)


def _refuse_text(path: object) -> None:
    """An :class:`InputError` for URDF text (or bytes) given where a path is expected."""
    if isinstance(path, (bytes, bytearray)):
        text = path.decode(errors="replace")
    elif isinstance(path, str) and path.lstrip().startswith("<"):
        text = path
    else:
        return
    start = one_line(" ".join(text.split())[:40])
    raise InputError(f"load_urdf: got URDF text ('{start}...'), not a path; pass text or "
                     "bytes to armdyn.load_urdf_string(text)")


def _chain(data: bytes, base: str | None, tip: str | None, source: str,
           tips: Sequence[str] | None = None, allow_nonphysical: bool = False,
           root_joint: str = "fixed") -> tuple[Chain, bytes, None, Any]:
    """An Arm's arguments: the chain, the bytes, no joint-terms file, the document if parsed.

    The chain comes from the model cache when these bytes were read before (then the document
    is None: parsed on first use); else from the import, whose parse travels with it.

    Parsing needs yourdfpy, whose import (of trimesh) alone takes about 0.5 s; a cached
    load reads the chain back from JSON instead (checked against its checksum). Warnings of
    the first load are replayed.
    """
    root = cache_dir()
    # deferred: importlib.metadata costs ~20 ms at start-up, needed only on a chain-cache load
    from importlib.metadata import PackageNotFoundError, version

    try:
        parser = version("yourdfpy")
    except PackageNotFoundError:  # pragma: no cover - a declared dependency
        parser = "?"
    tips = [tips] if isinstance(tips, str) else (None if tips is None else list(tips))
    key = hashlib.sha256(json.dumps([hashlib.sha256(data).hexdigest(), base, tip, __version__,
                                     parser, CHAIN_FORMAT]
                                    + ([tips] if tips is not None else [])
                                    + (["allow_nonphysical"] if allow_nonphysical else [])
                                    + ([root_joint] if root_joint != "fixed" else [])
                                    ).encode()).hexdigest()
    entry = root / "chains" / f"{key}.json" if root is not None else None
    if entry is not None and entry.exists():
        try:
            stored = json.loads(entry.read_text())
            body = json.dumps(stored["chain"], sort_keys=True)
            if stored["checksum"] != hashlib.sha256(body.encode()).hexdigest():
                raise ValueError("checksum mismatch")
            chain = dataclasses.replace(chain_from_dict(stored["chain"]), source=source)
            kinds = stored.get("categories") or ["ArmdynWarning"] * len(stored["warnings"])
            for message, kind in zip(stored["warnings"], kinds):
                warnings.warn(message.replace(stored["source"], source), _warning_class(kind),
                              stacklevel=3)
            return chain, data, None, None
        except Exception:  # a corrupt or edited entry: parse again, and overwrite it below
            pass
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with allowing_nonphysical(allow_nonphysical):
            chain, parsed = chain_and_document(data, base=base, tip=tip, source=source,
                                               tips=tips, root_joint=root_joint)
    for warning in caught:
        warnings.warn_explicit(warning.message, warning.category, warning.filename,
                               warning.lineno)
    if entry is not None and cache_writable(entry.parent):
        document = chain_to_dict(chain)
        ours = [w for w in caught if issubclass(w.category, ArmdynWarning)]
        stored = {"source": source, "warnings": [str(w.message) for w in ours],
                  "categories": [w.category.__name__ for w in ours], "chain": document,
                  "checksum": hashlib.sha256(
                      json.dumps(document, sort_keys=True).encode()).hexdigest()}
        atomic_write(entry, json.dumps(stored))
    return chain, data, None, parsed


def _warning_class(name: str) -> type[Warning]:
    """The armdyn warning class of that name (a cached chain's warnings are replayed as such)."""
    kind = getattr(errors, name, None)
    return kind if isinstance(kind, type) and issubclass(kind, ArmdynWarning) else ArmdynWarning
