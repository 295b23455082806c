"""URDF → :class:`~armdyn.chain.Chain`. The only module that touches XML and yourdfpy.

Loading happens in three passes, each with its own errors:

1. **Parse safely** with lxml: no DTD, no entities, no network, no recovery
   (yourdfpy's own loader silently "recovers" from broken XML, so it never sees
   a file that did not parse here).
2. **Check strictly** every element and number armdyn uses, on the raw XML, so
   that nothing is filled in by a library default (yourdfpy would invent
   ``ixx = 1`` for a missing attribute) and every message can name the element.
3. **Build** the object model with yourdfpy (meshes off), then the chain: pick
   base and tip, fold fixed joints and locked off-chain subtrees into the
   moving bodies, exactly as ``pinocchio.buildReducedModel`` with a zero lock
   configuration does.
"""

from __future__ import annotations

import io
import math
import re
import os
import warnings
from pathlib import Path

import numpy as np
from lxml import etree

from armdyn.chain import (
    ACTUATED_TYPES,
    CONTINUOUS,
    Body,
    Chain,
    Inertia,
    Joint,
    LinkPart,
)
from armdyn.errors import (
    ArmdynWarning,
    ChainSelectionError,
    UnsupportedJointError,
    URDFAxisError,
    URDFInertiaError,
    URDFSecurityError,
    URDFStructureError,
    URDFSyntaxError,
    URDFValueError,
)

__all__ = ["chain_from_string", "load_chain", "read_urdf_bytes"]

KNOWN_JOINT_TYPES = ACTUATED_TYPES + ("fixed",)
UNSUPPORTED_JOINT_TYPES = ("floating", "planar")
INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")

# Inertia checks compare eigenvalues with round-off in mind: URDFs print 6-9
# digits, so a tensor valid to that precision must pass. Relative to the trace.
INERTIA_RTOL = 1e-6
# ... plus an absolute floor, kg·m², for tensors of round-off alone (icub's head: ixz = 2.4e-35
# and every other entry 0).
INERTIA_ATOL = 1e-12
# A plain ASCII decimal number, as URDF parsers read it.
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
# An axis further than this from unit length is normalised with a warning.
AXIS_UNIT_TOL = 1e-6


def read_urdf_bytes(path: str | os.PathLike, xacro_args: dict | None = None) -> bytes:
    """Read a URDF file, with an :class:`URDFError` (not OSError) when it cannot be read.

    A ``.xacro`` file is expanded first (:mod:`armdyn.xacro_input`), with ``xacro_args``.
    """
    if str(path).endswith(".xacro"):
        from armdyn.urdf.xacro import expand_xacro

        return expand_xacro(path, xacro_args or {})
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise URDFStructureError(path, "file", None, f"cannot be read ({exc.strerror})",
                                 "give the path of a readable URDF file") from exc


def load_chain(path: str | os.PathLike, base: str | None = None, tip: str | None = None) -> Chain:
    """Load a URDF file into a chain from ``base`` to ``tip``.

    Args:
        path: URDF file.
        base: link whose frame is fixed; default the URDF's root link.
        tip: last link of the chain; default the end of the only actuated path.

    Raises:
        URDFError: (a subclass of it) for anything that would not give a correct model.
    """
    return chain_from_string(read_urdf_bytes(path), base=base, tip=tip, source=str(path))


def chain_from_string(text: str | bytes, base: str | None = None, tip: str | None = None,
                      source: str = "<string>") -> Chain:
    """Like :func:`load_chain`, from the URDF's text; ``source`` names it in messages."""
    data = text.encode() if isinstance(text, str) else text
    root = _parse_xml(data, source)
    mass_problems = _check_raw(root, source)
    robot = _yourdfpy_robot(data, source)
    return _build_chain(robot, source, base, tip, mass_problems)


# --------------------------------------------------------------------------- pass 1: parse


