"""Timing of armdyn against Pinocchio (reported, never asserted).

``timing`` (timers), ``workload`` (the same states and calls for both libraries),
``builds`` (build and cached-load figures from fresh processes, which run ``_child``),
``generated`` (random general arms), ``operations`` (operation counts, arithmetic peak),
``under_load`` (threads against one thread under load), ``suite`` (a whole run as one JSON
document), ``targets`` (goals checked by ``benchmarks/run.py``), ``long_chains`` (its 12-, 20-
and 30-joint section), ``markdown`` and ``plots``.
"""

from armdyn.bench.generated import general_arm, general_chain, general_urdf
from armdyn.bench.long_chains import (
    LONG_CHAIN_JOINTS,
    long_chain_figures,
    long_chain_markdown,
    long_chain_targets,
)
from armdyn.bench.markdown import markdown
from armdyn.bench.plots import PLOT_FILES, plot
from armdyn.bench.suite import (
                                JSON_SCHEMA,
                                Config,
                                ModelSpec,
                                benchmark_model,
                                benchmark_suite,
                                default_models,
                                generated_model,
)
from armdyn.bench.targets import check_targets
from armdyn.bench.timing import MIN_SAMPLES, Timing, compare_batched, compare_per_call, ratio
from armdyn.bench.workload import PINOCCHIO_FUNCTIONS, TIMED, Workload

__all__ = [
    "Config",
    "JSON_SCHEMA",
    "LONG_CHAIN_JOINTS",
    "MIN_SAMPLES",
    "ModelSpec",
    "PINOCCHIO_FUNCTIONS",
    "PLOT_FILES",
    "TIMED",
    "Timing",
    "Workload",
    "benchmark_model",
    "benchmark_suite",
    "check_targets",
    "compare_batched",
    "compare_per_call",
    "default_models",
    "general_arm",
    "general_chain",
    "general_urdf",
    "generated_model",
    "long_chain_figures",
    "long_chain_markdown",
    "long_chain_targets",
    "markdown",
    "plot",
    "ratio",
]
