"""Performance goals checked against a benchmarked model (reported, never asserted)."""

from __future__ import annotations

import math

from armdyn.bench.timing import ratio

# Goals of issue #5 (reported against, never asserted).
TARGET_BATCH_TAU_RATIO = 0.1  # batched τ per state ≤ 0.1 × Pinocchio's per-call rnea
TARGET_SINGLE_CALL_RATIO = 1.0  # single-call τ, M, C no slower than Pinocchio's
TARGET_SINGLE_CALL_QUANTITIES = ("tau", "M", "C")
TARGET_BUILD_SMALL_S = 2.0  # URDF → compiled, empty cache: design arm and UR5
TARGET_BUILD_7DOF_S = 10.0  # ... any general 7-DoF arm (and, here, anything smaller)
TARGET_MEMORY_MB = 2048.0  # peak memory of derivation and compilation
TARGET_CACHED_LOAD_S = 0.5


def _target(goal, robot, measured, threshold, unit) -> dict:
    finite = math.isfinite(measured)
    return {"goal": goal, "robot": robot, "measured": measured, "threshold": threshold,
            "unit": unit, "ratio_to_target": measured / threshold if finite else math.inf,
            "met": bool(finite and measured <= threshold)}


def check_targets(model: dict) -> list[dict]:
    """The goals of issue #5 for one benchmarked model: met or missed, with the ratio."""
    name, out = model["name"], []
    rnea = model["per_call"]["tau"]["pinocchio"].median
    largest = model["batched"]["tau"][-1]
    out.append(_target(f"batched tau per state (N = {largest['N']}) <= "
                       f"{TARGET_BATCH_TAU_RATIO:g} x Pinocchio per-call rnea", name,
                       ratio(largest["armdyn"].median, rnea), TARGET_BATCH_TAU_RATIO,
                       "x rnea"))
    for quantity in TARGET_SINGLE_CALL_QUANTITIES:
        entry = model["per_call"][quantity]
        out.append(_target(f"single-call {quantity} <= Pinocchio {entry['pinocchio_function']}",
                           name, entry["ratio"], TARGET_SINGLE_CALL_RATIO, "x Pinocchio"))
    if model.get("build_target_s") is not None:
        out.append(_target(f"URDF -> compiled, empty cache <= {model['build_target_s']:g} s",
                           name, model["build"]["total_s"], model["build_target_s"], "s"))
    out.append(_target(f"peak memory of derivation + compilation < {TARGET_MEMORY_MB:g} MB",
                       name, model["build"]["memory"]["peak_bound_mb"], TARGET_MEMORY_MB, "MB"))
    out.append(_target(f"cached load <= {TARGET_CACHED_LOAD_S:g} s", name,
                       model["cached_load"]["total_s"], TARGET_CACHED_LOAD_S, "s"))
    return out
