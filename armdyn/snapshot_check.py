"""The ``armdyn check`` command (its code is in :mod:`armdyn.snapshot`, with ``armdyn snapshot``).

A module of its own because each command of :data:`armdyn.cli.MODULE_COMMANDS` is a module
with ``add_arguments(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

from .snapshot import add_check_arguments as add_arguments
from .snapshot import run_check as run

__all__ = ["add_arguments", "run"]
