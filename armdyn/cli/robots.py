"""``armdyn robots``: every robot ``--robot NAME`` takes, with the chain armdyn picks for each.

The list is example-robot-data's, read at run time (:func:`~armdyn.urdf.example_robots.
robot_names`: every loader with a URDF), so that it is the list ``--robot`` accepts and the
one an unknown name's error counts. Each robot is loaded as ``--robot NAME`` would load it
(chain only, nothing compiled) and listed with its joints, base and default tip; a robot whose
actuated paths branch (two arms, a hand's fingers, legs) needs ``--tip``. A robot that
example-robot-data gives a free-flyer root joint (legged, flying) is marked: armdyn fixes
its root link, so ``--tip`` picks one leg or arm with the body held still.
"""

from __future__ import annotations

import warnings

from armdyn.arm import load_urdf
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import ChainSelectionError, URDFError
from armdyn.urdf.example_robots import DEFAULT_TIPS, free_flyer, robot_names, robot_urdf

HELP = "list the robots --robot NAME takes, with their default tip"


def add_arguments(parser) -> None:
    """``armdyn robots`` has no options."""
    parser.description = ("List every robot of example-robot-data that --robot NAME takes "
                          "(needs armdyn[robots]), with the chain armdyn picks for each.")


def run(args) -> int:
    """Print one line per robot, and a note on free-flyer robots.

    Each line: name, base in example-robot-data, joints, base -> default tip (or why there
    is none).
    """
    names = robot_names()
    lines = [f"{'robot':<28} {'base':<10} {'joints':>6}  chain (base -> default tip)"]
    for name in names:
        kind = "free-flyer" if free_flyer(name) else "fixed"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chain = load_urdf(robot_urdf(name), tip=DEFAULT_TIPS.get(name)).chain
        except ChainSelectionError as exc:
            several = exc.element == "tip link" and exc.name is None
            why = ("several actuated paths: give --tip LINK" if several else
                   f"{exc.element} '{exc.name}' {exc.problem}")
            lines.append(f"{name:<28} {kind:<10} {'-':>6}  {why}")
        except URDFError as exc:
            lines.append(f"{name:<28} {kind:<10} {'-':>6}  not loadable: {exc.problem}")
        else:
            shape = (f"{chain.base} -> {chain.tip}" if chain.is_serial else
                     f"{chain.base}: a tree, {len(chain.tips)} ends")
            lines.append(f"{name:<28} {kind:<10} {chain.dof:>6}  {shape}")
    lines.append(f"{len(names)} robots. free-flyer: example-robot-data gives the robot a "
                 "floating root joint; armdyn holds its root link fixed (--tip picks a limb, "
                 "--tips several).")
    print("\n".join(lines))
    return ExitCode.OK
