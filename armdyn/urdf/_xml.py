"""Pass 1 of the URDF import: safe XML parsing, and the strict reader of URDF numbers.

The parser has no DTD, no entities, no network and no recovery (yourdfpy's own loader
silently "recovers" from broken XML, so it never sees a file that did not parse here).
"""

from __future__ import annotations

import io
import math
import re

from lxml import etree

from armdyn.errors import URDFSecurityError, URDFSyntaxError, URDFValueError

__all__ = ["DECIMAL", "floats", "parse_xml", "refuse_doctype"]

# A plain ASCII decimal number, as URDF parsers read it.
DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_FINITE = "give finite decimal numbers like 0.25 or -1e-3"


def _doctype_error(source: str, what: str) -> URDFSecurityError:
    return URDFSecurityError(
        source, "DOCTYPE", None,
        "a DTD or entity declaration is present and is refused (it could read other "
        "files or expand without bound)", f"remove the <!DOCTYPE ...> block; {what} needs none")


def refuse_doctype(data: bytes, source: str, what: str = "URDF") -> None:
    """Refuse a DTD or entity declaration before any XML parser sees the bytes.

    With entities in use, a parser fails (or expands them) before it could be asked.

    Args:
        data: the file's bytes.
        source: the file, for the message.
        what: the kind of file (``"URDF"``, ``"xacro"``), for the message.

    Raises:
        URDFSecurityError: the bytes declare a DTD or an entity.
    """
    if re.search(rb"<!\s*(DOCTYPE|ENTITY)", data, flags=re.IGNORECASE):
        raise _doctype_error(source, what)


def parse_xml(data: bytes, source: str):
    """The ``<robot>`` root element of URDF bytes, parsed without DTDs, entities or recovery.

    Raises:
        URDFSecurityError: a DTD, an entity declaration or an entity reference.
        URDFSyntaxError: not well-formed XML, or not a named ``<robot>`` document.
    """
    parser = etree.XMLParser(
        resolve_entities=False,
        load_dtd=False,
        no_network=True,
        dtd_validation=False,
        huge_tree=False,
        recover=False,
        remove_comments=True,
    )
    refuse_doctype(data, source)
    try:
        tree = etree.parse(io.BytesIO(data), parser)
    except etree.XMLSyntaxError as exc:
        line = f" at line {exc.lineno}" if exc.lineno else ""
        message = " ".join(str(exc.msg).split())  # libxml2 ends some messages with a newline
        raise URDFSyntaxError(source, "XML", None, f"malformed{line}: {message}",
                              "fix the XML so that it parses (armdyn never guesses)") from exc
    if tree.docinfo.internalDTD is not None or tree.docinfo.doctype:
        raise _doctype_error(source, "URDF")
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


def floats(source, element, name, node, attribute, count, default=None, required=False):
    """The whitespace-separated numbers of ``node.attribute``, all finite, exactly ``count``.

    Args:
        source: the file, for messages.
        element: ``"link"`` or ``"joint"``: the element whose ``name`` messages give.
        name: that element's name.
        node: the XML element holding the attribute (``None``: the attribute is absent).
        attribute: the attribute's name.
        count: how many numbers it must hold.
        default: returned when the attribute is absent and not ``required``.
        required: whether an absent attribute is an error.

    Raises:
        URDFValueError: absent but required, the wrong count, or not a finite ASCII decimal.
    """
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
        if not DECIMAL.fullmatch(part):
            # Python's float() also takes "1_5", "infinity" and non-ASCII digits, which
            # URDF parsers (urdfdom, hence Pinocchio) refuse or read otherwise.
            try:
                finite = math.isfinite(float(part))
            except ValueError:
                finite = True
            problem = f"'{part}' is not a number" if finite else f"{part} is not finite"
            raise URDFValueError(source, element, name, f"{what}: {problem}", _FINITE)
        value = float(part)
        if not math.isfinite(value):  # a decimal beyond double range: urdfdom refuses it too
            raise URDFValueError(source, element, name, f"{what}: {part} is not finite in double "
                                 "precision (its magnitude is above 1.8e308)", _FINITE)
        values.append(value)
    return values