def _parse_xml(data: bytes, source: str):
    parser = etree.XMLParser(
        resolve_entities=False,
        load_dtd=False,
        no_network=True,
        dtd_validation=False,
        huge_tree=False,
        recover=False,
        remove_comments=True,
    )
    # Refuse DTDs before lxml sees them: with entities in use it fails (or expands) first.
    if re.search(rb"<!\s*(DOCTYPE|ENTITY)", data, flags=re.IGNORECASE):
        raise URDFSecurityError(
            source, "DOCTYPE", None,
            "a DTD or entity declaration is present and is refused (it could read other "
            "files or expand without bound)", "remove the <!DOCTYPE ...> block; URDF needs none")
    try:
        tree = etree.parse(io.BytesIO(data), parser)
    except etree.XMLSyntaxError as exc:
        line = f" at line {exc.lineno}" if exc.lineno else ""
        raise URDFSyntaxError(source, "XML", None, f"malformed{line}: {exc.msg}",
                              "fix the XML so that it parses (armdyn never guesses)") from exc
    if tree.docinfo.internalDTD is not None or tree.docinfo.doctype:
        raise URDFSecurityError(
            source, "DOCTYPE", None,
            "a DTD or entity declaration is present and is refused (it could read other "
            "files or expand without bound)", "remove the <!DOCTYPE ...> block; URDF needs none")
    root = tree.getroot()
    for node in root.iter():
        if isinstance(node, etree._Entity):
            raise URDFSecurityError(source, "entity", node.name, "entity references are refused",
                                    "write the value out in place")
    if root.tag != "robot":
        raise URDFSyntaxError(source, f"<{root.tag}>", None, "the root element is not <robot>",
                              "a URDF's root element is <robot name=...>")
    if not root.get("name"):
        raise URDFSyntaxError(source, "robot", None, "has no name attribute",
                              "write <robot name=\"...\">")
    return root


# --------------------------------------------------------------------------- pass 2: check


def _floats(source, element, name, node, attribute, count, default=None, required=False):
    """The whitespace-separated numbers of ``node.attribute``, all finite, exactly ``count``."""
    raw = node.get(attribute) if node is not None else None
    if raw is None:
        if required:
            raise URDFValueError(source, element, name,
                                 f"<{node.tag}> has no '{attribute}' attribute",
                                 f"give {count} number(s)")
        return default
    parts = raw.split()
    what = f"<{node.tag} {attribute}=\"{raw}\">"
    if len(parts) != count:
        raise URDFValueError(source, element, name, f"{what} has {len(parts)} number(s)",
                             f"give exactly {count}")
    values = []
    for part in parts:
        if not _DECIMAL.fullmatch(part):
            # Python's float() also takes "1_5", "infinity" and non-ASCII digits, which
            # URDF parsers (urdfdom, hence Pinocchio) refuse or read otherwise.
            try:
                finite = math.isfinite(float(part))
            except ValueError:
                finite = True
            problem = f"'{part}' is not a number" if finite else f"{part} is not finite"
            raise URDFValueError(source, element, name, f"{what}: {problem}",
                                 "give finite decimal numbers like 0.25 or -1e-3")
        values.append(float(part))
    return values


def _check_origin(source, element, name, parent):
    origin = parent.find("origin")
    if origin is not None:
        _floats(source, element, name, origin, "xyz", 3)
        _floats(source, element, name, origin, "rpy", 3)


