"""The URDF as text for the other readers of it: Pinocchio, iDynTree and MuJoCo.

The XML is parsed here, by the same safe parser as the import (:func:`armdyn.urdf._xml.
parse_xml`), so that the checks hand the engines text and never read XML themselves.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from lxml import etree

from armdyn.urdf._xml import parse_xml

__all__ = ["engine_text", "urdf_text"]


def urdf_text(urdf_bytes: bytes, source: str, document: Any = None) -> str:
    """The URDF decoded to text, whatever encoding it declares (Pinocchio takes text).

    ``document``: the URDF already parsed (:func:`armdyn.urdf.build.chain_and_document`),
    serialised instead of parsing ``urdf_bytes`` again.
    """
    root = document if document is not None else parse_xml(urdf_bytes, source)
    return etree.tostring(root, encoding="unicode")


def engine_text(urdf_bytes: bytes, source: str, locked: Iterable[str] = (),
                extra: tuple[str, Mapping[str, Mapping[str, str]]] | None = None,
                base: str | None = None) -> str:
    """The URDF as text an engine loads exactly as armdyn reads it.

    ``<visual>`` and ``<collision>`` are removed (their ``package://`` meshes would have to be
    found, and an engine could derive inertia from them); with ``base``, only that link and
    the links below it are kept (it becomes the root); a ``floating`` or ``planar`` joint
    left, and every joint named in ``locked``, becomes a fixed joint at its ``<origin>`` (its
    ``<mimic>`` dropped), which is exactly the joint locked at 0.

    Args:
        urdf_bytes: the URDF; source: its name, for errors.
        locked: joints to make fixed.
        extra: ``(tag, {child tag: attributes})``, an element appended to ``<robot>``
            (MuJoCo's ``("mujoco", {"compiler": {...}})``), replacing any element of that tag.
        base: the link to keep with what is below it (None: the whole model).
    """
    root = parse_xml(urdf_bytes, source)
    for node in root.xpath("//visual|//collision"):
        node.getparent().remove(node)
    if base is not None:
        _cut_below(root, base)
    locked = set(locked)
    for joint in root.findall("joint"):
        if joint.get("name") in locked or joint.get("type") in ("floating", "planar"):
            joint.set("type", "fixed")
            for child in joint.findall("mimic"):
                joint.remove(child)
    if extra is not None:
        tag, children = extra
        for old in root.findall(tag):
            root.remove(old)
        element = etree.SubElement(root, tag)
        for child, attributes in children.items():
            etree.SubElement(element, child, dict(attributes))
    return etree.tostring(root, encoding="unicode")


def _cut_below(root: etree._Element, base: str) -> None:
    """Keep ``base`` and the links below it as the whole ``<robot>``.

    Every other link is removed, with the joints to it (and to ``base``) and their
    transmissions.
    """
    joints = root.findall("joint")
    children: dict[str, list[str]] = {}
    for joint in joints:
        parent, child = joint.find("parent"), joint.find("child")
        if parent is not None and child is not None:
            children.setdefault(parent.get("link"), []).append(child.get("link"))
    below = [base]
    for link in below:
        below.extend(children.get(link, []))
    kept = set(below)
    removed_joints = set()
    for joint in joints:
        child = joint.find("child")
        if child is None or child.get("link") not in kept or child.get("link") == base:
            removed_joints.add(joint.get("name"))
            root.remove(joint)
    for link in root.findall("link"):
        if link.get("name") not in kept:
            root.remove(link)
    for transmission in root.findall("transmission"):
        names = {node.get("name") for node in transmission.findall("joint")}
        if names & removed_joints:
            root.remove(transmission)
