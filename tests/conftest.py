"""Shared fixtures: arms loaded and compiled once per session, reproducible states.

Derivation and compilation are the slow steps, so every test that needs a robot's
dynamics asks :func:`arm_of` / :func:`dynamics_of`, which keep one per session. The
compiled models go to a session-wide temporary cache (``ARMDYN_CACHE_DIR``), never
to the user's own.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
URDF_DIR = REPO / "urdf"
# The armature of tests/data/mixed_joints.urdf (j1..j4) that its tests with joint terms share:
# joint terms are compiled into the model as constants, so with the URDF's friction this is
# one model (and one set of derivatives) for all of them.
MIXED_ARMATURE = (0.05, 0.4, 0.02, 0.01)

# Set before armdyn compiles anything: a fresh cache for the whole session, so that every
# run exercises derivation and compilation from scratch once, and removed at the end.
# pytest-xdist's workers (``-n 2``) use their controller's, which is in their environment, so
# that a model one worker built the other loads.
_SESSION_CACHE = (os.environ.get("ARMDYN_TEST_SESSION_CACHE")
                  if os.environ.get("PYTEST_XDIST_WORKER") else None)
if not _SESSION_CACHE:
    _SESSION_CACHE = tempfile.mkdtemp(prefix="armdyn-test-cache-")
    os.environ["ARMDYN_TEST_SESSION_CACHE"] = _SESSION_CACHE
    atexit.register(shutil.rmtree, _SESSION_CACHE, ignore_errors=True)
os.environ["ARMDYN_CACHE_DIR"] = _SESSION_CACHE

# Arms of this repository, and of example-robot-data (loader name, tip link).
LOCAL_ARMS = ("design_arm", "pendulum", "planar_2r")
REAL_ARMS = {
    "ur3": None,
    "ur5": None,
    "ur10": None,
    "panda": "panda_hand",
    "xarm7": None,
    "double_pendulum_continuous": None,
}


# pytest-xdist workers for "-n auto" (pyproject's addopts): one per core, at most this many
# (each holds Pinocchio, SymPy and the compiled models: ~0.4 GB).
MAX_WORKERS = 4


# Tests measured over ~4 s each (tests/long_tests.txt, node ids): marked slow, as those
# marked in their own file are (tests/test_long_tests.py checks that each names a test).
LONG_TESTS = REPO / "tests" / "long_tests.txt"


def long_tests() -> set[str]:
    """The node ids of tests/long_tests.txt (comments and blank lines skipped)."""
    lines = (line.split("#", 1)[0].strip() for line in LONG_TESTS.read_text().splitlines())
    return {line for line in lines if line}


@pytest.hookimpl(tryfirst=True)  # before "-m 'not slow'" deselects by the marks
def pytest_collection_modifyitems(config, items):
    """Mark the tests of :data:`LONG_TESTS` slow."""
    chosen = long_tests()
    for item in items:
        if item.nodeid in chosen:
            item.add_marker(pytest.mark.slow)


def pytest_xdist_auto_num_workers(config):
    """How many workers ``-n auto`` starts: the cores this process may use, at most 4."""
    return max(1, min(MAX_WORKERS, len(os.sched_getaffinity(0))
                      if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))


class LazyModule:
    """A module imported when first used, so that collecting a test file that needs it does
    not import it (JAX, PyTorch and CasADi: ~4 s of CPU in every worker, which collects every
    file, for the one worker that runs them).

    Pair it with :func:`needs` (the file's skip when the module is missing) and call
    :meth:`load` in an autouse fixture where a test may run code that imports it first
    (JAX's float64 switch is then set before that code runs).
    """

    def __init__(self, name: str, setup=None):
        self._name, self._setup, self._module = name, setup, None

    def load(self):
        """The module, imported (and set up) on the first call."""
        if self._module is None:
            import importlib

            module = importlib.import_module(self._name)
            if self._setup is not None:
                self._setup(module)
            self._module = module
        return self._module

    def __getattr__(self, attribute: str):
        if attribute.startswith("_"):  # pytest's collection looks for its markers on it
            raise AttributeError(attribute)
        return getattr(self.load(), attribute)


def needs(name: str, reason: str):
    """A skip mark for a module that is not installed (found without importing it)."""
    from importlib.util import find_spec

    return pytest.mark.skipif(find_spec(name) is None, reason=reason)


def urdf_path(name: str) -> Path:
    """Path of a local URDF (``design_arm``) or of an example-robot-data robot (``ur5``)."""
    if name in LOCAL_ARMS:
        return URDF_DIR / f"{name}.urdf"
    from armdyn.urdf.example_robots import robot_urdf

    return robot_urdf(name)


@lru_cache(maxsize=None)
def arm_of(name: str):
    import armdyn

    return armdyn.load_urdf(urdf_path(name), tip=REAL_ARMS.get(name))


@lru_cache(maxsize=None)
def dynamics_of(name: str):
    return arm_of(name).dynamics()


def prismatic_arm(joints: int = 5, seed: int = 3):
    """A generated general arm whose even joints are prismatic and whose first is continuous."""
    from armdyn.arm import Arm
    from armdyn.bench.generated import general_urdf
    from armdyn.urdf.build import chain_from_string

    text = general_urdf(joints, seed)
    for i in range(2, joints + 1, 2):
        text = text.replace(f'<joint name="joint{i}" type="revolute">',
                            f'<joint name="joint{i}" type="prismatic">')
    text = text.replace('<joint name="joint1" type="revolute">',
                        '<joint name="joint1" type="continuous">')
    data = text.encode()
    return Arm(chain_from_string(data, source="<prismatic general arm>"), data)


def random_states(arm, count: int, seed: int = 0):
    """q within the joint limits, dq and ddq in [-2, 2]: shape (count, n) each."""
    from armdyn.checks.validate import sample_states

    states = sample_states(arm, count, seed)
    return states["q"], states["dq"], states["ddq"]


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def pinocchio_fext(ref, q, frame: str, wrench, world_axes: bool) -> list:
    """Pinocchio's ``fext`` of a wrench [f; τ] at a frame's origin (in the frame's axes, or the
    world's with ``world_axes``): per joint, moved to the frame's joint, in that joint's frame.
    """
    import pinocchio as pin

    from armdyn.checks.reference import frame_id

    model, data = ref.model, ref.data
    i = frame_id(model, frame)
    force = pin.Force(np.asarray(wrench, dtype=float))
    if world_axes:  # [f; τ] in world axes at the frame origin: into the frame's axes first
        pin.framesForwardKinematics(model, data, ref.to_q(q))
        rotation = data.oMf[i].rotation
        force = pin.Force(rotation.T @ force.linear, rotation.T @ force.angular)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[model.frames[i].parentJoint] = model.frames[i].placement.act(force)
    return fext


def edited_reference(arm, dyn, p):
    """Pinocchio's model (first joint at its place in the root) of the URDF with a parametric
    model's values ``p`` written in."""
    import armdyn
    from armdyn.checks.reference import root_frame_reference
    from armdyn.urdf.parameters import urdf_with_values

    values = dyn.parameter_map.urdf_values(p)
    edited = armdyn.load_urdf_string(urdf_with_values(arm.urdf_bytes, values, arm.source),
                                     arm.chain.base, **arm.chain.selection)
    return root_frame_reference(edited)


def pinocchio_frames_at(ref, q, dq, ddq):
    """Pinocchio's ``ref.data`` with every frame quantity at one state of ours: placements,
    velocities and accelerations, the joint Jacobians and their time variation
    (:func:`armdyn.checks.reference.frames_at`, which benchmarks/frames_timing.py uses too).

    Returns Pinocchio's configuration of ``q`` (for ``centerOfMass`` and the like).
    """
    from armdyn.checks.reference import frames_at  # imports Pinocchio: only frame tests need it

    return frames_at(ref, q, dq, ddq)
