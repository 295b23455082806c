"""A chain whose chosen URDF numbers are symbols: the bodies folded again, symbolically.

:func:`parametric_chain` rebuilds the numbers the derivation reads (joint origins in the
previous body's frame, each body's merged mass, centre of mass and inertia, gravity) from the
links one by one (:attr:`armdyn.chain.Body.parts`), with every chosen parameter a symbol
``p<k>`` and the others at their URDF values. What no chosen parameter touches keeps the
chain's own numbers, so the model at nominal values equals the non-parametric one.

A body of several links merges them by the parallel-axis theorem: its centre of mass divides
by the body's total mass, which must then stay non-zero.
"""

from __future__ import annotations

import ast
import dataclasses
import math
import operator
from typing import Any

import numpy as np
import symengine as se

from armdyn.chain import Body, Chain, Inertia
from armdyn.description import INERTIA_INDEX, ORIGIN_FIELDS, ParameterMap, ParameterSpace
from armdyn.symbolic.vectors import (
    ZERO,
    add,
    axis_rotation,
    constant,
    matmul,
    matrix,
    matvec,
    transpose,
    vector,
)


def parameter_symbols(count: int) -> list:
    """The symbols ``p0 … p<count-1>`` standing for the chosen parameters."""
    return [se.Symbol(f"p{k}") for k in range(count)]


def urdf_expressions(parameters: ParameterMap, symbols) -> dict:
    """``{URDF parameter: expression in symbols}``: what each URDF number becomes."""
    if not parameters.expressions:
        return dict(zip(parameters.inputs, symbols))
    inputs = dict(zip(parameters.inputs, symbols))
    return {name: _expression(ast.parse(str(text), mode="eval").body, inputs)
            for name, text in parameters.expressions}


_OPERATORS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
              ast.Div: operator.truediv, ast.Pow: operator.pow}
_FUNCTIONS = {"sqrt": se.sqrt, "sin": se.sin, "cos": se.cos, "tan": se.tan}


def _expression(node, inputs: dict):
    """A checked expression's syntax tree (:mod:`armdyn.urdf.parameter_map`) in SymEngine.

    Built node by node rather than parsed by SymEngine, which would read ``I`` as the
    imaginary unit and ``E`` as Euler's number.
    """
    if isinstance(node, ast.BinOp):
        return _OPERATORS[type(node.op)](_expression(node.left, inputs),
                                         _expression(node.right, inputs))
    if isinstance(node, ast.UnaryOp):
        value = _expression(node.operand, inputs)
        return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
        return _FUNCTIONS[node.func.id](_expression(node.args[0], inputs))
    if isinstance(node, ast.Name):
        return inputs[node.id] if node.id in inputs else se.RealDouble(math.pi)
    value = node.value
    return se.Integer(value) if isinstance(value, int) else constant(value)


class _Values:
    """Each parameter as a symbol (chosen) or its nominal value (a constant)."""

    def __init__(self, space: ParameterSpace, expressions: dict, let):
        self.space = space
        self.let = let
        self.symbols = expressions
        self.cos_sin: dict = {}

    def chosen(self, *names) -> bool:
        return any(name in self.symbols for name in names)

    def __call__(self, name):
        return self.symbols.get(name, constant(self.space.nominal[name]))

    def cos(self, name):
        return self._trig(name)[0]

    def sin(self, name):
        return self._trig(name)[1]

    def _trig(self, name):
        if name not in self.cos_sin:
            value = self(name)
            self.cos_sin[name] = ((se.cos(value), se.sin(value)) if value.is_Number else
                                  (self.let(se.cos(value)), self.let(se.sin(value))))
        return self.cos_sin[name]


