"""Task-space PD control with gravity compensation: the design arm holding a 2 kg payload.

The tool (``link6``'s origin) follows a circle of 10 cm radius. The controller is

    τ = g(q) + Jᵀ (Kp (x_d − x) + Kd (ẋ_d − J dq)) − D dq

with J the linear rows of the tool's Jacobian in world axes (``dyn.jacobian``), x the tool's
position (``dyn.placement``) and a joint damping D for the motions the 3-D task leaves free.
The arm is simulated with ``dyn.ddq`` of the arm holding the payload
(``arm.with_payload``), semi-implicit Euler at 1 kHz, twice: with the payload in the gravity
compensation, and without (the controller's model the bare arm), whose tool sags. The
tracking errors are printed, and plotted with ``--plot FILE``.

Usage::

    python examples/task_space_pd.py --plot tracking.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import armdyn

REPO = Path(__file__).resolve().parents[1]
DESIGN_ARM = REPO / "urdf" / "design_arm.urdf"
TOOL = "link6"
PAYLOAD = {"mass": 2.0, "com": (0.0, 0.0, 0.05), "inertia": (0.004, 0.004, 0.002)}
Q0 = np.array([0.0, 0.5, 1.0, 0.0, 0.6, 0.0])  # rad: elbow bent, away from singularities
KP, KD, DAMPING = 600.0, 60.0, 1.0  # N/m, N·s/m, N·m·s/rad
RADIUS, PERIOD = 0.10, 4.0  # m, s
DT = 1e-3  # s


def simulate(truth, model, duration: float) -> dict:
    """The closed loop: ``truth`` moves (its ddq), ``model`` gives the gravity compensation.

    Returns:
        ``{"t", "x", "x_d", "error"}``: times (s), tool and desired positions (m, (N, 3)),
        and the tracking error's norm (m).
    """
    steps = int(round(duration / DT))
    q, dq = Q0.copy(), np.zeros(6)
    centre = truth.placement(q, TOOL)[:3, 3] - np.array([RADIUS, 0.0, 0.0])
    omega = 2 * np.pi / PERIOD
    t = np.arange(steps) * DT
    x_log, desired_log = np.empty((steps, 3)), np.empty((steps, 3))
    for k in range(steps):
        phase = omega * t[k]
        x_d = centre + RADIUS * np.array([np.cos(phase), np.sin(phase), 0.0])
        v_d = RADIUS * omega * np.array([-np.sin(phase), np.cos(phase), 0.0])
        x = model.placement(q, TOOL)[:3, 3]
        J = model.jacobian(q, TOOL)[:3]  # linear rows, world axes
        force = KP * (x_d - x) + KD * (v_d - J @ dq)
        tau = model.g(q) + J.T @ force - DAMPING * dq
        dq = dq + DT * truth.ddq(q, dq, tau)
        q = q + DT * dq
        x_log[k], desired_log[k] = x, x_d
    return {"t": t, "x": x_log, "x_d": desired_log,
            "error": np.linalg.norm(x_log - desired_log, axis=1)}


def plot(runs: dict, path: str) -> None:
    """The tracking error of each run over time, and the paths seen from above."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for label, run in runs.items():
        left.plot(run["t"], 1000 * run["error"], label=label)
        right.plot(run["x"][:, 0], run["x"][:, 1], label=label)
    first = next(iter(runs.values()))
    right.plot(first["x_d"][:, 0], first["x_d"][:, 1], "k--", label="desired")
    left.set(xlabel="t (s)", ylabel="|x_d − x| (mm)", title="tracking error")
    right.set(xlabel="x (m)", ylabel="y (m)", title="tool path, from above", aspect="equal")
    left.legend()
    right.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    """Simulate both controllers, print their errors, plot them when asked."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="seconds (default 8)")
    parser.add_argument("--plot", metavar="FILE", help="write the tracking error plot (PNG)")
    args = parser.parse_args(argv)
    arm = armdyn.load_urdf(DESIGN_ARM)
    held = arm.with_payload(TOOL, **PAYLOAD)
    truth = held.dynamics()
    runs = {"payload compensated": simulate(truth, truth, args.duration),
            "payload not compensated": simulate(truth, arm.dynamics(), args.duration)}
    for label, run in runs.items():
        settled = run["error"][run["t"] >= min(1.0, args.duration / 2)]
        print(f"{label}: tracking error after 1 s: RMS {1000 * np.sqrt(np.mean(settled ** 2)):.2f}"
              f" mm, max {1000 * settled.max():.2f} mm")
    if args.plot:
        plot(runs, args.plot)
        print(f"plot: {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
