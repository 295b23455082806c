"""The inputs and outputs of the frame functions: checks, shapes, and the kernels' calls.

:func:`evaluate` is the one path every frame quantity takes: the C kernel's unchecked entry
when the arrays are ones it takes as they are, else the checks of :func:`check_states` (one line
naming the argument, the joint and the state) and the kernel on the checked batch.
"""

from __future__ import annotations

import math

import numpy as np

from armdyn.compiled.frame_kernels import REFERENCES, frame_kernels
from armdyn.errors import InputError, one_line

__all__ = ["call_lambdify", "check_reference", "check_states", "evaluate", "one_state", "shaped"]

def check_states(dyn, names, values):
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


def check_reference(reference, valid=REFERENCES, argument="reference") -> str:
    """``reference`` if it is one of ``valid``.

    Raises:
        InputError: naming ``argument``, the value and the valid ones.
    """
    if reference not in valid:
        raise InputError(one_line(f"{argument}={reference!r}: not a reference frame; valid: "
                                  + ", ".join(repr(r) for r in valid)))
    return reference


def shaped(values, single: bool, shape: tuple, out):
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


def call_lambdify(kernel, batch: list) -> np.ndarray:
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


def one_state(values, n: int):
    """The inputs of one state as one float64 array for the unchecked entry, or None.

    None unless every input is a finite float64 C-contiguous array of shape (n,): anything
    else goes through :func:`check_states`, which converts, broadcasts and says what is wrong.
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


def evaluate(dyn, frame_name, kind, reference, names, values, shape, out):
    """One quantity of a frame at the states ``values`` (named ``names``), shaped ``shape``.

    ``kind`` and ``reference`` as :meth:`FrameKernels.kernel` (``reference`` checked by the
    caller); ``out`` as the public functions'. Frames fixed to the world have a constant
    placement and zero motion.
    """
    kernels = frame_kernels(dyn)
    frame = kernels.frames.get(frame_name) if type(frame_name) is str else None
    if frame is None:
        frame = kernels.frame(frame_name)  # raises, naming the closest frames
    if kernels.c and frame.body >= 0:
        kernel = kernels.c_kernel(frame, kind, reference)
        result = kernel(*values, out)
        if result is not None:
            return result
        arrays = check_states(dyn, names, values)
        single = arrays[0].ndim == 1
        batch = [np.ascontiguousarray(np.atleast_2d(a)) for a in arrays]
        result = kernel(*batch)
        return shaped(result.reshape(batch[0].shape[0], -1), single, shape, out)
    if out is None and frame.body >= 0:
        inputs = one_state(values, dyn.dof)
        if inputs is not None:
            function, _ = kernels.kernel(frame, kind, reference)
            result = np.empty(shape)
            function.unsafe_real(inputs, result.reshape(-1))
            return result
    arrays = check_states(dyn, names, values)
    single = arrays[0].ndim == 1
    batch = [np.atleast_2d(a) for a in arrays]
    states = batch[0].shape[0]
    if frame.body >= 0:
        values = call_lambdify(kernels.kernel(frame, kind, reference), batch)
    elif kind == "placement":  # fixed to the world: a constant placement, no motion
        constant = np.eye(4)
        constant[:3, :3], constant[:3, 3] = frame.rotation, frame.translation
        values = np.tile(constant.ravel(), (states, 1))
    else:
        values = np.zeros((states, int(np.prod(shape))))
    return shaped(values, single, shape, out)


