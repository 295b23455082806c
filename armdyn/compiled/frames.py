"""Frames (URDF links) of a compiled model: placement, Jacobians, velocity, acceleration, wrenches.

Functions of ``(dyn, q, ..., frame)`` for any :class:`~armdyn.compiled.dynamics.Dynamics`;
:class:`FrameMethods` binds them as methods (``dyn.placement(q, "tool0")``). Each frame's
kernels are derived (:mod:`armdyn.symbolic.frames`) and compiled on first use, by SymEngine's
LLVM ``Lambdify`` (its ``"lambda"`` backend without LLVM), and kept in memory with the model.

Every function takes one state (arrays of shape (n,)) or a batch (N, n) and returns one
result, or one per state (a leading N axis); inputs broadcast against each other.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np

from armdyn.chain import Frame, link_frames, refuse_floating
from armdyn.compiled.c_extension import compiler_command
from armdyn.compiled.frame_c import build_kernels, caller
from armdyn.errors import (
    FrameNotFoundError,
    InputError,
    SingularJacobianError,
    SingularMassMatrixError,
    one_line,
)

__all__ = ["REFERENCES", "FrameKernels", "FrameMethods", "acceleration", "com",
           "com_jacobian", "ddq_with_wrenches", "frame_kernels", "jacobian", "jacobian_dot",
           "placement", "static_torque", "task_inertia", "tau_with_wrenches", "velocity"]

REFERENCES = ("local", "world", "local_world_aligned")
WRENCH_REFERENCES = ("local", "local_world_aligned")


class FrameKernels:
    """The compiled kernels of one chain's frames, built on first use and kept.

    Attributes:
        chain: the chain; frames: ``{name: Frame}`` in URDF order.
        timings: ``{(frame, kind): seconds}`` spent deriving and compiling each kernel.
    """

    def __init__(self, chain, c: bool = False):
        self.chain = chain
        self.frames = {frame.name: frame for frame in link_frames(chain)}
        self.timings: dict[tuple, float] = {}
        self.c = c
        # The C kernels built so far: fast[kind][frame] (placement), else
        # fast[kind][reference][frame]; "wrench" is x − Jᵀ w (wrench references).
        self.fast: dict = {kind: {} if kind == "placement" else {r: {} for r in REFERENCES}
                           for kind in C_KINDS}
        self.fast["wrench"] = {r: {} for r in WRENCH_REFERENCES}
        self._expressions: dict[str, object] = {}
        self._kernels: dict[tuple, tuple] = {}
        self._com = None

    def frame(self, name) -> Frame:
        """The frame of a link name.

        Raises:
            FrameNotFoundError: no link of that name (the message lists the closest).
        """
        frame = self.frames.get(name) if isinstance(name, str) else None
        if frame is None:
            raise FrameNotFoundError(name, list(self.frames))
        return frame

    def _frame_expressions(self, frame: Frame):
        if frame.name not in self._expressions:
            # SymEngine (65 ms to import) is needed only to build kernels
            from armdyn.symbolic.frames import frame_expressions

            self._expressions[frame.name] = frame_expressions(self.chain, frame)
        return self._expressions[frame.name]

    def kernel(self, frame: Frame, kind: str, reference: str | None = None):
        """The compiled function of one quantity, (N, inputs) → (N, width), and its width.

        Args:
            frame: a moving frame (``frame.body`` ≥ 0).
            kind: ``"placement"``, ``"jacobian"``, ``"velocity"``, ``"acceleration"``,
                ``"classical"`` or ``"jacobian_dot"``.
            reference: one of :data:`REFERENCES` (not for ``"placement"``).
        """
        key = (frame.name, kind, reference)
        if key not in self._kernels:
            start = time.perf_counter()
            exprs = self._frame_expressions(frame)
            values = getattr(exprs, kind)
            values = values if reference is None else values[reference]
            flat = [v for row in values for v in row] if kind in (
                "placement", "jacobian", "jacobian_dot") else values
            inputs = list(exprs.q)
            if kind != "placement" and kind != "jacobian":
                inputs += list(exprs.dq)
            if kind in ("acceleration", "classical"):
                inputs += list(exprs.ddq)
            self._kernels[key] = (_lambdify(exprs.program, inputs, flat), len(flat))
            self.timings[key] = time.perf_counter() - start
        return self._kernels[key]

    def c_kernel(self, frame: Frame, kind: str, reference: str | None = None):
        """The C kernel (:mod:`armdyn.compiled.frame_c`) of one quantity, built on first use.

        ``kind`` as for :meth:`kernel`, or ``"wrench"``: x − J(reference)ᵀ w of (q, x, w).
        """
        table = self.fast[kind] if kind == "placement" else self.fast[kind][reference]
        kernel = table.get(frame.name)
        if kernel is None:
            self.prepare([(frame.name, kind, reference)])
            kernel = table[frame.name]
        return kernel

    def prepare(self, wanted) -> None:
        """Build (or load from the cache) the C kernels of ``(frame, kind, reference)`` at once.

        One compiler run per kernel, all in parallel: what a test or a program that needs
        many frames calls first. Frames fixed to the world have no kernels (nothing moves).
        """
        if not self.c:
            return
        n = self.chain.dof
        missing, seen = [], set()
        for name, kind, reference in wanted:
            frame = self.frame(name)
            table = self.fast[kind] if kind == "placement" else self.fast[kind][reference]
            if frame.body >= 0 and frame.name not in table and (name, kind, reference) not in seen:
                seen.add((name, kind, reference))
                missing.append((frame, kind, reference, table))
        if not missing:
            return
        start = time.perf_counter()
        units = [(frame, kind, reference,
                  lambda frame=frame, kind=kind, reference=reference:
                  self._flat(frame, kind, reference)) for frame, kind, reference, _ in missing]
        built = build_kernels(self.chain, units, compiler_command() or [])
        Kernel = caller().Kernel
        for (frame, kind, reference, table), (library, address) in zip(missing, built):
            inputs, rows, cols, extra = _signature(kind, n)
            table[frame.name] = Kernel(address, n, inputs, rows, cols, library, extra)
        seconds = (time.perf_counter() - start) / len(missing)
        for frame, kind, reference, _ in missing:
            self.timings[(frame.name, kind, reference)] = seconds

    def prepare_frames(self, names) -> None:
        """Build one C kernel per frame that computes every quantity of it at once.

        Every quantity of the frame then comes from it (its part of the whole: each call
        computes them all), from one elimination of common subexpressions and one compiler
        run per frame, several times cheaper to build than the 16 kernels one by one: for
        code that needs every quantity of many frames (tests, validation). Quantities already
        built are kept. Nothing for a model without C kernels (:attr:`c` False).
        """
        if not self.c:
            return
        n = self.chain.dof
        frames = [self.frame(name) for name in dict.fromkeys(names)]
        frames = [frame for frame in frames if frame.body >= 0]
        if not frames:
            return
        start = time.perf_counter()
        units = [(frame, "every", None, lambda frame=frame: self._every(frame))
                 for frame in frames]
        built = build_kernels(self.chain, units, compiler_command() or [])
        Kernel = caller().Kernel
        parts = _every_layout(n)
        total = sum(width for *_, width in parts)
        for frame, (library, address) in zip(frames, built):
            offset = 0
            for kind, reference, width in parts:
                inputs, rows, cols, _ = _signature(kind, n)
                table = self.fast[kind] if kind == "placement" else self.fast[kind][reference]
                if frame.name not in table:
                    table[frame.name] = Kernel(address, n, inputs, rows, cols, library, 0,
                                               offset, total)
                offset += width
        seconds = (time.perf_counter() - start) / len(frames)
        for frame in frames:
            self.timings[(frame.name, "every", None)] = seconds

    def _every(self, frame: Frame):
        """(program, inputs, every quantity flat in :func:`_every_layout`'s order, ())."""
        flat = []
        for kind, reference, _ in _every_layout(self.chain.dof):
            # one program for all: the drift from J̇ here, not from its own recursion
            program, inputs, values, _ = self._flat(frame, kind, reference, recursion=False)
            flat += values
        return program, inputs, flat, ()

    def _flat(self, frame: Frame, kind: str, reference: str | None, recursion: bool = True):
        """(program, (q, dq, ddq), flat expressions, parameters) of one quantity.

        ``recursion``: the drift (classical, world axes) by its recursion, a program of its
        own; False: from the frame's J̇, in the frame's program.
        """
        if recursion and kind == "classical" and reference == "local_world_aligned":
            # the drift of task-space control: by the O(n) recursion, not from J̇ (far fewer
            # operations to compile and to run), and without deriving the frame's J̇
            # (SymEngine, 65 ms to import, needed only to build)
            from armdyn.symbolic.frame_drift import frame_drift

            drift = frame_drift(self.chain, frame)
            return drift.program, (drift.q, drift.dq, drift.ddq), list(drift.classical), ()
        exprs = self._frame_expressions(frame)
        inputs = (exprs.q, exprs.dq, exprs.ddq)
        if kind == "wrench":
            import symengine as se  # 65 ms to import, needed only to build

            w = [se.Symbol(f"wrench_{r + 1}") for r in range(6)]
            J = exprs.jacobian[reference]
            flat = [exprs.dq[j] - sum((J[r][j] * w[r] for r in range(6)), se.Integer(0))
                    for j in range(self.chain.dof)]
            return exprs.program, inputs, flat, tuple(w)
        values = getattr(exprs, kind)
        values = values if reference is None else values[reference]
        flat = [v for row in values for v in row] if kind in (
            "placement", "jacobian", "jacobian_dot") else list(values)
        return exprs.program, inputs, flat, ()

    def com_kernels(self):
        """(com, its Jacobian, the moving mass): (function, width) of q each, and kg."""
        if self._com is None:
            # SymEngine (65 ms to import) is needed only to build kernels
            from armdyn.symbolic.frames import centre_of_mass

            start = time.perf_counter()
            model = centre_of_mass(self.chain)
            flat = [v for row in model.jacobian for v in row]
            self._com = ((_lambdify(model.program, model.q, model.com), 3),
                         (_lambdify(model.program, model.q, flat), len(flat)), model.mass)
            self.timings[("<com>", "com")] = time.perf_counter() - start
        return self._com


def _lambdify(program, inputs, exprs):
    """SymEngine's LLVM Lambdify of the closed forms (its Python backend without LLVM)."""
    import symengine as se  # 65 ms to import, needed only to build

    closed = [program.expand(e) for e in exprs]
    if not getattr(se, "have_llvm", False):
        return se.Lambdify(inputs, closed, backend="lambda", cse=True)
    # opt_level 2: a quarter of the compile time of 3 for Panda's jacobian_dot, within 10 % of
    # its speed
    return se.Lambdify(inputs, closed, backend="llvm", cse=True, opt_level=2)


C_KINDS = ("placement", "jacobian", "velocity", "acceleration", "classical", "jacobian_dot")


def _signature(kind: str, n: int) -> tuple[int, int, int, int]:
    """(state inputs, rows, columns (0: a vector), wrench width) of a C kernel's call."""
    return {"placement": (1, 4, 4, 0), "jacobian": (1, 6, n, 0), "velocity": (2, 6, 0, 0),
            "acceleration": (3, 6, 0, 0), "classical": (3, 6, 0, 0),
            "jacobian_dot": (2, 6, n, 0), "wrench": (2, n, 0, 6)}[kind]


def _every_layout(n: int) -> list[tuple[str, str | None, int]]:
    """(kind, reference, width) of a frame's kernel of every quantity, in its order."""
    parts: list[tuple[str, str | None, int]] = [("placement", None, 16)]
    for kind in C_KINDS[1:]:
        width = 6 * n if kind in ("jacobian", "jacobian_dot") else 6
        parts += [(kind, reference, width) for reference in REFERENCES]
    return parts


def frame_kernels(dyn) -> FrameKernels:
    """The :class:`FrameKernels` of a model, made on first use and kept with it.

    A model of the C backend gets C kernels (:mod:`armdyn.compiled.frame_c`), the others
    SymEngine's LLVM (or its Python backend). ``dyn._frame_fast`` is the table of the C
    kernels built, which the methods call first.
    """
    refuse_floating(dyn.chain, "frames")
    kernels = dyn.__dict__.get("_frame_kernels")
    if kernels is None:
        c = getattr(dyn, "backend", None) == "c"
        kernels = dyn.__dict__["_frame_kernels"] = FrameKernels(dyn.chain, c)
        dyn.__dict__["_frame_fast"] = kernels.fast
        if c and isinstance(dyn, FrameMethods):
            _bind(dyn, kernels.fast)
    return kernels


def _bind(dyn, fast: dict) -> None:
    """The model's frame methods as C callables (``frame_call.c``'s ``Dispatch``).

    Each looks the frame's kernel up in ``fast`` and calls it, and hands every call it does
    not take (a kernel not built yet, other arrays, a bad argument) to the class's method,
    so that results and errors are the method's; it saves the Python layers of a call
    (about 0.2 µs, as much as the kernel). Set on the instance, as the model's C callables
    are (the model pickles without them).
    """
    dispatch = caller().Dispatch
    methods = type(dyn)
    default = "local_world_aligned"
    for name, tables, spatial, states, referenced in (
            ("placement", fast["placement"], None, 1, False),
            ("jacobian", fast["jacobian"], None, 1, True),
            ("velocity", fast["velocity"], None, 2, True),
            ("jacobian_dot", fast["jacobian_dot"], None, 2, True),
            ("acceleration", fast["classical"], fast["acceleration"], 3, True)):
        method = getattr(methods, name).__get__(dyn)
        dyn.__dict__[name] = dispatch(tables, spatial, method, states, referenced, default)


# --------------------------------------------------------------------------- inputs


def _states(dyn, names, values):
    """The inputs as float64 arrays of one shape, (n,) or (N, n), checked finite.

    Raises:
        InputError: a shape that is neither (n,) nor (N, n), arrays that do not broadcast,
            or a value that is not finite (naming the argument and the state).
    """
    n = dyn.dof
    arrays = []
    for name, value in zip(names, values):
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(one_line(f"{name}: {value!r:.40} is not an array of numbers; "
                                      f"give shape ({n},) or (N, {n})")) from exc
        if array.ndim == 0:
            array = np.full(n, float(array))
        if array.ndim not in (1, 2) or array.shape[-1] != n:
            raise InputError(f"{name}: shape {array.shape}; give shape ({n},) or (N, {n}) "
                             f"(joints {', '.join(dyn.joint_names)})")
        arrays.append(array)
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError as exc:
        shapes = ", ".join(f"{name} {a.shape}" for name, a in zip(names, arrays))
        raise InputError(f"{shapes}: the batches differ in length; give one N for all "
                         "(or a single state to broadcast)") from exc
    for name, array in zip(names, arrays):
        bad = ~np.isfinite(array)
        if bad.any():
            where = np.argwhere(bad)[0]
            state = f" at state {where[0]}" if array.ndim == 2 else ""
            raise InputError(f"{name}: {array[tuple(where)]} for joint "
                             f"'{dyn.joint_names[where[-1]]}'{state}; give finite values")
    return arrays


def _reference(reference, valid=REFERENCES, argument="reference") -> str:
    if reference not in valid:
        raise InputError(one_line(f"{argument}={reference!r}: not a reference frame; valid: "
                                  + ", ".join(repr(r) for r in valid)))
    return reference


def _result(values, single: bool, shape: tuple, out):
    """The (N, width) kernel values shaped (N, *shape), or shape for one state, into out."""
    result = values.reshape((-1, *shape))
    if single:
        result = result[0]
    if out is None:
        return np.ascontiguousarray(result)
    if not isinstance(out, np.ndarray) or out.shape != result.shape or out.dtype != np.float64:
        got = (f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray)
               else type(out).__name__)
        raise InputError(f"out: {got}; give a float64 array of shape {result.shape}")
    out[...] = result
    return out


