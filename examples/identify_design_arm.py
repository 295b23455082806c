"""Simulated measurements for identification: a "true" arm that differs from its URDF, in Pinocchio.

The URDF of an arm carries CAD estimates; the real arm differs. This script makes such a real
arm from the URDF in Pinocchio (every body's mass ±20 %, centre of mass moved by up to 2 cm,
inertia about the centre of mass stretched and turned a little, always physically valid;
armature, viscous and Coulomb friction added), moves it along a trajectory (``armdyn excite``'s
CSV) and writes what sensors would measure: t, q and τ with noise, no dq or ddq::

    τ = rnea(q, dq, ddq) with model.armature  +  fv dq  +  fc sign(dq)

Usage (the README's "Identify your arm")::

    armdyn excite urdf/design_arm.urdf -o trajectory.csv
    python examples/identify_design_arm.py trajectory.csv -o measured.csv
    armdyn identify urdf/design_arm.urdf --data measured.csv --method consistent ...

Another arm: ``--urdf FILE`` with the chain options of the ``armdyn`` commands, ``--base``,
``--tip`` (an arm with a gripper: Panda's ``--tip panda_hand``, fingers locked) and
``--xacro-arg NAME:=VALUE`` for a ``.xacro`` file; give ``armdyn excite`` the same.

The tests of armdyn's identification import :class:`Truth` from here as their oracle.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import armdyn
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.cli import exit_code
from armdyn.errors import ArmdynError
from armdyn.identification import measurements, read_csv

REPO = Path(__file__).resolve().parents[1]
DESIGN_ARM = REPO / "urdf" / "design_arm.urdf"
Q_NOISE = 1e-4  # rad: encoder noise
TAU_NOISE = 0.01  # of each joint's torque RMS


class Truth:
    """The "true" arm: the URDF's Pinocchio model with every body and joint changed (seeded).

    Attributes:
        reference: the :class:`~armdyn.checks.reference.PinocchioReference` whose model holds
            the true inertias and ``model.armature``.
        armature, viscous, coulomb: the true joint terms, shape (n,) each.
    """

    def __init__(self, arm, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.arm = arm
        self.reference = PinocchioReference(arm)
        model, pin = self.reference.model, self.reference.pin
        for name in arm.joint_names:
            index = joint_id(model, name, arm.source)
            model.inertias[index] = _changed(model.inertias[index], rng, pin)
        n = arm.dof
        self.armature = rng.uniform(0.01, 0.1, n)
        self.viscous = rng.uniform(0.1, 1.0, n)
        self.coulomb = rng.uniform(0.2, 1.5, n)
        model.armature[self.reference.v_index] = self.armature

    def parameters(self, columns=("armature", "viscous", "coulomb")) -> np.ndarray:
        """π of the regressor with these joint columns: 10 per body, then the joint terms."""
        model = self.reference.model
        bodies = [model.inertias[joint_id(model, name, self.arm.source)].toDynamicParameters()
                  for name in self.arm.joint_names]
        joints = {"armature": self.armature, "viscous": self.viscous, "coulomb": self.coulomb,
                  "offset": np.zeros(self.arm.dof)}
        return np.concatenate(bodies + [joints[kind] for kind in columns])

    def tau(self, q, dq, ddq) -> np.ndarray:
        """The true torques, shape (N, n), of states of shape (N, n)."""
        rigid = np.array([self.reference.tau(*state) for state in zip(q, dq, ddq)])
        return rigid + self.viscous * dq + self.coulomb * np.sign(dq)


def _changed(inertia, rng, pin):
    """A rigid body near ``inertia``: mass ±20 %, CoM moved, Σ_c = A Σ_c Aᵀ (so always valid)."""
    mass = inertia.mass * rng.uniform(0.8, 1.2)
    lever = inertia.lever + rng.uniform(-0.02, 0.02, 3)
    about_com = inertia.inertia
    second = 0.5 * np.trace(about_com) * np.eye(3) - about_com  # ∫ x xᵀ dm about the CoM
    angle = rng.uniform(-0.2, 0.2, 3)
    turn = pin.exp3(angle)
    stretch = np.diag(rng.uniform(0.85, 1.15, 3)) @ turn
    second = stretch @ second @ stretch.T * (mass / max(inertia.mass, 1e-300))
    return pin.Inertia(mass, lever, np.trace(second) * np.eye(3) - second)


def simulate(truth: Truth, trajectory, seed: int = 0, q_noise: float = Q_NOISE,
             tau_noise: float = TAU_NOISE, keep_derivatives: bool = False):
    """Measurements of the true arm along a trajectory (with dq, ddq): noisy q and τ.

    Args:
        truth: the true arm; trajectory: Measurements with q, dq and ddq.
        seed: of the noise; q_noise: its standard deviation on q (rad or m); tau_noise: on τ,
            as a fraction of each joint's torque RMS.
        keep_derivatives: also give dq and ddq (noise-free).
    """
    rng = np.random.default_rng(seed + 1000)
    tau = truth.tau(trajectory.q, trajectory.dq, trajectory.ddq)
    scale = tau_noise * np.sqrt(np.mean(tau ** 2, axis=0))
    q = trajectory.q + q_noise * rng.standard_normal(trajectory.q.shape)
    tau = tau + scale * rng.standard_normal(tau.shape)
    extra = (trajectory.dq, trajectory.ddq) if keep_derivatives else (None, None)
    return measurements(trajectory.t, q, tau, *extra, truth.arm.joint_names, "<simulated>")


def main(argv=None) -> int:
    """``python examples/identify_design_arm.py TRAJECTORY.csv -o MEASURED.csv``."""
    parser = argparse.ArgumentParser(prog=Path(__file__).name,
                                     description=__doc__.splitlines()[0])
    parser.add_argument("trajectory", help="CSV of armdyn excite (t, q, dq, ddq)")
    parser.add_argument("-o", "--output", required=True, help="CSV to write (t, q, tau)")
    parser.add_argument("--urdf", default=str(DESIGN_ARM), help="the arm's URDF or .xacro")
    parser.add_argument("--base", metavar="LINK", help="base link (default: the URDF's root)")
    parser.add_argument("--tip", metavar="LINK",
                        help="tip link (default: every actuated joint, the whole tree)")
    parser.add_argument("--xacro-arg", metavar="NAME:=VALUE", action="append", default=[],
                        help="argument of a .xacro input (repeatable)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the true arm and noise")
    parser.add_argument("--q-noise", type=float, default=Q_NOISE, help="rad")
    parser.add_argument("--tau-noise", type=float, default=TAU_NOISE,
                        help="fraction of each joint's torque RMS")
    args = parser.parse_args(argv)
    xacro_args = {}
    for item in args.xacro_arg:
        name, sep, value = item.partition(":=")
        if not sep or not name:
            parser.error(f"--xacro-arg {item!r}: write NAME:=VALUE")
        xacro_args[name] = value
    try:
        arm = armdyn.load_urdf(args.urdf, base=args.base, tip=args.tip, xacro_args=xacro_args)
        truth = Truth(arm, args.seed)
        measured = simulate(truth, read_csv(args.trajectory, arm.joint_names), args.seed,
                            args.q_noise, args.tau_noise)
        measured.to_csv(args.output)
    except ArmdynError as exc:  # one line and the exit code, as the armdyn commands do
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return int(exit_code(exc))
    print(f"{args.output}: {measured.samples} samples of t, q, tau from the true arm "
          f"(seed {args.seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
