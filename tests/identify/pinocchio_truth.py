"""A "true" arm that differs from its URDF, and its torques computed by Pinocchio.

The truth: every body's mass scaled by a factor in [0.8, 1.2], its centre of mass moved by up to
2 cm per axis, its inertia about the centre of mass scaled by [0.8, 1.2] and turned by up to
0.2 rad (so it stays physical); armature, viscous and Coulomb friction added. The torques are
Pinocchio's ``rnea`` on the model with those inertias and ``model.armature``, plus
fv dq + fc sign(dq): an oracle independent of armdyn's regressor.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from armdyn.chain import Inertia
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.symbolic.regressor import body_parameters

TERMS = "armature,viscous,coulomb"


def _rotation(rng, angle: float) -> np.ndarray:
    return pin.exp3(rng.uniform(-angle, angle, 3))


def true_parameters(arm, rng) -> np.ndarray:
    """π of a perturbed arm: 10 per body, then armature, viscous, Coulomb per joint."""
    values = []
    for body in arm.chain.bodies:
        inertia = body.inertia
        turn = _rotation(rng, 0.2)
        moved = Inertia(inertia.mass * rng.uniform(0.8, 1.2),
                        inertia.com + rng.uniform(-0.02, 0.02, 3),
                        turn @ inertia.inertia @ turn.T * rng.uniform(0.8, 1.2))
        values.append(body_parameters(moved))
    n = arm.dof
    values += [rng.uniform(0.01, 0.1, n), rng.uniform(0.1, 0.5, n), rng.uniform(0.2, 1.0, n)]
    return np.concatenate(values)


def pinocchio_torques(arm, parameters, q, dq, ddq) -> np.ndarray:
    """τ of the arm with ``parameters`` (as :func:`true_parameters`), shape (N, n), by Pinocchio.

    Bodies from ``pin.Inertia.FromDynamicParameters``, armature through ``model.armature``
    (``rnea`` adds Ia ddq), friction added as fv dq + fc sign(dq).
    """
    reference = PinocchioReference(arm)
    model, n = reference.model, arm.dof
    for i, name in enumerate(arm.joint_names):
        index = joint_id(model, name, arm.source)
        model.inertias[index] = pin.Inertia.FromDynamicParameters(parameters[10 * i:10 * i + 10])
        model.armature[model.joints[index].idx_v] = parameters[10 * n + i]
    viscous, coulomb = parameters[11 * n:12 * n], parameters[12 * n:13 * n]
    rigid = np.array([reference.tau(*state) for state in zip(q, dq, ddq)])
    return rigid + viscous * dq + coulomb * np.sign(dq)


def recorder(arm, seed: int = 5, truth_seed: int = 11):
    """``record(t)``: Measurements of t, q and τ of a true arm at the times t, exactly.

    q from the Fourier series of an excitation (``armdyn.excite``, its random start), so that
    any time stamps, jittered or gapped, have their exact states; τ by
    :func:`pinocchio_torques` of :func:`true_parameters`. Also returns the truth.
    """
    from armdyn.identification import excite, measurements
    from armdyn.identification.excitation import fourier

    trajectory = excite(arm, iterations=0, seed=seed)
    truth = true_parameters(arm, np.random.default_rng(truth_seed))
    omega = 2 * np.pi * trajectory.base_frequency

    def states(t):
        return fourier(trajectory.a, trajectory.b, trajectory.q0, omega, t)

    def record(t, current_gains=None):
        q, dq, ddq = states(t)
        tau = pinocchio_torques(arm, truth, q, dq, ddq)
        if current_gains is not None:
            return measurements(t, q, None, joint_names=arm.joint_names, source="<recorded>",
                                current=tau / current_gains)
        return measurements(t, q, tau, joint_names=arm.joint_names, source="<recorded>")

    record.states = states
    record.truth = truth
    return record