def parametric_chain(chain: Chain, space: ParameterSpace, expressions: dict,
                     let=None) -> Chain:
    """The chain with URDF parameters of ``space`` replaced by ``expressions`` (name: expr).

    Its arrays become nested lists of SymEngine expressions where a symbol enters; every other
    field is the chain's own. ``let`` (a :meth:`Program.let
    <armdyn.symbolic.program.Program.let>`) names each such expression once.
    """
    let = let or (lambda expr: expr)
    values = _Values(space, expressions, let)
    poses = [_link_poses(body, values, space) for body in chain.bodies]
    joints = []
    for i, (joint, body) in enumerate(zip(chain.joints, chain.bodies)):
        first = body.parts[0]
        above = chain.parent(i)
        if above < 0 or first.parent not in poses[above]:
            # The parent's pose in the parent body (or the base) is fixed: the folded origin
            # is that pose times the joint's own origin.
            parent = _inverse_times(joint, first)
        else:
            parent = poses[above][first.parent]
        own = _joint_origin(first, values)
        if own is None and (above < 0 or not _symbolic(parent)):
            joints.append(joint)
            continue
        own = own or (matrix(first.origin_rotation), vector(first.origin_translation))
        rotation, translation = _compose(parent, own)
        joints.append(dataclasses.replace(joint, origin_rotation=_named(rotation, let),
                                          origin_translation=_named(translation, let)))
    bodies = [_body(body, pose, values, space, let) for body, pose in zip(chain.bodies, poses)]
    # A symbolic chain's numbers are expressions where the data chain has arrays (as its
    # origins above): gravity too, a list of three.
    gravity: Any = ([values(f"gravity.{axis}") for axis in "xyz"]
               if values.chosen("gravity.x", "gravity.y", "gravity.z") else chain.gravity)
    return dataclasses.replace(chain, joints=tuple(joints), bodies=tuple(bodies), gravity=gravity)


def link_pose(body: Body, space: ParameterSpace, expressions: dict, link: str) -> tuple:
    """(R, t) of a link of ``body`` in the body's frame, the parameters ``expressions`` in it.

    The chosen origins of the fixed joints between the body's first link and ``link`` (and
    the positions of locked joints among them) are symbols; the rest the URDF's numbers.
    """
    values = _Values(space, expressions, lambda expr: expr)
    identity = (matrix(np.eye(3)), [ZERO] * 3)  # a body without parts: its first link
    return _link_poses(body, values, space).get(link, identity)


def _named(values, let):
    """Every entry of a vector or matrix given a name (``let``)."""
    if isinstance(values[0], list):
        return [_named(row, let) for row in values]
    return [let(v) for v in values]


def _symbolic(pose) -> bool:
    rotation, translation = pose
    return any(not e.is_Number for row in rotation for e in row) or any(
        not e.is_Number for e in translation)


def _inverse_times(joint, part):
    """The fixed pose A with (joint's folded origin) = A ∘ (part's own origin)."""
    rotation = joint.origin_rotation @ part.origin_rotation.T
    translation = joint.origin_translation - rotation @ part.origin_translation
    return matrix(rotation), vector(translation)


def _compose(outer, inner):
    (r1, t1), (r2, t2) = outer, inner
    return matmul(r1, r2), add(matvec(r1, t2), t1)


def _joint_origin(part, values: _Values):
    """The joint's ``<origin>`` with its chosen parameters as symbols; None when none is."""
    fields = [f"{part.joint}.origin.{name}" for name in ORIGIN_FIELDS]
    if not values.chosen(*fields):
        return None
    translation = [values(name) for name in fields[:3]]
    if values.chosen(*fields[3:]):
        rotation = _rpy_rotation(values, fields[3:])
    else:
        rotation = matrix(part.origin_rotation)
    return rotation, translation


