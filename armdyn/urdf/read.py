"""The bytes of a URDF: read from its file, ``.xacro`` files expanded first."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from armdyn.errors import ArmdynWarning, URDFStructureError, one_line
from armdyn.urdf.xacro import expand_xacro

__all__ = ["read_urdf_bytes"]


def read_urdf_bytes(path: str | os.PathLike, xacro_args: dict | None = None) -> bytes:
    """Read a URDF file, with an :class:`URDFError` (not OSError) when it cannot be read.

    A ``.xacro`` file is expanded first (:func:`armdyn.urdf.expand_xacro`), with ``xacro_args``.

    Warns:
        armdyn.errors.ArmdynWarning: ``xacro_args`` given for a file that is not ``.xacro``
            (they are ignored).
    """
    if str(path).endswith(".xacro"):
        return expand_xacro(path, xacro_args or {})
    if xacro_args:
        warnings.warn(one_line(f"{path}: xacro argument(s) {', '.join(sorted(xacro_args))} "
                               "given for a file that is not .xacro; ignored"), ArmdynWarning,
                      stacklevel=3)
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise URDFStructureError(path, "file", None, f"cannot be read ({exc.strerror})",
                                 "give the path of a readable URDF file") from exc
