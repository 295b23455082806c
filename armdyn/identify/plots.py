"""PNG plots of an identification: measured against predicted torque, one panel per joint.

matplotlib is optional (``pip install matplotlib``, in ``armdyn[bench]``); without it
:func:`plot_torques` raises :class:`~armdyn.errors.MissingDependencyError`.
"""

from __future__ import annotations

import os
from pathlib import Path

from armdyn.errors import MissingDependencyError

__all__ = ["plot_torques"]


def _pyplot():
    try:  # deferred: matplotlib is optional and its import costs ~0.3 s
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # (optional, as above)
    except ImportError as exc:
        raise MissingDependencyError("plots need matplotlib: pip install matplotlib (or "
                                     "'armdyn[bench]')") from exc
    return plt


def plot_torques(result, folder: str | os.PathLike, name: str = "torques.png") -> Path:
    """Measured and predicted τ per joint over time; the held-out samples shaded.

    Args:
        result: an :class:`~armdyn.identify.result.Identification`.
        folder: where the PNG goes (made if missing).
        name: the file's name.

    Returns:
        the PNG's path.

    Raises:
        MissingDependencyError: matplotlib is not installed.
    """
    plt = _pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    parts = [part for part in (result.fit, result.validation) if part is not None]
    dof = len(result.joint_names)
    figure, axes = plt.subplots(dof, 1, figsize=(8, 1.6 * dof + 0.6), sharex=True,
                                squeeze=False)
    for j, (axis, joint) in enumerate(zip(axes[:, 0], result.joint_names)):
        for k, part in enumerate(parts):
            axis.plot(part.t, part.measured[:, j], color="0.45", lw=1.2,
                      label="measured" if k == 0 else None)
            axis.plot(part.t, part.predicted[:, j], color="tab:red", lw=0.9, ls="--",
                      label=f"predicted ({result.method})" if k == 0 else None)
        if result.validation is not None:
            axis.axvspan(result.validation.t[0], result.validation.t[-1], color="tab:blue",
                         alpha=0.08, label="held out" if j == 0 else None)
        rms = (result.validation or result.fit).rms[j]
        axis.set_ylabel(joint, fontsize=8)
        axis.text(0.995, 0.95, f"RMS {rms:.3g}", transform=axis.transAxes, ha="right",
                  va="top", fontsize=7)
        axis.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=7, loc="upper left", ncol=3)
    axes[-1, 0].set_xlabel("t [s]", fontsize=8)
    figure.suptitle(f"{Path(result.urdf).name}: measured vs predicted τ (N·m; N for a "
                    "prismatic joint)", fontsize=9)
    figure.tight_layout()
    path = folder / name
    figure.savefig(path, dpi=90)
    plt.close(figure)
    return path
