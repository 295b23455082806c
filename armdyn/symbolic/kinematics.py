"""Forward kinematics and link Jacobians of a chain, as symbols of a :class:`Program`.

For body i, with R_i its rotation and p_i its frame origin in the world frame:

* joint i sits in its parent body λ(i)'s frame at a fixed origin (λ(i) = i − 1 on a serial
  chain, the base for −1), so its origin o_i and unit axis z_i in the world frame follow from
  R_λ(i), p_λ(i); a revolute joint then turns the frame by Rodrigues' formula about z_i, a
  prismatic one slides it: p_i = o_i + z_i q_i;
* the centre of mass is c_i = p_i + R_i c_i^body, the inertia R_i I_i R_iᵀ;
* column j of the linear Jacobian J_v_i = ∂c_i/∂q for a joint j that supports body i (j = i or
  an ancestor of it) is z_j × (c_i − o_j) (revolute) or z_j (prismatic); of the angular
  Jacobian J_w_i it is z_j (revolute) or 0 (prismatic); the other columns are structural
  zeros (on a tree, a joint's terms involve only its supporting joints).

Positions are measured from the first joint's origin o_0, along the world axes: translating
the whole arm changes none of M, C, g and τ (gravity is uniform), while positions measured
from a root frame far away would cost accuracy, ~2e-15·(distance in m)² relative, as the
terms of M and of the Jacobians' cross products cancel. The base's rotation is kept: it
sets the direction of gravity.

The inputs are q_i for prismatic joints and (cos q_i, sin q_i) for revolute ones, so that
each trigonometric function is computed once per call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import symengine as se

from armdyn.chain import Chain
from armdyn.symbolic.program import Program
from armdyn.symbolic.vectors import (
    ZERO,
    add,
    axis_rotation,
    cross,
    matmul,
    matrix,
    matvec,
    transpose,
    vector,
)


@dataclass
class Kinematics:
    """World-frame kinematics of every body as program symbols.

    Positions are relative to the first joint's origin o_0 (so o_0 = 0), directions are in
    the world frame.

    Attributes:
        q, dq, ddq: input symbols; cos_sin: {i: (cos q_i, sin q_i) symbols} of revolute joints.
        axes[i]: world axis z_i of joint i; origins[i]: world position o_i of joint i;
        positions[i]: origin p_i of body i's frame (o_i, or o_i + z_i q_i for prismatic);
        coms[i]: centre of mass c_i; world_inertias[i][a][b] (a <= b): R_i I_i R_iᵀ;
        linear[i][j], angular[i][j]: column j of J_v_i and J_w_i;
        suffix_inertias[j][a][b] (a <= b): Σ_{i in subtree(j)} R_i I_i R_iᵀ (a serial
            chain: Σ_{i ≥ j}).
    """

    q: list
    dq: list
    ddq: list
    cos_sin: dict
    axes: list
    origins: list
    positions: list
    coms: list
    world_inertias: list
    linear: list
    angular: list
    suffix_inertias: list

    def inertia_below(self, j, a, b):
        """Entry (a, b) of Σ_{i in subtree(j)} R_i I_i R_iᵀ."""
        return self.suffix_inertias[j][min(a, b)][max(a, b)]

    def world_inertia(self, i, a, b):
        """Entry (a, b) of R_i I_i R_iᵀ."""
        return self.world_inertias[i][min(a, b)][max(a, b)]


def kinematics(chain: Chain, program: Program, track: bool = True,
               at_zero: frozenset = frozenset()) -> Kinematics:
    """Forward kinematics and Jacobians of every body as named symbols.

    With ``track`` every symbol carries its derivatives ∂/∂q (needed for C by Christoffel
    symbols); without, the program is plain straight-line code. ``at_zero``: joints whose
    position is always 0 where the model is used (a free flyer's virtual joints): their q
    (or cos q, sin q) are the numbers 0 (1, 0), so the expressions they enter simplify; their
    rates stay inputs, and derivatives with respect to their positions are not the chain's.
    """
    q, dq, ddq, cos_sin = _inputs(chain, program, at_zero)

    def let_all(values):
        return [program.let(v, track=track) for v in values]

    frames = _forward_kinematics(chain, program, q, cos_sin, let_all, track)
    axes, origins, positions, coms, world_inertias = frames
    suffix = _suffix_inertias(chain, program, world_inertias, track)
    linear, angular = _jacobian_columns(chain, axes, origins, coms, let_all)
    return Kinematics(q, dq, ddq, cos_sin, axes, origins, positions, coms, world_inertias,
                      linear, angular, suffix)


def _inputs(chain: Chain, program: Program, at_zero: frozenset = frozenset()):
    """q, dq, ddq symbols and the (cos q_i, sin q_i) inputs of revolute joints.

    The joints of ``at_zero`` have the numbers q_i = 0 (cos q_i = 1, sin q_i = 0) instead.
    """
    q, dq, ddq, cos_sin = [], [], [], {}
    for i, joint in enumerate(chain.joints):
        q_i = se.Symbol(f"q{i + 1}")
        if i in at_zero:
            q_i = se.Integer(0)
            if joint.is_revolute:
                cos_sin[i] = (se.Integer(1), se.Integer(0))
        elif joint.is_revolute:
            s_i = se.Symbol(f"s{i + 1}")
            c_i = program.input(f"c{i + 1}", {i: -s_i}, value=se.cos(q_i))
            program.input(f"s{i + 1}", {i: c_i}, value=se.sin(q_i))
            cos_sin[i] = (c_i, s_i)
        else:
            program.input(f"q{i + 1}", {i: se.Integer(1)})
        q.append(q_i)
        dq.append(se.Symbol(f"dq{i + 1}"))
        ddq.append(se.Symbol(f"ddq{i + 1}"))
    return q, dq, ddq, cos_sin


def body_frames(chain, q, cos_sin, let_all):
    """Per body, in chain order: rotation R_i, frame origin p_i, joint axis z_i, joint origin o_i.

    Positions are measured from o_0; a generator, so stop it after the bodies needed.
    ``let_all`` names a list of expressions in the program (and returns their symbols).
    Each body's frame follows from its parent body's (:meth:`Chain.parent`).
    """
    base_rotation = matrix(chain.base_rotation)
    frames = []
    first_offset = vector(chain.joints[0].origin_translation) if chain.joints else None
    for i, joint in enumerate(chain.joints):
        parent = chain.parent(i)
        rotation, position = ((base_rotation, None) if parent < 0 else frames[parent])
        joint_rotation = matmul(rotation, matrix(joint.origin_rotation))
        if i == 0:  # o_0 is the origin: the base's translation is dropped
            origin = [ZERO] * 3
        elif position is None:  # another joint on the base: from o_0, in the world frame
            offset = [t - t0 for t, t0 in zip(vector(joint.origin_translation), first_offset)]
            origin = let_all(matvec(rotation, offset))
        else:
            origin = let_all(add(matvec(rotation, vector(joint.origin_translation)), position))
        # The world axis does not depend on q_i: R(q_i) leaves its own axis unchanged.
        axis = let_all(matvec(joint_rotation, vector(joint.axis)))
        if joint.is_revolute:
            c_i, s_i = cos_sin[i]
            rotation = [let_all(row) for row in
                        matmul(joint_rotation, axis_rotation(joint.axis, c_i, s_i))]
            position = origin
        else:
            rotation = [let_all(row) for row in joint_rotation]
            position = let_all(o + a * q[i] for o, a in zip(origin, axis))
        frames.append((rotation, position))
        yield rotation, position, axis, origin


def _forward_kinematics(chain, program, q, cos_sin, let_all, track):
    """Axes, joint origins, frame origins, centres of mass and world inertias of every body.

    They are the axes z_i, joint origins o_i, frame origins p_i, centres of mass c_i and world
    inertias R_i I_i R_iᵀ (upper triangle), with positions from o_0.
    """
    axes, origins, positions, coms, world_inertias = [], [], [], [], []
    for body, (rotation, position, axis, origin) in zip(
            chain.bodies, body_frames(chain, q, cos_sin, let_all)):
        com = let_all(p + v for p, v in zip(position, matvec(rotation, vector(body.inertia.com))))
        rotated = matmul(matmul(rotation, matrix(body.inertia.inertia)), transpose(rotation))
        world_inertias.append([[program.let(rotated[a][b], track=track) if a <= b else None
                                for b in range(3)] for a in range(3)])
        axes.append(axis)
        origins.append(origin)
        positions.append(position)
        coms.append(com)
    return axes, origins, positions, coms, world_inertias


def _suffix_inertias(chain, program, world_inertias, track) -> list:
    """The sums Σ_{i in subtree(j)} R_i I_i R_iᵀ of the world inertias, for every j.

    They suffice: the rotational term of M summed over bodies is linear in the inertias, and
    J_w_i columns a, b are the same axes for every body i below both a and b. Summed from
    the leaves: each body's sum is added into its parent's.
    """
    n = len(world_inertias)
    suffix: list[Any] = [None] * n
    below: list[Any] = [None] * n  # the sums of each body's children's subtrees
    for i in range(n - 1, -1, -1):
        children = below[i]
        suffix[i] = [[None if a > b else (world_inertias[i][a][b] if children is None
                                          else program.let(children[a][b]
                                                           + world_inertias[i][a][b],
                                                           track=track))
                      for b in range(3)] for a in range(3)]
        parent = chain.parent(i)
        if parent >= 0:
            if below[parent] is None:
                below[parent] = suffix[i]
            else:
                below[parent] = [[None if a > b else program.let(
                    below[parent][a][b] + suffix[i][a][b], track=track)
                    for b in range(3)] for a in range(3)]
    return suffix


def _jacobian_columns(chain, axes, origins, coms, let_all):
    """Columns of J_v_i and J_w_i.

    J_v_i column j = ∂c_i/∂q_j is written in its closed form z_j × (c_i − o_j) (revolute) or
    z_j (prismatic) so that M needs first derivatives only.
    """
    n = chain.dof
    linear, angular = [], []
    for i in range(n):
        columns_v, columns_w = [], []
        supports = set(chain.supports(i))
        for j in range(n):
            if j not in supports:
                columns_v.append([ZERO] * 3)
                columns_w.append([ZERO] * 3)
            elif chain.joints[j].is_revolute:
                lever = [c - o for c, o in zip(coms[i], origins[j])]
                columns_v.append(let_all(cross(axes[j], lever)))
                columns_w.append(axes[j])
            else:
                columns_v.append(axes[j])
                columns_w.append([ZERO] * 3)
        linear.append(columns_v)
        angular.append(columns_w)
    return linear, angular
