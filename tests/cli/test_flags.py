"""The command line gives the Python arguments named in library messages as its flags."""

from __future__ import annotations

import pytest

from armdyn import cli
from armdyn.cli._flags import flag_words
from conftest import urdf_path


@pytest.mark.parametrize("library, command_line", [
    ("pass tip= to pick one", "pass --tip to pick one"),
    ("(a gripper?): tip='hand' gives the arm", "(a gripper?): --tip hand gives the arm"),
    ("below the joint: base='base_link'", "below the joint: --base base_link"),
    ("pass xacro_args={'payload': ...}", "pass --xacro-arg payload:=VALUE"),
    ("entries='zz': give 1-based indices", "--entry zz: give 1-based indices"),
    ("lint: mass=-1.0: must be > 0 kg", "lint: --mass -1.0: must be > 0 kg"),
    ("give the snapshot as against=, or", "give the snapshot as --against, or"),
    ("(or load with allow_nonphysical=True to", "(or load with --allow-nonphysical to"),
    ("(modelled as given: allow_nonphysical=True)", "(modelled as given: --allow-nonphysical)"),
    ("load_urdf: root_joint='x' is not", "load_urdf: --root-joint x is not"),
    # Not an argument with a flag: left alone.
    ("<xacro:arg name=... default=...>", "<xacro:arg name=... default=...>"),
    ("joint.tip='x' and mytip='y'", "joint.tip='x' and mytip='y'"),
    ("link 'tip=x': mass", "link 'tip=x': mass"),
    ("allow_nonphysical=False", "allow_nonphysical=False"),
])
def test_flag_words(library, command_line):
    assert flag_words(library) == command_line


def test_a_library_error_is_printed_with_the_flag(capsys):
    """lint's ``mass=`` check, raised by the library, reads ``--mass`` on the command line."""
    assert cli.main(["lint", str(urdf_path("planar_2r")), "--mass", "-1"]) == cli.ExitCode.USAGE
    err = capsys.readouterr().err
    assert "--mass -1" in err and "mass=" not in err
