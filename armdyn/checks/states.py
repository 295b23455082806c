"""The states at which armdyn is compared with Pinocchio or with a snapshot."""

from __future__ import annotations

import math

import numpy as np

from armdyn.chain import CONTINUOUS, PRISMATIC
from armdyn.errors import InputError

__all__ = ["ACCELERATION_RANGE", "HAND_PICKED", "MAX_SAMPLES", "PRISMATIC_RANGE",
           "VELOCITY_RANGE", "check_state_options", "position_ranges", "sample_states"]

# Velocity and acceleration ranges of random states (rad/s, rad/s² or m/s, m/s²),
# typical of arm motion; position ranges come from the joint limits.
VELOCITY_RANGE = 2.0
ACCELERATION_RANGE = 5.0
# Position range of joints without limits: continuous joints over a full turn; prismatic
# joints without limits over ±PRISMATIC_RANGE m.
PRISMATIC_RANGE = 1.0
# The hand-picked states before the random ones.
HAND_PICKED = 6
# The most random states a check takes (a million states of a 7-joint arm: ~0.5 GB of
# reference values and a run of minutes).
MAX_SAMPLES = 1_000_000


def check_state_options(samples, seed) -> None:
    """Raises InputError unless 0 <= ``samples`` <= MAX_SAMPLES and ``seed`` is an integer >= 0."""
    if samples < 0:
        raise InputError(f"samples must be >= 0, got {samples}")
    if samples > MAX_SAMPLES:
        raise InputError(f"samples must be <= {MAX_SAMPLES:,}, got {samples}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")


def position_ranges(chain) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper positions of the random states.

    The joint limits, else a full turn (revolute) or ±PRISMATIC_RANGE (prismatic).
    """
    n = chain.dof
    lower, upper = np.empty(n), np.empty(n)
    coordinates = [joint for joint in chain.joints if joint.mimic is None]  # mimic: none
    for i, joint in enumerate(coordinates):
        if joint.type == CONTINUOUS or joint.lower is None or joint.upper is None:
            span = PRISMATIC_RANGE if joint.type == PRISMATIC else math.pi
            lower[i], upper[i] = -span, span
        else:
            lower[i], upper[i] = joint.lower, joint.upper
    return lower, upper


def sample_states(arm, samples: int, seed: int) -> dict:
    """Reproducible states within the joint limits, after a few hand-picked ones.

    The hand-picked states: all zero; every joint at its lower limit and at its upper
    limit (with dq = 0 and with dq at its range); random q with dq = 0.

    Args:
        arm: an :class:`armdyn.Arm` (only its chain is read).
        samples: number of random states after the hand-picked ones.
        seed: seed of the random states.

    Returns:
        ``{"q", "dq", "ddq"}``, arrays of shape (HAND_PICKED + samples, dof); with a floating
        base (HAND_PICKED + samples, nq) and (…, nv), the base's entries first.

    Raises:
        InputError: ``samples`` or ``seed`` out of range (:func:`check_state_options`).
    """
    check_state_options(samples, seed)
    n = arm.dof
    lower, upper = position_ranges(arm.chain)
    rng = np.random.default_rng(seed)
    v, a = VELOCITY_RANGE, ACCELERATION_RANGE
    ones = np.ones(n)
    picked_q = [np.zeros(n), lower, upper, lower, upper, rng.uniform(lower, upper)]
    picked_dq = [np.zeros(n), np.zeros(n), np.zeros(n), v * ones, -v * ones, np.zeros(n)]
    picked_ddq = [np.zeros(n), np.zeros(n), a * ones, -a * ones, np.zeros(n), a * ones]
    q = np.vstack(picked_q + [rng.uniform(lower, upper, size=(samples, n))])
    dq = np.vstack(picked_dq + [rng.uniform(-v, v, size=(samples, n))])
    ddq = np.vstack(picked_ddq + [rng.uniform(-a, a, size=(samples, n))])
    if arm.chain.root_joint == "planar":
        return _with_planar_base(q, dq, ddq, seed)
    if arm.chain.floating:
        return _with_floating_base(q, dq, ddq, seed)
    return {"q": q, "dq": dq, "ddq": ddq}


def _with_floating_base(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, seed: int) -> dict:
    """The joints' states with a free-flyer base's in front, Pinocchio's order.

    The base's q is [x, y, z, qx, qy, qz, qw]: the first state at the origin with the identity
    orientation, the others at random positions within ±PRISMATIC_RANGE m and uniformly
    random unit quaternions; its velocity and acceleration are random within the ranges
    (zero in the first state). A random stream of their own, so the joints' states are those
    of the fixed base.
    """
    rng = np.random.default_rng([seed, 1])
    count = q.shape[0]
    position = rng.uniform(-PRISMATIC_RANGE, PRISMATIC_RANGE, size=(count, 3))
    quaternion = rng.normal(size=(count, 4))
    quaternion /= np.linalg.norm(quaternion, axis=1, keepdims=True)
    velocity = rng.uniform(-VELOCITY_RANGE, VELOCITY_RANGE, size=(count, 6))
    acceleration = rng.uniform(-ACCELERATION_RANGE, ACCELERATION_RANGE, size=(count, 6))
    position[0], quaternion[0], velocity[0], acceleration[0] = 0.0, (0, 0, 0, 1), 0.0, 0.0
    return {"q": np.hstack([position, quaternion, q]), "dq": np.hstack([velocity, dq]),
            "ddq": np.hstack([acceleration, ddq])}


def _with_planar_base(q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, seed: int) -> dict:
    """The joints' states with a planar base's in front: [x, y, cos θ, sin θ], [vx, vy, ω].

    As :func:`_with_floating_base`: the first state at the origin, the others random.
    """
    rng = np.random.default_rng([seed, 2])
    count = q.shape[0]
    position = rng.uniform(-PRISMATIC_RANGE, PRISMATIC_RANGE, size=(count, 2))
    angle = np.asarray(rng.uniform(-math.pi, math.pi, size=count))
    angle[0] = 0.0
    velocity = rng.uniform(-VELOCITY_RANGE, VELOCITY_RANGE, size=(count, 3))
    acceleration = rng.uniform(-ACCELERATION_RANGE, ACCELERATION_RANGE, size=(count, 3))
    position[0], velocity[0], acceleration[0] = 0.0, 0.0, 0.0
    return {"q": np.hstack([position, np.cos(angle)[:, None], np.sin(angle)[:, None], q]),
            "dq": np.hstack([velocity, dq]), "ddq": np.hstack([acceleration, ddq])}
