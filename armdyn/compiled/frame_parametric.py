"""Frames of a parametric model: kinematics, centre of mass, wrenches, task inertia at p.

A parametric model's URDF numbers (``arm.dynamics(parameters=[...])``) move its frames when
they are joint origins (of the bodies' joints, or of the fixed joints inside a body); masses
and inertias do not, but they move the centre of mass, and all of them enter τ and M (so the
wrenches' torques and the task inertia). :class:`ParametricFrameMethods` gives
``ParametricDynamics`` the frame methods of :class:`~armdyn.compiled.frames.FrameMethods` with
``p`` before ``out``, as its other functions take it. Each (frame, quantity, reference) is
derived with the parameters as symbols
(:func:`armdyn.symbolic.frames.parametric_frame_expressions`, the centre of mass by
:func:`~armdyn.symbolic.frames.parametric_centre_of_mass`) and compiled on first use by
SymEngine's LLVM ``Lambdify`` (its Python backend without LLVM), kept with the model.
"""
from __future__ import annotations

import time

import numpy as np

from armdyn.chain import link_frames, refuse_floating
from armdyn.compiled.frame_inputs import check_reference, check_states, shaped
from armdyn.compiled.frame_kernels import WRENCH_REFERENCES, lambdify
from armdyn.compiled.frame_wrenches import wrench_array
from armdyn.compiled.task_inertia import check_linear, operational_inertia
from armdyn.errors import FrameNotFoundError, InputError

__all__ = ["ParametricFrameKernels", "ParametricFrameMethods", "parametric_frame_kernels",
           "with_wrenches"]

# kind: (the states it takes, the result's shape for n joints)
_KINDS = {"placement": (1, lambda n: (4, 4)), "jacobian": (1, lambda n: (6, n)),
          "velocity": (2, lambda n: (6,)), "acceleration": (3, lambda n: (6,)),
          "classical": (3, lambda n: (6,)), "jacobian_dot": (2, lambda n: (6, n))}
_STATE_NAMES = ("q", "dq", "ddq")


class ParametricFrameKernels:
    """The Lambdify kernels of a parametric model's frames, (N, states + p) → (N, width).

    Attributes:
        frames: ``{name: Frame}`` in URDF order; timings: ``{(frame, kind, reference): s}``.
    """

    def __init__(self, dyn):
        self.chain, self.space, self.parameters = dyn.chain, dyn.space, dyn.parameter_map
        self.frames = {frame.name: frame for frame in link_frames(dyn.chain)}
        self.timings: dict[tuple, float] = {}
        self._expressions: dict[str, tuple] = {}
        self._kernels: dict[tuple, object] = {}
        self._com: tuple | None = None

    def frame(self, name):
        """The frame of a link name (FrameNotFoundError naming the closest otherwise)."""
        frame = self.frames.get(name) if isinstance(name, str) else None
        if frame is None:
            raise FrameNotFoundError(name, list(self.frames))
        return frame

    def kernel(self, frame, kind: str, reference: str | None):
        """The compiled function of one quantity of a moving frame, built on first use."""
        key = (frame.name, kind, reference)
        if key not in self._kernels:
            start = time.perf_counter()
            if frame.name not in self._expressions:
                # SymEngine (65 ms to import) is needed only to build kernels
                from armdyn.symbolic.frames import parametric_frame_expressions

                self._expressions[frame.name] = parametric_frame_expressions(
                    self.chain, self.space, self.parameters, frame)
            exprs, symbols = self._expressions[frame.name]
            values = getattr(exprs, kind)
            values = values if reference is None else values[reference]
            flat = [v for row in values for v in row] if kind in (
                "placement", "jacobian", "jacobian_dot") else list(values)
            states = _KINDS[kind][0]
            inputs = [s for part in (exprs.q, exprs.dq, exprs.ddq)[:states] for s in part]
            self._kernels[key] = lambdify(exprs.program, inputs + list(symbols), flat)
            self.timings[key] = time.perf_counter() - start
        return self._kernels[key]


    def com_kernels(self) -> tuple:
        """(com, its Jacobian flat): Lambdify functions of (q, p), built on first use."""
        if self._com is None:
            start = time.perf_counter()
            # SymEngine (65 ms to import) is needed only to build kernels
            from armdyn.symbolic.frames import parametric_centre_of_mass

            model, symbols = parametric_centre_of_mass(self.chain, self.space, self.parameters)
            inputs = list(model.q) + list(symbols)
            flat = [v for row in model.jacobian for v in row]
            self._com = (lambdify(model.program, inputs, model.com),
                         lambdify(model.program, inputs, flat))
            self.timings[("<com>", "com", None)] = time.perf_counter() - start
        return self._com


