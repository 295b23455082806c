"""Timing of armdyn against Pinocchio, shared by ``armdyn bench`` and ``benchmarks/run.py``.

Everything is measured in one process (builds and cached loads in fresh child
processes, which that process starts and waits for), so that ratios between armdyn
and Pinocchio hold on a noisy machine:

* **Build** and **cached load**: see :mod:`armdyn.bench.builds`.
* **Per call**: M, C, g, τ and forward dynamics against Pinocchio's ``crba``,
  ``computeCoriolisMatrix``, ``computeGeneralizedGravity``, ``rnea`` and ``aba``,
  both called from Python on the same states. After a warm-up, samples of the two
  libraries alternate (so drift of the machine hits both); a sample times a loop
  of calls cycling through the states. Figures are the median per-call time over
  samples, with quartiles, minimum and maximum, in µs.
* **Batched**: armdyn called once on arrays of N states against a Python loop
  calling Pinocchio on each state, in µs per state (median of a few repeats,
  alternating the two).
* **Operations** of every function and the measured arithmetic peak: see
  :mod:`armdyn.bench.operations`.
* **Threads under load**: batches on the threads against one thread, quiet and with a
  busy-loop process per core: see :mod:`armdyn.bench.under_load`.

Ratios are ``armdyn / Pinocchio`` times: below 1, armdyn is faster. Nothing here
prints; the ``armdyn bench`` command does.
"""

from __future__ import annotations

import datetime
import math
import os
import platform
import shutil
import subprocess
import tempfile
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from armdyn._provenance import cpu_model, git_revision, source_fingerprint, versions
from armdyn.bench.builds import (
    cache_at,
    measure_build,
    measure_cached_load,
    measure_derivative_build,
    pinocchio_model_seconds,
)
from armdyn.bench.generated import general_urdf
from armdyn.bench.operations import peak_operations_per_ns, quantity_operations
from armdyn.bench.parametric import (
    build_joint_terms,
    build_parametric,
    joint_terms_figures,
    parametric_figures,
)
from armdyn.bench.timing import SAMPLE_SECONDS, Timing
from armdyn.bench.under_load import threads_under_load
from armdyn.bench.workload import PER_CALL_STATES, STATE_SEED, Workload
from armdyn.compiled.build import compile_dynamics
from armdyn.compiled.c_extension import (
    LARGE_UNIT_FLAGS,
    LARGE_UNIT_LINES,
    batch_threads,
    c_flags,
    find_c_compiler,
)
from armdyn.errors import ArmdynError, ArmdynWarning
from armdyn.loading import load_urdf
from armdyn.urdf.example_robots import robot_urdf

# /2: goals ("targets", a model's "build_target_s") left the document; benchmarks/run.py
# adds its own "targets" list (armdyn.bench.targets).
JSON_SCHEMA = "armdyn.bench/2"
DESIGN_ARM_URDF = Path(__file__).resolve().parents[2] / "urdf" / "design_arm.urdf"


@dataclass(frozen=True)
class Config:
    """What to measure and how much.

    Attributes:
        calls: timed calls per quantity and library for the per-call figures.
        warmup: untimed calls before them.
        batch_sizes: numbers of states N of the batched figures.
        batch_repeats: timed repeats of each batched call at N = 10⁵ (the median is
            reported); smaller N get more, up to five times as many.
        scaling_joints: joint counts of the generated chains of the scaling figures.
        scaling_batch: N of the batched figure of the scaling chains.
        load_sizes: N of the threads-against-one-thread figures, quiet and under load
            (:mod:`armdyn.bench.under_load`).
        load_repeats: timed repeats of each of them.
        quick: the smoke-test configuration (a few seconds; figures are rough).
    """

    calls: int = 20000
    warmup: int = 500
    batch_sizes: tuple = (1000, 10000, 100000)
    batch_repeats: int = 3
    scaling_joints: tuple = tuple(range(1, 11))
    scaling_batch: int = 10000
    load_sizes: tuple = (1000, 10000)
    load_repeats: int = 31
    quick: bool = False

    @staticmethod
    def quick_mode(calls: int | None = None) -> Config:
        """The smoke-test configuration (``calls`` per-call calls, default 200)."""
        return Config(calls=calls or 200, warmup=20, batch_sizes=(10, 100), batch_repeats=1,
                      scaling_joints=(2,), scaling_batch=100, load_sizes=(1000,),
                      load_repeats=3, quick=True)


