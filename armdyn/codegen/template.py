"""The templates of generated source: complete files in ``codegen/templates/``, as written.

A template's fields are ``${name}`` (:class:`string.Template`), each filled from the
configuration of the target that renders it; every field must be given, and nothing else of
the text is touched. Generated text is never read back or edited: what a reader sees in a
template is what is generated around the kernels. ``wrapper.c`` has no fields: it is
compiled as written, configured by the header :mod:`armdyn.codegen.extension_source` writes.
"""

from __future__ import annotations

import functools
import importlib.resources
import string

__all__ = ["render", "template_bytes"]


@functools.cache
def _text(name: str) -> str:
    return template_bytes(name).decode()


def template_bytes(name: str) -> bytes:
    """The template ``name`` (a file of ``codegen/templates/``) as stored."""
    return importlib.resources.files("armdyn.codegen").joinpath("templates").joinpath(
        name).read_bytes()


def render(name: str, /, **fields: object) -> str:
    """The template ``name`` with its ``${field}`` fields filled (each one must be given).

    Raises:
        KeyError: a field of the template is not given (a bug of the caller).
    """
    return string.Template(_text(name)).substitute(fields)