def _call(kernel, batch: list) -> np.ndarray:
    """A (Lambdify, width) kernel at (N, ·) inputs: (N, width).

    One state goes through the unchecked entry: the plain call costs several µs of argument
    handling (the inputs are checked here).
    """
    function, width = kernel
    if batch[0].shape[0] == 1:
        inputs = np.concatenate([a[0] for a in batch])
        result = np.empty(width)
        function.unsafe_real(inputs, result)
        return result.reshape(1, -1)
    values = np.asarray(function(np.concatenate(batch, axis=1)), dtype=float)
    return values.reshape(batch[0].shape[0], -1)


def _single(values, n: int):
    """The inputs of one state as one float64 array for the unchecked entry, or None.

    None unless every input is a finite float64 C-contiguous array of shape (n,): anything
    else goes through :func:`_states`, which converts, broadcasts and says what is wrong.
    """
    for value in values:
        if (type(value) is not np.ndarray or value.dtype != np.float64 or value.shape != (n,)
                or not value.flags.c_contiguous):
            return None
    if len(values) == 1:
        inputs = values[0]
    else:  # slice copies cost a third of np.concatenate's call
        inputs = np.empty(len(values) * n)
        for k, value in enumerate(values):
            inputs[k * n:(k + 1) * n] = value
    # One dot product: not finite if an input is not (or if it overflows, beyond 1e154: the
    # checked path then looks at each value).
    return inputs if math.isfinite(inputs @ inputs) else None


