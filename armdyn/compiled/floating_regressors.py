"""The regressor of a floating base: Y(q, v, a) with Y π = τ, nv rows, the base body included.

τ is linear in the bodies' parameters, and a floating base's τ is the virtual chain's
(:mod:`armdyn.compiled.floating`) at the mapped state, τ(q, v, a) = τ_virtual(0, v, a − c(v) −
[g_B; 0]); so is Y, of the virtual chain's regressor at that state, without the columns of its
massless virtual bodies (five for a free flyer, two for a planar base): the base body's ten
parameters first (about the root link's origin, in its frame), then each body's, as
Pinocchio's ``computeJointTorqueRegressor`` of the ``JointModelFreeFlyer`` model (whose joint 1
carries the root link's inertia; a fixed base's root link is the world's and has no columns).

:class:`FloatingRegressor` is the model's method (a mixin of
:class:`~armdyn.compiled.floating.FloatingDynamics`); :class:`FloatingRegressors` is the same
on the virtual chain's regressors alone (no M, C, g, τ compiled), what
:meth:`armdyn.Arm.base_parameters` uses, with the random floating states the base-parameter
engine stacks.
"""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np

from armdyn.chain import PLANAR_BASE, ROOT_JOINTS, Chain
from armdyn.compiled.floating_state import virtual_chain
from armdyn.compiled.regressors import Regressors
from armdyn.description import INERTIAL_FIELDS, body_parameters, parameter_names
from armdyn.errors import InputError

__all__ = ["FloatingRegressor", "FloatingRegressors", "floating_parameters",
           "refuse_joint_columns", "virtual_columns"]


def virtual_columns(chain: Chain) -> int:
    """The virtual chain's regressor columns that are not the floating chain's (massless)."""
    return 10 * (ROOT_JOINTS[chain.root_joint][1] - 1)


def floating_parameters(chain: Chain) -> tuple[np.ndarray, list[str]]:
    """(π, names) of a floating chain's regressor: the base body's ten, then each body's.

    The base body (``chain.base_inertia``: the root link and what is fixed to it) about the
    root link's origin, in its frame, named ``<root link>.m`` …
    """
    base = chain.base_inertia
    if base is None:
        raise InputError(f"{chain.source}: a floating chain without its base body's mass "
                         "properties (chain.base_inertia); load it with load_urdf")
    values = [body_parameters(base)] + [body_parameters(body.inertia) for body in chain.bodies]
    names = [f"{chain.root}.{name}" for name in INERTIAL_FIELDS] + parameter_names(chain)
    return np.concatenate(values), names


def refuse_joint_columns(columns, what: str = "regressor") -> None:
    """Joint columns (armature, friction, offset) of a floating base: not modelled yet."""
    if columns:
        raise InputError(f"{what}: joint columns ({columns!r:.40}) of a floating base are not "
                         "modelled yet; leave them out (the bodies' columns only)")


class FloatingRegressor:
    """``regressor(q, v, ddq)`` of a floating model (its ``_states``, state maps and model)."""

    model: Any
    chain: Chain
    _KV: int

    def regressor(self, q, v, ddq, columns=None, out=None):
        """Y(q, v, ddq) with Y @ π = τ, shape (nv, 10 (n + 1)) or (N, nv, 10 (n + 1)).

        π is :meth:`armdyn.Arm.inertial_parameters`: the base body's ten parameters, then each
        body's (Pinocchio's ``computeJointTorqueRegressor`` with a free flyer). q, v, ddq as
        for :meth:`tau`. Joint columns are not modelled for a floating base yet.

        Raises:
            InputError: a bad input (lengths nq and nv), ``out``, or joint columns.
        """
        refuse_joint_columns(columns)
        cut = virtual_columns(self.chain)
        # One state of float64 arrays: mapped with Python floats, as tau's fast path (NumPy's
        # per-call overhead on the base's few numbers is 100 times the kernel's time).
        fast = self._fast_base(q, v, ddq) if out is None else None
        if fast is not None:
            shifted = ddq.copy()
            shifted[:self._KV] -= self._fast_shift(v, fast[1])
            with contextlib.suppress(InputError):  # a non-finite entry: said below
                return np.ascontiguousarray(self.model.regressor(fast[0], v, shifted)[:, cut:])
        (q, v, ddq), batch = self._states([("q", q), ("v", v), ("ddq", ddq)])
        virtual, gravity = self._configuration(q)
        shifted = ddq.copy()
        shifted[:, :self._KV] -= self._base_acceleration(gravity, v)
        Y = self.model.regressor(virtual, v, shifted)  # no joint columns: the bodies' only
        return self._shaped(Y[..., cut:], batch, out)

    def regressor_width(self, columns=None) -> int:
        """Columns of Y: ten per body, the base's included."""
        refuse_joint_columns(columns)
        return 10 * (self.chain.dof + 1)

    # provided by FloatingDynamics
    _fast_base: Any
    _fast_shift: Any
    _states: Any
    _configuration: Any
    _base_acceleration: Any
    _shaped: Any


