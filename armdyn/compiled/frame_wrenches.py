"""External wrenches on frames in the dynamics: τ = RNEA − Σ Jᵀ w, forward dynamics, statics.

A wrench w = [force (N); torque (N·m)] acts at a frame's origin, in the frame's axes
(``wrench_reference="local"``) or the world's (``"local_world_aligned"``). With C kernels
built, x − J(frame)ᵀ w runs in C per frame (:func:`_wrenches_in_c`); otherwise from the
frame's Jacobian.
"""

from __future__ import annotations

import math

import numpy as np

from armdyn.compiled.frame_inputs import (
    check_reference,
    check_states,
    evaluate,
    one_state,
    shaped,
)
from armdyn.compiled.frame_kernels import WRENCH_REFERENCES, frame_kernels
from armdyn.errors import InputError, one_line

__all__ = ["ddq_with_wrenches", "static_torque", "tau_with_wrenches", "wrench_array"]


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
    if dyn.chain.floating:  # J with the base's columns (an import cycle: it imports this module)
        from armdyn.compiled.frame_floating import floating_with_wrenches

        return floating_with_wrenches(dyn, names, inputs, wrenches, wrench_reference, out,
                                      model, sign)
    wrench_reference = check_reference(wrench_reference, WRENCH_REFERENCES, "wrench_reference")
    if not isinstance(wrenches, dict):
        raise InputError(f"wrenches: {type(wrenches).__name__}; give a dict {{frame: w}} with "
                         "w = [force; torque] of shape (6,) or (N, 6)")
    q = inputs[0]
    kernels = frame_kernels(dyn)
    if kernels.c and out is None:
        result = _wrenches_in_c(dyn, kernels, inputs, wrenches, wrench_reference, model)
        if result is not None:
            return result
    if out is None and one_state(inputs, dyn.dof) is not None:
        total = np.zeros(dyn.dof)
        for name, wrench in wrenches.items():
            if not (type(wrench) is np.ndarray and wrench.dtype == np.float64
                    and wrench.shape == (6,) and math.isfinite(wrench @ wrench)):
                wrench = wrench_array(name, wrench, 1)[0]
            total += _jacobian(dyn, q, name, wrench_reference).T @ wrench
        if model is None:
            return dyn.ddq(q, inputs[1], inputs[2] + total)
        return model(*inputs) + sign * total
    arrays = check_states(dyn, names, inputs)
    q = arrays[0]
    states = np.atleast_2d(q).shape[0]
    total = np.zeros((states, dyn.dof))
    for name, wrench in wrenches.items():
        frame_kernels(dyn).frame(name)
        w = wrench_array(name, wrench, states)
        J = _jacobian(dyn, q, name, wrench_reference).reshape(-1, 6, dyn.dof)
        total += np.einsum("sri,sr->si", J, w)
    if q.ndim == 1:
        total = total[0]
    if model is None:
        result = dyn.ddq(q, arrays[1], arrays[2] + total)
    else:
        result = np.asarray(model(*arrays), dtype=float) + sign * total
    return shaped(np.asarray(result).reshape(states, -1), q.ndim == 1, (dyn.dof,), out)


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


def _jacobian(dyn, q, name, wrench_reference: str) -> np.ndarray:
    """The frame's Jacobian in the wrench's reference (as ``frames.jacobian``)."""
    return evaluate(dyn, name, "jacobian", wrench_reference, ("q",), (q,), (6, dyn.dof), None)


def wrench_array(name, wrench, states: int) -> np.ndarray:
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