def _evaluate(dyn, frame_name, kind, reference, names, values, shape, out):
    kernels = frame_kernels(dyn)
    frame = kernels.frames.get(frame_name) if type(frame_name) is str else None
    if frame is None:
        frame = kernels.frame(frame_name)  # raises, naming the closest frames
    if kernels.c and frame.body >= 0:
        kernel = kernels.c_kernel(frame, kind, reference)
        result = kernel(*values, out)
        if result is not None:
            return result
        arrays = _states(dyn, names, values)
        single = arrays[0].ndim == 1
        batch = [np.ascontiguousarray(np.atleast_2d(a)) for a in arrays]
        result = kernel(*batch)
        return _result(result.reshape(batch[0].shape[0], -1), single, shape, out)
    if out is None and frame.body >= 0:
        inputs = _single(values, dyn.dof)
        if inputs is not None:
            function, _ = kernels.kernel(frame, kind, reference)
            result = np.empty(shape)
            function.unsafe_real(inputs, result.reshape(-1))
            return result
    arrays = _states(dyn, names, values)
    single = arrays[0].ndim == 1
    batch = [np.atleast_2d(a) for a in arrays]
    states = batch[0].shape[0]
    if frame.body >= 0:
        values = _call(kernels.kernel(frame, kind, reference), batch)
    elif kind == "placement":  # fixed to the world: a constant placement, no motion
        constant = np.eye(4)
        constant[:3, :3], constant[:3, 3] = frame.rotation, frame.translation
        values = np.tile(constant.ravel(), (states, 1))
    else:
        values = np.zeros((states, int(np.prod(shape))))
    return _result(values, single, shape, out)