class _Regressors:
    """The virtual chain's regressors as the ``model`` of a floating model (only Y is used)."""

    method = "fast"

    def __init__(self, regressors: Regressors) -> None:
        self.regressors = regressors
        self.backend = regressors.backend
        self.joint_terms = None

    def regressor(self, q, dq, ddq, columns=None, out=None, keep=None):
        return self.regressors.regressor(q, dq, ddq, columns, out, keep)


class FloatingRegressors:
    """The regressors of a floating chain on its virtual chain's, for the base parameters.

    What :func:`armdyn.compiled.base_parameters.base_parameters` asks of its regressors:
    ``chain``, ``backend``, ``bodies``, ``regressor``, ``selected``, ``of_chain`` and
    ``random_states`` (floating states: unit quaternions, or unit (cos θ, sin θ)).
    """

    def __init__(self, chain: Chain, virtual: Regressors) -> None:
        self.chain = chain
        self.backend = virtual.backend
        self.dof = chain.dof
        self.bodies = chain.dof + 1  # the base body's parameters first
        self._virtual = virtual
        # deferred: armdyn.compiled.floating imports this module's mixin (a cycle)
        from armdyn.compiled.floating import floating_dynamics

        self._model = floating_dynamics(chain, _Regressors(virtual))

    def __reduce__(self):
        return FloatingRegressors, (self.chain, self._virtual)

    def regressor(self, q, v, ddq, columns=None, out=None) -> np.ndarray:
        """Y(q, v, ddq), as :meth:`FloatingRegressor.regressor`."""
        return self._model.regressor(q, v, ddq, columns, out)

    def selected(self, q, v, ddq, columns, keep, out=None) -> np.ndarray:
        """Columns ``keep`` of Y (the base regressor Y_b)."""
        result = self.regressor(q, v, ddq, columns)[..., list(keep)]
        if out is None:
            return result
        return self._model._shaped(result.reshape((-1,) + result.shape[-2:]),
                                   result.shape[:-2], out)

    def of_chain(self, chain: Chain, backend: str) -> FloatingRegressors:
        """The regressors of another floating chain (a stretched copy), with this loader."""
        return FloatingRegressors(chain, self._virtual.of_chain(virtual_chain(chain), backend))

    def random_states(self, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``count`` random states (q (count, nq), v, ddq (count, nv)) from ``seed``.

        Base positions in ±1 m and uniformly random orientations; joints in ±π; v, ddq normal.
        """
        rng = np.random.default_rng(seed)
        chain, n = self.chain, self.chain.dof
        v = rng.normal(size=(count, chain.nv))
        ddq = rng.normal(size=(count, chain.nv))
        joints = rng.uniform(-np.pi, np.pi, (count, n))
        position = rng.uniform(-1.0, 1.0, (count, 3))
        if chain.root_joint == PLANAR_BASE:
            angle = rng.uniform(-np.pi, np.pi, count)
            base = np.column_stack([position[:, :2], np.cos(angle), np.sin(angle)])
        else:
            quaternion = rng.normal(size=(count, 4))
            base = np.hstack([position, quaternion / np.linalg.norm(quaternion, axis=1,
                                                                    keepdims=True)])
        return np.hstack([base, joints]), v, ddq
