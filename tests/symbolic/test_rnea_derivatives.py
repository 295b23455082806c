"""The recursive derivatives in each frame, and forward mode, each against Pinocchio.

The kernels keep the cheapest of the three (``derivative_outputs``), so the tests of the
compiled functions exercise one per arm; here every candidate is evaluated (NumPy code of
its program) whichever is kept.
"""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.arm import Arm
from armdyn.bench.generated import general_urdf
from armdyn.checks.reference import PinocchioReference
from armdyn.codegen.c_source import python_source
from armdyn.symbolic.derivatives import (
    forward_mode_blocks,
    recursive_blocks,
    seeds,
    substituted,
)
from armdyn.symbolic.equations import derive
from armdyn.symbolic.rnea_derivatives import FRAMES, ROUND_OFF, rotation_matrix
from armdyn.urdf.build import chain_from_string
from conftest import arm_of, prismatic_arm, random_states

# Exact on both sides: round-off only (as the compiled derivatives' tests).
RTOL = 1e-12


def candidates(derivation) -> dict:
    """{name: (∂τ/∂q, ∂τ/∂dq, M, ∂g/∂q)} of forward mode and of each frame, flattened."""
    table = seeds(derivation)
    n = derivation.chain.dof
    forward = forward_mode_blocks(derivation, list(derivation.tau), table)
    gravity = forward_mode_blocks(derivation, list(derivation.g), table)[0]
    M = [derivation.M[i][j] for i in range(n) for j in range(n)]
    out = {"forward mode": forward + [M, gravity]}
    for frame in FRAMES:
        out[frame] = (recursive_blocks(derivation, frame)[:3]
                      + [recursive_blocks(derivation, frame, gravity_only=True)[0]])
    return out


def evaluate(derivation, blocks, q, dq, ddq) -> list:
    namespace: dict = {}
    exec(python_source(derivation, {"k": sum(blocks, [])}), namespace)
    values = namespace["k"](q[:, None], dq[:, None], ddq[:, None])
    flat = np.array([float(np.asarray(v).ravel()[0]) for v in values])
    return list(flat.reshape(len(blocks), q.size, q.size))


def prismatic_first_arm():
    """A generated arm whose first and third joints are prismatic (the first body's frame then
    slides, and does not turn)."""
    text = general_urdf(4, 2)
    for i in (1, 3):
        text = text.replace(f'<joint name="joint{i}" type="revolute">',
                            f'<joint name="joint{i}" type="prismatic">')
    return Arm(chain_from_string(text.encode(), source="<prismatic first joint>"), text.encode())


ARMS = {"prismatic": prismatic_arm, "prismatic first": prismatic_first_arm}


@pytest.mark.parametrize("name", ["ur5", "panda", "double_pendulum_continuous", *ARMS])
def test_every_candidate_matches_pinocchio(name):
    """∂τ/∂q, ∂τ/∂dq, M and ∂g/∂q of each way of deriving them, ≤ 1e-12 relative."""
    arm = ARMS[name]() if name in ARMS else arm_of(name)
    derivation = derive(arm.chain, "fast")
    reference = PinocchioReference(arm)
    q, dq, ddq = (x[-2:] for x in random_states(arm, 2, seed=11))
    for label, blocks in candidates(derivation).items():
        for s in range(q.shape[0]):
            expected = reference.derivatives(q[s], dq[s], ddq[s], np.zeros(arm.dof))
            wanted = [*expected["tau_derivatives"], expected["g_derivative"]]
            got = evaluate(derivation, blocks, q[s], dq[s], ddq[s])
            for k, (mine, theirs) in enumerate(zip(got, wanted)):
                assert np.abs(mine - theirs).max() <= RTOL * np.abs(theirs).max(), (label, k)


def test_rotation_round_off_is_made_exact():
    """cos(π/2) of a URDF's rpy is written 0 (and 1 - 1e-17 as 1); other entries are kept."""
    turned = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(np.pi / 2), -1.0], [0.0, 1.0, 6e-17]])
    snapped = rotation_matrix(turned)
    assert [[float(x) for x in row] for row in snapped] == [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    assert snapped[1][1].is_zero
    kept = rotation_matrix([[0.6, -0.8, 0.0], [0.8, 0.6, 0.0], [0.0, 0.0, 1.0 - 10 * ROUND_OFF]])
    assert float(kept[0][0]) == 0.6 and float(kept[2][2]) == 1.0 - 10 * ROUND_OFF


@pytest.mark.parametrize("name", ["ur5", "panda", *ARMS])
def test_each_frames_own_tau_and_bias_match_rnea(name):
    """The recursion's τ = S · Fc (the bias of forward dynamics' derivatives at ddq = 0),
    in each frame, against Pinocchio's rnea, ≤ 1e-12 relative."""
    arm = ARMS[name]() if name in ARMS else arm_of(name)
    derivation = derive(arm.chain, "fast")
    reference = PinocchioReference(arm)
    q, dq, ddq = (x[-2:] for x in random_states(arm, 2, seed=12))
    for frame in FRAMES:
        tau = recursive_blocks(derivation, frame)[3]
        bias = substituted(derivation.program, tau, {a: 0 for a in derivation.ddq})
        namespace: dict = {}
        exec(python_source(derivation, {"k": list(tau) + list(bias)}), namespace)
        for s in range(q.shape[0]):
            values = namespace["k"](q[s][:, None], dq[s][:, None], ddq[s][:, None])
            got = np.array([float(np.asarray(v).ravel()[0]) for v in values])
            for mine, acceleration in ((got[:arm.dof], ddq[s]), (got[arm.dof:], 0 * ddq[s])):
                theirs = reference.tau(q[s], dq[s], acceleration)
                assert np.abs(mine - theirs).max() <= RTOL * np.abs(theirs).max(), frame
