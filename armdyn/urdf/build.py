"""URDF → :class:`~armdyn.chain.Chain`: the three passes, and pass 3's folding.

Loading happens in three passes, each with its own errors:

1. **Parse safely** (:mod:`armdyn.urdf._xml`).
2. **Check strictly** every element and number armdyn uses, on the raw XML
   (:mod:`armdyn.urdf.checks`).
3. **Build** the object model with yourdfpy (meshes off), then the chain: the link tree,
   the base and tip (:mod:`armdyn.urdf.tree`), then fixed joints and locked off-chain
   subtrees folded into the moving bodies, exactly as ``pinocchio.buildReducedModel`` with a
   zero lock configuration does.
"""

from __future__ import annotations

import io
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from armdyn.chain import (
    ACTUATED_TYPES,
    CONTINUOUS,
    FIXED_BASE,
    ROOT_JOINTS,
    Body,
    Chain,
    Inertia,
    Joint,
    LinkPart,
    Mimic,
)
from armdyn.errors import (
    ArmdynWarning,
    InputError,
    UnsupportedJointError,
    URDFAxisError,
    URDFStructureError,
    URDFValueError,
    URDFWarning,
    one_line,
)
from armdyn.urdf._xml import parse_xml
from armdyn.urdf.checks import JOINTS_MODELLED, UNSUPPORTED_JOINT_TYPES, check_raw
from armdyn.urdf.tree import Tree, select_joints

__all__ = ["AXIS_UNIT_TOL", "chain_and_document", "chain_from_string"]

# An axis further than this from unit length is normalised with a warning.
AXIS_UNIT_TOL = 1e-6
# Joints off the chain that are locked at 0 (their motion there is the identity).
LOCKABLE_TYPES = ACTUATED_TYPES + UNSUPPORTED_JOINT_TYPES
_SUMS = ("give masses, lengths and inertias whose sums and products stay within double "
         "precision (magnitudes below 1.8e308)")


def chain_from_string(text: str | bytes, base: str | None = None, tip: str | None = None,
                      source: str = "<string>", tips=None,
                      root_joint: str = FIXED_BASE, mimic: bool = False) -> Chain:
    """The chain (a kinematic tree) of a URDF's text below ``base``.

    Args:
        text: the URDF document.
        base: link whose frame is fixed; default the URDF's root link.
        tip: last link of one chain (every actuated joint off it locked at 0); default:
            every actuated joint below ``base`` is modelled (the whole tree).
        source: names the URDF in messages (a file name).
        tips: end links of several chains whose union is modelled (the rest locked at 0);
            not together with ``tip``.
        root_joint: ``"fixed"`` (default) or ``"free-flyer"``: the root link floats, a body
            of its own (``Chain.base_inertia``), as Pinocchio's ``JointModelFreeFlyer``.
        mimic: model each modelled joint with a ``<mimic>`` as following its leader
            (``Joint.mimic``: no coordinate of its own), as Pinocchio's
            ``buildModelFromUrdf(..., mimic=True)``; default: every joint independent.

    Raises:
        URDFError: (a subclass of it) for anything that would not give a correct model.
        InputError: an unknown ``root_joint``; a floating base with a ``base`` other than the
            root link.
    """
    return chain_and_document(text, base, tip, source, tips, root_joint, mimic)[0]