def _rpy_rotation(values: _Values, fields):
    """Rz(yaw) Ry(pitch) Rx(roll) of symbols or constants."""
    roll, pitch, yaw = fields
    cr, sr = values.cos(roll), values.sin(roll)
    cp, sp = values.cos(pitch), values.sin(pitch)
    cy, sy = values.cos(yaw), values.sin(yaw)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def _link_poses(body: Body, values: _Values, space: ParameterSpace) -> dict:
    """``{link: (R, t)}`` of each link of the body in the body's frame (its first link's)."""
    identity = (matrix(np.eye(3)), [ZERO] * 3)
    poses = {body.parts[0].link: identity} if body.parts else {}
    for part in body.parts[1:]:
        own = _joint_origin(part, values) or (matrix(part.origin_rotation),
                                               vector(part.origin_translation))
        pose = _compose(poses[part.parent], own)
        locked = space.locked.get(part.joint)
        if locked is not None and values.chosen(f"{part.joint}.q"):
            pose = _compose(pose, _locked_motion(locked, values(f"{part.joint}.q")))
        poses[part.link] = pose
    return poses


def _locked_motion(locked, q):
    if locked.type == "prismatic":
        return matrix(np.eye(3)), [constant(a) * q for a in locked.axis]
    return axis_rotation(locked.axis, se.cos(q), se.sin(q)), [ZERO] * 3


def _body(body: Body, poses: dict, values: _Values, space: ParameterSpace, let) -> Body:
    """The body's merged mass properties with the chosen parameters as symbols."""
    touched = any(values.chosen(*_inertial_names(part.link)) for part in body.parts) or any(
        _symbolic(poses[part.link]) for part in body.parts)
    if not touched:
        return body
    parts = [(_part_inertia(part, values, space), poses[part.link]) for part in body.parts]
    placed = []
    for (mass, com, tensor), (rotation, translation) in parts:
        placed.append((mass, add(matvec(rotation, com), translation),
                       matmul(matmul(rotation, tensor), transpose(rotation))))
    if len(placed) == 1:
        mass, com, tensor = placed[0]
    else:
        mass, com, tensor = _merged(placed)
    return Body(body.links, Inertia(let(mass), _named(com, let), _named(tensor, let)), body.parts)


def _inertial_names(link: str) -> list[str]:
    return ([f"{link}.mass"] + [f"{link}.com.{a}" for a in "xyz"]
            + [f"{link}.inertia.{name}" for name in INERTIA_INDEX])


def _part_inertia(part, values: _Values, space: ParameterSpace):
    """(mass, com, tensor) of one link in its own frame, tensor rotated from its inertial frame."""
    link = part.link
    if not values.chosen(*_inertial_names(link)):
        own = part.inertia
        return constant(own.mass), vector(own.com), matrix(own.inertia)
    mass = values(f"{link}.mass")
    com = [values(f"{link}.com.{a}") for a in "xyz"]
    tensor = [[ZERO] * 3 for _ in range(3)]
    for name, (r, c) in INERTIA_INDEX.items():
        tensor[r][c] = tensor[c][r] = values(f"{link}.inertia.{name}")
    rotation = space.inertial_rotations.get(link)
    if rotation is not None:
        R = matrix(rotation)
        tensor = matmul(matmul(R, tensor), transpose(R))
    return mass, com, tensor


def _merged(placed):
    """Rigid union of (mass, com, tensor) in one frame (parallel-axis theorem)."""
    mass = sum((m for m, _, _ in placed), ZERO)
    if mass.is_Number and float(mass) == 0.0:  # massless: the tensors add, as in Inertia.__add__
        return mass, [ZERO] * 3, [[sum((t[r][k] for _, _, t in placed), ZERO) for k in range(3)]
                                  for r in range(3)]
    com = [sum((m * c[a] for m, c, _ in placed), ZERO) / mass for a in range(3)]
    tensor = [[ZERO] * 3 for _ in range(3)]
    for m, c, inertia in placed:
        d = [c[a] - com[a] for a in range(3)]
        square = sum((x * x for x in d), ZERO)
        for r in range(3):
            for k in range(3):
                tensor[r][k] += inertia[r][k] + m * ((square if r == k else ZERO) - d[r] * d[k])
    return mass, com, tensor
