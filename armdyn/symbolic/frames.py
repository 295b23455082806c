"""Kinematics of one frame (a URDF link) as symbols of a :class:`Program`.

For a frame fixed to body b at (R_fb, p_fb) in joint b's frame, with R_b, p_b the body's
rotation and frame origin (positions from the first joint's origin o_0, as in
:mod:`armdyn.symbolic.kinematics`), the frame sits at R = R_b R_fb, p = p_b + R_b p_fb;
in the root frame its origin is o_0 + p (o_0 a constant: the base's pose and the first
joint's origin).

The Jacobians are Pinocchio's, rows [linear; angular], in its three references:

* ``local_world_aligned``: the frame origin's velocity and the angular velocity, world axes:
  column j of a joint supporting b is [z_j × (p − o_j); z_j] (revolute) or [z_j; 0]
  (prismatic), the others zero;
* ``world``: the spatial velocity at the root's origin: [o_j × z_j; z_j] (o_j in the root
  frame) or [z_j; 0];
* ``local``: ``local_world_aligned`` in the frame's axes, Rᵀ times each half.

Time derivatives d/dt = Σ_k dq_k ∂/∂q_k are taken by the program's forward mode. Pinocchio's
``getFrameJacobianTimeVariation`` is d/dt of the Jacobian in each of the three references
(checked against it); the local one is Rᵀ J̇ − ω × J of the aligned one, half by half. The
spatial accelerations are those of ``getFrameAcceleration``: d/dt of the ``local`` or
``world`` velocity, and for ``local_world_aligned`` the ``local`` one in world axes; the
classical accelerations add ω × v to the linear half (in the same reference), as
``getFrameClassicalAcceleration``.

The centre of mass is that of the moving bodies (Pinocchio's ``centerOfMass``: what is fixed
to the world does not move and does not count), its Jacobian ∂c/∂q.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import symengine as se

from armdyn.chain import Chain, Frame
from armdyn.symbolic.kinematics import _inputs, body_frames
from armdyn.symbolic.parametric import (
    link_pose,
    parameter_symbols,
    parametric_chain,
    urdf_expressions,
)
from armdyn.symbolic.program import Program
from armdyn.symbolic.vectors import (
    ZERO,
    add,
    constant,
    cross,
    matmul,
    matrix,
    matvec,
    transpose_times,
    vector,
)

REFERENCES = ("local", "world", "local_world_aligned")


@dataclass
class FrameExpressions:
    """One frame's kinematics as symbols of :attr:`program` (lists of expressions).

    Attributes:
        program: the straight-line program defining every symbol.
        q, dq, ddq: the input symbols (q_i stands for cos q_i, sin q_i of revolute joints
            through the program's inputs; :meth:`Program.expand` gives closed forms in q).
        placement: 4 × 4 nested list, [[R, p], [0, 1]] in the root frame.
        jacobian, jacobian_dot: {reference: 6 × n nested list}, rows [linear; angular].
        velocity: {reference: 6}; acceleration, classical: {reference: 6}, spatial and
            classical accelerations.
    """

    program: Program
    q: list
    dq: list
    ddq: list
    placement: list
    jacobian: dict
    jacobian_dot: dict
    velocity: dict
    acceleration: dict
    classical: dict


def first_origin(chain: Chain) -> np.ndarray:
    """The first joint's origin o_0 in the root frame, shape (3,), m."""
    return chain.base_rotation @ chain.joints[0].origin_translation + chain.base_translation


def _bodies(chain: Chain, program: Program, cos_sin: dict, q: list, last: int):
    """Rotation, frame origin, joint axis and joint origin of bodies 0 … last (tracked)."""

    def let_all(values):
        return [program.let(v) for v in values]

    frames = list(itertools.islice(body_frames(chain, q, cos_sin, let_all), last + 1))
    rotations, positions, axes, origins = (list(part) for part in zip(*frames))
    return rotations, positions, axes, origins


def _time_derivative(program: Program, expr, dq):
    """d/dt of an expression of tracked symbols: Σ_k dq_k ∂expr/∂q_k (a symbol)."""
    derivative = program.derivative(se.sympify(expr))
    return program.let(sum((d * dq[k] for k, d in derivative.items()), ZERO), track=False)


def frame_expressions(chain: Chain, frame: Frame, program: Program | None = None,
                      pose: tuple | None = None, origin: list | None = None) -> FrameExpressions:
    """The kinematics of a frame fixed to a moving body (``frame.body`` ≥ 0) as symbols.

    A parametric model's chain (:func:`parametric_frame_expressions`) gives its ``program``,
    the frame's ``pose`` (R, t) in its body and the first joint's ``origin`` o_0 as
    expressions; by default they are the frame's and the chain's numbers.
    """
    program = program or Program()
    q, dq, ddq, cos_sin = _inputs(chain, program)
    n, b = chain.dof, frame.body
    rotations, positions, axes, origins = _bodies(chain, program, cos_sin, q, b)
    rotation, translation = pose or (frame.rotation, frame.translation)
    R = [[program.let(v) for v in row]
         for row in matmul(rotations[b], matrix(rotation))]
    p = [program.let(v) for v in add(positions[b], matvec(rotations[b],
                                                          vector(translation)))]
    o0 = vector(first_origin(chain)) if origin is None else origin
    p_root = [program.let(o + v, track=False) for o, v in zip(o0, p)]
    one = se.Integer(1)
    placement = [R[0] + [p_root[0]], R[1] + [p_root[1]], R[2] + [p_root[2]],
                 [ZERO, ZERO, ZERO, one]]
    columns = _columns(chain, program, b, R, p, o0, axes, origins)
    jacobian = {ref: [[cols[j][r] for j in range(n)] for r in range(6)]
                for ref, cols in columns.items()}
    velocity = {ref: [program.let(sum((J[r][j] * dq[j] for j in range(n)), ZERO))
                      for r in range(6)] for ref, J in jacobian.items()}
    rate = _rates(program, R, jacobian, columns["local"], velocity["local"][3:], dq)
    spatial, classical = _accelerations(program, jacobian, rate, velocity, dq, ddq)
    return FrameExpressions(program, q, dq, ddq, placement, jacobian, rate, velocity, spatial,
                            classical)


def _columns(chain: Chain, program: Program, b: int, R, p, o0, axes, origins) -> dict:
    """{reference: n columns [linear; angular]} of the Jacobian of a frame of body b at (R, p)."""
    aligned, world = [], []
    for j in range(chain.dof):
        if not chain.supported(j, b):  # j does not move body b (j > b, or another branch)
            aligned.append([ZERO] * 6)
            world.append([ZERO] * 6)
        elif chain.joints[j].is_revolute:
            lever = [program.let(v) for v in cross(axes[j], [a - o for a, o in
                                                               zip(p, origins[j])])]
            moment = [program.let(v) for v in cross(add(o0, origins[j]), axes[j])]
            aligned.append(lever + axes[j])
            world.append(moment + axes[j])
        else:
            aligned.append(axes[j] + [ZERO] * 3)
            world.append(axes[j] + [ZERO] * 3)
    local = [[program.let(v) for v in transpose_times(R, c[:3]) + transpose_times(R, c[3:])]
             for c in aligned]
    return {"local": local, "world": world, "local_world_aligned": aligned}


def _rates(program: Program, R, jacobian: dict, local: list, omega: list, dq: list) -> dict:
    """{reference: J̇ (6 × n)}: forward mode for world and aligned; local from the aligned.

    ``local``: the local Jacobian's columns; ``omega``: the local angular velocity.
    """
    n = len(dq)
    rate = {ref: [[_time_derivative(program, J[r][j], dq) for j in range(n)] for r in range(6)]
            for ref, J in jacobian.items() if ref != "local"}
    # d/dt (Rᵀ J_aligned) = Rᵀ J̇_aligned − ω_local × J_local, half by half (Ṙ = [ω]× R):
    # far cheaper than forward mode through Rᵀ.
    aligned_rate = rate["local_world_aligned"]
    rate["local"] = [[None] * n for _ in range(6)]
    for j in range(n):
        for half in (0, 3):
            turned = transpose_times(R, [aligned_rate[half + r][j] for r in range(3)])
            carried = cross(omega, [local[j][half + r] for r in range(3)])
            for r in range(3):
                rate["local"][half + r][j] = program.let(turned[r] - carried[r], track=False)
    return rate


def _accelerations(program: Program, jacobian: dict, rate: dict, velocity: dict, dq: list,
                   ddq: list) -> tuple[dict, dict]:
    """({reference: spatial acceleration}, {reference: classical acceleration}), 6 each."""
    n = len(dq)

    def combine(J, dJ):
        return [program.let(sum((J[r][j] * ddq[j] + dJ[r][j] * dq[j] for j in range(n)), ZERO),
                            track=False) for r in range(6)]

    spatial = {ref: combine(jacobian[ref], rate[ref]) for ref in ("local", "world")}
    derivative_aligned = combine(jacobian["local_world_aligned"], rate["local_world_aligned"])
    v = velocity["local_world_aligned"]
    drift = cross(v[3:], v[:3])  # ω × v, world axes
    spatial["local_world_aligned"] = [program.let(x, track=False) for x in (
        [a - d for a, d in zip(derivative_aligned[:3], drift)] + derivative_aligned[3:])]
    classical = {"local_world_aligned": derivative_aligned}
    for ref in ("local", "world"):
        w = velocity[ref]
        extra = cross(w[3:], w[:3])
        classical[ref] = [program.let(a + e, track=False)
                          for a, e in zip(spatial[ref][:3], extra)] + spatial[ref][3:]
    return spatial, classical


def parametric_frame_expressions(chain: Chain, space, parameters, frame: Frame):
    """A frame's kinematics with the URDF numbers of ``parameters`` as symbols p0, p1, ….

    Joint origins among them move the frame (through the bodies' joints, and through the
    fixed joints between the frame's link and its body's first link).

    Args:
        chain: the chain; space: its :class:`~armdyn.description.ParameterSpace`;
        parameters: a :class:`~armdyn.description.ParameterMap` (the model's inputs).
        frame: a frame of a moving body.

    Returns:
        (:class:`FrameExpressions`, the symbols p0 … p<k-1>).
    """
    program, symbols, expressions, model, origin = _parametric_model(chain, space, parameters)
    pose = link_pose(chain.bodies[frame.body], space, expressions, frame.name)
    return frame_expressions(model, frame, program, pose, origin), symbols


def _parametric_model(chain: Chain, space, parameters):
    """The chain's model with the URDF numbers of ``parameters`` as symbols.

    Returns:
        (program, the symbols p0 …, the URDF's numbers as expressions of them, the model,
        the first joint's origin in the root frame).
    """
    program = Program()
    symbols = parameter_symbols(len(parameters.inputs))
    expressions = urdf_expressions(parameters, symbols)

    def let(expr):
        return program.let(expr, track=False)

    model = parametric_chain(chain, space, expressions, let=let)
    first = model.joints[0].origin_translation
    origin = [let(v) for v in add(matvec(matrix(chain.base_rotation), vector(first)),
                                  vector(chain.base_translation))]
    return program, symbols, expressions, model, origin


@dataclass
class CentreOfMass:
    """The moving bodies' centre of mass as symbols of :attr:`program`.

    Attributes:
        program, q: the program and its input symbols.
        com: 3 expressions, root frame, m; jacobian: 3 × n nested list, ∂com/∂q.
        mass: the moving mass, kg (an expression of a parametric model's symbols).
    """

    program: Program
    q: list
    com: list
    jacobian: list
    mass: Any


def centre_of_mass(chain: Chain, program: Program | None = None,
                   origin: list | None = None) -> CentreOfMass:
    """The centre of mass of the chain's moving bodies and its Jacobian, as symbols.

    A parametric model's chain (:func:`parametric_centre_of_mass`) gives its ``program``
    and the first joint's ``origin`` o_0 as expressions; its masses and centres of mass may
    be expressions too (:attr:`CentreOfMass.mass` is then one).
    """
    program = program or Program()
    q, _, _, cos_sin = _inputs(chain, program)
    n = chain.dof
    rotations, positions, _, _ = _bodies(chain, program, cos_sin, q, n - 1)
    total = sum((constant(body.inertia.mass) for body in chain.bodies), ZERO)
    base = chain.base_inertia.mass if chain.base_inertia is not None else 0.0
    mass = chain.total_mass if total.is_Number else program.let(total + base, track=False)
    weighted = [ZERO] * 3
    for i, body in enumerate(chain.bodies):
        c = add(positions[i], matvec(rotations[i], vector(body.inertia.com)))
        weighted = add(weighted, [constant(body.inertia.mass) * v for v in c])
    o0 = vector(first_origin(chain)) if origin is None else origin
    if total.is_Number:
        share = constant(1.0 / float(total)) if float(total) > 0 else ZERO
    else:  # the moving bodies' mass as an expression of the parameters
        share = program.let(1 / total, track=False)
    relative = [program.let(share * w) for w in weighted]
    com = [program.let(o + v, track=False) for o, v in zip(o0, relative)]
    jacobian = [[program.d(v, j) for j in range(n)] for v in relative]
    return CentreOfMass(program, q, com, jacobian, mass)


def parametric_centre_of_mass(chain: Chain, space, parameters):
    """The centre of mass and its Jacobian with the URDF numbers of ``parameters`` as symbols.

    Masses, centres of mass and joint origins among them move it.

    Returns:
        (:class:`CentreOfMass`, the symbols p0 … p<k-1>).
    """
    program, symbols, _, model, origin = _parametric_model(chain, space, parameters)
    return centre_of_mass(model, program, origin), symbols