def chain_and_document(text: str | bytes, base: str | None = None, tip: str | None = None,
                       source: str = "<string>", tips=None,
                       root_joint: str = FIXED_BASE, mimic: bool = False) -> tuple[Chain, Any]:
    """The chain of a URDF's text, and the document as parsed (safely) for its checks.

    The document travels with the chain (:class:`armdyn.arm.Arm` keeps it), so that the
    readers of the same bytes (``<dynamics>``, the text for Pinocchio, the parameters) do not
    parse them again; they must not modify it. Arguments and errors: :func:`chain_from_string`.
    """
    check_root_joint(root_joint)
    data = text.encode() if isinstance(text, str) else text
    root = parse_xml(data, source)
    deferred = check_raw(root, source)
    robot = _yourdfpy_robot(data, source)
    tree = Tree.from_robot(robot, source)
    if root_joint != FIXED_BASE and base is not None and base != tree.root:
        raise InputError(one_line(
            f"{source}: base='{base}' with root_joint='{root_joint}': the root joint floats "
            f"the URDF's root link '{tree.root}'; leave base out (or give base='{tree.root}')"))
    base, ends, chain_joints = select_joints(tree, base, tip, tips, root_joint != FIXED_BASE)
    # a serial chain's end (no joint at all, a single floating body: the base)
    tip = max(ends, key=lambda end: len(tree.path_from_root(end)), default=base)
    with np.errstate(over="ignore", invalid="ignore"):  # overflow is refused just below
        folded = _fold_bodies(tree, base, chain_joints)
    carrier = {name: i for i, names in enumerate(folded.links) for name in names}
    serial = all(parent == i - 1 for i, parent in enumerate(folded.parents))
    modelled = f"the chain {base} -> {tip}" if serial else f"the tree below {base}"
    for link_name, problem in deferred:
        if link_name in carrier:
            if isinstance(problem, UnsupportedJointError):  # on the chain: refused above
                joint = tree.parent_joint[link_name]
                raise _off_chain(source, joint, modelled, chain_joints[carrier[link_name]])
            raise problem
        if root_joint != FIXED_BASE and not isinstance(problem, UnsupportedJointError):
            # a link fixed to the root: part of the floating base's body
            warnings.warn(one_line(f"{problem} (kept as Pinocchio does: the link is part of "
                                   "the floating base)"), URDFWarning, stacklevel=2)
            continue
        warnings.warn(one_line(f"{problem} (ignored: the link does not move with "
                               f"{modelled})"), URDFWarning, stacklevel=2)
    with np.errstate(over="ignore", invalid="ignore"):
        _refuse_non_finite(source, chain_joints, folded)
    mimics = _mimics(source, robot, chain_joints) if mimic else {}
    joints = tuple(_chain_joint(source, joint, rotation, translation, mimics.get(joint.name))
                   for joint, (rotation, translation) in zip(chain_joints, folded.origins))
    _warn_massless_tip(source, folded)
    bodies = tuple(Body(tuple(names), inertia, tuple(parts))
                   for names, inertia, parts in zip(folded.links, folded.masses, folded.parts))
    chain_names = {joint.name for joint in chain_joints}
    locked = tuple(sorted(j.name for j in robot.joints
                          if j.type in LOCKABLE_TYPES and j.name not in chain_names))
    return Chain(source=source, robot_name=robot.name, root=tree.root, base=base, tip=tip,
                 joints=joints, bodies=bodies, base_rotation=folded.base_pose[0],
                 base_translation=folded.base_pose[1], locked_joints=locked,
                 links=tuple(link.name for link in robot.links),
                 fixed_parts=tuple(folded.fixed_parts),
                 parents=() if serial else tuple(folded.parents),
                 tips=() if serial else tuple(ends), root_joint=root_joint,
                 base_inertia=None if root_joint == FIXED_BASE else folded.base_mass), root


def check_root_joint(root_joint: object) -> None:
    """An :class:`InputError` unless ``root_joint`` names a root joint armdyn models."""
    if root_joint not in ROOT_JOINTS:
        known = ", ".join(f"'{name}'" for name in ROOT_JOINTS)
        raise InputError(one_line(f"root_joint={root_joint!r:.40}: not a root joint armdyn "
                                  f"models; give one of {known}"))


def _yourdfpy_robot(data: bytes, source: str):
    import yourdfpy  # deferred: its import (of trimesh) alone takes about 0.5 s

    try:
        # Quietly: yourdfpy (trimesh) also composes the poses of visuals and collisions, which
        # armdyn does not use and so does not check; "inf" there would warn from numpy.
        with np.errstate(all="ignore"):
            urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False,
                                      load_meshes=False, build_collision_scene_graph=False,
                                      load_collision_meshes=False)
    except Exception as exc:  # wrap: the abstraction must not leak yourdfpy's errors
        raise URDFStructureError(source, "robot", None, f"yourdfpy could not read it ({exc})",
                                 "a URDF as specified at wiki.ros.org/urdf/XML") from exc
    return urdf.robot