def _check_raw(root, source: str) -> dict:
    """Every element and number armdyn uses is present, finite and in range.

    Returns the links whose mass properties no rigid body can have (negative mass, an
    inertia that is not positive semi-definite or breaks the triangle inequality), as
    {link: error}: an error once the chain shows the link moves with it, else a warning.
    """
    mass_problems = {}
    link_names = set()
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise URDFStructureError(source, "link", None, "has no name attribute",
                                     "write <link name=\"...\">")
        if name in link_names:
            raise URDFStructureError(source, "link", name, "is defined twice",
                                     "give every link a unique name")
        link_names.add(name)
        inertial = link.find("inertial")
        if inertial is None:
            continue
        _check_origin(source, "link", name, inertial)
        mass_node = inertial.find("mass")
        if mass_node is None:
            raise URDFValueError(source, "link", name, "<inertial> has no <mass>",
                                 "give <mass value=\"...\"/> (kg), or drop <inertial> for a "
                                 "massless link")
        (mass,) = _floats(source, "link", name, mass_node, "value", 1, required=True)
        if mass < 0:
            mass_problems[name] = URDFInertiaError(source, "link", name,
                                                   f"mass {mass} is negative", "a mass is >= 0 kg")
        inertia_node = inertial.find("inertia")
        if inertia_node is None:
            raise URDFValueError(source, "link", name, "<inertial> has no <inertia>",
                                 "give <inertia ixx ixy ixz iyy iyz izz/> (kg m^2)")
        values = {key: _floats(source, "link", name, inertia_node, key, 1, required=True)[0]
                  for key in INERTIA_KEYS}
        try:
            _check_inertia_tensor(source, name, values)
        except URDFInertiaError as problem:
            mass_problems.setdefault(name, problem)

    joint_names = set()
    for joint in root.findall("joint"):
        name = joint.get("name")
        if not name:
            raise URDFStructureError(source, "joint", None, "has no name attribute",
                                     "write <joint name=\"...\" type=\"...\">")
        if name in joint_names:
            raise URDFStructureError(source, "joint", name, "is defined twice",
                                     "give every joint a unique name")
        joint_names.add(name)
        kind = joint.get("type")
        if kind in UNSUPPORTED_JOINT_TYPES:
            raise UnsupportedJointError(
                source, "joint", name, f"type '{kind}' is not supported",
                "armdyn models fixed-base serial arms: revolute, continuous, prismatic, fixed")
        if kind not in KNOWN_JOINT_TYPES:
            raise URDFValueError(source, "joint", name, f"unknown type '{kind}'",
                                 "valid types: " + ", ".join(KNOWN_JOINT_TYPES))
        for end in ("parent", "child"):
            node = joint.find(end)
            if node is None or not node.get("link"):
                raise URDFStructureError(source, "joint", name, f"has no <{end} link=...>",
                                         f"name the {end} link")
            if node.get("link") not in link_names:
                raise URDFStructureError(source, "joint", name,
                                         f"{end} link '{node.get('link')}' is not defined",
                                         "add that <link> or fix the name")
        _check_origin(source, "joint", name, joint)
        axis_node = joint.find("axis")
        if axis_node is not None and kind != "fixed":
            axis = _floats(source, "joint", name, axis_node, "xyz", 3, required=True)
            if np.linalg.norm(axis) == 0.0:
                raise URDFAxisError(source, "joint", name, f"axis xyz=\"{axis_node.get('xyz')}\""
                                    " has zero length", "give a non-zero axis, e.g. \"0 0 1\"")
        limit = joint.find("limit")
        if limit is not None:
            bounds = [(_floats(source, "joint", name, limit, key, 1) or [None])[0]
                      for key in ("lower", "upper", "effort", "velocity")]
            lower, upper = bounds[0], bounds[1]
            if lower is not None and upper is not None and lower > upper:
                raise URDFValueError(source, "joint", name,
                                     f"<limit lower=\"{lower}\" upper=\"{upper}\">: lower > upper",
                                     "lower <= upper")
        mimic = joint.find("mimic")
        if mimic is not None:
            _floats(source, "joint", name, mimic, "multiplier", 1)
            _floats(source, "joint", name, mimic, "offset", 1)
    return mass_problems


def _check_inertia_tensor(source, link, values):
    """Positive semi-definite, and principal moments obey the triangle inequality."""
    tensor = np.array([
        [values["ixx"], values["ixy"], values["ixz"]],
        [values["ixy"], values["iyy"], values["iyz"]],
        [values["ixz"], values["iyz"], values["izz"]],
    ])
    text = " ".join(f"{key}={values[key]:g}" for key in INERTIA_KEYS)
    scale = max(np.trace(np.abs(tensor)), np.finfo(float).tiny)
    moments = np.sort(np.linalg.eigvalsh(tensor))
    floor = INERTIA_RTOL * scale + INERTIA_ATOL
    if moments[0] < -floor:
        raise URDFInertiaError(
            source, "link", link,
            f"inertia ({text}) is not positive semi-definite (principal moment {moments[0]:.3g})",
            "a rigid body's principal moments are >= 0")
    if moments[0] + moments[1] < moments[2] - floor:
        raise URDFInertiaError(
            source, "link", link,
            f"inertia ({text}) breaks the triangle inequality: principal moments "
            f"{moments[0]:.4g} + {moments[1]:.4g} < {moments[2]:.4g}",
            "each principal moment is at most the sum of the other two")


# --------------------------------------------------------------------------- pass 3: build