@dataclass
class ModelSpec:
    """One arm to benchmark.

    Attributes:
        name: label in tables and plots.
        path: its URDF file.
        base, tip: chain ends (None: the defaults).
        parameters: names, globs or a parameter file (``--parameters``): its parametric model
            is timed beside the plain one too (:mod:`armdyn.bench.parametric`); None: not.
        joint_terms: kinds (``--joint-terms``): the model with them is timed beside the plain
            one too; joint_terms_file: the armature file it takes armature from.
        allow_nonphysical: load it with non-physical inertias as given
            (:func:`armdyn.load_urdf`).
    """

    name: str
    path: Path
    base: str | None = None
    tip: str | None = None
    parameters: str | None = None
    joint_terms: str | None = None
    joint_terms_file: str | None = None
    allow_nonphysical: bool = False


def benchmark_model(spec: ModelSpec, config: Config, batch_sizes=None, progress=None,
                    derivatives: bool = True, under_load: bool = True) -> dict:
    """Every figure for one arm (see the module docstring); JSON-ready except Timings.

    With ``derivatives``, also the derivative functions: their build on first use (empty
    cache), their operation counts and their per-call and batched timings, and
    ``"operations"``: every quantity's (:func:`armdyn.bench.operations.quantity_operations`).
    With ``under_load`` (C backend), ``"threads_under_load"``: batches on the threads against
    one thread, quiet and with a competing process per core. With ``spec.parameters``,
    ``"parametric"``: its build and τ, M against the plain model's; with
    ``spec.joint_terms``, ``"joint_terms"``: the same for the model with them.
    """
    say = progress or (lambda message: None)
    sizes = tuple(batch_sizes if batch_sizes is not None else config.batch_sizes)
    scratch = Path(tempfile.mkdtemp(prefix="armdyn-bench-"))
    try:
        cache = scratch / "cache"
        cache.mkdir()
        say(f"{spec.name}: building with an empty cache")
        build = measure_build(spec.path, spec.base, spec.tip, cache, spec.allow_nonphysical)
        say(f"{spec.name}: cached load")
        cached = measure_cached_load(spec.path, spec.base, spec.tip, cache,
                                     spec.allow_nonphysical)
        arm = load_urdf(spec.path, base=spec.base, tip=spec.tip,
                        joint_terms_file=spec.joint_terms_file,
                        allow_nonphysical=spec.allow_nonphysical)
        with cache_at(cache):
            dynamics = compile_dynamics(arm.chain)
            if derivatives:
                say(f"{spec.name}: building the derivative kernels")
                derivative_build = measure_derivative_build(dynamics)
            if spec.parameters:
                say(f"{spec.name}: building the parametric model")
                parametric, parametric_build_s = build_parametric(arm, spec.parameters,
                                                                  dynamics.backend)
            if spec.joint_terms:
                say(f"{spec.name}: building the model with joint terms")
                with_terms, terms_build_s = build_joint_terms(arm, spec.joint_terms,
                                                              dynamics.backend)
        pinocchio_model_s = pinocchio_model_seconds(arm)
        say(f"{spec.name}: per-call timings")
        workload = Workload(arm, dynamics, max(*sizes, *config.load_sizes, PER_CALL_STATES),
                            derivatives)
        per_call = workload.per_call(config.calls, config.warmup)
        say(f"{spec.name}: batched timings (N = {', '.join(str(s) for s in sizes)})")
        batched = workload.batched(sizes, config.batch_repeats)
        loaded = None
        if under_load and dynamics.backend == "c":
            say(f"{spec.name}: threads against one thread, quiet and under load")
            loaded = threads_under_load(workload, config.load_sizes, config.load_repeats)
        if spec.parameters:
            say(f"{spec.name}: parametric model (p at nominal) against the plain one")
            figures = {"build_s": parametric_build_s, **parametric_figures(
                workload, parametric, config.calls, config.warmup, sizes, config.batch_repeats)}
        if spec.joint_terms:
            say(f"{spec.name}: model with joint terms against the plain one")
            terms_figures = {"build_s": terms_build_s, **joint_terms_figures(
                workload, with_terms, config.calls, config.warmup, sizes, config.batch_repeats)}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return {
        **({"derivatives": derivative_build,
            "operations": quantity_operations(derivative_build["operations"], arm.dof)}
           if derivatives else {}),
        **({"threads_under_load": loaded} if loaded is not None else {}),
        "name": spec.name, "source": str(spec.path), "robot": arm.chain.robot_name,
        "base": arm.chain.base, "tip": arm.chain.tip, "dof": arm.dof,
        "joint_names": list(arm.joint_names), "urdf_sha256": arm.urdf_sha256,
        "backend": dynamics.backend, "method": dynamics.method,
        "build": build, "cached_load": cached,
        "pinocchio_model_s": pinocchio_model_s, "per_call": per_call, "batched": batched,
        **({"parametric": figures} if spec.parameters else {}),
        **({"joint_terms": terms_figures} if spec.joint_terms else {}),
    }


