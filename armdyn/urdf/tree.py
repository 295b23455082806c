"""The link tree of a URDF and the joints a chain models: Pinocchio's order, checked.

:class:`Tree` holds the links as one tree (each link's parent joint and child joints);
:func:`select_joints` picks the modelled joints (the whole tree below the base, or the chains
to ``tip``/``tips``) in Pinocchio's order (``buildModelFromUrdf``: depth first, sibling joints
by name).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from armdyn.chain import ACTUATED_TYPES
from armdyn.errors import ChainSelectionError, URDFStructureError
from armdyn.urdf.checks import UNSUPPORTED_JOINT_TYPES, unsupported_joint

__all__ = ["Tree", "depth_first", "select_joints"]

# --------------------------------------------------------------------------- the tree


@dataclass
class Tree:
    """The links of a URDF as one tree: each link's parent joint and child joints."""

    source: str
    links: dict
    parent_joint: dict
    children: dict
    root: str

    @classmethod
    def from_robot(cls, robot, source: str) -> Tree:
        """The tree of a yourdfpy robot; an error if the links are not exactly one tree."""
        links = {link.name: link for link in robot.links}
        parent_joint: dict[str, Any] = {}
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
        children: dict[str, list] = {name: [] for name in links}
        for joint in robot.joints:
            children[joint.parent].append(joint)
        tree = cls(source, links, parent_joint, children, roots[0])
        reachable = set(tree.walk())
        if reachable != set(links):
            cut = sorted(set(links) - reachable)
            raise URDFStructureError(source, "link", cut[0],
                                     "is not reachable from the root link: joints form a cycle",
                                     "a URDF is one tree with exactly one root link")
        return tree

    def walk(self, start: str | None = None) -> list[str]:
        """The links below ``start`` (default the root): ``start`` first, then the rest.

        Parents come before children.
        """
        order = [self.root if start is None else start]
        for name in order:
            order.extend(joint.child for joint in self.children[name])
        return order

    def path_from_root(self, link_name: str) -> list:
        """Joints from the root down to ``link_name``."""
        path = []
        while link_name in self.parent_joint:
            joint = self.parent_joint[link_name]
            path.append(joint)
            link_name = joint.parent
        return path[::-1]


# --------------------------------------------------------------------------- base and joints


def select_joints(tree: Tree, base: str | None, tip: str | None, tips,
                  floating: bool = False):
    """``(base, end links, modelled actuated joints in Pinocchio's order)``, checked.

    The order is Pinocchio's (``buildModelFromUrdf``): depth first from the root, the joints
    below a link by name (urdfdom keeps them in a name-sorted map). ``floating``: the root
    link floats (a free-flyer or planar root joint), so no actuated joint at all is a model
    too (one rigid floating body: a drone), with no joints and no end links.
    """
    source = tree.source
    base = tree.root if base is None else base
    if base not in tree.links:
        raise ChainSelectionError(source, "base link", base, "is not a link of the URDF",
                                  _names_hint(tree.links))
    if tip is not None and tips is not None:
        raise ChainSelectionError(source, "tip link", tip, "given together with tips=",
                                  "pass either tip= (one chain) or tips= (several)")
    if tips is not None:
        tips = [tips] if isinstance(tips, str) else list(tips)
        if not tips:
            raise ChainSelectionError(source, "tips", None, "is empty",
                                      "name at least one end link, or leave tips out")
    chosen = None if tip is None and tips is None else ([tip] if tip is not None else tips)
    if chosen is None:
        selected = _joints_below(tree, base, floating)
    else:
        by_name: dict[str, Any] = {}
        for end in chosen:
            for joint in _path_joints(tree, base, end):
                by_name[joint.name] = joint
        selected = list(by_name.values())
    names = {joint.name for joint in selected}
    ordered = [joint for joint in depth_first(tree, base) if joint.name in names]
    if chosen is not None:
        ends = list(dict.fromkeys(chosen))
    else:
        has_child = {_modelled_parent(tree, joint, base, names) for joint in ordered}
        ends = [joint.child for joint in ordered if joint.name not in has_child]
    return base, ends, ordered


