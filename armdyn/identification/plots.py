"""PNG plots of an identification: measured against predicted torque, one panel per joint.

matplotlib is optional (``pip install matplotlib``, in ``armdyn[bench]``); without it
:func:`plot_torques` raises :class:`~armdyn.errors.MissingDependencyError`.
"""

from __future__ import annotations

import os
from pathlib import Path

from armdyn._optional import pyplot

__all__ = ["plot_torques"]



def plot_torques(result, folder: str | os.PathLike, name: str = "torques.png") -> Path:
    """Measured and predicted τ per joint over time, and their difference; held-out shaded.

    Each recording is drawn on its own (several recordings' times may overlap; lines never
    join one file to the next).

    Args:
        result: an :class:`~armdyn.identification.result.Identification`.
        folder: where the PNG goes (made if missing).
        name: the file's name.

    Returns:
        the PNG's path.

    Raises:
        MissingDependencyError: matplotlib is not installed.
    """
    plt = pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    pieces = [(recording.fit, recording.validation) for recording in result.recordings] or \
        [(result.fit, result.validation)]
    parts = [part for piece in pieces for part in piece if part is not None]
    held = [validation for _, validation in pieces if validation is not None]
    dof = len(result.joint_names)
    figure, axes = plt.subplots(dof, 2, figsize=(9, 1.2 * dof + 0.6), sharex=True,
                                squeeze=False, gridspec_kw={"width_ratios": (3, 2)})
    for j, joint in enumerate(result.joint_names):
        torque, residual = axes[j]
        for k, part in enumerate(parts):
            torque.plot(part.t, part.measured[:, j], color="0.45", lw=1.2,
                        label="measured" if k == 0 else None)
            torque.plot(part.t, part.predicted[:, j], color="tab:red", lw=0.9, ls="--",
                        label=f"predicted ({result.method})" if k == 0 else None)
            residual.plot(part.t, part.measured[:, j] - part.predicted[:, j], color="tab:red",
                          lw=0.7)
        for axis in (torque, residual):
            for k, part in enumerate(held):
                axis.axvspan(part.t[0], part.t[-1], color="tab:blue", alpha=0.08,
                             label="held out" if axis is torque and k == 0 else None)
            axis.tick_params(labelsize=7)
        torque.set_ylabel(joint, fontsize=8)
        label = "held-out RMS" if result.validation is not None else "RMS"
        residual.text(0.99, 0.95, f"{label} {(result.validation or result.fit).rms[j]:.3g}",
                      transform=residual.transAxes, ha="right", va="top", fontsize=7)
    axes[0, 0].legend(fontsize=7, loc="upper left", ncol=3)
    axes[0, 0].set_title("τ (N·m; N for a prismatic joint)", fontsize=8)
    axes[0, 1].set_title("measured − predicted", fontsize=8)
    for axis in axes[-1]:
        axis.set_xlabel("t [s]", fontsize=8)
    figure.suptitle(f"{Path(result.urdf).name}: measured vs predicted torque", fontsize=9)
    figure.tight_layout()
    path = folder / name
    figure.savefig(path, dpi=72)
    plt.close(figure)
    return path
