"""What a build makes: a small frozen :class:`BuildRequest`, and its cache key.

A request names one family of kernels of one chain: the model's M, C, g, τ and ddq; their
derivatives; a regressor Y (with joint columns, or only some columns kept); or the energy
regressors. Everything that builds, caches or loads kernels takes a request, and its
:attr:`~BuildRequest.key` is the name of the kernels in the memo and on disk.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import sys
import sysconfig

import numpy as np

from armdyn._version import __version__
from armdyn.chain import Chain, refuse_mimic
from armdyn.compiled.c_extension import wrapper_fingerprint
from armdyn.description import JointTerms, ParameterMap, ParameterSpace
from armdyn.errors import InputError

# Bump when generated code changes, so old cache entries are not reused.
CODEGEN_VERSION = "17"
BACKENDS = ("c", "llvm", "numpy")
# The families of kernels a request can name (each built apart, when first asked for, so that
# M, C, g and τ cost nothing more).
PARTS = ("model", "derivatives", "regressor", "energy")


@dataclasses.dataclass(frozen=True, eq=False)
class BuildRequest:
    """One family of kernels of one chain, as the build, the memo and the disk cache see it.

    Attributes:
        chain: the chain (``arm.chain``).
        backend: ``"c"``, ``"llvm"`` or ``"numpy"`` (already chosen).
        method: ``"fast"`` or ``"christoffel"`` (the model and its derivatives).
        part: one of :data:`PARTS`.
        joint_terms: armature and friction of the model and its derivatives, or None.
        space: the chain's parameters, with ``parameters``.
        parameters: the parametric model's :class:`~armdyn.urdf.parameter_map.ParameterMap`,
            or None.
        columns: the regressor's joint columns (kinds of
            :data:`armdyn.urdf.joint_terms.REGRESSOR_COLUMNS`).
        keep: indices of the regressor's columns computed, in order (None: all).
    """

    chain: Chain
    backend: str
    method: str = "fast"
    part: str = "model"
    joint_terms: JointTerms | None = None
    space: ParameterSpace | None = None
    parameters: ParameterMap | None = None
    columns: tuple = ()
    keep: tuple | None = None

    def __post_init__(self) -> None:
        # Every kernel models each joint as a coordinate: a mimic chain's model is built on
        # its independent joints (armdyn.compiled.mimic), and the other stages refuse it.
        refuse_mimic(self.chain, f"the compiled {self.part}")
        if self.parameters and self.space is None:
            raise InputError("BuildRequest: parameters= needs the chain's parameters as space= "
                             "(arm.parameter_space)")

    def derivatives(self) -> BuildRequest:
        """The derivative functions of this model (same method, terms and parameters)."""
        return dataclasses.replace(self, part="derivatives")

    def regressor(self, columns=(), keep=None) -> BuildRequest:
        """The regressor Y of this chain with these joint columns (and only ``keep``)."""
        return BuildRequest(self.chain, self.backend, part="regressor",
                            columns=tuple(columns),
                            keep=None if keep is None else tuple(int(c) for c in keep))

    def energy(self) -> BuildRequest:
        """The energy regressors y_T and y_V of this chain."""
        return BuildRequest(self.chain, self.backend, part="energy")

    @property
    def parameter_count(self) -> int:
        """Entries of ``p`` the kernels take (0: not a parametric model)."""
        return len(self.parameters.inputs) if self.parameters else 0

    @functools.cached_property
    def key(self) -> str:
        """The kernels' name in the memo and the disk cache (a SHA-256, hex)."""
        return _cache_key(self)

    def __getstate__(self) -> dict:
        """Pickled without its key: the other side computes its own (its wrapper, flags)."""
        return {k: v for k, v in self.__dict__.items() if k != "key"}

    def describe(self) -> str:
        """What the build makes, for progress lines: ``"ur5 (6 joints)"``."""
        return f"{self.chain.robot_name} ({self.chain.dof} joints)"


def chain_fingerprint(chain: Chain) -> str:
    """A hash of every number and name the dynamics depend on."""
    digest = hashlib.sha256()

    def add(value):
        if isinstance(value, np.ndarray):
            digest.update(np.ascontiguousarray(value, dtype=float).tobytes())
        else:
            digest.update(repr(value).encode())
        digest.update(b"|")

    add(chain.base_rotation)
    add(chain.base_translation)
    add(chain.gravity)
    for joint, body in zip(chain.joints, chain.bodies):
        for value in (joint.name, joint.type, joint.origin_rotation, joint.origin_translation,
                      joint.axis, body.inertia.mass, body.inertia.com, body.inertia.inertia):
            add(value)
    return digest.hexdigest()


def _terms(request: BuildRequest):
    """What, besides the part, sets the kernels: joint terms, or the regressor's columns."""
    if request.part == "regressor":
        return request.columns, request.keep
    return request.joint_terms


def _cache_key(request: BuildRequest) -> str:
    chain, backend, parameters = request.chain, request.backend, request.parameters
    text = (f"{chain_fingerprint(chain)}|{backend}|{request.method}|{__version__}|"
            f"{CODEGEN_VERSION}|{sys.implementation.cache_tag}|{sysconfig.get_platform()}")
    if backend == "c":  # the wrapper (and NumPy's C API) the extension was built with
        text += f"|{wrapper_fingerprint()}"
    terms = _terms(request)
    if request.part != "model" or terms:
        text += f"|{request.part}" + (f"|{terms!r}" if terms else "")
    space = request.space
    if parameters and space is not None:  # (a space always comes with parameters)
        # The names; the links one by one (the parametric model folds them again); what the
        # chain does not hold: inertial frames, locked joints' axes.
        extra = [list(parameters.inputs), [list(e) for e in parameters.expressions],
                 [[_link_key(link) for link in body.parts] for body in chain.bodies],
                 sorted((k, v.tolist()) for k, v in space.inertial_rotations.items()),
                 sorted((k, v.type, v.axis.tolist()) for k, v in space.locked.items())]
        text += "|" + json.dumps(extra)
    return hashlib.sha256(text.encode()).hexdigest()


def _link_key(link) -> list:
    """A link of a body as plain data (floats exact through repr)."""
    own = link.inertia
    return [link.link, link.joint, link.parent, repr(link.origin_rotation.tolist()),
            repr(link.origin_translation.tolist()), repr(float(own.mass)),
            repr(own.com.tolist()), repr(own.inertia.tolist())]