def _yourdfpy_robot(data: bytes, source: str):
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(io.BytesIO(data), build_scene_graph=False, load_meshes=False,
                                  build_collision_scene_graph=False,
                                  load_collision_meshes=False)
    except Exception as exc:  # wrap: the abstraction must not leak yourdfpy's errors
        raise URDFStructureError(source, "robot", None, f"yourdfpy could not read it ({exc})",
                                 "a URDF as specified at wiki.ros.org/urdf/XML") from exc
    return urdf.robot


def _transform(matrix):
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


def _build_chain(robot, source: str, base: str | None, tip: str | None,
                 mass_problems: dict) -> Chain:
    links = {link.name: link for link in robot.links}
    parent_joint = {}
    for joint in robot.joints:
        if joint.child in parent_joint:
            raise URDFStructureError(
                source, "link", joint.child,
                f"is the child of two joints ('{parent_joint[joint.child].name}' and "
                f"'{joint.name}'): the links form a loop, not a tree",
                "every link but the root has exactly one parent joint")
        parent_joint[joint.child] = joint
    roots = [name for name in links if name not in parent_joint]
    if len(roots) != 1:
        problem = ("no root link: the joints form a cycle" if not roots
                   else "several root links: " + ", ".join(sorted(roots)))
        raise URDFStructureError(source, "robot", robot.name, problem,
                                 "a URDF is one tree with exactly one root link")
    root = roots[0]
    children = {name: [] for name in links}
    for joint in robot.joints:
        children[joint.parent].append(joint)
    reachable, stack = set(), [root]
    while stack:
        name = stack.pop()
        reachable.add(name)
        stack.extend(joint.child for joint in children[name])
    if reachable != set(links):
        cut = sorted(set(links) - reachable)
        raise URDFStructureError(source, "link", cut[0],
                                 "is not reachable from the root link: joints form a cycle",
                                 "a URDF is one tree with exactly one root link")

    def path_from_root(link_name):
        """Joints from the root down to ``link_name``."""
        path = []
        while link_name in parent_joint:
            joint = parent_joint[link_name]
            path.append(joint)
            link_name = joint.parent
        return path[::-1]

    base = root if base is None else base
    if base not in links:
        raise ChainSelectionError(source, "base link", base, "is not a link of the URDF",
                                  _names_hint(links))
    if tip is None:
        tip = _default_tip(source, base, children)
    elif tip not in links:
        raise ChainSelectionError(source, "tip link", tip, "is not a link of the URDF",
                                  _names_hint(links))
    tip_path = path_from_root(tip)
    links_above_tip = [root] + [joint.child for joint in tip_path]
    if base not in links_above_tip:
        raise ChainSelectionError(source, "tip link", tip, f"is not below the base link '{base}'",
                                  "choose a tip among the descendants of the base")
    base_depth = links_above_tip.index(base)
    chain_joints = [joint for joint in tip_path[base_depth:] if joint.type in ACTUATED_TYPES]
    if not chain_joints:
        raise ChainSelectionError(source, "tip link", tip,
                                  f"no actuated joint between base '{base}' and it",
                                  "choose base and tip with at least one moving joint between")
    for joint in chain_joints:
        if joint.mimic is not None:
            raise UnsupportedJointError(
                source, "joint", joint.name, f"mimics joint '{joint.mimic.joint}' and is on the "
                "chain; mimic joints are not supported",
                "armdyn treats each chain joint as independent: remove <mimic>, or end the chain "
                "before it")
    chain_index = {joint.name: i for i, joint in enumerate(chain_joints)}

    # Walk the tree once from the root, carrying the pose of each link in the frame of the
    # body that owns it (None: fixed to the world). Off-chain actuated joints are locked at 0,
    # where their motion is the identity, so only their origin counts, like fixed joints.
    owner_mass = [Inertia.zero() for _ in chain_joints]
    owner_links = [[joint.child] for joint in chain_joints]
    owner_parts = [[] for _ in chain_joints]
    origins = [None] * len(chain_joints)
    base_pose = None
    poses = {root: (None, np.eye(3), np.zeros(3))}
    order = [root]
    for link_name in order:
        owner, rotation, translation = poses[link_name]
        if link_name == base:
            base_pose = (rotation, translation)
        if owner is not None:
            owner_mass[owner] = owner_mass[owner] + _link_inertia(links[link_name]).transformed(
                rotation, translation)
            above = parent_joint[link_name]
            owner_parts[owner].append(LinkPart(link_name, above.name, above.parent,
                                               *_transform(above.origin),
                                               _link_inertia(links[link_name])))
            if link_name != chain_joints[owner].child:
                owner_links[owner].append(link_name)
        for joint in children[link_name]:
            joint_rotation, joint_translation = _transform(joint.origin)
            pose_rotation = rotation @ joint_rotation
            pose_translation = rotation @ joint_translation + translation
            if joint.name in chain_index:
                i = chain_index[joint.name]
                origins[i] = (pose_rotation, pose_translation)
                poses[joint.child] = (i, np.eye(3), np.zeros(3))
            else:
                poses[joint.child] = (owner, pose_rotation, pose_translation)
            order.append(joint.child)

    chain = []
    for i, joint in enumerate(chain_joints):
        rotation, translation = origins[i]
        if i == 0:
            # From the base frame: base_pose^-1 * (root-to-joint pose).
            base_rotation, base_translation = base_pose
            rotation = base_rotation.T @ rotation
            translation = base_rotation.T @ (translation - base_translation)
        axis = _unit_axis(source, joint)
        lower = upper = effort = velocity = None
        if joint.limit is not None:
            effort, velocity = joint.limit.effort, joint.limit.velocity
            if joint.type != CONTINUOUS:
                lower, upper = joint.limit.lower, joint.limit.upper
        chain.append(Joint(joint.name, joint.type, joint.parent, joint.child, rotation,
                           translation, axis, lower, upper, effort, velocity))
    for i, link_name in enumerate(owner_links):
        if (i == len(chain) - 1 and owner_mass[i].mass == 0.0
                and not np.any(owner_mass[i].inertia)):
            warnings.warn(f"{source}: link '{link_name[0]}': the last body of the chain has no "
                          "mass; its joint has no effect on the dynamics", ArmdynWarning,
                          stacklevel=3)
    moving = {name for names in owner_links for name in names}
    for link_name, problem in mass_problems.items():
        if link_name in moving:
            raise problem
        warnings.warn(f"{problem} (ignored: the link does not move with the chain "
                      f"{base} -> {tip})", ArmdynWarning, stacklevel=3)
    bodies = tuple(Body(tuple(names), inertia, tuple(parts))
                   for names, inertia, parts in zip(owner_links, owner_mass, owner_parts))
    locked = tuple(sorted(j.name for j in robot.joints
                          if j.type in ACTUATED_TYPES and j.name not in chain_index))
    return Chain(source=source, robot_name=robot.name, root=root, base=base, tip=tip,
                 joints=tuple(chain), bodies=bodies, base_rotation=base_pose[0],
                 base_translation=base_pose[1], locked_joints=locked)


