"""A chain's JSON form (snapshots, the chain cache, frame kernels' keys) and back.

Plain data: arrays as nested lists, floats exact. Fields added since the first form (trees,
floating bases, frames, mimic joints) are left out where they hold their default, so the form
of a chain that has none of them is as it was, and chains written before them load.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from armdyn.chain import FIXED_BASE, Body, Chain, Inertia, Joint, LinkPart, Mimic

__all__ = ["chain_from_dict", "chain_to_dict"]


def _plain(value: object) -> object:
    return value.tolist() if isinstance(value, np.ndarray) else value


def _record(obj: Any) -> dict[str, Any]:
    return {name: _plain(getattr(obj, name)) for name in obj.__dataclass_fields__}


def _part_record(part: LinkPart) -> dict:
    return {**_record(part), "inertia": _record(part.inertia)}


def _joint_record(joint: Joint) -> dict:
    data = _record(joint)
    if joint.mimic is None:  # the form of a joint as before mimic joints
        del data["mimic"]
    else:
        data["mimic"] = _record(joint.mimic)
    return data


def chain_to_dict(chain: Chain) -> dict:
    """The chain's JSON form: plain data (arrays as nested lists, floats exact)."""
    data = _record(chain)
    data["joints"] = [_joint_record(joint) for joint in chain.joints]
    data["bodies"] = [{"links": list(body.links), "inertia": _record(body.inertia),
                       "parts": [_part_record(part) for part in body.parts]}
                      for body in chain.bodies]
    data["locked_joints"] = list(chain.locked_joints)
    data["links"] = list(chain.links)
    data["fixed_parts"] = [_part_record(part) for part in chain.fixed_parts]
    # A serial chain's form is as before trees (snapshots and caches unchanged).
    for name in ("parents", "tips"):
        if data[name]:
            data[name] = list(data[name])
        else:
            del data[name]
    # So is a fixed base's (as before floating bases).
    if chain.root_joint == FIXED_BASE:
        del data["root_joint"]
    if chain.base_inertia is None:
        del data["base_inertia"]
    else:
        data["base_inertia"] = _record(chain.base_inertia)
    return data


def _inertia(data: dict) -> Inertia:
    return Inertia(float(data["mass"]), np.asarray(data["com"], dtype=float),
                   np.asarray(data["inertia"], dtype=float))


def _part(data: dict) -> LinkPart:
    return LinkPart(data["link"], data["joint"], data["parent"],
                    np.asarray(data["origin_rotation"], dtype=float),
                    np.asarray(data["origin_translation"], dtype=float), _inertia(data["inertia"]))


def chain_from_dict(data: dict) -> Chain:
    """The inverse of :func:`chain_to_dict` (a KeyError or TypeError when data lacks a field)."""
    array = np.asarray
    joints = tuple(Joint(**{**j, "origin_rotation": array(j["origin_rotation"], dtype=float),
                            "origin_translation": array(j["origin_translation"], dtype=float),
                            "axis": array(j["axis"], dtype=float),
                            # absent from chains written before mimic joints
                            "mimic": Mimic(**j["mimic"]) if j.get("mimic") else None})
                   for j in data["joints"])
    bodies = tuple(Body(tuple(b["links"]), _inertia(b["inertia"]),
                        tuple(_part(p) for p in b["parts"])) for b in data["bodies"])
    return Chain(**{**data, "joints": joints, "bodies": bodies,
                    "base_rotation": array(data["base_rotation"], dtype=float),
                    "base_translation": array(data["base_translation"], dtype=float),
                    "locked_joints": tuple(data["locked_joints"]),
                    "gravity": array(data["gravity"], dtype=float),
                    # absent from chains written before frames were kept (snapshots, caches)
                    "links": tuple(data.get("links", ())),
                    "fixed_parts": tuple(_part(p) for p in data.get("fixed_parts", ())),
                    # absent from chains written before trees (serial chains)
                    "parents": tuple(int(p) for p in data.get("parents", ())),
                    "tips": tuple(data.get("tips", ())),
                    # absent from chains written before floating bases (fixed bases)
                    "root_joint": data.get("root_joint", FIXED_BASE),
                    "base_inertia": (_inertia(data["base_inertia"]) if data.get("base_inertia")
                                     else None)})