# --------------------------------------------------------------------------- the functions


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
    return _evaluate(dyn, frame, "placement", None, ("q",), (q,), (4, 4), out)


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
    reference = _reference(reference)
    return _evaluate(dyn, frame, "jacobian", reference, ("q",), (q,), (6, dyn.dof), out)


def velocity(dyn, q, dq, frame: str, reference: str = "local_world_aligned", out=None):
    """The frame's velocity J(q) dq, [linear (m/s); angular (rad/s)], in ``reference``.

    As Pinocchio's ``getFrameVelocity``; arguments as :func:`jacobian`, dq in rad/s or m/s.

    Returns:
        shape (6,) or (N, 6).
    """
    reference = _reference(reference)
    return _evaluate(dyn, frame, "velocity", reference, ("q", "dq"), (q, dq), (6,), out)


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
    reference = _reference(reference)
    if not isinstance(classical, (bool, np.bool_)):
        raise InputError(f"classical={classical!r}: give True (classical) or False (spatial)")
    kind = "classical" if classical else "acceleration"
    return _evaluate(dyn, frame, kind, reference, ("q", "dq", "ddq"), (q, dq, ddq), (6,), out)


def jacobian_dot(dyn, q, dq, frame: str, reference: str = "local_world_aligned", out=None):
    """The Jacobian's time variation, as Pinocchio's ``getFrameJacobianTimeVariation``.

    dJ/dt of the Jacobian in ``reference`` (so that J ddq + J̇ dq is the spatial acceleration
    for ``"local"`` and ``"world"``, the classical one for ``"local_world_aligned"``).
    Arguments as :func:`velocity`.

    Returns:
        shape (6, n) or (N, 6, n), per second.
    """
    reference = _reference(reference)
    return _evaluate(dyn, frame, "jacobian_dot", reference, ("q", "dq"), (q, dq),
                     (6, dyn.dof), out)


