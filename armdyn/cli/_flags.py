"""The command line's words for the library's Python arguments, in the messages it prints.

Library messages name a Python argument as ``name='value'`` or ``name=`` (``tip='hand'``,
``pass tip= to pick one``) and never a flag; :func:`flag_words` rewrites the arguments that
have a flag into it (``--tip hand``) before the command line prints an error or a warning.
"""

from __future__ import annotations

import re

__all__ = ["FLAGS", "SWITCHES", "flag_words"]

# Python argument (of load_urdf, export_c, write_identified, select_entries, lint, check_urdf,
# mesh_inertials)
# -> the flag of the commands that pass it.
FLAGS = {"against": "--against", "base": "--base", "density": "--density",
         "entries": "--entry", "folder": "-o", "mass": "--mass", "masses": "--mass",
         "out_urdf": "-o", "package_paths": "--package-path", "root_joint": "--root-joint",
         "tip": "--tip", "tips": "--tips"}
# Boolean arguments written ``name=True``: the flag alone.
SWITCHES = {"allow_nonphysical": "--allow-nonphysical"}
_SWITCH = re.compile(r"(?<![^\s(])(" + "|".join(SWITCHES) + r")=True\b")
# An argument starts the message or follows a space or "(": never inside a quoted name of the
# user's (a link named 'tip=x' stays as it is).
_ARGUMENT = re.compile(r"(?<![^\s(])(" + "|".join(FLAGS) + r")=(?:'([^']*)'|([-+\w.]+))?")
_XACRO = re.compile(r"(?<![^\s(])xacro_args=\{'([^']*)': [^}]*\}")
_PACKAGE = re.compile(r"(?<![^\s(])package_paths=\{'([^']*)': ([A-Z]+)\}")


def flag_words(text: str) -> str:
    """``text`` with its Python arguments in the command line's words.

    ``tip='hand'`` becomes ``--tip hand``, ``tip=`` ``--tip``, ``xacro_args={'m': ...}``
    ``--xacro-arg m:=VALUE``, ``package_paths={'arm': FOLDER}`` ``--package-path
    arm=FOLDER``, ``allow_nonphysical=True`` ``--allow-nonphysical``; anything else is left
    as it is.
    """
    text = _SWITCH.sub(lambda match: SWITCHES[match[1]], text)
    text = _XACRO.sub(lambda match: f"--xacro-arg {match[1]}:=VALUE", text)
    text = _PACKAGE.sub(lambda match: f"--package-path {match[1]}={match[2]}", text)

    def flag(match: re.Match) -> str:
        value = match[2] if match[2] is not None else match[3]
        return FLAGS[match[1]] + (f" {value}" if value is not None else "")

    return _ARGUMENT.sub(flag, text)