def _off_chain(source: str, joint, modelled: str, carrier) -> UnsupportedJointError:
    """The error of a floating or planar joint not modelled whose child moves with one that is.

    ``modelled`` names what is: "the chain BASE -> TIP" or "the tree below BASE".
    """
    return UnsupportedJointError(
        source, "joint", joint.name,
        f"type '{joint.type}' is not supported where the chain moves: it is off {modelled}, "
        f"but its parent link '{joint.parent}' moves with chain joint '{carrier.name}'",
        f"make it a fixed joint (what locking it at its origin gives), or remove it; "
        f"{JOINTS_MODELLED}")


# --------------------------------------------------------------------------- folding


@dataclass
class _Folded:
    """Per chain joint its origin, moved mass and links; and the base link's pose.

    A joint's origin (R, p) is in its parent body's frame (joint 0: the root's); its mass is
    the mass it moves, its links are the links that make it; the base link's pose is in the
    root frame. ``fixed_parts``: the links fixed to the world but the root, parents first.
    """

    origins: list
    masses: list
    links: list
    parts: list
    base_pose: tuple[np.ndarray, np.ndarray]
    fixed_parts: list
    parents: list
    base_mass: Inertia


def _transform(matrix) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of a 4 × 4 origin (None: the identity)."""
    if matrix is None:
        return np.eye(3), np.zeros(3)
    matrix = np.asarray(matrix, dtype=float)
    return matrix[:3, :3].copy(), matrix[:3, 3].copy()


def _link_inertia(link) -> Inertia:
    """Mass properties of one URDF link in its own frame (the inertial frame's rpy applied)."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return Inertia.zero()
    rotation, translation = _transform(inertial.origin)
    # The tensor is given in the (rotated) inertial frame: in the link frame it is R I R^T.
    return Inertia(float(inertial.mass), translation,
                   rotation @ np.asarray(inertial.inertia, dtype=float) @ rotation.T)


def _fold_bodies(tree: Tree, base: str, chain_joints: list) -> _Folded:
    """Every link folded into the chain body that carries it (or none: fixed to the world).

    Walks the tree once from the root, carrying the pose of each link in the frame of the
    body that owns it (None: fixed to the world). Off-chain actuated joints are locked at 0,
    where their motion is the identity, so only their origin counts, like fixed joints.
    """
    chain_index = {joint.name: i for i, joint in enumerate(chain_joints)}
    folded = _Folded(origins=[None] * len(chain_joints),
                     masses=[Inertia.zero() for _ in chain_joints],
                     links=[[joint.child] for joint in chain_joints],
                     parts=[[] for _ in chain_joints],
                     base_pose=(np.eye(3), np.zeros(3)), fixed_parts=[],
                     parents=[-1] * len(chain_joints), base_mass=Inertia.zero())
    # link -> (the chain body that carries it, or None: the world; its pose in that body)
    poses: dict[str, tuple[int | None, np.ndarray, np.ndarray]] = {
        tree.root: (None, np.eye(3), np.zeros(3))}
    for link_name in tree.walk():
        owner, rotation, translation = poses[link_name]
        if link_name == base:
            folded.base_pose = (rotation, translation)
        if owner is not None:
            own = _link_inertia(tree.links[link_name])
            folded.masses[owner] = folded.masses[owner] + own.transformed(rotation, translation)
            above = tree.parent_joint[link_name]
            above_rotation, above_translation = _transform(above.origin)
            folded.parts[owner].append(LinkPart(link_name, above.name, above.parent,
                                                above_rotation, above_translation, own))
            if link_name != chain_joints[owner].child:
                folded.links[owner].append(link_name)
        else:  # the mass of a floating base: links fixed to the root, in the root's frame
            own = _link_inertia(tree.links[link_name])
            folded.base_mass = folded.base_mass + own.transformed(rotation, translation)
        if owner is None and link_name != tree.root:  # fixed to the world: kept as a frame
            above = tree.parent_joint[link_name]
            # Its inertia does not enter the model (and an off-chain link's is only warned
            # about): zero, so that the chain's numbers stay those the model uses.
            above_rotation, above_translation = _transform(above.origin)
            folded.fixed_parts.append(LinkPart(link_name, above.name, above.parent,
                                               above_rotation, above_translation,
                                               Inertia.zero()))
        for joint in tree.children[link_name]:
            joint_rotation, joint_translation = _transform(joint.origin)
            pose_rotation = rotation @ joint_rotation
            pose_translation = rotation @ joint_translation + translation
            if joint.name in chain_index:
                i = chain_index[joint.name]
                folded.origins[i] = (pose_rotation, pose_translation)
                folded.parents[i] = -1 if owner is None else owner
                poses[joint.child] = (i, np.eye(3), np.zeros(3))
            else:
                poses[joint.child] = (owner, pose_rotation, pose_translation)
    # Joints on the base from the base frame: base_pose^-1 * (root-to-joint pose).
    base_rotation, base_translation = folded.base_pose
    for i, parent in enumerate(folded.parents):
        if parent == -1:
            rotation, translation = folded.origins[i]
            folded.origins[i] = (base_rotation.T @ rotation,
                                 base_rotation.T @ (translation - base_translation))
    return folded


def _chain_joint(source: str, joint, rotation, translation, mimic: Mimic | None = None) -> Joint:
    """The chain's :class:`Joint` for a yourdfpy joint whose origin is (rotation, translation)."""
    axis = _unit_axis(source, joint)
    lower = upper = effort = velocity = None
    if joint.limit is not None:
        effort, velocity = joint.limit.effort, joint.limit.velocity
        if joint.type != CONTINUOUS:
            lower, upper = joint.limit.lower, joint.limit.upper
    return Joint(joint.name, joint.type, joint.parent, joint.child, rotation, translation, axis,
                 lower, upper, effort, velocity, mimic)


def _mimics(source: str, robot, chain_joints: list) -> dict[str, Mimic]:
    """``{joint: Mimic}`` of the modelled joints with a ``<mimic>``, checked.

    As Pinocchio's ``mimic=True``: a ``<mimic>`` of a fixed joint (or of one not modelled,
    locked at 0) is ignored; the leader must be a modelled joint that mimics none.
    """
    modelled = {joint.name for joint in chain_joints}
    followers = {joint.name for joint in chain_joints if joint.mimic is not None}
    kinds = {joint.name: joint.type for joint in robot.joints}
    out = {}
    for joint in chain_joints:
        if joint.mimic is None:
            continue
        leader = joint.mimic.joint
        value = f"<mimic joint=\"{leader}\">"
        if leader not in modelled:
            why = ("is not a joint of the URDF" if leader not in kinds else
                   f"is a {kinds[leader]} joint, not modelled" if kinds[leader] not in
                   ACTUATED_TYPES else "is locked (not on the modelled chains)")
            raise URDFStructureError(source, "joint", joint.name, f"{value}: the leader {why}",
                                     "mimic a modelled joint (with tip=/tips=, include its "
                                     "chain), or load with mimic=False")
        if leader in followers:
            raise URDFStructureError(source, "joint", joint.name, f"{value}: the leader mimics "
                                     f"'{_leader_of(chain_joints, leader)}' itself",
                                     "mimic the first joint of the two (a mimic of a mimic is "
                                     "not modelled, as in Pinocchio)")
        if (kinds[leader] == CONTINUOUS) != (joint.type == CONTINUOUS):
            raise URDFStructureError(source, "joint", joint.name, f"{value}: a {joint.type} "
                                     f"joint mimics a {kinds[leader]} one", "mimic a joint "
                                     "with as many configuration entries (continuous joints "
                                     "have cos θ, sin θ: Pinocchio refuses the mix), or load "
                                     "with mimic=False")
        values = []
        for attribute, default in (("multiplier", 1.0), ("offset", 0.0)):
            number = getattr(joint.mimic, attribute)
            number = default if number is None else float(number)
            if not np.isfinite(number):  # refused by the raw checks; kept as a guard
                raise URDFValueError(source, "joint", joint.name,
                                     f"<mimic {attribute}=\"{number}\"> is not finite",
                                     "give a finite number")
            values.append(number)
        out[joint.name] = Mimic(leader, *values)
    return out


def _leader_of(chain_joints: list, name: str) -> str:
    """The leader of the mimic joint ``name`` (yourdfpy joints)."""
    return next(joint.mimic.joint for joint in chain_joints if joint.name == name)


def _unit_axis(source, joint) -> np.ndarray:
    """The joint's axis divided by its length, computed without overflow or underflow."""
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    # Scaled by the largest component first: the plain norm squares the components, so
    # 1e200 would overflow and 1e-160 lose digits to subnormal numbers.
    peak = float(np.max(np.abs(axis)))
    if not np.isfinite(peak) or peak == 0.0:  # refused by the raw checks; kept as a guard
        raise URDFAxisError(source, "joint", joint.name,
                            f"axis {axis.tolist()} has zero or non-finite length",
                            "give a non-zero finite axis")
    scaled = axis / peak
    norm = float(np.linalg.norm(scaled))
    with np.errstate(over="ignore"):
        length = peak * norm
    if abs(length - 1.0) > AXIS_UNIT_TOL:
        warnings.warn(one_line(f"{source}: joint '{joint.name}': axis {axis.tolist()} has "
                               f"length {length:.6g}; normalised"), ArmdynWarning, stacklevel=4)
    return scaled / norm


def _warn_massless_tip(source: str, folded: _Folded) -> None:
    """A warning for each last body of a chain (a leaf of the tree) with no mass."""
    for i, last in enumerate(folded.masses):
        if i in folded.parents:
            continue
        if last.mass == 0.0 and not np.any(last.inertia):
            warnings.warn(one_line(f"{source}: link '{folded.links[i][0]}': the last body of "
                                   "the chain has no mass; its joint has no effect on the "
                                   "dynamics"), ArmdynWarning, stacklevel=3)


def _finite(*values) -> bool:
    return all(np.all(np.isfinite(value)) for value in values)


def _refuse_non_finite(source: str, chain_joints: list, folded: _Folded) -> None:
    """Every number of the folded chain, and a bound on its mass matrix, is finite.

    Finite URDF numbers can still overflow once composed: two masses of 1e308 merged into
    one body, fixed offsets summed, or m·|c|² of a heavy body far from its joint.
    """
    if not _finite(*folded.base_pose):
        raise URDFValueError(source, "link", chain_joints[0].parent,
                             "its pose, composed from the joints above it, is not finite", _SUMS)
    reach = 0.0
    for joint, (rotation, translation) in zip(chain_joints, folded.origins):
        if not _finite(rotation, translation):
            raise URDFValueError(source, "joint", joint.name, "its origin, composed with the "
                                 "fixed joints before it, is not finite", _SUMS)
        reach += float(np.linalg.norm(translation))
    for names, inertia in zip(folded.links, folded.masses):
        com = inertia.com
        about_joint = inertia.inertia + inertia.mass * (com @ com * np.eye(3) - np.outer(com, com))
        # |M| <= total mass x (reach)^2 + rotational inertia: bound it by this body's share.
        lever = reach + float(np.linalg.norm(com))
        bound = inertia.mass * lever * lever + float(np.abs(inertia.inertia).sum())
        if not _finite(inertia.mass, com, inertia.inertia, about_joint, bound * 1e3):
            raise URDFValueError(source, "link", names[0],
                                 f"its mass properties are not finite once folded (mass "
                                 f"{inertia.mass:g}; links {', '.join(names)}), or overflow "
                                 "the mass matrix", _SUMS)
