"""A frame's classical acceleration in world axes by recursion over the joints, O(n).

The task-space drift (J̇ dq, with J ddq when ddq ≠ 0) as :mod:`armdyn.symbolic.frames` has it
from forward-mode J̇ costs O(n²) and most of a frame's derivation; the recursion of the
velocities and accelerations of the joints' origins gives the same six numbers in a few
cross products per joint. In world axes, positions from o_0, for the joints j from the base
to the frame's body b (a tree: its branch; j + 1 below is the next joint on it): ω_j, α_j
the angular velocity and acceleration of body j (ω_{-1} = α_{-1} = 0),
U_j, A_j the velocity and acceleration of body j − 1's point at joint j's origin o_j
(U_0 = A_0 = 0), z_j the axis, π_j = z_j dq_j for a prismatic joint (else 0):

* revolute: ω_j = ω_{j-1} + z_j dq_j, α_j = α_{j-1} + (ω_{j-1} × z_j) dq_j + z_j ddq_j;
  prismatic: ω_j = ω_{j-1}, α_j = α_{j-1}, π̇_j = (ω_{j-1} × z_j) dq_j + z_j ddq_j;
* U_{j+1} = U_j + ω_j × (o_{j+1} − o_j) + π_j,
  A_{j+1} = A_j + α_j × (o_{j+1} − o_j) + ω_j × (U_{j+1} − U_j) + π̇_j;

and the frame's origin P (fixed to body b) moves with v = U_b + ω_b × (P − o_b) + π_b and
a = A_b + α_b × (P − o_b) + ω_b × (v − U_b) + π̇_b: the classical acceleration [a; α_b] of
Pinocchio's ``getFrameClassicalAcceleration(..., LOCAL_WORLD_ALIGNED)``.
"""

from __future__ import annotations

from dataclasses import dataclass

from armdyn.chain import Chain, Frame
from armdyn.symbolic.frames import _bodies
from armdyn.symbolic.kinematics import _inputs
from armdyn.symbolic.program import Program
from armdyn.symbolic.vectors import ZERO, add, cross, matvec, scale, sub, vector


@dataclass
class FrameDrift:
    """A frame's classical acceleration in world axes as symbols of :attr:`program`.

    Attributes:
        program: the straight-line program; q, dq, ddq: its input symbols.
        classical: 6 expressions, [linear (m/s²); angular (rad/s²)].
    """

    program: Program
    q: list
    dq: list
    ddq: list
    classical: list


def frame_drift(chain: Chain, frame: Frame) -> FrameDrift:
    """The classical acceleration of a frame fixed to a moving body, by the recursion above."""
    program = Program()
    q, dq, ddq, cos_sin = _inputs(chain, program)
    b = frame.body
    rotations, positions, axes, origins = _bodies(chain, program, cos_sin, q, b)

    def let(values):
        return [program.let(v, track=False) for v in values]

    zero = [ZERO] * 3
    omega, alpha, U, A = zero, zero, zero, zero
    path = chain.supports(b)  # the joints from the base to body b (a tree: one branch)
    for step, j in enumerate(path):
        z = axes[j]
        turning = let(scale(dq[j], cross(omega, z)))  # ż_j dq_j
        rate = let(add(turning, scale(ddq[j], z)))
        if chain.joints[j].is_revolute:
            omega = let(add(omega, scale(dq[j], z)))
            alpha = let(add(alpha, rate))
            pi, pi_rate = zero, zero
        else:
            pi, pi_rate = let(scale(dq[j], z)), rate
        if j == b:
            break
        lever = let(sub(origins[path[step + 1]], origins[j]))
        U_next = let(add(add(U, cross(omega, lever)), pi))
        A = let(add(add(add(A, cross(alpha, lever)), cross(omega, sub(U_next, U))), pi_rate))
        U = U_next
    point = let(add(positions[b], matvec(rotations[b], vector(frame.translation))))
    r = let(sub(point, origins[b]))
    v = let(add(add(U, cross(omega, r)), pi))
    a = let(add(add(add(A, cross(alpha, r)), cross(omega, sub(v, U))), pi_rate))
    return FrameDrift(program, q, dq, ddq, a + alpha)


__all__ = ["FrameDrift", "frame_drift"]
