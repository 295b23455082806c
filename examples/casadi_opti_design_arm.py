"""A torque-optimal point-to-point motion of the design arm with CasADi Opti and IPOPT.

Usage: python examples/casadi_opti_design_arm.py [--plot FILE.png] [--knots N]

The exported τ (``dyn.to_casadi()``, a casadi.Function of SX) inside an optimisation: knots
k = 0..N over T = 1.5 s, the accelerations piecewise constant (q and dq integrated exactly for
that), rest at both ends, the joints within their URDF position and effort limits; minimise
Σ |τ_k|² h (plus a small weight on the accelerations). The solution's torques are then checked
against armdyn's own ``dyn.tau`` on the same states, and plotted when asked.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

import armdyn

URDF = Path(__file__).resolve().parents[1] / "urdf" / "design_arm.urdf"
DURATION = 1.5  # s
START = np.array([0.0, -0.5, 1.0, 0.0, 0.5, 0.0])
GOAL = np.array([1.2, 0.4, -0.6, 1.0, -0.4, 1.5])
SMOOTHING = 1e-3  # (N m)² per (rad/s²)²


def solve(knots: int = 30):
    """(times, q, dq, ddq, tau, seconds): the optimal motion, the states at the knots."""
    arm = armdyn.load_urdf(URDF)
    dyn = arm.dynamics()
    tau_of = dyn.to_casadi().tau.map(knots)  # N states per call, one per column
    n, h = arm.dof, DURATION / knots
    opti = ca.Opti()
    q, dq = opti.variable(n, knots + 1), opti.variable(n, knots + 1)
    ddq = opti.variable(n, knots)
    opti.subject_to(q[:, 1:] == q[:, :-1] + h * dq[:, :-1] + h * h / 2 * ddq)
    opti.subject_to(dq[:, 1:] == dq[:, :-1] + h * ddq)
    opti.subject_to(q[:, 0] == START)
    opti.subject_to(q[:, -1] == GOAL)
    opti.subject_to(dq[:, 0] == 0)
    opti.subject_to(dq[:, -1] == 0)
    tau = tau_of(q[:, :-1], dq[:, :-1], ddq)
    for i, joint in enumerate(arm.chain.joints):
        if joint.lower is not None and joint.upper is not None:
            opti.subject_to(opti.bounded(joint.lower, q[i, :], joint.upper))
        if joint.effort is not None:
            opti.subject_to(opti.bounded(-joint.effort, tau[i, :], joint.effort))
    # A small weight on the accelerations: without it the light wrist joints chatter between
    # knots (τ² alone barely sees their tiny inertia).
    opti.minimize(h * ca.sumsqr(tau) + SMOOTHING * h * ca.sumsqr(ddq))
    for k in range(knots + 1):  # a straight line as the first guess
        opti.set_initial(q[:, k], START + (GOAL - START) * k / knots)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes"})
    start = time.perf_counter()
    solution = opti.solve()
    seconds = time.perf_counter() - start
    values = [np.array(solution.value(x)).T for x in (q, dq, ddq, tau)]
    return np.arange(knots) * h, *values, seconds, dyn


def main(argv=None) -> int:
    """Solve, check against dyn.tau, print, and plot when asked."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plot", type=Path, help="PNG of the torques (needs matplotlib)")
    parser.add_argument("--knots", type=int, default=30)
    args = parser.parse_args(argv)
    times, q, dq, ddq, tau, seconds, dyn = solve(args.knots)
    armdyn_tau = dyn.tau(q[:-1], dq[:-1], ddq)
    error = np.abs(tau - armdyn_tau).max() / np.abs(armdyn_tau).max()
    cost = DURATION / args.knots * (tau ** 2).sum()
    print(f"solved in {seconds:.2f} s: sum |tau|^2 h = {cost:.3f} N^2 m^2 s; largest |tau| "
          f"{np.abs(tau).max():.2f} N m; the exported tau against "
          f"dyn.tau: {error:.1e} relative")
    if error > 1e-10:
        print("the exported tau differs from dyn.tau", file=sys.stderr)
        return 1
    if args.plot:
        from armdyn._optional import pyplot

        plt = pyplot()
        figure, axes = plt.subplots(figsize=(7, 4))
        for i, name in enumerate(dyn.joint_names):
            axes.step(times, tau[:, i], where="post", label=name)
        axes.set_xlabel("t (s)")
        axes.set_ylabel("τ (N m)")
        axes.legend(ncol=3, fontsize="small")
        figure.tight_layout()
        figure.savefig(args.plot, dpi=100)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
