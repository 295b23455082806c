"""Edit an XML document's bytes in place: attribute values and inserted elements only.

An XML library writes a document back in its own way (attribute quotes, whitespace, the
declaration, character references), so a user's file would change beyond the numbers meant.
:func:`scan` finds the elements and their attributes as byte spans instead (comments,
processing instructions and CDATA skipped), and :class:`Edits` replaces or inserts bytes at
those spans; every other byte stays as it was. The documents are those armdyn has already
parsed safely (:mod:`armdyn.urdf._xml`), so well-formed and without a DTD.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass, field

from armdyn.errors import IdentificationError

__all__ = ["Edits", "Element", "by_name", "scan"]

_SKIPPED = re.compile(rb"<!--.*?-->|<!\[CDATA\[.*?\]\]>|<\?.*?\?>|<!DOCTYPE[^>]*>", re.DOTALL)
_TAG = re.compile(rb"<(/?)([^\s/>!?]+)((?:\s+[^\s=/>]+\s*=\s*(?:\"[^\"]*\"|'[^']*'))*)\s*(/?)>")
_ATTRIBUTE = re.compile(rb"([^\s=/>]+)\s*=\s*(?:\"([^\"]*)\"|'([^']*)')")


@dataclass
class Element:
    """One element's spans in the document's bytes.

    Attributes:
        name: the tag name.
        start, start_end: the start tag's span (``<name ...>`` or ``<name .../>``).
        attributes_end: the offset just after the last attribute (where one is added).
        attributes: ``{name: (start, end)}`` of each attribute's value (inside its quotes).
        end_start, end: the end tag's span (equal to ``start_end`` when self-closing).
        children: the child elements, in order.
    """

    name: str
    start: int
    start_end: int
    attributes_end: int
    attributes: dict
    end_start: int = -1
    end: int = -1
    children: list = field(default_factory=list)

    @property
    def self_closing(self) -> bool:
        """Whether the element is written ``<name .../>``."""
        return self.end_start == self.start_end == self.end

    def child(self, name: str) -> Element | None:
        """The first child element called ``name``, or None."""
        return next((child for child in self.children if child.name == name), None)


def scan(data: bytes) -> Element:
    """The root element of a document, with every element's spans (see :class:`Element`)."""
    stack: list[Element] = []
    root: Element | None = None
    position = 0
    skipped = _SKIPPED.search(data)
    while True:
        tag = _TAG.search(data, position)
        if tag is None:
            break
        if skipped is not None and skipped.start() < tag.start():
            position = skipped.end()
            skipped = _SKIPPED.search(data, position)
            continue
        position = tag.end()
        closing, name, attributes, empty = tag.group(1), tag.group(2).decode(), tag.group(3), \
            tag.group(4)
        if closing:
            element = stack.pop()
            element.end_start, element.end = tag.start(), tag.end()
            continue
        values = {match.group(1).decode(): (tag.start(3) + match.start(_quoted(match)),
                                            tag.start(3) + match.end(_quoted(match)))
                  for match in _ATTRIBUTE.finditer(attributes)}
        element = Element(name, tag.start(), tag.end(), tag.end(3), values)
        if stack:
            stack[-1].children.append(element)
        else:
            root = element
        if empty:
            element.end_start = element.end = tag.end()
        else:
            stack.append(element)
    if root is None or stack:
        raise IdentificationError("the URDF's text could not be scanned for editing "
                                  "(unbalanced tags)")
    return root


def _quoted(match: re.Match[bytes]) -> int:
    """The group of an attribute's value: 2 in double quotes, 3 in single ones."""
    return 2 if match.group(2) is not None else 3


def by_name(edits: Edits, root: Element, tag: str) -> dict[str, Element]:
    """The root's ``<tag name=...>`` children by (unescaped) name."""
    found = {}
    for element in root.children:
        name = edits.value(element, "name")
        if element.name == tag and name is not None:
            found[html.unescape(name)] = element
    return found


class Edits:
    """Replacements and insertions in a document's bytes, applied together by :meth:`apply`."""

    def __init__(self, data: bytes):
        self.data = data
        self.newline = b"\r\n" if b"\r\n" in data else b"\n"
        self._changes: list[tuple[int, int, bytes]] = []

    def value(self, element: Element, name: str) -> str | None:
        """An attribute's value as written (None: absent)."""
        span = element.attributes.get(name)
        return None if span is None else self.data[span[0]:span[1]].decode()

    def set(self, element: Element, name: str, value: str) -> None:
        """Set an attribute's value: its old value replaced, or the attribute added last."""
        span = element.attributes.get(name)
        if span is not None:
            self._changes.append((span[0], span[1], value.encode()))
        else:
            at = element.attributes_end
            self._changes.append((at, at, f' {name}="{value}"'.encode()))

    def insert(self, parent: Element, lines: list[str]) -> None:
        """Insert ``lines`` (an element's text) as ``parent``'s last child, indented like it."""
        indent = self._indent(parent.start)
        inner = (self._indent(parent.children[0].start) if parent.children
                 else indent + b"  ")
        text = b"".join(self.newline + inner + line.encode() for line in lines)
        if parent.self_closing:
            close = self.newline + indent + f"</{parent.name}>".encode()
            self._changes.append((parent.attributes_end, parent.start_end,
                                  b">" + text + close))
        elif parent.children:
            at = parent.children[-1].end
            self._changes.append((at, at, text))
        else:
            self._changes.append((parent.start_end, parent.end_start,
                                  text + self.newline + indent))

    def _indent(self, offset: int) -> bytes:
        line_start = max(self.data.rfind(b"\n", 0, offset) + 1, 0)
        prefix = self.data[line_start:offset]
        return prefix if not prefix.strip() else b""

    def apply(self) -> bytes:
        """The document with every change made (the changes may not overlap)."""
        out, position = [], 0
        for start, end, text in sorted(self._changes, key=lambda change: change[:2]):
            if start < position:
                raise IdentificationError("overlapping edits of the URDF's text")
            out += [self.data[position:start], text]
            position = end
        return b"".join(out) + self.data[position:]
