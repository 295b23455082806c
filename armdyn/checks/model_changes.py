"""What differs between the chain now and a snapshot's, per link and joint.

Joints are matched by name; masses, centres of mass, inertias, joint origins and axes, merged
links and chain-level settings (base, tip, gravity, locked joints) are compared within the
check's tolerances. A renaming of the joints by position alone is recognised as such.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from armdyn.chain import Body, Chain, Inertia, Joint, LinkPart, rpy
from armdyn.checks.check_result import ModelChange, pair_text

__all__ = ["joint_list_change", "model_changes", "renamed_joints"]

INERTIA_ENTRIES = (("ixx", 0, 0), ("ixy", 0, 1), ("ixz", 0, 2), ("iyy", 1, 1), ("iyz", 1, 2),
                   ("izz", 2, 2))


def model_changes(chain: Chain, recorded: Chain, rtol: float, atol: float) -> list:
    """Per link and joint, what differs between the chain now and the recorded one.

    Joints are matched by name; a joint of one chain not in the other is not compared here
    (the result's ``structure`` says that the joints changed).
    """
    differs = _differs(rtol, atol)
    changes = _chain_level_changes(chain, recorded, differs)
    old = {joint.name: (joint, body) for joint, body in zip(recorded.joints, recorded.bodies)}
    for joint, body in zip(chain.joints, chain.bodies):
        if joint.name in old:
            old_joint, old_body = old[joint.name]
            changes += _joint_changes(joint, old_joint, differs)
            changes += _body_changes(joint, body, old_body, differs, chain.locked_joints)
    return changes


# (new, old) -> whether they differ beyond the tolerances.
Differs = Callable[[Any, Any], bool]


def _differs(rtol: float, atol: float) -> Differs:
    def differs(new: Any, old: Any) -> bool:
        return not np.allclose(np.asarray(new, dtype=float), np.asarray(old, dtype=float),
                               rtol=rtol, atol=atol)
    return differs


def _chain_level_changes(chain: Chain, recorded: Chain, differs: Differs) -> list[ModelChange]:
    """Base, tip, base placement, gravity, locked joints, a floating base's mass properties."""
    changes = []
    for key in ("base", "tip"):
        if getattr(chain, key) != getattr(recorded, key):
            changes.append(ModelChange("chain", None, None, f"{key} link "
                                       f"'{getattr(recorded, key)}' -> '{getattr(chain, key)}'"))
    if differs(chain.base_translation, recorded.base_translation) or differs(
            chain.base_rotation, recorded.base_rotation):
        changes.append(ModelChange("geometry", chain.base, None, "placement of the base link "
                                   "in the root's frame: xyz " + pair_text(
                                       recorded.base_translation, chain.base_translation, "m")))
    if differs(chain.gravity, recorded.gravity):
        changes.append(ModelChange("chain", None, None, "gravity " + pair_text(
            recorded.gravity, chain.gravity, "m/s^2")))
    old_locked, new_locked = set(recorded.locked_joints), set(chain.locked_joints)
    if old_locked != new_locked:
        parts = [f"+{name}" for name in sorted(new_locked - old_locked)]
        parts += [f"-{name}" for name in sorted(old_locked - new_locked)]
        changes.append(ModelChange("chain", None, None, "joints locked off the chain: "
                                   + ", ".join(parts)))
    if chain.base_inertia is not None and recorded.base_inertia is not None:  # floating
        changes += _inertia_changes(chain.root, None, chain.base_inertia,
                                    recorded.base_inertia, differs,
                                    f"the frame of link '{chain.root}'", " (the floating base)")
    return changes


def _joint_changes(joint: Joint, old: Joint, differs: Differs) -> list[ModelChange]:
    """Type, links, axis and origin of one actuated joint."""
    changes = []
    if joint.type != old.type:
        changes.append(ModelChange("joint", None, joint.name,
                                   f"type '{old.type}' -> '{joint.type}'"))
    if (joint.parent, joint.child) != (old.parent, old.child):
        changes.append(ModelChange("joint", None, joint.name, f"links {old.parent} -> "
                                   f"{old.child} became {joint.parent} -> {joint.child}"))
    if differs(joint.axis, old.axis):
        changes.append(ModelChange("joint", None, joint.name,
                                   "axis " + pair_text(old.axis, joint.axis)))
    if differs(joint.origin_translation, old.origin_translation):
        changes.append(ModelChange("geometry", joint.parent, joint.name,
                                   f"joint '{joint.name}' origin xyz " + pair_text(
                                       old.origin_translation, joint.origin_translation, "m")))
    if differs(joint.origin_rotation, old.origin_rotation):
        changes.append(ModelChange("geometry", joint.parent, joint.name,
                                   f"joint '{joint.name}' origin rpy " + pair_text(
                                       np.array(rpy(old.origin_rotation)),
                                       np.array(rpy(joint.origin_rotation)), "rad")))
    return changes


def _body_changes(joint: Joint, body: Body, old: Body, differs: Differs,
                  locked: Sequence[str] = ()) -> list[ModelChange]:
    """What changed in the body the joint ``joint`` moves.

    Link by link where both records have the links one by one (a moved fixed joint, a merged
    link's inertial, named as such), else its merged mass properties.
    """
    link = body.links[0]
    if list(body.links) != list(old.links):
        return [ModelChange("body", link, joint.name, "links merged into it: "
                            f"{', '.join(old.links)} -> {', '.join(body.links)}")]
    if body.parts and old.parts:
        changes = []
        for part, was in zip(body.parts, old.parts):
            changes += _part_changes(joint, part, was, differs, part.link == link, locked)
        return changes
    merged = f" (body with {', '.join(body.links[1:])})" if len(body.links) > 1 else ""
    return _inertia_changes(link, joint.name, body.inertia, old.inertia, differs,
                            f"the frame of joint '{joint.name}'", merged)


def _part_changes(joint: Joint, part: LinkPart, was: LinkPart, differs: Differs, first: bool,
                  locked: Sequence[str]) -> list[ModelChange]:
    """What changed in one merged link: the origin of the joint above it and its own inertial.

    The origin of the joint above it is compared unless that is the chain joint (compared as
    such).
    """
    changes = []
    if not first:
        kind = "locked joint" if part.joint in locked else "fixed joint"
        if differs(part.origin_translation, was.origin_translation):
            changes.append(ModelChange("geometry", part.parent, joint.name,
                                       f"{kind} '{part.joint}' origin xyz " + pair_text(
                                           was.origin_translation, part.origin_translation,
                                           "m")))
        if differs(part.origin_rotation, was.origin_rotation):
            changes.append(ModelChange("geometry", part.parent, joint.name,
                                       f"{kind} '{part.joint}' origin rpy " + pair_text(
                                           np.array(rpy(was.origin_rotation)),
                                           np.array(rpy(part.origin_rotation)), "rad")))
    merged = "" if first else f" (merged into the body of joint '{joint.name}')"
    return changes + _inertia_changes(part.link, joint.name, part.inertia, was.inertia, differs,
                                      f"the frame of link '{part.link}'", merged)


def _inertia_changes(link: str, joint: str | None, new: Inertia, was: Inertia, differs: Differs,
                     frame: str, note: str) -> list[ModelChange]:
    """Mass, centre of mass and inertia entries that differ."""
    changes = []
    if differs(new.mass, was.mass):
        changes.append(ModelChange("mass", link, joint, pair_text(was.mass, new.mass, "kg") + note))
    if differs(new.com, was.com):
        changes.append(ModelChange("centre of mass", link, joint,
                                   pair_text(was.com, new.com, f"m in {frame}") + note))
    if differs(new.inertia, was.inertia):
        entries = [f"{name} " + pair_text(was.inertia[i, j], new.inertia[i, j])
                   for name, i, j in INERTIA_ENTRIES
                   if differs(new.inertia[i, j], was.inertia[i, j])]
        changes.append(ModelChange("inertia", link, joint, ", ".join(entries)
                                   + f" kg*m^2 (about the CoM, in {frame})" + note))
    return changes


def renamed_joints(chain: Chain, recorded: Chain, rtol: float, atol: float) -> list | None:
    """The renamed joints, when a renaming by position is the only change; else None.

    The recorded joints are renamed position by position to the current names; when that
    leaves no other change, values compare by position.
    """
    if chain.dof != recorded.dof:
        return None
    names = dict(zip(recorded.joint_names, chain.joint_names))

    def renamed(body: Body) -> Body:
        return replace(body, parts=tuple(replace(p, joint=names.get(p.joint, p.joint))
                                         for p in body.parts))

    mapped = replace(recorded, joints=tuple(replace(j, name=names[j.name])
                                            for j in recorded.joints),
                     bodies=tuple(renamed(b) for b in recorded.bodies))
    if model_changes(chain, mapped, rtol, atol):
        return None
    return [ModelChange("joint", None, new, f"renamed: '{old}' -> '{new}' (same place in the "
                        "chain)") for old, new in names.items() if old != new]


def joint_list_change(recorded: list, names: list) -> ModelChange:
    """Which joints were added or removed (or, with the same set, reordered)."""
    added = [f"+{name}" for name in names if name not in recorded]
    removed = [f"-{name}" for name in recorded if name not in names]
    if added or removed:
        return ModelChange("chain", None, None, "joints: " + ", ".join(added + removed))
    return ModelChange("chain", None, None, f"joints in another order: {', '.join(recorded)} "
                       f"-> {', '.join(names)}")