def generated_model(joints: int, folder: Path) -> ModelSpec:
    """A :func:`general_urdf` arm (seed 0), written to ``folder`` for the child processes."""
    path = Path(folder) / f"general_{joints}dof.urdf"
    path.write_text(general_urdf(joints, seed=0))
    return ModelSpec(f"general_{joints}dof", path)


def default_models(folder: Path) -> list[ModelSpec]:
    """The design arm, UR5, Panda (to panda_hand) and a generated general 7-DoF arm.

    Args:
        folder: where the generated arm's URDF is written.

    Warns:
        ArmdynWarning: the design arm's URDF is not there (armdyn runs from an
            installed package, not from the repository): it is left out.
    """
    # The design arm's URDF lives in the repository (urdf/), not in an installed package.
    design = [ModelSpec("design_arm", DESIGN_ARM_URDF)] if DESIGN_ARM_URDF.exists() else []
    if not design:
        warnings.warn(f"{DESIGN_ARM_URDF} not found (run from a checkout of the repository to "
                      "include the design arm, urdf/design_arm.urdf)", ArmdynWarning,
                      stacklevel=2)
    return design + [
        ModelSpec("ur5", robot_urdf("ur5")),
        ModelSpec("panda", robot_urdf("panda"), tip="panda_hand"),  # the 7-DoF arm
        generated_model(7, folder),
    ]


def _measure_all(models, config: Config, scaling: bool, progress, folder: Path):
    """``(robots, scaled)``: the figures of ``models`` and of the scaling chains."""
    if models is None:
        models = default_models(folder)
    robots = [benchmark_model(spec, config, progress=progress) for spec in models]
    scaled = []
    if scaling:
        for joints in config.scaling_joints:
            spec = generated_model(joints, folder)
            scaled.append(benchmark_model(spec, config, batch_sizes=(config.scaling_batch,),
                                          progress=progress, derivatives=False,
                                          under_load=False))
    for model in robots + scaled:
        if model["source"].startswith(str(folder)):
            model["source"] = f"armdyn.bench.general_urdf({model['dof']}, seed=0)"
    return robots, scaled


def machine_info() -> dict:
    """CPU model, core count, OS, interpreter, C compiler and flags, batch threads, peak.

    The peak is the measured rate of simple double arithmetic, operations per ns
    (:func:`armdyn.bench.operations.peak_operations_per_ns`; None without a C compiler).
    """
    compiler = find_c_compiler()
    version = None
    if compiler:
        try:
            version = subprocess.run([compiler, "--version"], capture_output=True, text=True,
                                     check=False).stdout.splitlines()[0]
        except (OSError, IndexError):
            version = None
    try:
        peak = peak_operations_per_ns()
    except ArmdynError:
        peak = None
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "c_compiler": version,
            "c_flags": " ".join(c_flags()),
            "c_flags_large_units": f"{' '.join(LARGE_UNIT_FLAGS)} over {LARGE_UNIT_LINES} lines",
            "batch_threads": batch_threads(), "peak_operations_per_ns": peak}


def benchmark_suite(models: list[ModelSpec] | None = None, config: Config = Config(),
                    scaling: bool = True, progress=None) -> dict:
    """Benchmark ``models`` (default: :func:`default_models`) and the scaling chains.

    Returns the JSON document (schema :data:`JSON_SCHEMA`) as a dict; Timings are
    already converted.
    """
    started = time.perf_counter()
    source = source_fingerprint()
    folder = Path(tempfile.mkdtemp(prefix="armdyn-bench-urdf-"))
    try:
        robots, scaled = _measure_all(models, config, scaling, progress, folder)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    document = {
        "schema": JSON_SCHEMA,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "mode": "quick" if config.quick else "full",
        "config": {**asdict(config), "per_call_states": PER_CALL_STATES,
                   "sample_seconds": SAMPLE_SECONDS, "state_seed": STATE_SEED},
        "machine": machine_info(),
        "versions": versions(),
        "ratio": "armdyn time / Pinocchio time (below 1: armdyn is faster)",
        "robots": robots,
        "scaling": scaled,
        "armdyn_git": git_revision(),
        "armdyn_source_sha256": source,
        "source_changed_during_run": source_fingerprint() != source,
        "elapsed_s": time.perf_counter() - started,
    }
    return jsonable(document)


def jsonable(value):
    """``value`` with Timings as dicts, non-finite floats as strings, NumPy scalars as Python."""
    if isinstance(value, Timing):
        return value.to_json()
    if isinstance(value, dict):
        return {key: jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value