def com(dyn, q, out=None) -> np.ndarray:
    """The centre of mass of the moving bodies in the root frame, m, shape (3,) or (N, 3).

    As Pinocchio's ``centerOfMass``: links fixed to the world do not count.
    """
    return _com(dyn, q, 0, (3,), out)


def com_jacobian(dyn, q, out=None) -> np.ndarray:
    """∂com/∂q, shape (3, n) or (N, 3, n), as Pinocchio's ``jacobianCenterOfMass``."""
    return _com(dyn, q, 1, (3, dyn.dof), out)


def _com(dyn, q, which, shape, out):
    (q,) = _states(dyn, ("q",), (q,))
    function = frame_kernels(dyn).com_kernels()[which]
    return _result(_call(function, [np.atleast_2d(q)]), q.ndim == 1, shape, out)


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
    if not isinstance(linear, (bool, np.bool_)):
        raise InputError(f"linear={linear!r}: give True (3 linear rows) or False (all 6 rows)")
    J = jacobian(dyn, q, frame, reference)
    single = J.ndim == 2
    rows = 3 if linear else 6
    J = J.reshape(-1, 6, dyn.dof)[:, :rows, :]
    Q = np.broadcast_to(np.asarray(q, dtype=float), (J.shape[0], dyn.dof))
    # The rank from the singular values, with NumPy's tolerance (σ_max · max(shape) · eps).
    ranks = np.linalg.matrix_rank(J)
    for state in np.flatnonzero(ranks < rows)[:1]:
        raise SingularJacobianError(frame, int(ranks[state]), rows, int(state), Q[state])
    M = np.asarray(dyn.M(Q if not single else Q[0])).reshape(-1, dyn.dof, dyn.dof)
    try:  # M = L Lᵀ: J M⁻¹ Jᵀ = (L⁻¹ Jᵀ)ᵀ (L⁻¹ Jᵀ), symmetric by construction
        L = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise SingularMassMatrixError("M(q) is not positive definite at a state: task_inertia "
                                      "undefined (is a body massless?)") from None
    X = np.linalg.solve(L, np.swapaxes(J, 1, 2))
    inverse = np.swapaxes(X, 1, 2) @ X
    result = np.linalg.inv(inverse)
    result = 0.5 * (result + np.swapaxes(result, 1, 2))
    return _result(result, single, (rows, rows), out)


