"""The performance goals of armdyn's benchmarks, checked by ``benchmarks/run.py``.

Reported, never asserted, and not part of ``armdyn bench``'s output. Each goal is about
named models (the default set: ``design_arm``, ``ur5``, ``panda``, ``general_7dof``) and,
for batched figures, one N; a goal whose model or N a run did not measure is reported
as "not measured", never as missed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from armdyn.bench.suite import jsonable
from armdyn.bench.timing import ratio

DEFAULT_SET = ("design_arm", "ur5", "panda", "general_7dof")
SEVEN_DOF = ("panda", "general_7dof")
BATCH_TAU_RATIO = 0.1  # batched τ per state ≤ 0.1 × one Pinocchio rnea call from Python
# Derivatives: per call ≤ 0.5 × Pinocchio's analytical derivatives from Python, batched per
# state ≤ 0.05 × one such call; their build on first use for a 7-DoF arm ≤ 5 s.
DERIVATIVE_RATIO = 0.5
BATCH_DERIVATIVE_RATIO = 0.05
DERIVATIVE_BUILD_S = 5.0
# The single call from Python on UR5 and Panda: each quantity at most this fraction of its
# Pinocchio function's call from Python.
SPEED_SET = ("ur5", "panda")
SINGLE_CALL_RATIOS = (("tau", "rnea", 0.5), ("M", "crba", 0.5),
                      ("g", "computeGeneralizedGravity", 0.5),
                      ("C", "computeCoriolisMatrix", 0.4), ("ddq", "aba", 0.4))
# Batched τ and M per state at N = 10⁴ ≤ 0.05 × one Pinocchio call from Python.
BATCH_RATIO = 0.05
BATCH_SET = ("ur5", "panda", "general_7dof")
# Batches on the threads no slower per state than on one thread, quiet and under load.
THREADS_RATIO = 1.0
MET, MISSED, NOT_MEASURED = "met", "missed", "not measured"


@dataclass(frozen=True)
class Target:
    """One goal.

    Attributes:
        goal: what is compared with what, in words.
        robots: the model names it applies to.
        threshold: the largest value that meets it, in ``unit``.
        unit: of the measured value and the threshold.
        measure: the value from a model's entry of the benchmark document (None: the run
            did not measure it).
    """

    goal: str
    robots: tuple[str, ...]
    threshold: float
    unit: str
    measure: Callable[[dict], float | None]


def _batched_tau(size: int, quantity: str = "tau") -> Callable[[dict], float | None]:
    """Batched ``quantity`` per state at N = ``size`` over one per-call Pinocchio call.

    None: N or the quantity not run.
    """

    def measure(model: dict) -> float | None:
        for entry in model["batched"].get(quantity, ()):
            if entry["N"] == size:
                return ratio(entry["armdyn"]["median_us"],
                             model["per_call"][quantity]["pinocchio"]["median_us"])
        return None
    return measure


def _threads(load: str, quantity: str, size: int) -> Callable[[dict], float | None]:
    """Threads / one thread per state (``load``: "quiet" or "under_load"); None: not run."""

    def measure(model: dict) -> float | None:
        rows = model.get("threads_under_load", {}).get(load, {}).get(quantity, ())
        return next((row["ratio"] for row in rows if row["N"] == size), None)
    return measure


def _single_call(quantity: str) -> Callable[[dict], float | None]:
    return lambda model: model["per_call"].get(quantity, {}).get("ratio")


def _derivative_build(model: dict) -> float | None:
    return model.get("derivatives", {}).get("build_s")


TARGETS = (
    Target(f"batched tau per state, N = 100000, <= {BATCH_TAU_RATIO:g} x one Pinocchio rnea "
           "call", DEFAULT_SET, BATCH_TAU_RATIO, "x rnea", _batched_tau(100000)),
    Target(f"batched tau per state, N = 10000, <= {BATCH_TAU_RATIO:g} x one Pinocchio rnea "
           "call", ("ur5", "panda"), BATCH_TAU_RATIO, "x rnea", _batched_tau(10000)),
    Target("single-call tau <= Pinocchio rnea", DEFAULT_SET, 1.0, "x Pinocchio",
           _single_call("tau")),
    Target("single-call M <= Pinocchio crba", DEFAULT_SET, 1.0, "x Pinocchio",
           _single_call("M")),
    Target("single-call C <= Pinocchio computeCoriolisMatrix", DEFAULT_SET, 1.0, "x Pinocchio",
           _single_call("C")),
    *(Target(f"single-call {quantity} <= {limit:g} x Pinocchio {function}", SPEED_SET, limit,
             "x Pinocchio", _single_call(quantity))
      for quantity, function, limit in SINGLE_CALL_RATIOS),
    *(Target(f"batched {quantity} per state (N = 10000) <= {BATCH_RATIO:g} x one Pinocchio "
             f"{function} call", BATCH_SET, BATCH_RATIO, "x Pinocchio",
             _batched_tau(10000, quantity))
      for quantity, function in (("tau", "rnea"), ("M", "crba"))),
    *(Target(f"batched {quantity} on the threads <= {THREADS_RATIO:g} x one thread per "
             f"state, N = {size}, {words}", DEFAULT_SET, THREADS_RATIO, "x one thread",
             _threads(load, quantity, size))
      for load, words in (("quiet", "quiet machine"),
                          ("under_load", "a busy-loop process per core"))
      for quantity in ("tau", "M") for size in (1000, 10000)),
    Target(f"single-call tau_derivatives <= {DERIVATIVE_RATIO:g} x Pinocchio "
           "computeRNEADerivatives", DEFAULT_SET, DERIVATIVE_RATIO, "x Pinocchio",
           _single_call("tau_derivatives")),
    Target(f"single-call ddq_derivatives <= {DERIVATIVE_RATIO:g} x Pinocchio "
           "computeABADerivatives", DEFAULT_SET, DERIVATIVE_RATIO, "x Pinocchio",
           _single_call("ddq_derivatives")),
    Target(f"batched tau_derivatives per state, N = 10000, <= {BATCH_DERIVATIVE_RATIO:g} x one "
           "Pinocchio computeRNEADerivatives call", DEFAULT_SET, BATCH_DERIVATIVE_RATIO,
           "x Pinocchio", _batched_tau(10000, "tau_derivatives")),
    Target(f"batched ddq_derivatives per state, N = 10000, <= {BATCH_DERIVATIVE_RATIO:g} x one "
           "Pinocchio computeABADerivatives call", DEFAULT_SET, BATCH_DERIVATIVE_RATIO,
           "x Pinocchio", _batched_tau(10000, "ddq_derivatives")),
    Target(f"derivative kernels built on first use, empty cache <= {DERIVATIVE_BUILD_S:g} s",
           SEVEN_DOF, DERIVATIVE_BUILD_S, "s", _derivative_build),
    Target("URDF -> compiled, empty cache <= 2 s", ("design_arm", "ur5"), 2.0, "s",
           lambda model: model["build"]["total_s"]),
    Target("URDF -> compiled, empty cache <= 10 s", SEVEN_DOF, 10.0, "s",
           lambda model: model["build"]["total_s"]),
    Target("C compiler on the kernels <= 10 s", SEVEN_DOF, 10.0, "s",
           lambda model: model["build"].get("c_compiler_s")),
    Target("peak memory of derivation + compilation < 2048 MB", DEFAULT_SET, 2048.0, "MB",
           lambda model: model["build"]["memory"]["peak_bound_mb"]),
    Target("cached load (load_urdf + dynamics(), fresh process) <= 0.5 s", DEFAULT_SET, 0.5,
           "s", lambda model: model["cached_load"]["total_s"]),
)


def _row(target: Target, robot: str, measured: float | None) -> dict:
    """One goal on one model: met, missed or not measured, with measured / threshold."""
    row = {"goal": target.goal, "robot": robot, "threshold": target.threshold,
           "unit": target.unit, "measured": None, "ratio_to_target": None, "met": None,
           "status": NOT_MEASURED}
    if measured is None:
        return row
    measured = float(measured)  # the document writes a non-finite value as a string
    met = math.isfinite(measured) and measured <= target.threshold
    row.update(measured=measured, ratio_to_target=measured / target.threshold, met=met,
               status=MET if met else MISSED)
    return row


def check_targets(document: dict, targets: tuple[Target, ...] = TARGETS) -> list[dict]:
    """Every goal on every model it names, from a benchmark document (JSON form).

    Args:
        document: :func:`armdyn.bench.benchmark_suite`'s result.
        targets: the goals (default :data:`TARGETS`).

    Returns:
        One row per (goal, model): ``goal``, ``robot``, ``threshold``, ``unit``,
        ``measured`` and ``ratio_to_target`` (None when not measured), ``met`` (None when
        not measured) and ``status`` (``"met"``, ``"missed"`` or ``"not measured"``).
    """
    models = {model["name"]: model for model in document["robots"]}
    rows = []
    for target in targets:
        for robot in target.robots:
            model = models.get(robot)
            rows.append(_row(target, robot, None if model is None else target.measure(model)))
    return jsonable(rows)
