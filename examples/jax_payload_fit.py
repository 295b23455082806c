"""Fit the mass of the design arm's last link from torques, by gradients through τ with JAX.

Usage: python examples/jax_payload_fit.py [--mass KG] [--noise NM]

Torques "measured" on 200 states by armdyn's C model with the last link's mass set to
``--mass`` (plus Gaussian noise), then the parametric model's exported τ(q, dq, ddq, p)
(``dyn.to_jax()``, p = [link6.mass]) fitted to them: least squares by Newton steps, the gradient
and the curvature both from ``jax.grad``. τ is affine in a mass, so one step lands on the fit.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

import armdyn

URDF = Path(__file__).resolve().parents[1] / "urdf" / "design_arm.urdf"
PARAMETER = "link6.mass"


def fit(true_mass: float, noise: float, samples: int = 200, seed: int = 0):
    """(fitted mass, nominal mass, steps): the least-squares mass of simulated torques."""
    jax.config.update("jax_enable_x64", True)
    arm = armdyn.load_urdf(URDF)
    dyn = arm.dynamics(parameters=[PARAMETER])
    rng = np.random.default_rng(seed)
    lower = np.array([j.lower for j in arm.chain.joints])
    upper = np.array([j.upper for j in arm.chain.joints])
    q = rng.uniform(lower, upper, (samples, arm.dof))
    dq, ddq = rng.uniform(-2, 2, (2, samples, arm.dof))
    measured = dyn.tau(q, dq, ddq, dyn.values(**{PARAMETER: true_mass}))
    measured = measured + rng.normal(0, noise, measured.shape)
    tau = dyn.to_jax().tau

    def loss(mass):
        return jnp.mean((tau(q, dq, ddq, jnp.reshape(mass, (1,))) - measured) ** 2)

    gradient, curvature = jax.jit(jax.grad(loss)), jax.jit(jax.grad(jax.grad(loss)))
    mass = float(dyn.nominal[0])
    for step in range(1, 6):
        change = float(gradient(mass) / curvature(mass))
        mass -= change
        if abs(change) < 1e-12 * max(1.0, abs(mass)):
            break
    return mass, float(dyn.nominal[0]), step


def main(argv=None) -> int:
    """Fit, print, and exit 1 unless the fit is within 1 % of the mass simulated."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mass", type=float, default=0.6, help="simulated mass, kg")
    parser.add_argument("--noise", type=float, default=0.01, help="torque noise (std), N m")
    args = parser.parse_args(argv)
    mass, nominal, steps = fit(args.mass, args.noise)
    print(f"{PARAMETER}: URDF {nominal:g} kg, simulated {args.mass:g} kg, fitted {mass:.4f} kg "
          f"in {steps} Newton steps (noise {args.noise:g} N m)")
    return 0 if abs(mass - args.mass) <= 0.01 * abs(args.mass) else 1


if __name__ == "__main__":
    sys.exit(main())
