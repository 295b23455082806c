"""The two PNG figures of a benchmark document (matplotlib optional: ``armdyn[bench]``)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from armdyn._optional import pyplot
from armdyn.bench.targets import BATCH_TAU_RATIO
from armdyn.bench.workload import PINOCCHIO_FUNCTIONS, TIMED

PLOT_FILES = ("time_vs_joints.png", "batch_vs_N.png")
_COLOURS = dict(zip(TIMED, ("C0", "C1", "C2", "C3", "C4")))



def plot(document: dict, folder: str | os.PathLike) -> list[Path]:
    """Write ``time_vs_joints.png`` (from the scaling chains) and ``batch_vs_N.png``.

    Args:
        document: a benchmark document (:func:`armdyn.bench.benchmark_suite`); when it
            carries goals (``benchmarks/run.py``), the batched plot draws the τ goal.
        folder: where the files go (created if missing).

    Returns:
        The files written (a figure without data, e.g. no scaling chains, is left out).

    Raises:
        MissingDependencyError: matplotlib is not installed.
    """
    plt = pyplot()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    title = (f"{document['machine']['cpu']}, {document['machine']['cores']} cores; armdyn "
             f"{document['versions'].get('armdyn')} vs Pinocchio "
             f"{document['versions'].get('pinocchio')}")
    written = []
    if document.get("scaling"):
        written.append(_time_vs_joints(plt, document["scaling"], title, folder / PLOT_FILES[0]))
    if document.get("robots"):
        goal = BATCH_TAU_RATIO if document.get("targets") else None
        written.append(_batch_vs_n(plt, document["robots"], title, folder / PLOT_FILES[1], goal))
    return written


def _time_vs_joints(plt, scaling: list[dict], title: str, path: Path) -> Path:
    joints = [model["dof"] for model in scaling]
    figure, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    for axis, quantity in zip(axes.flat, TIMED):
        for library, style, key in (("armdyn", "-o", "armdyn"),
                                    ("Pinocchio", "--s", "pinocchio")):
            timings = [model["per_call"][quantity][key] for model in scaling]
            _errorbar(axis, joints, timings, style, f"{library} per call")
        _errorbar(axis, joints, [m["batched"][quantity][0]["armdyn"] for m in scaling], "-^",
                  f"armdyn batched, per state (N={scaling[0]['batched'][quantity][0]['N']})")
        _errorbar(axis, joints, [m["batched"][quantity][0]["pinocchio_loop"] for m in scaling],
                  "--v", "Pinocchio Python loop, per state")
        _style_joints_axis(axis, f"{quantity} vs pinocchio.{PINOCCHIO_FUNCTIONS[quantity]}",
                           "µs", joints)
    _build_times(axes.flat[5], scaling, joints)
    figure.suptitle(f"Time against number of joints (generated general chains)\n{title}",
                    fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def _build_times(axis, scaling: list[dict], joints: list[int]) -> None:
    builds = [model["build"] for model in scaling]
    axis.plot(joints, [b["derive_s"] for b in builds], "-o", label="armdyn derive")
    axis.plot(joints, [b["compile_s"] for b in builds], "-o", label="armdyn compile")
    axis.plot(joints, [b["total_s"] for b in builds], "-o",
              label="armdyn URDF → compiled (empty cache)")
    axis.plot(joints, [m["cached_load"]["total_s"] for m in scaling], "-o",
              label="armdyn cached load")
    axis.plot(joints, [m["pinocchio_model_s"] for m in scaling], "--s",
              label="Pinocchio model from URDF")
    _style_joints_axis(axis, "model build", "s", joints)


def _batch_vs_n(plt, robots: list[dict], title: str, path: Path, goal: float | None) -> Path:
    columns = min(len(robots), 2)
    rows = math.ceil(len(robots) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(7 * columns, 4.8 * rows), squeeze=False)
    for axis, robot in zip(axes.flat, robots):
        _batch_axis(axis, robot, goal)
    for axis in list(axes.flat)[len(robots):]:
        axis.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
    figure.suptitle(f"Batched time per state against N (solid: armdyn, one call on N states;"
                    f" dashed: Python loop over Pinocchio)\n{title}", fontsize=10)
    figure.tight_layout(rect=(0, 0.1, 1, 1))
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def _batch_axis(axis, robot: dict, goal: float | None) -> None:
    """One robot's batched times against N; with ``goal``, its line (goal × one rnea call)."""
    for quantity in TIMED:
        entries = robot["batched"][quantity]
        sizes = [entry["N"] for entry in entries]
        axis.plot(sizes, [e["armdyn"]["median_us"] for e in entries], "-o",
                  color=_COLOURS[quantity], label=f"armdyn {quantity}")
        axis.plot(sizes, [e["pinocchio_loop"]["median_us"] for e in entries], "--s",
                  color=_COLOURS[quantity], alpha=0.6,
                  label=f"Pinocchio loop {PINOCCHIO_FUNCTIONS[quantity]}")
    if goal is not None:
        rnea = robot["per_call"]["tau"]["pinocchio"]["median_us"]
        axis.axhline(goal * rnea, color=_COLOURS["tau"], linestyle=":",
                     label=f"target for tau: {goal:g} × rnea per call")
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel("N states")
    axis.set_ylabel("µs per state")
    axis.set_title(f"{robot['name']} ({robot['dof']} joints)")
    axis.grid(True, which="both", alpha=0.3)


def _style_joints_axis(axis, title: str, unit: str, joints) -> None:
    """Log scale against the number of joints, with grid and legend."""
    axis.set_title(title)
    axis.set_xlabel("joints")
    axis.set_ylabel(unit)
    axis.set_yscale("log")
    axis.set_xticks(joints)
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7)


def _errorbar(axis, x, timings, style, label):
    medians = np.array([t["median_us"] for t in timings])
    low = medians - np.array([t["p25_us"] for t in timings])
    high = np.array([t["p75_us"] for t in timings]) - medians
    axis.errorbar(x, medians, yerr=[low, high], fmt=style, capsize=2, label=label,
                  markersize=4)