def _modelled_parent(tree: Tree, joint, base: str, names: set) -> str | None:
    """The name of the nearest modelled joint above ``joint`` (None: it hangs from the base)."""
    link_name = joint.parent
    while link_name != base and link_name in tree.parent_joint:
        above = tree.parent_joint[link_name]
        if above.name in names:
            return above.name
        link_name = above.parent
    return None


def depth_first(tree: Tree, base: str) -> list:
    """Every joint below ``base``, depth first, the joints below a link sorted by name.

    Iterative, so any depth works.
    """
    order, stack = [], sorted(tree.children[base], key=lambda j: j.name, reverse=True)
    while stack:
        joint = stack.pop()
        order.append(joint)
        stack.extend(sorted(tree.children[joint.child], key=lambda j: j.name, reverse=True))
    return order


def _path_joints(tree: Tree, base: str, tip: str) -> list:
    """The actuated joints from ``base`` to the link ``tip``, checked."""
    source = tree.source
    if tip not in tree.links:
        raise ChainSelectionError(source, "tip link", tip, "is not a link of the URDF",
                                  _names_hint(tree.links))
    tip_path = tree.path_from_root(tip)
    links_above_tip = [tree.root] + [joint.child for joint in tip_path]
    if base not in links_above_tip:
        raise ChainSelectionError(source, "tip link", tip, f"is not below the base link '{base}'",
                                  "choose a tip among the descendants of the base")
    base_depth = links_above_tip.index(base)
    moving_above = False
    for joint in tip_path[base_depth:]:
        if joint.type in UNSUPPORTED_JOINT_TYPES:
            raise unsupported_joint(source, joint.name, joint.type,
                                    None if moving_above else joint.child)
        moving_above = moving_above or joint.type in ACTUATED_TYPES
    chain_joints = [joint for joint in tip_path[base_depth:] if joint.type in ACTUATED_TYPES]
    if not chain_joints:
        raise ChainSelectionError(source, "tip link", tip,
                                  f"no actuated joint between base '{base}' and it",
                                  "choose base and tip with at least one moving joint between")
    return chain_joints


def _joints_below(tree: Tree, base: str, floating: bool = False) -> list:
    """Every actuated joint below ``base`` with no floating or planar joint above it.

    A floating or planar joint whose subtree has actuated joints is refused (its child
    would move); one with none below it is locked like any joint not modelled.
    """
    selected: list = []
    blocked: dict[str, Any] = {}
    for joint in depth_first(tree, base):
        above = blocked.get(joint.parent)
        if joint.type in UNSUPPORTED_JOINT_TYPES and above is None:
            blocked[joint.child] = joint
        else:
            if above is not None:
                blocked[joint.child] = above
            if joint.type in ACTUATED_TYPES:
                if above is not None:
                    moving = any(j.type in ACTUATED_TYPES for j in selected
                                 if _above(tree, j, above, base))
                    raise unsupported_joint(tree.source, above.name, above.type,
                                            None if moving else above.child)
                selected.append(joint)
    if not selected:
        unsupported = [joint for joint in depth_first(tree, base)
                       if joint.type in UNSUPPORTED_JOINT_TYPES]
        if unsupported:  # a URDF whose only moving joints are floating or planar
            first = unsupported[0]
            raise unsupported_joint(tree.source, first.name, first.type,
                                    note=f" (base link '{base}' has no other kind of moving "
                                         "joint below it)")
        if not floating:
            raise ChainSelectionError(tree.source, "base link", base,
                                      "has no actuated joint below it",
                                      "choose a base above the arm's joints, or "
                                      "root_joint='free-flyer' to model a single floating body")
    return selected


def _above(tree: Tree, joint, other, base: str) -> bool:
    """Whether ``joint`` is on the path from ``base`` to ``other``."""
    link_name = other.parent
    while link_name != base and link_name in tree.parent_joint:
        above = tree.parent_joint[link_name]
        if above is joint:
            return True
        link_name = above.parent
    return False


def _names_hint(links) -> str:
    names = sorted(links)
    shown = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
    return f"valid links: {shown}"
