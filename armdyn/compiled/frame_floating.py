"""Frames of a robot on a floating base (free flyer or planar): every frame quantity, nv columns.

A :class:`~armdyn.compiled.floating.FloatingDynamics` maps onto the fixed-base model of its
virtual chain (k = 6 joints at the base for a free flyer, 3 for a planar base,
:func:`~armdyn.compiled.floating.virtual_chain`). At the virtual joints' zero position their
rates are the base's v (its velocity in its own frame, Pinocchio's), so the frame-relative
(``local``) quantities are the virtual chain's at (0, joints):

* the Jacobian J (the base's k columns first, as Pinocchio's) and the velocity J v;
* the spatial acceleration at the virtual ddq = a − c(v) on the base's entries, c(v) the
  virtual joints' velocity product (Pinocchio's free flyer and planar joint have none);
* J̇: the virtual chain's less what moving its virtual joints would do to the base columns,
  J[:, :k] E(v), E's column j = −Σ_{i>j} v_i Sᵀ(S_i × S_j) (S the virtual joints' motion
  axes, × the motion cross product), so that E(v) v_B = c(v);
* the centre of mass and its Jacobian in the base frame.

The base's pose (q[:3], the quaternion q[3:7]; planar x, y, (cos θ, sin θ)) then moves them
into the world: the placement is the base pose times the frame's in the base frame,
``local_world_aligned`` turns both halves by the frame's R, ``world`` acts with the frame's
placement (linear + p × angular), and J̇ picks up the time derivative of that map
(Ṙ = R [ω]×, Ẋ = X [v]×). Classical accelerations add ω × v to the spatial ones in the same
reference (Pinocchio's ``getFrameClassicalAcceleration``). Wrenches act through Jᵀ w on the
floating model's τ (``[force, moment on the base in the base frame, joint torques]``).
Frames are the floating chain's links (:func:`armdyn.chain.link_frames`): those fixed to the
base belong to the virtual chain's last virtual body.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from armdyn.chain import PLANAR_BASE, Frame, link_frames
from armdyn.compiled.floating_state import rotation_matrices, skew
from armdyn.compiled.frame_inputs import check_reference
from armdyn.compiled.frame_kernels import WRENCH_REFERENCES, frame_kernels
from armdyn.compiled.frame_wrenches import wrench_array
from armdyn.compiled.task_inertia import check_linear, operational_inertia
from armdyn.errors import FrameNotFoundError, InputError

__all__ = ["floating_acceleration", "floating_com", "floating_com_jacobian",
           "floating_jacobian", "floating_jacobian_dot", "floating_placement",
           "floating_task_inertia", "floating_velocity", "floating_with_wrenches",
           "prepare_floating_frames"]


def _base_joints(dyn) -> int:
    """k: the virtual chain's joints before the robot's (6 free flyer, 3 planar)."""
    return dyn.nv - dyn.dof


def _frame(dyn, name) -> Frame:
    """The frame ``name`` as a frame of the virtual chain (registered with its kernels)."""
    frames = dyn.__dict__.get("_floating_frames")
    if frames is None:
        k = _base_joints(dyn)
        base = k - 1  # the virtual body that carries the base link
        frames = {frame.name: dataclasses.replace(
            frame, body=frame.body + k if frame.body >= 0 else base)
            for frame in link_frames(dyn.chain)}
        dyn.__dict__["_floating_frames"] = frames
    frame = frames.get(name) if isinstance(name, str) else None
    if frame is None:
        raise FrameNotFoundError(name, list(frames))
    # The virtual chain's own frames have the base link fixed to the world and lack the links
    # fixed to it: the floating chain's frames replace them.
    frame_kernels(dyn.model).frames[frame.name] = frame
    return frame


def _states(dyn, named) -> tuple[list[np.ndarray], np.ndarray, tuple]:
    """([q (N, nq), others (N, nv)…], the virtual chain's q (N, nv), the batch shape).

    Raises:
        InputError: a shape that is neither (size,) nor (N, size), batches that differ, a
            value that is not finite (naming the argument, the entry and the state), or a
            base orientation not of unit length (never normalised).
    """
    flat, batch = dyn._states(named)
    virtual, _ = dyn._configuration(flat[0])
    return flat, virtual, batch


def _base_poses(dyn, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R (N, 3, 3), p (N, 3)) of the base in the world, as Pinocchio's root joint."""
    if dyn.chain.root_joint == PLANAR_BASE:
        c, s = Q[:, 2], Q[:, 3]
        R = np.zeros((Q.shape[0], 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        p = np.zeros((Q.shape[0], 3))
        p[:, :2] = Q[:, :2]
        return R, p
    return rotation_matrices(Q[:, 3:7]), Q[:, :3]


def _world_placements(dyn, Q, virtual, frame) -> np.ndarray:
    """The frame in the world, (N, 4, 4): the base pose times the frame in the base frame."""
    R, p = _base_poses(dyn, Q)
    base = np.zeros((Q.shape[0], 4, 4))
    base[:, :3, :3], base[:, :3, 3], base[:, 3, 3] = R, p, 1.0
    local = np.asarray(dyn.model.placement(virtual, frame.name)).reshape(-1, 4, 4)
    return base @ local


def _motion_axes(dyn) -> np.ndarray:
    """S (6, k): the virtual joints' motion axes [linear; angular], in the base frame."""
    axes = dyn.__dict__.get("_virtual_axes")
    if axes is None:
        k = _base_joints(dyn)
        axes = np.zeros((6, k))
        for j, joint in enumerate(dyn.model.chain.joints[:k]):
            axes[(3 if joint.is_revolute else 0):(6 if joint.is_revolute else 3), j] = joint.axis
        dyn.__dict__["_virtual_axes"] = axes
    return axes


def _cross_matrices(motion: np.ndarray) -> np.ndarray:
    """[m]× (…, 6, 6) of motions m = [v; ω] (…, 6): the motion cross product m × ·."""
    v, w = motion[..., :3], motion[..., 3:]
    out = np.zeros(motion.shape[:-1] + (6, 6))
    out[..., :3, :3] = out[..., 3:, 3:] = skew(w)
    out[..., :3, 3:] = skew(v)
    return out


def _base_rate(dyn, v: np.ndarray) -> np.ndarray:
    """E(v) (N, k, k) of the module docstring: column j is −Σ_{i>j} v_i Sᵀ(S_i × S_j)."""
    S = _motion_axes(dyn)
    k = S.shape[1]
    crosses = _cross_matrices(S.T)  # [S_i]× (k, 6, 6)
    # P[i, :, j] = Sᵀ (S_i × S_j), kept for i > j only
    P = np.einsum("ra,irs,sj->iaj", S, crosses, S) * np.tril(np.ones((k, k)), -1)[:, None, :]
    return -np.einsum("ni,iaj->naj", v[:, :k], P)


def _velocity_product(dyn, v: np.ndarray) -> np.ndarray:
    """c(v) = E(v) v_B (N, k): the virtual chain's base acceleration at ddq = 0."""
    k = _base_joints(dyn)
    return np.einsum("naj,nj->na", _base_rate(dyn, v), v[:, :k])


def _turned(R: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Both halves of x (N, 6, …) turned by R (N, 3, 3)."""
    return np.concatenate([R @ x[:, :3], R @ x[:, 3:]], axis=1)


def _acted(placement: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Motions x (N, 6, …) in the frame's axes at its origin, moved to the world's origin."""
    R, p = placement[:, :3, :3], placement[:, :3, 3]
    linear, angular = R @ x[:, :3], R @ x[:, 3:]
    return np.concatenate([linear + np.cross(p[:, :, None], angular, axis=1), angular], axis=1)


def _in_reference(reference, placement, x):
    """Motions x (N, 6, …) given ``local`` in ``reference``."""
    if reference == "local":
        return x
    if reference == "local_world_aligned":
        return _turned(placement[:, :3, :3], x)
    return _acted(placement, x)


def floating_placement(dyn, q, frame, out=None) -> np.ndarray:
    """A frame's homogeneous transform in the world, (4, 4) or (N, 4, 4).

    Args:
        dyn: a floating model; q: [x, y, z, qx, qy, qz, qw, joints] (planar: [x, y, cos θ,
            sin θ, joints]), shape (nq,) or (N, nq).
        frame: a link name; out: optional float64 array of the result's shape.
    """
    frame = _frame(dyn, frame)
    (Q,), virtual, batch = _states(dyn, [("q", q)])
    return dyn._shaped(_world_placements(dyn, Q, virtual, frame), batch, out)


def _local_jacobian(dyn, virtual, frame) -> np.ndarray:
    return np.asarray(dyn.model.jacobian(virtual, frame.name, "local")).reshape(
        virtual.shape[0], 6, dyn.nv)


def floating_jacobian(dyn, q, frame, reference="local_world_aligned", out=None):
    """A frame's Jacobian (6, nv) or (N, 6, nv), rows [linear; angular], as Pinocchio's.

    Its first columns are the base's (v, ω in the base frame), then the joints';
    ``reference`` as for :func:`armdyn.compiled.frames.jacobian`.
    """
    reference = check_reference(reference)
    frame = _frame(dyn, frame)
    (Q,), virtual, batch = _states(dyn, [("q", q)])
    J = _local_jacobian(dyn, virtual, frame)
    if reference != "local":
        J = _in_reference(reference, _world_placements(dyn, Q, virtual, frame), J)
    return dyn._shaped(J, batch, out)


def _local_velocity(dyn, virtual, v, frame) -> np.ndarray:
    return np.asarray(dyn.model.velocity(virtual, v, frame.name, "local")).reshape(-1, 6)


def floating_velocity(dyn, q, v, frame, reference="local_world_aligned", out=None):
    """The frame's velocity J v (6,) or (N, 6) in ``reference`` (``getFrameVelocity``)."""
    reference = check_reference(reference)
    frame = _frame(dyn, frame)
    (Q, V), virtual, batch = _states(dyn, [("q", q), ("v", v)])
    velocity = _local_velocity(dyn, virtual, V, frame)
    if reference != "local":
        placement = _world_placements(dyn, Q, virtual, frame)
        velocity = _in_reference(reference, placement, velocity[:, :, None])[:, :, 0]
    return dyn._shaped(velocity, batch, out)


def floating_acceleration(dyn, q, v, a, frame, reference="local_world_aligned",
                          classical=True, out=None):
    """The frame's acceleration J a + J̇ v (6,) or (N, 6), as Pinocchio's.

    ``classical``: True as ``getFrameClassicalAcceleration``, False the spatial one of
    ``getFrameAcceleration``; a = 0 gives the drift J̇ v.
    """
    reference = check_reference(reference)
    if not isinstance(classical, (bool, np.bool_)):
        raise InputError(f"classical={classical!r}: give True (classical) or False (spatial)")
    frame = _frame(dyn, frame)
    (Q, V, A), virtual, batch = _states(dyn, [("q", q), ("v", v), ("a", a)])
    k = _base_joints(dyn)
    shifted = A.copy()
    shifted[:, :k] -= _velocity_product(dyn, V)
    spatial = np.asarray(dyn.model.acceleration(virtual, V, shifted, frame.name, "local",
                                                classical=False)).reshape(-1, 6)
    velocity = _local_velocity(dyn, virtual, V, frame)
    if reference != "local":
        placement = _world_placements(dyn, Q, virtual, frame)
        spatial = _in_reference(reference, placement, spatial[:, :, None])[:, :, 0]
        velocity = _in_reference(reference, placement, velocity[:, :, None])[:, :, 0]
    if classical:
        spatial = spatial.copy()
        spatial[:, :3] += np.cross(velocity[:, 3:], velocity[:, :3])
    return dyn._shaped(spatial, batch, out)


def floating_jacobian_dot(dyn, q, v, frame, reference="local_world_aligned", out=None):
    """The Jacobian's time variation (6, nv) or (N, 6, nv) (``getFrameJacobianTimeVariation``).

    d/dt of the Jacobian in ``reference`` as the base moves with v.
    """
    reference = check_reference(reference)
    frame = _frame(dyn, frame)
    (Q, V), virtual, batch = _states(dyn, [("q", q), ("v", v)])
    k = _base_joints(dyn)
    J = _local_jacobian(dyn, virtual, frame)
    rate = np.asarray(dyn.model.jacobian_dot(virtual, V, frame.name, "local")).reshape(J.shape)
    rate = rate.copy()
    rate[:, :, :k] -= J[:, :, :k] @ _base_rate(dyn, V)
    if reference != "local":
        placement = _world_placements(dyn, Q, virtual, frame)
        velocity = _local_velocity(dyn, virtual, V, frame)
        if reference == "local_world_aligned":  # d/dt (R J) = R (J̇ + [ω]× J), half by half
            turn = np.zeros((J.shape[0], 6, 6))
            turn[:, :3, :3] = turn[:, 3:, 3:] = skew(velocity[:, 3:])
        else:  # d/dt (X J) = X (J̇ + [v]× J)
            turn = _cross_matrices(velocity)
        rate = _in_reference(reference, placement, rate + turn @ J)
    return dyn._shaped(rate, batch, out)


def floating_com(dyn, q, out=None) -> np.ndarray:
    """The centre of mass in the world (3,) or (N, 3), m, as Pinocchio's ``centerOfMass``."""
    (Q,), virtual, batch = _states(dyn, [("q", q)])
    R, p = _base_poses(dyn, Q)
    local = np.asarray(dyn.model.com(virtual)).reshape(-1, 3)
    return dyn._shaped(np.einsum("nij,nj->ni", R, local) + p, batch, out)


def floating_com_jacobian(dyn, q, out=None) -> np.ndarray:
    """J_com (3, nv) or (N, 3, nv): d com / dt = J_com v, Pinocchio's ``jacobianCenterOfMass``."""
    (Q,), virtual, batch = _states(dyn, [("q", q)])
    R, _ = _base_poses(dyn, Q)
    local = np.asarray(dyn.model.com_jacobian(virtual)).reshape(-1, 3, dyn.nv)
    return dyn._shaped(R @ local, batch, out)


def floating_with_wrenches(dyn, names, inputs, wrenches, wrench_reference, out, model, sign):
    """model(*inputs) + sign Σ Jᵀ w (model None: ddq at τ + Σ Jᵀ w), as ``frame_wrenches``."""
    wrench_reference = check_reference(wrench_reference, WRENCH_REFERENCES, "wrench_reference")
    if not isinstance(wrenches, dict):
        raise InputError(f"wrenches: {type(wrenches).__name__}; give a dict {{frame: w}} with "
                         "w = [force; torque] of shape (6,) or (N, 6)")
    arrays, virtual, batch = _states(dyn, list(zip(names, inputs)))
    Q = arrays[0]
    states = Q.shape[0]
    total = np.zeros((states, dyn.nv))
    for name, wrench in wrenches.items():
        frame = _frame(dyn, name)
        w = wrench_array(name, wrench, states)
        J = _local_jacobian(dyn, virtual, frame)
        if wrench_reference != "local":
            J = _in_reference(wrench_reference, _world_placements(dyn, Q, virtual, frame), J)
        total += np.einsum("sri,sr->si", J, w)
    if model is None:
        result = dyn.ddq(arrays[0], arrays[1], arrays[2] + total)
    else:
        result = np.asarray(model(*arrays), dtype=float) + sign * total
    return dyn._shaped(np.asarray(result).reshape(states, -1), batch, out)


def floating_task_inertia(dyn, q, frame, linear=False, reference="local_world_aligned",
                          out=None) -> np.ndarray:
    """Λ = (J M⁻¹ Jᵀ)⁻¹ of a frame on a floating base ((6, 6), or (3, 3) with ``linear``).

    As :func:`armdyn.compiled.frames.task_inertia`, J and M with the base's rows and columns.
    """
    rows = check_linear(linear)
    reference = check_reference(reference)
    name = frame
    frame = _frame(dyn, frame)
    (Q,), virtual, batch = _states(dyn, [("q", q)])
    J = _local_jacobian(dyn, virtual, frame)
    if reference != "local":
        J = _in_reference(reference, _world_placements(dyn, Q, virtual, frame), J)
    M = np.asarray(dyn.M(Q)).reshape(-1, dyn.nv, dyn.nv)
    return dyn._shaped(operational_inertia(J[:, :rows, :], M, name, Q), batch, out)


def prepare_floating_frames(dyn, names) -> None:
    """Build the virtual chain's C kernel of every quantity of each frame at once.

    As :meth:`~armdyn.compiled.frame_kernels.FrameKernels.prepare_frames`: for code that
    needs every quantity of many frames (tests, validation); nothing without C kernels.
    """
    frames = [_frame(dyn, name).name for name in names]
    frame_kernels(dyn.model).prepare_frames(frames)
