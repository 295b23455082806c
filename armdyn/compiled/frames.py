"""Frames (URDF links) of a compiled model: placement, Jacobians, velocity, acceleration, wrenches.

Functions of ``(dyn, q, ..., frame)`` for any :class:`~armdyn.compiled.dynamics.Dynamics`;
:class:`FrameMethods` binds them as methods (``dyn.placement(q, "tool0")``). Each frame's
kernels are derived (:mod:`armdyn.symbolic.frames`) and compiled on first use, by SymEngine's
LLVM ``Lambdify`` (its ``"lambda"`` backend without LLVM), and kept in memory with the model.

Every function takes one state (arrays of shape (n,)) or a batch (N, n) and returns one
result, or one per state (a leading N axis); inputs broadcast against each other.

:mod:`armdyn.compiled.frame_kernels` builds and keeps the kernels,
:mod:`armdyn.compiled.frame_inputs` checks the arguments and calls them,
:mod:`armdyn.compiled.frame_wrenches` puts external wrenches into the dynamics; every name of
those the other modules use is importable from here as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from armdyn.compiled import frame_floating as floating
from armdyn.compiled.frame_inputs import (
    call_lambdify,
    check_reference,
    check_states,
    evaluate,
    shaped,
)
from armdyn.compiled.frame_kernels import (
    C_KINDS,
    REFERENCES,
    WRENCH_REFERENCES,
    FrameKernels,
    frame_kernels,
)
from armdyn.compiled.frame_wrenches import ddq_with_wrenches, static_torque, tau_with_wrenches
from armdyn.compiled.task_inertia import check_linear, operational_inertia
from armdyn.errors import InputError

__all__ = ["C_KINDS", "REFERENCES", "WRENCH_REFERENCES", "FrameKernels", "FrameMethods",
           "acceleration", "com", "com_jacobian", "ddq_with_wrenches", "frame_kernels",
           "jacobian", "jacobian_dot", "placement", "static_torque", "task_inertia",
           "tau_with_wrenches", "velocity"]


def placement(dyn, q, frame: str, out=None) -> np.ndarray:
    """The frame's homogeneous transform in the root frame.

    Args:
        dyn: the compiled model.
        q: joint positions, shape (n,) or (N, n), rad or m.
        frame: a link name of the URDF (:attr:`FrameKernels.frames`).
        out: optional float64 array of the result's shape.

    Returns:
        shape (4, 4) or (N, 4, 4): [[R, p], [0, 1]], p in m.

    Raises:
        FrameNotFoundError: an unknown frame; InputError: a bad q or out.
    """
    if dyn.chain.floating:
        return floating.floating_placement(dyn, q, frame, out)
    return evaluate(dyn, frame, "placement", None, ("q",), (q,), (4, 4), out)


def jacobian(dyn, q, frame: str, reference: str = "local_world_aligned", out=None):
    """The frame's Jacobian, rows [linear; angular], as Pinocchio's ``getFrameJacobian``.

    Args:
        dyn, q, frame, out: as :func:`placement`.
        reference: ``"local_world_aligned"`` (the frame origin's velocity and the angular
            velocity in world axes), ``"world"`` (the spatial velocity at the root's origin,
            world axes) or ``"local"`` (the frame origin's velocity and the angular velocity
            in the frame's axes).

    Returns:
        shape (6, n) or (N, 6, n): m/rad or m/m (linear rows), 1 or 0 (angular rows).
    """
    if dyn.chain.floating:
        return floating.floating_jacobian(dyn, q, frame, reference, out)
    reference = check_reference(reference)
    return evaluate(dyn, frame, "jacobian", reference, ("q",), (q,), (6, dyn.dof), out)


def velocity(dyn, q, dq, frame: str, reference: str = "local_world_aligned", out=None):
    """The frame's velocity J(q) dq, [linear (m/s); angular (rad/s)], in ``reference``.

    As Pinocchio's ``getFrameVelocity``; arguments as :func:`jacobian`, dq in rad/s or m/s.

    Returns:
        shape (6,) or (N, 6).
    """
    if dyn.chain.floating:
        return floating.floating_velocity(dyn, q, dq, frame, reference, out)
    reference = check_reference(reference)
    return evaluate(dyn, frame, "velocity", reference, ("q", "dq"), (q, dq), (6,), out)


def acceleration(dyn, q, dq, ddq, frame: str, reference: str = "local_world_aligned",
                 classical: bool = True, out=None):
    """The frame's acceleration J ddq + J̇ dq, [linear (m/s²); angular (rad/s²)].

    With ``ddq = 0`` this is the drift J̇ dq of task-space control.

    Args:
        dyn, q, dq, frame, reference, out: as :func:`velocity`; ddq in rad/s² or m/s².
        classical: True: the classical acceleration (the second derivative of the frame
            origin's position for ``"local_world_aligned"``), as Pinocchio's
            ``getFrameClassicalAcceleration``; False: the spatial acceleration, as its
            ``getFrameAcceleration``.

    Returns:
        shape (6,) or (N, 6).
    """
    if dyn.chain.floating:
        return floating.floating_acceleration(dyn, q, dq, ddq, frame, reference, classical, out)
    reference = check_reference(reference)
    if not isinstance(classical, (bool, np.bool_)):
        raise InputError(f"classical={classical!r}: give True (classical) or False (spatial)")
    kind = "classical" if classical else "acceleration"
    return evaluate(dyn, frame, kind, reference, ("q", "dq", "ddq"), (q, dq, ddq), (6,), out)


def jacobian_dot(dyn, q, dq, frame: str, reference: str = "local_world_aligned", out=None):
    """The Jacobian's time variation, as Pinocchio's ``getFrameJacobianTimeVariation``.

    dJ/dt of the Jacobian in ``reference`` (so that J ddq + J̇ dq is the spatial acceleration
    for ``"local"`` and ``"world"``, the classical one for ``"local_world_aligned"``).
    Arguments as :func:`velocity`.

    Returns:
        shape (6, n) or (N, 6, n), per second.
    """
    if dyn.chain.floating:
        return floating.floating_jacobian_dot(dyn, q, dq, frame, reference, out)
    reference = check_reference(reference)
    return evaluate(dyn, frame, "jacobian_dot", reference, ("q", "dq"), (q, dq),
                     (6, dyn.dof), out)


def com(dyn, q, out=None) -> np.ndarray:
    """The centre of mass of the moving bodies in the root frame, m, shape (3,) or (N, 3).

    As Pinocchio's ``centerOfMass``: links fixed to the world do not count (a floating
    base's do: it moves), in the world.
    """
    if dyn.chain.floating:
        return floating.floating_com(dyn, q, out)
    return _com(dyn, q, 0, (3,), out)


def com_jacobian(dyn, q, out=None) -> np.ndarray:
    """∂com/∂q, shape (3, n) or (N, 3, n), as Pinocchio's ``jacobianCenterOfMass``.

    On a floating base, (3, nv): d com / dt = J_com v.
    """
    if dyn.chain.floating:
        return floating.floating_com_jacobian(dyn, q, out)
    return _com(dyn, q, 1, (3, dyn.dof), out)


def _com(dyn, q, which, shape, out):
    (q,) = check_states(dyn, ("q",), (q,))
    function = frame_kernels(dyn).com_kernels()[which]
    return shaped(call_lambdify(function, [np.atleast_2d(q)]), q.ndim == 1, shape, out)


def task_inertia(dyn, q, frame: str, linear: bool = False,
                 reference: str = "local_world_aligned", out=None) -> np.ndarray:
    """The operational-space (task) inertia Λ = (J M⁻¹ Jᵀ)⁻¹ of a frame.

    Args:
        dyn, q, frame, out: as :func:`jacobian`.
        linear: True: the 3 × 3 of the linear rows of J only (the frame origin's motion).
        reference: the Jacobian's reference (as :func:`jacobian`); Λ maps the frame's
            acceleration in it to the wrench in the same axes.

    Returns:
        shape (6, 6) (or (3, 3) with ``linear``), or one per state: kg (linear block),
        kg·m² (angular block), kg·m (mixed).

    Raises:
        SingularJacobianError: J is of less than full row rank at a state (naming the frame,
            the rank and the state); SingularMassMatrixError: M(q) is not positive definite.
    """
    if dyn.chain.floating:
        return floating.floating_task_inertia(dyn, q, frame, linear, reference, out)
    rows = check_linear(linear)
    J = jacobian(dyn, q, frame, reference)
    single = J.ndim == 2
    J = J.reshape(-1, 6, dyn.dof)[:, :rows, :]
    Q = np.broadcast_to(np.asarray(q, dtype=float), (J.shape[0], dyn.dof))
    M = np.asarray(dyn.M(Q if not single else Q[0])).reshape(-1, dyn.dof, dyn.dof)
    result = operational_inertia(J, M, frame, Q)
    return shaped(result, single, (rows, rows), out)


class FrameMethods:
    """The frame functions as methods of a model (a mixin of ``Dynamics``).

    ``dyn.placement(q, frame)`` is ``placement(dyn, q, frame)``, and so on; ``dyn.frames``
    lists the frames' names in URDF order. ``tau`` and ``ddq`` with ``wrenches=`` are
    :func:`tau_with_wrenches` and :func:`ddq_with_wrenches`, for ``Dynamics`` to call.
    """

    # The C kernels built (frame_kernels sets it per model): the methods call them first, as
    # Dynamics calls its fast entries, which answer None for anything they do not take.
    _frame_fast: Mapping = MappingProxyType({})
    # frame_kernels binds the methods as C callables (frame_kernels.bind) for such a class
    binds_frames = True

    @property
    def frames(self) -> list[str]:
        """Every link of the URDF, in the file's order."""
        return list(frame_kernels(self).frames)

    def placement(self, q, frame, out=None):  # noqa: D102 - see the function
        try:
            result = self._frame_fast["placement"][frame](q, out)
        except (KeyError, TypeError):
            result = None
        return placement(self, q, frame, out) if result is None else result

    def jacobian(self, q, frame, reference="local_world_aligned", out=None):  # noqa: D102
        try:
            result = self._frame_fast["jacobian"][reference][frame](q, out)
        except (KeyError, TypeError):
            result = None
        return jacobian(self, q, frame, reference, out) if result is None else result

    def velocity(self, q, dq, frame, reference="local_world_aligned", out=None):  # noqa: D102
        try:
            result = self._frame_fast["velocity"][reference][frame](q, dq, out)
        except (KeyError, TypeError):
            result = None
        return velocity(self, q, dq, frame, reference, out) if result is None else result

    def acceleration(self, q, dq, ddq, frame, reference="local_world_aligned",  # noqa: D102
                     classical=True, out=None):
        try:
            kind = "classical" if classical is True else (
                "acceleration" if classical is False else None)
            result = self._frame_fast[kind][reference][frame](q, dq, ddq, out)
        except (KeyError, TypeError):
            result = None
        if result is None:
            return acceleration(self, q, dq, ddq, frame, reference, classical, out)
        return result

    def jacobian_dot(self, q, dq, frame, reference="local_world_aligned",  # noqa: D102
                     out=None):
        try:
            result = self._frame_fast["jacobian_dot"][reference][frame](q, dq, out)
        except (KeyError, TypeError):
            result = None
        return jacobian_dot(self, q, dq, frame, reference, out) if result is None else result

    def com(self, q, out=None):  # noqa: D102
        return com(self, q, out)

    def com_jacobian(self, q, out=None):  # noqa: D102
        return com_jacobian(self, q, out)

    def static_torque(self, q, wrenches, wrench_reference="local", out=None):  # noqa: D102
        return static_torque(self, q, wrenches, wrench_reference, out)

    def task_inertia(self, q, frame, linear=False, reference="local_world_aligned",  # noqa: D102
                     out=None):
        return task_inertia(self, q, frame, linear, reference, out)
