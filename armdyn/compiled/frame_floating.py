"""Frames of a robot on a free-flyer base: placement in the world and Jacobians of nv columns.

A :class:`~armdyn.compiled.floating.FloatingDynamics` maps onto the fixed-base model of its
virtual chain (six joints at the base, :func:`~armdyn.compiled.floating.virtual_chain`). At
the virtual joints' zero position their rates are the free flyer's v = [v, ω] in the base
frame, so a frame's ``local`` Jacobian is the virtual chain's at (0, joints), its first six
columns the base's, as Pinocchio's; the placement in the world is the base's pose (q[:3],
the quaternion q[3:7]) times the frame's in the base frame; the other references follow
from the placement. Frames are the floating chain's links (:func:`armdyn.chain.link_frames`):
those fixed to the base belong to the virtual chain's last virtual body.

Not yet for a floating base: velocity, accelerations, J̇, the centre of mass, wrenches and
the task inertia (they need the free flyer's velocity product, not only its configuration).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armdyn.chain import Frame, link_frames
from armdyn.compiled.floating import QUATERNION_TOL
from armdyn.compiled.frame_inputs import check_reference, shaped
from armdyn.compiled.frame_kernels import frame_kernels
from armdyn.errors import FrameNotFoundError, InputError

__all__ = ["floating_jacobian", "floating_placement"]

_BASE_JOINTS = 6  # the virtual chain's joints before the robot's


def _frame(dyn, name) -> Frame:
    """The frame ``name`` as a frame of the virtual chain (registered with its kernels)."""
    frames = dyn.__dict__.get("_floating_frames")
    if frames is None:
        base = _BASE_JOINTS - 1  # the virtual body that carries the base link
        frames = {frame.name: dataclasses.replace(
            frame, body=frame.body + _BASE_JOINTS if frame.body >= 0 else base)
            for frame in link_frames(dyn.chain)}
        dyn.__dict__["_floating_frames"] = frames
    frame = frames.get(name) if isinstance(name, str) else None
    if frame is None:
        raise FrameNotFoundError(name, list(frames))
    # The virtual chain's own frames have the base link fixed to the world and lack the links
    # fixed to it: the floating chain's frames replace them.
    frame_kernels(dyn.model).frames[frame.name] = frame
    return frame


def _configuration(dyn, q) -> tuple[np.ndarray, np.ndarray, bool]:
    """(q as (N, nq), the virtual chain's q (N, n + 6), one state?) of a checked q."""
    try:
        array = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"q is not an array of numbers ({exc})") from None
    if array.ndim not in (1, 2) or array.shape[-1] != dyn.nq:
        raise InputError(f"q has shape {array.shape}; expected ({dyn.nq},) or (N, {dyn.nq}): "
                         f"[x, y, z, qx, qy, qz, qw, joints...] (nq = n + 7)")
    Q = np.atleast_2d(array)
    bad = np.argwhere(~np.isfinite(Q))
    if bad.size:
        s, k = bad[0]
        raise InputError(f"q: {Q[s, k]} at entry {k}{f' (state {s})' if Q.shape[0] > 1 else ''};"
                         " give finite values")
    norms = np.linalg.norm(Q[:, 3:7], axis=1)
    wrong = np.flatnonzero(np.abs(norms - 1) > QUATERNION_TOL)
    if wrong.size:
        s = int(wrong[0])
        raise InputError(f"q{f' (state {s})' if Q.shape[0] > 1 else ''}: the base quaternion "
                         f"q[3:7] = {Q[s, 3:7].tolist()} has norm {float(norms[s])!r}, not 1 "
                         f"(within {QUATERNION_TOL:g}); give a unit quaternion")
    virtual = np.zeros((Q.shape[0], dyn.dof + _BASE_JOINTS))
    virtual[:, _BASE_JOINTS:] = Q[:, 7:]
    return Q, virtual, array.ndim == 1


def _rotations(quaternions: np.ndarray) -> np.ndarray:
    """R (N, 3, 3) of unit quaternions (N, 4) as [qx, qy, qz, qw], as Pinocchio's.

    Written here so as to depend on floating.py's public names only.
    """
    x, y, z, w = quaternions.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)],
        axis=-2)


def _placements(dyn, Q, virtual, frame) -> np.ndarray:
    """The frame in the world, (N, 4, 4): the base pose times the frame in the base frame."""
    base = np.zeros((Q.shape[0], 4, 4))
    base[:, :3, :3] = _rotations(Q[:, 3:7])
    base[:, :3, 3] = Q[:, :3]
    base[:, 3, 3] = 1.0
    local = np.asarray(dyn.model.placement(virtual, frame.name)).reshape(-1, 4, 4)
    return base @ local


def floating_placement(dyn, q, frame, out=None) -> np.ndarray:
    """A frame's homogeneous transform in the world, (4, 4) or (N, 4, 4).

    Args:
        dyn: a free-flyer model; q: [x, y, z, qx, qy, qz, qw, joints], shape (nq,) or (N, nq).
        frame: a link name; out: optional float64 array of the result's shape.
    """
    frame = _frame(dyn, frame)
    Q, virtual, single = _configuration(dyn, q)
    return shaped(_placements(dyn, Q, virtual, frame).reshape(Q.shape[0], -1), single,
                  (4, 4), out)


def floating_jacobian(dyn, q, frame, reference="local_world_aligned", out=None):
    """A frame's Jacobian (6, nv) or (N, 6, nv), rows [linear; angular], as Pinocchio's.

    Its first six columns are the base's (v, ω in the base frame), then the joints';
    ``reference`` as for :func:`armdyn.compiled.frames.jacobian`.
    """
    reference = check_reference(reference)
    frame = _frame(dyn, frame)
    Q, virtual, single = _configuration(dyn, q)
    J = np.asarray(dyn.model.jacobian(virtual, frame.name, "local")).reshape(
        Q.shape[0], 6, dyn.nv)
    if reference != "local":
        placement = _placements(dyn, Q, virtual, frame)
        R, p = placement[:, :3, :3], placement[:, :3, 3]
        linear, angular = R @ J[:, :3], R @ J[:, 3:]
        if reference == "world":  # the spatial velocity at the world's origin: v + p × ω
            linear = linear + np.cross(p[:, :, None], angular, axis=1)
        J = np.concatenate([linear, angular], axis=1)
    return shaped(J.reshape(Q.shape[0], -1), single, (6, dyn.nv), out)