def parametric_frame_kernels(dyn) -> ParametricFrameKernels:
    """The :class:`ParametricFrameKernels` of a parametric model, made on first use."""
    refuse_floating(dyn.chain, "frames")
    kernels = dyn.__dict__.get("_parametric_frame_kernels")
    if kernels is None:
        kernels = dyn.__dict__["_parametric_frame_kernels"] = ParametricFrameKernels(dyn)
    return kernels


def evaluate(dyn, frame_name, kind: str, reference, values: tuple, p, out):
    """One quantity of a frame at the states ``values`` and parameters ``p`` (None: nominal).

    Raises:
        FrameNotFoundError: an unknown frame; InputError: bad states, ``p`` or ``out``.
    """
    kernels = parametric_frame_kernels(dyn)
    frame = kernels.frame(frame_name)
    states, shape_of = _KINDS[kind]
    shape = shape_of(dyn.dof)
    columns, single = _columns(dyn, _STATE_NAMES[:states], values, p)
    count = columns[0].shape[0]
    if frame.body >= 0:
        function = kernels.kernel(frame, kind, reference)
        result = np.asarray(function(np.concatenate(columns, axis=1)), dtype=float)
        return shaped(result.reshape(count, -1), single, shape, out)
    # fixed to the world: the parameter space has no numbers of the joints between the root
    # and the base (armdyn.urdf.parameters), so nothing moves these frames
    if kind == "placement":  # fixed to the world: a constant placement, no motion
        constant = np.eye(4)
        constant[:3, :3], constant[:3, 3] = frame.rotation, frame.translation
        return shaped(np.tile(constant.ravel(), (count, 1)), single, shape, out)
    return shaped(np.zeros((count, int(np.prod(shape)))), single, shape, out)


def _columns(dyn, names, values, p) -> tuple[list[np.ndarray], bool]:
    """The states and p checked and broadcast to one count, (count, ·) each; one state?

    Raises:
        InputError: bad states, a non-finite p, or p's sets and the states' counts differ.
    """
    arrays = check_states(dyn, names, values)
    single = arrays[0].ndim == 1
    batch = [np.atleast_2d(a) for a in arrays]
    params = np.atleast_2d(dyn._inputs.parameter_values(p))
    if not np.all(np.isfinite(params)):
        row, column = np.argwhere(~np.isfinite(params))[0]
        raise InputError(f"p: {params[row, column]} for parameter '{dyn.parameters[column]}'"
                         f"{f' (set {row})' if params.shape[0] > 1 else ''}; give finite values")
    count = max(batch[0].shape[0], params.shape[0])
    if batch[0].shape[0] not in (1, count) or params.shape[0] not in (1, count):
        raise InputError(f"p has {params.shape[0]} sets but the states have {batch[0].shape[0]};"
                         " give one set, or one per state")
    single = single and params.shape[0] == 1
    return [np.broadcast_to(a, (count, a.shape[1])) for a in batch + [params]], single


def with_wrenches(dyn, names, values, wrenches, wrench_reference, p, out, model, sign):
    """model(*states, p) + sign Σ J(p)ᵀ w (model None: ddq at τ + Σ Jᵀ w), at parameters p.

    As :func:`armdyn.compiled.frame_wrenches.tau_with_wrenches`; ``p`` as the model's.
    """
    wrench_reference = check_reference(wrench_reference, WRENCH_REFERENCES, "wrench_reference")
    if not isinstance(wrenches, dict):
        raise InputError(f"wrenches: {type(wrenches).__name__}; give a dict {{frame: w}} with "
                         "w = [force; torque] of shape (6,) or (N, 6)")
    columns, single = _columns(dyn, names, values, p)
    *states, params = columns
    count, n = states[0].shape[0], dyn.dof
    total = np.zeros((count, n))
    for name, wrench in wrenches.items():
        w = wrench_array(name, wrench, count)
        J = evaluate(dyn, name, "jacobian", wrench_reference, (states[0],), params, None)
        total += np.einsum("sri,sr->si", J.reshape(count, 6, n), w)
    if model is None:
        result = dyn.ddq(states[0], states[1], states[2] + total, params)
    else:
        result = np.asarray(model(*states, params), dtype=float) + sign * total
    return shaped(np.asarray(result).reshape(count, -1), single, (n,), out)


