"""The kinematic chain: plain frozen data, no SymPy, no I/O.

Conventions (the same as Pinocchio's):

* The world frame is the URDF's root link. ``Chain.base_rotation`` and
  ``Chain.base_translation`` place the chosen base link in it (through any
  joints between the root and the base, locked at 0).
* The joints form a tree: joint ``i`` hangs from body ``Chain.parent(i)`` (``-1``: the
  base), always a lower index (parents before children, Pinocchio's depth-first order). A
  serial chain stores no parents (``Chain.parents == ()``): joint ``i`` hangs from body
  ``i - 1``.
* Joint ``i`` sits in the frame of its parent body (the base for ``-1``) at
  ``origin_rotation``/``origin_translation``; its motion is a rotation about, or a
  translation along, the unit ``axis`` given in the joint frame.
* Body ``i`` is everything rigidly attached to joint ``i``'s child: the child
  link, links hanging from it on fixed joints, and whole subtrees behind
  actuated joints that are not modelled (locked at 0). Its inertia is
  expressed in joint ``i``'s frame.
* The base is fixed (``Chain.root_joint == "fixed"``), or floats (``"free-flyer"``; or moves
  in the world's x-y plane, ``"planar"``: q = [x, y, cos θ, sin θ, …], v = [vx, vy, ω, …]): then
  the base is the URDF's root link, a body of its own (``Chain.base_inertia``: the root link
  and everything fixed to it, in its frame) moved by a root joint with Pinocchio's
  conventions, q = [x, y, z, qx, qy, qz, qw, joints…] and v = [linear, angular velocity of
  the base in the base frame, dq] (nq = n + 7, nv = n + 6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from armdyn.errors import InputError, one_line

REVOLUTE = "revolute"
CONTINUOUS = "continuous"
PRISMATIC = "prismatic"
ACTUATED_TYPES = (REVOLUTE, CONTINUOUS, PRISMATIC)
FIXED_BASE = "fixed"
FREE_FLYER = "free-flyer"
PLANAR_BASE = "planar"
# The root joints a chain can have: name -> (entries of q, entries of v) it adds.
ROOT_JOINTS = {FIXED_BASE: (0, 0), FREE_FLYER: (7, 6), PLANAR_BASE: (4, 3)}
# The joints of the fixed-base chain a floating base is modelled on (armdyn.compiled.
# floating_state.virtual_chain), first in it: not URDF names ('#' is not in a joint name
# armdyn loads), so a chain that starts with them is such a virtual chain.
VIRTUAL_FREE_FLYER = ("#base_x", "#base_y", "#base_z", "#base_rx", "#base_ry", "#base_rz")
VIRTUAL_PLANAR = ("#base_x", "#base_y", "#base_rz")


def is_virtual_free_flyer(chain: Chain) -> bool:
    """Whether ``chain`` is the virtual chain of a free flyer (its six joints first, no gravity)."""
    names = tuple(joint.name for joint in chain.joints[:6])
    return names == VIRTUAL_FREE_FLYER and not np.any(chain.gravity)


@dataclass(frozen=True)
class Inertia:
    """Mass properties of a rigid body in some frame.

    Attributes:
        mass: kg.
        com: centre of mass, shape (3,), m.
        inertia: rotational inertia about the centre of mass, shape (3, 3), kg·m².
    """

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))

    @staticmethod
    def zero() -> Inertia:
        """The inertia of nothing: zero mass, centre of mass and inertia tensor."""
        return Inertia(0.0, np.zeros(3), np.zeros((3, 3)))

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> Inertia:
        """The same body seen from a frame in which this one sits at (rotation, translation)."""
        return Inertia(
            self.mass,
            rotation @ self.com + translation,
            rotation @ self.inertia @ rotation.T,
        )

    def __add__(self, other: Inertia) -> Inertia:
        """Rigid union of two bodies given in the same frame (parallel-axis theorem)."""
        mass = self.mass + other.mass
        if mass == 0.0:
            # Massless but with rotational inertia (URDFs do write this): keep the tensors,
            # as Pinocchio does; with no mass there is no parallel-axis term.
            return Inertia(0.0, np.zeros(3), self.inertia + other.inertia)
        com = (self.mass * self.com + other.mass * other.com) / mass
        inertia = np.zeros((3, 3))
        for body in (self, other):
            d = body.com - com
            inertia += body.inertia + body.mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
        return Inertia(mass, com, inertia)


@dataclass(frozen=True)
class Mimic:
    """A joint that follows another (URDF ``<mimic>``): q = multiplier · q_leader + offset.

    Attributes:
        joint: the leader, a modelled joint that mimics none.
        multiplier: finite; offset: rad or m, finite.
    """

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class Joint:
    """One actuated joint of the chain.

    Attributes:
        name: the URDF joint name.
        type: ``"revolute"``, ``"continuous"`` or ``"prismatic"``.
        parent: URDF link the joint hangs from; child: URDF link it moves.
        origin_rotation: shape (3, 3); origin_translation: shape (3,), m. The joint
            frame in the frame of the previous body (fixed joints folded in).
        axis: unit vector, shape (3,), in the joint frame.
        lower, upper: position limits (rad or m); ``None`` for continuous joints.
        effort, velocity: limits from the URDF, ``None`` when not given.
        mimic: the joint it follows (``load_urdf(..., mimic=True)``): it has no coordinate
            of its own; None: an independent joint (a coordinate of q).
    """

    name: str
    type: str
    parent: str
    child: str
    origin_rotation: np.ndarray
    origin_translation: np.ndarray
    axis: np.ndarray
    lower: float | None = None
    upper: float | None = None
    effort: float | None = None
    velocity: float | None = None
    mimic: Mimic | None = None

    @property
    def is_revolute(self) -> bool:
        """Whether the joint rotates (revolute or continuous)."""
        return self.type in (REVOLUTE, CONTINUOUS)


@dataclass(frozen=True)
class LinkPart:
    """One URDF link merged into a body, as the URDF gives it (for telling what changed).

    Attributes:
        link: the link's name.
        joint: the URDF joint whose child it is (the chain joint for the body's first link;
            else a fixed joint, or an actuated joint off the chain locked at 0).
        parent: that joint's parent link.
        origin_rotation: shape (3, 3); origin_translation: shape (3,), m. That joint's
            ``<origin>`` in the frame of ``parent``.
        inertia: the link's own ``<inertial>`` in the link's frame.
    """

    link: str
    joint: str
    parent: str
    origin_rotation: np.ndarray
    origin_translation: np.ndarray
    inertia: Inertia


@dataclass(frozen=True)
class Body:
    """The moving body of joint ``i``.

    Attributes:
        links: URDF links merged into it, the joint's child first.
        inertia: merged mass properties in the joint frame.
        parts: the same links one by one (empty when not known, e.g. a chain built by hand).
    """

    links: tuple[str, ...]
    inertia: Inertia
    parts: tuple[LinkPart, ...] = ()


@dataclass(frozen=True)
class Chain:
    """A kinematic tree (a serial chain from ``base`` to ``tip`` as its simplest case).

    joints[i] moves bodies[i]; joint i hangs from body :meth:`parent` (i) (-1: the base).

    Attributes:
        source: path of the URDF (or ``"<string>"``).
        robot_name: the ``<robot name>``.
        root: the URDF's root link (the world frame).
        base, tip: the chosen end links (a tree: ``tip`` is its first end, ``tips`` all).
        joints, bodies: one per actuated joint, in chain order (a tree: depth first,
            sibling joints by name, as Pinocchio's ``buildModelFromUrdf``).
        base_rotation, base_translation: the base link in the world frame.
        locked_joints: actuated joints of the URDF not on the chain, locked at 0.
        gravity: world gravity, shape (3,), m/s² (Pinocchio's default).
        links: every link of the URDF, in the file's order (empty: not known, e.g. a chain
            built by hand or read from an older cache).
        fixed_parts: the links fixed to the world (not moving with the chain) but the root,
            parents first, each with the URDF joint above it (fixed, or actuated and locked
            at 0): where :func:`link_frames` places them. Their inertia is left zero: it does
            not enter the model.
        parents: index of the body each joint hangs from (-1: the base), each lower than
            the joint's own; empty: a serial chain (joint i hangs from body i - 1).
        tips: the end links of a tree (each the first link of a body with no child
            joint); empty: a serial chain, whose end is ``tip``.
        root_joint: ``"fixed"`` (the base does not move), ``"free-flyer"`` (the base is a
            free body: q gains [x, y, z, qx, qy, qz, qw] and v [linear, angular], first) or
            ``"planar"`` (it moves in the x-y plane: q gains [x, y, cos θ, sin θ], v
            [vx, vy, ω]).
        base_inertia: with a floating base, the mass properties of the base body (the root
            link and every link fixed to it, or behind joints locked at 0) in the root
            link's frame; None for a fixed base, whose own mass does not enter the model.
    """

    source: str
    robot_name: str
    root: str
    base: str
    tip: str
    joints: tuple[Joint, ...]
    bodies: tuple[Body, ...]
    base_rotation: np.ndarray
    base_translation: np.ndarray
    locked_joints: tuple[str, ...] = ()
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    links: tuple[str, ...] = ()
    fixed_parts: tuple[LinkPart, ...] = ()
    parents: tuple[int, ...] = ()
    tips: tuple[str, ...] = ()
    root_joint: str = FIXED_BASE
    base_inertia: Inertia | None = None

    @property
    def floating(self) -> bool:
        """Whether the base moves (a root joint other than ``"fixed"``)."""
        return self.root_joint != FIXED_BASE

    @property
    def nq(self) -> int:
        """Entries of q: the root joint's (7 for a free flyer) and one per coordinate."""
        return ROOT_JOINTS[self.root_joint][0] + self.dof

    @property
    def nv(self) -> int:
        """Entries of v, τ and ddq: the root joint's (6 for a free flyer), one per coordinate."""
        return ROOT_JOINTS[self.root_joint][1] + self.dof

    @property
    def mimic(self) -> bool:
        """Whether a joint follows another (``Joint.mimic``: fewer coordinates than joints)."""
        return any(joint.mimic is not None for joint in self.joints)

    def mimic_map(self) -> tuple[np.ndarray, np.ndarray]:
        """``(G, b)``: every joint's position from the coordinates, q_joints = G q + b.

        G has shape (joints, dof): column k is coordinate k's joint (1) and the joints that
        mimic it (their multiplier); b holds the mimic joints' offsets. Velocities and
        accelerations map by G alone, and forces back by Gᵀ (virtual work).
        """
        column = {joint.name: k for k, joint in enumerate(
            j for j in self.joints if j.mimic is None)}
        G, b = np.zeros((len(self.joints), len(column))), np.zeros(len(self.joints))
        for i, joint in enumerate(self.joints):
            if joint.mimic is None:
                G[i, column[joint.name]] = 1.0
            else:
                G[i, column[joint.mimic.joint]] = joint.mimic.multiplier
                b[i] = joint.mimic.offset
        return G, b

    def independent(self) -> Chain:
        """The same chain with every joint independent (a coordinate each, mimic dropped)."""
        if not self.mimic:
            return self
        return replace(self, joints=tuple(replace(joint, mimic=None) for joint in self.joints))

    @property
    def is_serial(self) -> bool:
        """Whether every joint hangs from the body before it (joint 0 from the base)."""
        return all(parent == i - 1 for i, parent in enumerate(self.parent_indices))

    @property
    def span(self) -> str:
        """What is modelled, for messages: ``"base -> tip"``, or the tree below ``base``."""
        if self.is_serial:
            return f"{self.base} -> {self.tip}"
        return f"the tree below {self.base} (ends: {', '.join(self.tips)})"

    @property
    def parent_indices(self) -> tuple[int, ...]:
        """The parent body of every joint (-1: the base), serial chains included."""
        return self.parents or tuple(range(-1, len(self.joints) - 1))

    def parent(self, i: int) -> int:
        """The body joint ``i`` hangs from (-1: the base)."""
        return self.parents[i] if self.parents else i - 1

    def supports(self, i: int) -> list[int]:
        """The joints that move body ``i``: its ancestors' and its own, from the base."""
        out = []
        while i >= 0:
            out.append(i)
            i = self.parent(i)
        return out[::-1]

    def children(self, i: int) -> list[int]:
        """The joints hanging from body ``i`` (-1: from the base), in order."""
        return [k for k, parent in enumerate(self.parent_indices) if parent == i]

    def subtree(self, i: int) -> list[int]:
        """Body ``i`` and every body below it, in order (the bodies joint ``i`` moves)."""
        parents, inside = self.parent_indices, {i}
        for k in range(i + 1, len(parents)):
            if parents[k] in inside:
                inside.add(k)
        return sorted(inside)

    def supported(self, j: int, i: int) -> bool:
        """Whether joint ``j`` moves body ``i`` (j is i or one of its ancestors)."""
        while i > j:
            i = self.parent(i)
        return i == j

    @property
    def selection(self) -> dict[str, Any]:
        """The ``tip=`` (a serial chain) or ``tips=`` (a tree) that loads these joints again."""
        return {"tips": list(self.tips)} if self.tips else {"tip": self.tip}

    @property
    def dof(self) -> int:
        """Number of coordinates: the actuated joints of the chain but those that mimic one."""
        return sum(joint.mimic is None for joint in self.joints)

    @property
    def joint_names(self) -> list[str]:
        """Names of the chain joints that are coordinates (none that mimics), base to tip."""
        return [joint.name for joint in self.joints if joint.mimic is None]

    @property
    def total_mass(self) -> float:
        """Mass that moves, kg (a fixed base's own mass does not count; a floating one's does)."""
        base = self.base_inertia.mass if self.base_inertia is not None else 0.0
        return float(base + sum(body.inertia.mass for body in self.bodies))


def refuse_floating(chain: Chain, what: str) -> None:
    """An :class:`~armdyn.errors.InputError` when ``what`` meets a floating base (not modelled).

    For the functions that would otherwise compute the fixed base's result of a floating
    chain without saying so.
    """
    if chain.floating:
        raise InputError(f"{what}: not modelled for a floating base yet "
                         f"(root_joint='{chain.root_joint}'); load the robot with "
                         "root_joint='fixed' (the default) for it")


def refuse_mimic(chain: Chain, what: str) -> None:
    """An :class:`~armdyn.errors.InputError` when ``what`` meets mimic joints (not modelled).

    For the stages that model every joint as independent and would otherwise give the result
    of a chain with more coordinates than the mimic one without saying so.
    """
    if chain.mimic:
        names = ", ".join(j.name for j in chain.joints if j.mimic is not None)
        raise InputError(one_line(f"{what}: not modelled with mimic joints yet ({names:.80}); "
                                  "load the robot with mimic=False (the default: every joint "
                                  "independent) for it"))


@dataclass(frozen=True)
class Frame:
    """A URDF link as a frame: where it sits on the body that carries it.

    Attributes:
        name: the link's name.
        body: index of the chain body it is fixed to; -1: fixed to the world (the root frame).
        rotation: shape (3, 3); translation: shape (3,), m. The link's frame in the frame of
            joint ``body`` (body -1: in the root frame).
    """

    name: str
    body: int
    rotation: np.ndarray
    translation: np.ndarray


def link_frames(chain: Chain) -> tuple[Frame, ...]:
    """Every link of the chain's URDF as a :class:`Frame`, in the URDF's order.

    A link merged into a body (by a fixed joint, or behind an off-chain joint locked at 0)
    sits where the joints' origins put it; links fixed to the world are placed from the
    root. A chain that does not know its links' parts (built by hand, or from an older cache)
    gives the root, the base and each body's first link only.
    """
    identity, zero = np.eye(3), np.zeros(3)
    poses = {chain.root: (-1, identity, zero), chain.base: (-1, chain.base_rotation,
                                                            chain.base_translation)}

    def place(part: LinkPart, body: int) -> None:
        _, rotation, translation = poses[part.parent]
        poses[part.link] = (body, rotation @ part.origin_rotation,
                            rotation @ part.origin_translation + translation)

    for part in chain.fixed_parts:
        place(part, -1)
    for i, body in enumerate(chain.bodies):
        poses[body.links[0]] = (i, identity, zero)
        for part in body.parts:
            if part.link != body.links[0]:
                place(part, i)
    order = list(chain.links) or list(poses)
    return tuple(Frame(name, *poses[name]) for name in order if name in poses)


def rpy(rotation: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (rad) of a rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.asin(max(-1.0, min(1.0, -float(rotation[2, 0]))))
    return (math.atan2(rotation[2, 1], rotation[2, 2]), pitch,
            math.atan2(rotation[1, 0], rotation[0, 0]))
