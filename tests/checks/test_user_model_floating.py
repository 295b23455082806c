"""``compare`` of a user's model of a floating robot against Pinocchio's free flyer.

A hand-derived rigid body (the quadrotor ``hector`` of example-robot-data on a free flyer:
Newton-Euler in the body frame, τ = I (a − [Rᵀ g; 0]) + v ×* I v) must pass; the same with
gravity left in the world's axes must fail on g and τ; a legged robot's model (solo12: armdyn's
own functions, as a user's compiled model would be handed in) passes at Pinocchio's states.
"""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from armdyn import cli
from armdyn.checks.user_model import compare
from conftest import urdf_path


def _skew(a):
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def _rotation(quaternion):
    x, y, z, w = quaternion
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class RigidBody:
    """A free rigid body by hand: spatial inertia about the body origin in [v; ω] order."""

    def __init__(self, mass, com, inertia, gravity, rotate_gravity=True):
        c = _skew(com)
        self.I = np.block([[mass * np.eye(3), -mass * c], [mass * c, inertia - mass * c @ c]])
        self.gravity = np.asarray(gravity, dtype=float)
        self.rotate = rotate_gravity

    def _gravity(self, q):
        g = _rotation(q[3:7]).T @ self.gravity if self.rotate else self.gravity
        return np.concatenate([g, np.zeros(3)])

    def _bias(self, v):
        f = self.I @ v  # the momentum [p; L], then v ×* f = [ω × p; v × p + ω × L]
        return np.concatenate([np.cross(v[3:], f[:3]),
                               np.cross(v[:3], f[:3]) + np.cross(v[3:], f[3:])])

    def M(self, q):
        return self.I

    def g(self, q):
        return -self.I @ self._gravity(q)

    def tau(self, q, v, a):
        return self.I @ (a - self._gravity(q)) + self._bias(v)

    def ddq(self, q, v, tau):
        return np.linalg.solve(self.I, tau - self._bias(v)) + self._gravity(q)


@pytest.fixture(scope="module")
def hector():
    return armdyn.load_urdf(urdf_path("hector"), root_joint="free-flyer")


def _model(arm, rotate=True):
    body = arm.chain.base_inertia
    return RigidBody(body.mass, body.com, body.inertia, arm.chain.gravity, rotate)


def test_a_hand_derived_rigid_body_matches_the_free_flyer(hector):
    """M, g, τ and forward dynamics of Newton-Euler by hand pass at validate's states (q of
    7 with unit quaternions, v of 6)."""
    body = _model(hector)
    report = compare(hector, M=body.M, g=body.g, tau=body.tau, ddq=body.ddq, samples=10)
    assert report.passed, report.table()
    assert {r.name for r in report.quantities} == {"M", "g", "tau", "ddq"}


def test_gravity_left_in_the_world_axes_fails(hector):
    """The check can fail: gravity not turned into the base frame is wrong wherever the
    body is tilted: g and τ fail, M (which has no gravity) passes."""
    body = _model(hector, rotate=False)
    report = compare(hector, M=body.M, g=body.g, tau=body.tau, samples=10)
    passed = {r.name: r.passed for r in report.quantities}
    assert passed == {"M": True, "g": False, "tau": False}, report.table()


def test_a_wrong_length_says_nv_and_the_base_entries(hector):
    """A g of the joints' length only (the base's six forgotten) fails with the lengths."""
    report = compare(hector, g=lambda q: np.zeros(0), samples=1)
    problem = report.quantities[0].problem
    assert "expected (6,)" in problem and "vx, vy, vz, wx, wy, wz" in problem, problem


def test_a_legged_robots_model_against_rnea():
    """solo12 on a free flyer: a model handed in as functions of one state (here armdyn's
    compiled model), C entry by entry and C·v too."""
    solo = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    dyn = solo.dynamics()
    report = compare(solo, M=dyn.M, C=dyn.C, g=dyn.g, tau=dyn.tau, ddq=dyn.ddq, samples=4)
    assert report.passed, report.table()
    assert {r.name for r in report.quantities} == {"M", "C", "C·dq", "g", "tau", "ddq"}


def test_the_command_line_compares_a_floating_model(hector, tmp_path, capsys):
    """``armdyn compare URDF --root-joint free-flyer --model FILE``: exit 0, the report."""
    model = tmp_path / "drone.py"
    body = hector.chain.base_inertia
    model.write_text(
        "import numpy as np\n"
        f"I = np.array({_model(hector).I.tolist()!r})\n"
        f"mass = {body.mass!r}\n"
        "def M(q):\n    return I\n")
    code = cli.main(["compare", str(urdf_path("hector")), "--root-joint", "free-flyer",
                     "--model", str(model), "--samples", "2"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "M" in out
