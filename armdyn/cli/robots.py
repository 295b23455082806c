"""``armdyn robots``: the fixed-base robots ``--robot NAME`` takes, with the chain of each.

Each robot of example-robot-data with a fixed base and a URDF is loaded as ``--robot NAME``
would load it (chain only, nothing compiled), and listed with its joints, base and default tip;
a robot whose actuated paths branch (two arms, a hand's fingers) needs ``--tip``.
"""

from __future__ import annotations

import warnings

from armdyn.arm import load_urdf
from armdyn.cli.exit_codes import ExitCode
from armdyn.errors import ChainSelectionError, URDFError
from armdyn.urdf.example_robots import DEFAULT_TIPS, fixed_base_robots, robot_urdf

HELP = "list the robots --robot NAME takes, with their default tip"


def add_arguments(parser) -> None:
    """``armdyn robots`` has no options."""
    parser.description = ("List the fixed-base robots of example-robot-data that --robot NAME "
                          "takes (needs armdyn[robots]), with the chain armdyn picks for each.")


def run(args) -> int:
    """Print one line per robot: name, joints, base -> default tip (or why there is none)."""
    lines = [f"{'robot':<28} {'joints':>6}  chain (base -> default tip)"]
    for name in fixed_base_robots():
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chain = load_urdf(robot_urdf(name), tip=DEFAULT_TIPS.get(name)).chain
        except ChainSelectionError:
            lines.append(f"{name:<28} {'-':>6}  several actuated paths: give --tip LINK")
        except URDFError as exc:
            lines.append(f"{name:<28} {'-':>6}  not loadable: {exc.problem}")
        else:
            lines.append(f"{name:<28} {chain.dof:>6}  {chain.base} -> {chain.tip}")
    print("\n".join(lines))
    return ExitCode.OK
