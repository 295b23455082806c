"""Frames as SymPy (dyn.symbolic.placement(...), armdyn.symbolic.frame_view) and as
straight-line code (armdyn derive --frame), against the compiled (Pinocchio-checked) frames
and the identity J = ∂p/∂q."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy

from armdyn.cli import main
from armdyn.errors import FrameNotFoundError
from armdyn.symbolic.frame_view import SymbolicFrames
from conftest import arm_of, dynamics_of, urdf_path


@pytest.mark.parametrize("robot, frame, full", [("planar_2r", "link2", True),
                                                ("ur5", "wrist_1_link", False)])
def test_sympy_frames_equal_the_compiled(robot, frame, full):
    """Placement and Jacobian as SymPy evaluate to the compiled model's at a state; on the
    planar arm (small enough to expand everything) also the Jacobian in two more references,
    the velocity, the classical acceleration and J̇."""
    dyn = dynamics_of(robot)
    model = dyn.symbolic
    frames = model.frames
    rng = np.random.default_rng(4)
    q, dq, ddq = rng.uniform(-1, 1, (3, dyn.dof))

    def at(matrix):
        function = sympy.lambdify([*frames.q, *frames.dq, *frames.ddq], matrix, "numpy")
        return np.array(function(*q, *dq, *ddq), dtype=float)

    np.testing.assert_allclose(at(model.placement(frame)), dyn.placement(q, frame), atol=1e-12)
    np.testing.assert_allclose(at(model.jacobian(frame)), dyn.jacobian(q, frame), atol=1e-12)
    if full:
        for reference in ("local", "world"):
            np.testing.assert_allclose(at(model.jacobian(frame, reference)),
                                       dyn.jacobian(q, frame, reference), atol=1e-12)
        np.testing.assert_allclose(at(model.velocity(frame))[:, 0], dyn.velocity(q, dq, frame),
                                   atol=1e-12)
        np.testing.assert_allclose(at(model.acceleration(frame))[:, 0],
                                   dyn.acceleration(q, dq, ddq, frame), atol=1e-12)
        np.testing.assert_allclose(at(model.jacobian_dot(frame, "world")),
                                   dyn.jacobian_dot(q, dq, frame, "world"), atol=1e-12)


def test_jacobian_is_the_derivative_of_the_position():
    """The linear rows of the world-axes Jacobian are ∂p/∂q exactly (symbolic identity)."""
    frames = SymbolicFrames(arm_of("planar_2r").chain)
    p = frames.placement("link2")[:3, 3]
    J = frames.jacobian("link2")[:3, :]
    assert sympy.simplify(p.jacobian(list(frames.q)) - J) == sympy.zeros(3, 2)


def test_frame_fixed_to_the_world_and_unknown():
    """A frame fixed to the world has its constant placement and zero motion; an unknown
    name lists the closest."""
    frames = SymbolicFrames(arm_of("ur5").chain)
    assert frames.placement("world") == sympy.eye(4)
    assert frames.jacobian("world") == sympy.zeros(6, 6)
    with pytest.raises(FrameNotFoundError, match="closest: tool0"):
        frames.placement("tool")


def test_derive_frame_runs_as_written(capsys):
    """armdyn derive --frame prints straight-line code whose lines, run in order, give the
    compiled placement and Jacobian."""
    assert main(["derive", str(urdf_path("ur5")), "--frame", "tool0"]) == 0
    text = capsys.readouterr().out
    q = np.linspace(-1.0, 1.2, 6)
    namespace = {"cos": math.cos, "sin": math.sin, "placement": {}, "J": {},
                 **{f"q{i + 1}": value for i, value in enumerate(q)}}
    for line in text.splitlines()[1:]:
        exec(line, namespace)  # noqa: S102 - the lines armdyn printed, as a reader would run them
    placement = np.array([[namespace["placement"][i, j] for j in range(1, 5)]
                          for i in range(1, 5)])
    J = np.array([[namespace["J"][i, j] for j in range(1, 7)] for i in range(1, 7)])
    dyn = dynamics_of("ur5")
    np.testing.assert_allclose(placement, dyn.placement(q, "tool0"), atol=1e-12)
    np.testing.assert_allclose(J, dyn.jacobian(q, "tool0"), atol=1e-12)


@pytest.mark.parametrize("argv, match", [
    (["--frame", "tool"], "closest: tool0"),
    (["--frame", "tool0", "--format", "python"], "give --format text or latex"),
    (["--frame", "tool0", "--quantity", "M"], "--quantity not with --frame"),
])
def test_derive_frame_errors(capsys, argv, match):
    """Bad --frame uses exit 2 with one line."""
    assert main(["derive", str(urdf_path("ur5")), *argv]) == 2
    error = capsys.readouterr().err.strip()
    assert __import__("re").search(match, error) and "\n" not in error