def tau_with_wrenches(dyn, q, dq, ddq, wrenches: dict, wrench_reference: str = "local",
                      out=None) -> np.ndarray:
    """Inverse dynamics with external wrenches on frames: τ = RNEA − Σ J(frame)ᵀ w.

    Args:
        dyn, q, dq, ddq: as ``dyn.tau``.
        wrenches: ``{frame: w}``, w = [force (N); torque (N·m)] applied at the frame's origin,
            shape (6,) (the same at every state) or (N, 6).
        wrench_reference: ``"local"``: w in the frame's axes; ``"local_world_aligned"``: in
            the world's axes.
        out: optional float64 array of τ's shape.

    Returns:
        τ in N·m or N, shape (n,) or (N, n).

    Raises:
        FrameNotFoundError: an unknown frame; InputError: a wrench that is not of shape (6,)
            or (N, 6) or not finite, an unknown wrench_reference, or bad states.
    """
    if out is None and type(wrenches) is dict:  # the C kernels x − Jᵀ w, when built
        try:
            table = dyn._frame_fast["wrench"][wrench_reference]
            tau = dyn.tau(q, dq, ddq)
            for name, wrench in wrenches.items():
                tau = table[name](q, tau, wrench)
            if tau is not None:
                return tau
        except (KeyError, TypeError, AttributeError):
            pass
    return _with_wrenches(dyn, ("q", "dq", "ddq"), (q, dq, ddq), wrenches, wrench_reference,
                          out, lambda *x: dyn.tau(*x), -1.0)


def ddq_with_wrenches(dyn, q, dq, tau, wrenches: dict, wrench_reference: str = "local",
                      out=None) -> np.ndarray:
    """Forward dynamics with external wrenches on frames: ddq = M⁻¹ (τ + Σ Jᵀ w − C dq − g).

    As Pinocchio's ``aba(..., fext)``; arguments as :func:`tau_with_wrenches`, tau in N·m or
    N, the result in rad/s² or m/s².
    """
    return _with_wrenches(dyn, ("q", "dq", "tau"), (q, dq, tau), wrenches, wrench_reference,
                          out, None, 1.0)


def static_torque(dyn, q, wrenches: dict, wrench_reference: str = "local", out=None):
    """The torque that holds the arm still against gravity and the wrenches: g − Σ Jᵀ w.

    Arguments as :func:`tau_with_wrenches` (τ at dq = ddq = 0).
    """
    return _with_wrenches(dyn, ("q",), (q,), wrenches, wrench_reference, out,
                          lambda q: dyn.g(q), -1.0)


