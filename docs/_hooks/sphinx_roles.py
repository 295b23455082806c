"""Griffe extension: the docstrings' Sphinx roles as Markdown code for the API reference.

The package's docstrings cross-reference with Sphinx roles (``:func:`~armdyn.arm.load_urdf```),
which Markdown would show as typed. Each becomes inline code: the last name with ``~``, else the
whole path (``load_urdf``; ``armdyn.arm.load_urdf``). Not cross-links: most targets are internal
and not in the reference, and a link to a missing page fails the strict build.
"""

from __future__ import annotations

import re

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")


def plain(text: str) -> str:
    """``text`` with every Sphinx role replaced by inline code."""
    return ROLE.sub(lambda m: f"`{m.group(2).rsplit('.', 1)[-1] if m.group(1) else m.group(2)}`",
                    text)


class SphinxRoles(griffe.Extension):
    """Rewrite the roles of every docstring griffe loads."""

    def on_instance(self, *, node, obj, agent, **kwargs) -> None:  # griffe's hook
        """Rewrite the roles of one object's docstring."""
        if obj.docstring is not None:
            obj.docstring.value = plain(obj.docstring.value)
