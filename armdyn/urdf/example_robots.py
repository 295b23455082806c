"""Robots of example-robot-data by loader name, as URDF paths (no Pinocchio model built)."""

from __future__ import annotations

import os
from pathlib import Path

from armdyn.errors import MissingDependencyError, UnknownRobotError

# example-robot-data-loaders 5.0.0 maps "ur3" to the UR5 loader (ROBOTS["ur3"] is
# UR5Loader), so `example_robot_data.load("ur3")` returns a UR5. armdyn resolves it
# to the UR3 loader class, whose URDF is ur3_robot.urdf.
_LOADER_FIXES = {"ur3": "UR3Loader"}

# Robots whose tree has several actuated paths: the chain armdyn picks for --robot.
def _loaders():
    try:
        import example_robot_data
        from example_robot_data import robots_loader
    except ImportError as exc:  # the extra armdyn[robots]
        raise MissingDependencyError(
            "robots by name need example-robot-data: pip install \"armdyn[robots]\"") from exc
    return example_robot_data, robots_loader


def robot_names() -> list[str]:
    """Every name ``--robot`` takes, sorted: the loaders of example-robot-data with a URDF.

    Read from the installed example-robot-data-loaders each time (the one list of robots:
    ``armdyn robots`` lists these, and an unknown name's error counts them).
    """
    example_robot_data, _ = _loaders()
    return sorted(name for name, loader in example_robot_data.ROBOTS.items()
                  if loader.urdf_filename)


def free_flyer(name: str) -> bool:
    """Whether example-robot-data loads the robot with a free-flyer root joint.

    Legged and flying robots, and so100 and so101 too; armdyn holds the URDF's root link
    fixed either way.
    """
    example_robot_data, _ = _loaders()
    return bool(example_robot_data.ROBOTS[name].free_flyer)


def _loader(name: str):
    example_robot_data, robots_loader = _loaders()
    if name not in example_robot_data.ROBOTS:
        raise UnknownRobotError(name, robot_names())
    loader = example_robot_data.ROBOTS[name]
    if name in _LOADER_FIXES:
        loader = getattr(robots_loader, _LOADER_FIXES[name])
    if not loader.urdf_filename:
        raise UnknownRobotError(name, robot_names(),
                                problem="is described in SDF, not URDF (armdyn reads URDF)")
    return example_robot_data, loader


def robot_urdf(name: str) -> Path:
    """The URDF file of an example-robot-data robot, by its loader name (e.g. ``"ur5"``).

    Raises:
        UnknownRobotError: not a name of :func:`robot_names` (the closest names given).
        MissingDependencyError: example-robot-data is not installed.
    """
    example_robot_data, loader = _loader(name)
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    return (Path(example_robot_data.getModelPath(relative)) / relative).resolve()