def _with_wrenches(dyn, names, inputs, wrenches, wrench_reference, out, model, sign):
    """model(*inputs) + sign Σ Jᵀ w (model None: ddq at τ + Σ Jᵀ w)."""
    wrench_reference = _reference(wrench_reference, WRENCH_REFERENCES, "wrench_reference")
    if not isinstance(wrenches, dict):
        raise InputError(f"wrenches: {type(wrenches).__name__}; give a dict {{frame: w}} with "
                         "w = [force; torque] of shape (6,) or (N, 6)")
    q = inputs[0]
    kernels = frame_kernels(dyn)
    if kernels.c and out is None:
        result = _wrenches_in_c(dyn, kernels, inputs, wrenches, wrench_reference, model)
        if result is not None:
            return result
    if out is None and _single(inputs, dyn.dof) is not None:
        total = np.zeros(dyn.dof)
        for name, wrench in wrenches.items():
            if not (type(wrench) is np.ndarray and wrench.dtype == np.float64
                    and wrench.shape == (6,) and math.isfinite(wrench @ wrench)):
                wrench = _wrench(name, wrench, 1)[0]
            total += jacobian(dyn, q, name, wrench_reference).T @ wrench
        if model is None:
            return dyn.ddq(q, inputs[1], inputs[2] + total)
        return model(*inputs) + sign * total
    arrays = _states(dyn, names, inputs)
    q = arrays[0]
    states = np.atleast_2d(q).shape[0]
    total = np.zeros((states, dyn.dof))
    for name, wrench in wrenches.items():
        frame_kernels(dyn).frame(name)
        w = _wrench(name, wrench, states)
        J = jacobian(dyn, q, name, wrench_reference).reshape(-1, 6, dyn.dof)
        total += np.einsum("sri,sr->si", J, w)
    if q.ndim == 1:
        total = total[0]
    if model is None:
        result = dyn.ddq(q, arrays[1], arrays[2] + total)
    else:
        result = np.asarray(model(*arrays), dtype=float) + sign * total
    return _result(np.asarray(result).reshape(states, -1), q.ndim == 1, (dyn.dof,), out)


def _wrenches_in_c(dyn, kernels, inputs, wrenches, wrench_reference, model):
    """model(*inputs) − Σ Jᵀ w by the C kernels x − Jᵀ w (model None: ddq at τ + Σ Jᵀ w).

    None unless every array is one the kernels take as it is (then the checked path runs).
    """
    fast = kernels.fast["wrench"][wrench_reference]
    q = inputs[0]
    x = inputs[-1] if model is None else model(*inputs)
    if type(x) is not np.ndarray:
        return None
    for name, wrench in wrenches.items():
        kernel = fast.get(name) if type(name) is str else None
        if kernel is None:
            frame = kernels.frames.get(name) if type(name) is str else None
            if frame is None or frame.body < 0:
                return None
            kernel = kernels.c_kernel(frame, "wrench", wrench_reference)
        if model is None:
            if type(wrench) is not np.ndarray:
                return None
            wrench = -wrench  # x − Jᵀ(−w) = τ + Jᵀ w
        x = kernel(q, x, wrench)
        if x is None:
            return None
    return dyn.ddq(q, inputs[1], x) if model is None else x


def _wrench(name, wrench, states: int) -> np.ndarray:
    """A wrench as shape (states, 6), checked."""
    try:
        w = np.asarray(wrench, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(one_line(f"wrenches['{name}']: {wrench!r:.40} is not an array of "
                                  "numbers; give [fx, fy, fz, tx, ty, tz]")) from exc
    if w.shape not in ((6,), (states, 6)):
        valid = "(6,)" + (f" or ({states}, 6)" if states > 1 else "")
        raise InputError(one_line(f"wrenches['{name}']: shape {w.shape}; give shape {valid}, "
                                  "[force (N); torque (N·m)]"))
    if not np.all(np.isfinite(w)):
        raise InputError(one_line(f"wrenches['{name}']: {w.tolist()!s:.80} is not finite; "
                                  "give finite values"))
    return np.broadcast_to(w, (states, 6))


class FrameMethods:
    """The frame functions as methods of a model (a mixin of ``Dynamics``).

    ``dyn.placement(q, frame)`` is ``placement(dyn, q, frame)``, and so on; ``dyn.frames``
    lists the frames' names in URDF order. ``tau`` and ``ddq`` with ``wrenches=`` are
    :func:`tau_with_wrenches` and :func:`ddq_with_wrenches`, for ``Dynamics`` to call.
    """

    # The C kernels built (frame_kernels sets it per model): the methods call them first, as
    # Dynamics calls its fast entries, which answer None for anything they do not take.
    _frame_fast: Mapping = MappingProxyType({})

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