def _unit_axis(source, joint) -> np.ndarray:
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    norm = float(np.linalg.norm(axis))
    if norm == 0.0:  # already refused in _check_raw; kept so the chain can never hold one
        raise URDFAxisError(source, "joint", joint.name, "axis has zero length",
                            "give a non-zero axis")
    if abs(norm - 1.0) > AXIS_UNIT_TOL:
        warnings.warn(f"{source}: joint '{joint.name}': axis {axis.tolist()} has length "
                      f"{norm:.6g}; normalised", ArmdynWarning, stacklevel=4)
    return axis / norm


def _names_hint(links) -> str:
    names = sorted(links)
    shown = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
    return f"valid links: {shown}"


def _default_tip(source, base, children) -> str:
    """The end of the only actuated path below ``base``; an error naming the candidates if many.

    An end is the child of an actuated joint with no actuated joint anywhere below it;
    links hanging on fixed joints only (a camera, a flange) do not make another path.
    """
    ends = []

    def actuated_below(link_name) -> bool:
        """Whether any actuated joint is below ``link_name``; records the ends on the way."""
        found = False
        for joint in children[link_name]:
            below = actuated_below(joint.child)
            if joint.type in ACTUATED_TYPES:
                found = True
                if not below:
                    ends.append(joint.child)
            found |= below
        return found

    actuated_below(base)
    ends = sorted(ends)
    if len(ends) == 1:
        return ends[0]
    if not ends:
        raise ChainSelectionError(source, "base link", base, "has no actuated joint below it",
                                  "choose a base above the arm's joints")
    raise ChainSelectionError(
        source, "tip link", None,
        f"not given and there are {len(ends)} actuated paths below '{base}' "
        f"(ending at {', '.join(ends)})", "pass tip= (--tip) to pick one")