class ParametricFrameMethods:
    """The frame methods of a parametric model (a mixin of ``ParametricDynamics``).

    As :class:`~armdyn.compiled.frames.FrameMethods`, each with ``p`` (shape (k,) or (N, k);
    None: the nominal values) before ``out``; ``tau`` and ``ddq`` with ``wrenches=`` call
    :func:`with_wrenches`.
    """

    @property
    def frames(self) -> list[str]:
        """Every link of the URDF, in the file's order."""
        return list(parametric_frame_kernels(self).frames)

    def placement(self, q, frame, p=None, out=None):
        """The frame's homogeneous transform in the root frame, (4, 4) or (N, 4, 4), at p."""
        return evaluate(self, frame, "placement", None, (q,), p, out)

    def jacobian(self, q, frame, reference="local_world_aligned", p=None, out=None):
        """The frame's Jacobian (6, n) or (N, 6, n), rows [linear; angular], at p."""
        reference = check_reference(reference)
        return evaluate(self, frame, "jacobian", reference, (q,), p, out)

    def velocity(self, q, dq, frame, reference="local_world_aligned", p=None, out=None):
        """The frame's velocity J dq, (6,) or (N, 6), at p."""
        reference = check_reference(reference)
        return evaluate(self, frame, "velocity", reference, (q, dq), p, out)

    def acceleration(self, q, dq, ddq, frame, reference="local_world_aligned",
                     classical=True, p=None, out=None):
        """The frame's acceleration J ddq + J̇ dq (classical or spatial), (6,) or (N, 6)."""
        reference = check_reference(reference)
        if not isinstance(classical, (bool, np.bool_)):
            raise InputError(f"classical={classical!r}: give True (classical) or False "
                             "(spatial)")
        kind = "classical" if classical else "acceleration"
        return evaluate(self, frame, kind, reference, (q, dq, ddq), p, out)

    def jacobian_dot(self, q, dq, frame, reference="local_world_aligned", p=None, out=None):
        """The Jacobian's time variation (6, n) or (N, 6, n), at p."""
        reference = check_reference(reference)
        return evaluate(self, frame, "jacobian_dot", reference, (q, dq), p, out)

    def com(self, q, p=None, out=None):
        """The centre of mass of the moving bodies in the root frame, (3,) or (N, 3), at p."""
        return self._com(q, p, 0, (3,), out)

    def com_jacobian(self, q, p=None, out=None):
        """∂com/∂q, (3, n) or (N, 3, n), at p (as Pinocchio's ``jacobianCenterOfMass``)."""
        return self._com(q, p, 1, (3, self.dof), out)

    def _com(self, q, p, which, shape, out):
        columns, single = _columns(self, ("q",), (q,), p)
        function = parametric_frame_kernels(self).com_kernels()[which]
        result = np.asarray(function(np.concatenate(columns, axis=1)), dtype=float)
        return shaped(result.reshape(columns[0].shape[0], -1), single, shape, out)

    def static_torque(self, q, wrenches, wrench_reference="local", p=None, out=None):
        """The torque g − Σ J(frame)ᵀ w at p, (n,) or (N, n), that holds the arm still."""
        return with_wrenches(self, ("q",), (q,), wrenches, wrench_reference, p, out,
                             lambda q, p: self.g(q, p), -1.0)

    def task_inertia(self, q, frame, linear=False, reference="local_world_aligned", p=None,
                     out=None):
        """Λ = (J M⁻¹ Jᵀ)⁻¹ of a frame at p, (6, 6) (or (3, 3) with ``linear``).

        As :func:`armdyn.compiled.frames.task_inertia`.
        """
        rows = check_linear(linear)
        reference = check_reference(reference)
        columns, single = _columns(self, ("q",), (q,), p)
        Q, params = columns
        J = evaluate(self, frame, "jacobian", reference, (Q,), params, None)
        J = J.reshape(-1, 6, self.dof)[:, :rows, :]
        M = np.asarray(self.M(Q, params)).reshape(-1, self.dof, self.dof)
        return shaped(operational_inertia(J, M, frame, Q), single, (rows, rows), out)
