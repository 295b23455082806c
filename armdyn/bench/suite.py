"""Timing of armdyn against Pinocchio, shared by ``armdyn bench`` and ``benchmarks/run.py``.

Everything is measured in one process (builds and cached loads in fresh child
processes, which that process starts and waits for), so that ratios between armdyn
and Pinocchio hold on a noisy machine:

* **Build**: in a fresh Python process with an empty temporary cache, the time of
  ``load_urdf`` (including the lazy import of the URDF parser), derivation and
  compilation (code generation plus the C compiler), and the peak resident memory
  of that process and of its largest child (the compiler), from ``getrusage``.
* **Cached load**: in another fresh process with the cache just filled,
  ``load_urdf(...).dynamics()`` timed with ``perf_counter`` (``import armdyn``
  timed separately).
* **Per call**: M, C, g, τ and forward dynamics against Pinocchio's ``crba``,
  ``computeCoriolisMatrix``, ``computeGeneralizedGravity``, ``rnea`` and ``aba``,
  both called from Python on the same states. After a warm-up, samples of the two
  libraries alternate (so drift of the machine hits both); a sample times a loop
  of calls cycling through the states. Figures are the median per-call time over
  samples, with quartiles, minimum and maximum, in µs.
* **Batched**: armdyn called once on arrays of N states against a Python loop
  calling Pinocchio on each state, in µs per state (median of a few repeats,
  alternating the two).

Pinocchio is called on its own coordinates (the mapping of armdyn's coordinates,
done once beforehand, is not timed): its best case from Python. Ratios are
``armdyn / Pinocchio`` times: below 1, armdyn is faster. No function here prints;
:func:`run` (the ``armdyn bench`` command) does.
"""

from __future__ import annotations

import contextlib
import datetime
import functools
import gc
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from armdyn import __version__
from armdyn._provenance import git_revision, machine_info, source_fingerprint, versions
from armdyn.chain import rpy as chain_rpy
from armdyn.errors import ArmdynError, InputError, MissingDependencyError

JSON_SCHEMA = "armdyn.bench/1"

# armdyn quantity -> the Pinocchio function it is timed against.
QUANTITIES = ("M", "C", "g", "tau", "ddq")
PINOCCHIO_FUNCTIONS = {"M": "crba", "C": "computeCoriolisMatrix",
                       "g": "computeGeneralizedGravity", "tau": "rnea", "ddq": "aba"}

# Goals of issue #5 (reported against, never asserted).
TARGET_BATCH_TAU_RATIO = 0.1  # batched τ per state ≤ 0.1 × Pinocchio's per-call rnea
TARGET_SINGLE_CALL_RATIO = 1.0  # single-call τ, M, C no slower than Pinocchio's
TARGET_SINGLE_CALL_QUANTITIES = ("tau", "M", "C")
TARGET_BUILD_SMALL_S = 2.0  # URDF → compiled, empty cache: design arm and UR5
TARGET_BUILD_7DOF_S = 10.0  # ... any general 7-DoF arm (and, here, anything smaller)
TARGET_MEMORY_MB = 2048.0  # peak memory of derivation and compilation
TARGET_CACHED_LOAD_S = 0.5

# A per-call sample loops over enough calls to last about this long, so that the
# clock's resolution and the overhead of reading it stay below 1 %.
SAMPLE_SECONDS = 100e-6
MIN_SAMPLES = 5
# Batches of fewer states than this get proportionally more repeats (at most 5x).
BATCH_REPEAT_STATES = 100000
# States cycled through by the per-call loops.
PER_CALL_STATES = 64
STATE_SEED = 0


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
        quick: the smoke-test configuration (a few seconds; figures are rough).
    """

    calls: int = 20000
    warmup: int = 500
    batch_sizes: tuple = (1000, 10000, 100000)
    batch_repeats: int = 3
    scaling_joints: tuple = tuple(range(1, 11))
    scaling_batch: int = 10000
    quick: bool = False

    @staticmethod
    def quick_mode(calls: int | None = None) -> Config:
        return Config(calls=calls or 200, warmup=20, batch_sizes=(10, 100), batch_repeats=1,
                      scaling_joints=(2,), scaling_batch=100, quick=True)


@dataclass(frozen=True)
class Timing:
    """Spread of one measured time, in µs (per call or per state).

    Attributes:
        median, p25, p75, min, max: over the samples.
        samples: number of timed samples.
        per_sample: calls (or states) in each sample.
    """

    median: float
    p25: float
    p75: float
    min: float
    max: float
    samples: int
    per_sample: int

    @staticmethod
    def of(seconds_per_unit, per_sample: int) -> Timing:
        us = np.asarray(seconds_per_unit, dtype=float) * 1e6
        p25, median, p75 = np.percentile(us, (25, 50, 75))
        return Timing(float(median), float(p25), float(p75), float(us.min()), float(us.max()),
                      int(us.size), int(per_sample))

    def to_json(self) -> dict:
        return {f"{key}_us" if key not in ("samples", "per_sample") else key: value
                for key, value in asdict(self).items()}


@dataclass
class ModelSpec:
    """One arm to benchmark.

    Attributes:
        name: label in tables and plots.
        path: its URDF file.
        base, tip: chain ends (None: the defaults).
        build_target_s: the goal for URDF → compiled with an empty cache (None: no goal).
    """

    name: str
    path: Path
    base: str | None = None
    tip: str | None = None
    build_target_s: float | None = None


# --------------------------------------------------------------------------- generated chains


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation matrix uniformly distributed over SO(3) (from a random unit quaternion)."""
    quaternion = rng.normal(size=4)
    w, x, y, z = quaternion / np.linalg.norm(quaternion)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def general_urdf(joints: int, seed: int = 0) -> str:
    """URDF text of a random serial arm with ``joints`` revolute joints, nothing special.

    Every joint has a random unit axis and a random origin (offset up to 0.3 m per
    coordinate, rotation uniform over SO(3)); every link a random mass (0.5-5 kg),
    centre of mass (up to 0.1 m per coordinate) and full inertia tensor: that of a
    uniform box with random edges (3-30 cm) in a random orientation, so it is positive
    definite and obeys the triangle inequality. Numbers are written with ``repr``, so
    armdyn and Pinocchio read exactly the same values.

    Args:
        joints: number of joints, >= 1.
        seed: seed of the random numbers; the same (joints, seed) gives the same text.
    """
    if joints < 1:
        raise InputError(f"a generated chain needs at least 1 joint, got {joints}")
    rng = np.random.default_rng(seed)

    def numbers(values):
        return " ".join(repr(float(v)) for v in values)

    lines = ['<?xml version="1.0"?>',
             f"<!-- Generated by armdyn.bench.general_urdf({joints}, seed={seed}). -->",
             f'<robot name="general_{joints}dof">', '  <link name="base_link"/>']
    parent = "base_link"
    for i in range(1, joints + 1):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        xyz = rng.uniform(-0.3, 0.3, size=3)
        rpy = chain_rpy(_random_rotation(rng))
        mass = float(rng.uniform(0.5, 5.0))
        com = rng.uniform(-0.1, 0.1, size=3)
        a, b, c = rng.uniform(0.03, 0.3, size=3)
        box = np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0
        turn = _random_rotation(rng)
        inertia = turn @ box @ turn.T
        tensor = " ".join(f'{key}="{float(inertia[r, s])!r}"' for key, (r, s) in (
            ("ixx", (0, 0)), ("ixy", (0, 1)), ("ixz", (0, 2)), ("iyy", (1, 1)), ("iyz", (1, 2)),
            ("izz", (2, 2))))
        lines += [
            f'  <joint name="joint{i}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link{i}"/>',
            f'    <origin xyz="{numbers(xyz)}" rpy="{numbers(rpy)}"/>',
            f'    <axis xyz="{numbers(axis)}"/>',
            '    <limit lower="-3.0" upper="3.0" effort="100.0" velocity="3.0"/>',
            "  </joint>",
            f'  <link name="link{i}">',
            "    <inertial>",
            f'      <origin xyz="{numbers(com)}" rpy="0 0 0"/>',
            f'      <mass value="{mass!r}"/>',
            f"      <inertia {tensor}/>",
            "    </inertial>",
            "  </link>",
        ]
        parent = f"link{i}"
    lines += ["</robot>", ""]
    return "\n".join(lines)


def general_arm(joints: int, seed: int = 0):
    """The :class:`armdyn.Arm` of :func:`general_urdf` (its URDF bytes kept for Pinocchio)."""
    from armdyn.arm import Arm
    from armdyn.urdf.build import chain_from_string

    data = general_urdf(joints, seed).encode()
    return Arm(chain_from_string(data, source=f"<general_urdf({joints}, seed={seed})>"), data)


def general_chain(joints: int, seed: int = 0):
    """The :class:`armdyn.chain.Chain` of :func:`general_urdf`."""
    return general_arm(joints, seed).chain


# --------------------------------------------------------------------------- timing


@contextlib.contextmanager
def _no_gc():
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _loop_seconds(function, arguments: list) -> float:
    start = time.perf_counter()
    for args in arguments:
        function(*args)
    return time.perf_counter() - start


def compare_per_call(candidates: dict, calls: int = 10000, warmup: int = 500) -> dict:
    """Per-call time of each candidate, with samples of the candidates alternating.

    Args:
        candidates: ``{label: (function, argument_tuples)}``; each sample calls
            ``function(*args)`` cycling through ``argument_tuples``.
        calls: timed calls per candidate (at least ``MIN_SAMPLES`` samples are taken).
        warmup: untimed calls per candidate first (they also size the samples).

    Returns:
        ``{label: Timing}``, µs per call.
    """
    warmup = max(warmup, 1)
    estimates = {}
    with _no_gc():
        for label, (function, arguments) in candidates.items():
            cycle = [arguments[i % len(arguments)] for i in range(warmup)]
            estimates[label] = _loop_seconds(function, cycle) / warmup
    fastest = max(min(estimates.values()), 1e-9)
    per_sample = max(1, min(calls, math.ceil(SAMPLE_SECONDS / fastest)))
    samples = max(MIN_SAMPLES, math.ceil(calls / per_sample))
    loops = {label: [arguments[i % len(arguments)] for i in range(per_sample)]
             for label, (_, arguments) in candidates.items()}
    seconds = {label: [] for label in candidates}
    with _no_gc():
        for _ in range(samples):
            for label, (function, _) in candidates.items():
                seconds[label].append(_loop_seconds(function, loops[label]) / per_sample)
    return {label: Timing.of(values, per_sample) for label, values in seconds.items()}


def compare_batched(candidates: dict, states: int, repeats: int = 3) -> dict:
    """Time per state of whole-batch callables, repeats of the candidates alternating.

    Args:
        candidates: ``{label: (run, warm_up)}``: ``run()`` processes ``states`` states;
            ``warm_up()`` (or None) is called once, untimed, before.
        states: number of states one ``run()`` processes.
        repeats: timed runs per candidate.

    Returns:
        ``{label: Timing}``, µs per state.
    """
    for _, warm_up in candidates.values():
        if warm_up is not None:
            warm_up()
    seconds = {label: [] for label in candidates}
    with _no_gc():
        for _ in range(max(repeats, 1)):
            for label, (run, _) in candidates.items():
                start = time.perf_counter()
                run()
                seconds[label].append((time.perf_counter() - start) / states)
    return {label: Timing.of(values, states) for label, values in seconds.items()}


def ratio(armdyn_time: float, pinocchio_time: float) -> float:
    """``armdyn / Pinocchio`` (below 1: armdyn is faster); inf when Pinocchio took no time."""
    return armdyn_time / pinocchio_time if pinocchio_time > 0 else math.inf


class _Workload:
    """The same states for armdyn and Pinocchio, and the calls that time them."""

    def __init__(self, arm, dynamics, states: int):
        from armdyn.checks.validate import PinocchioReference, sample_states

        self.reference = PinocchioReference(arm)
        self.dynamics = dynamics
        drawn = sample_states(arm, max(states - 6, 0), STATE_SEED)
        self.q, self.dq, self.ddq = (np.ascontiguousarray(drawn[k][:states])
                                     for k in ("q", "dq", "ddq"))
        self.tau = dynamics.tau(self.q, self.dq, self.ddq)
        self.states = states
        self._pinocchio_states = None

    def pinocchio_states(self):
        """Per-state arguments in Pinocchio's coordinates: (q, v, a, tau) lists."""
        if self._pinocchio_states is None:
            ref = self.reference
            self._pinocchio_states = (
                [ref.configuration(q) for q in self.q], [ref.tangent(v) for v in self.dq],
                [ref.tangent(a) for a in self.ddq], [ref.tangent(t) for t in self.tau])
        return self._pinocchio_states

    def functions(self):
        """``{quantity: (armdyn function, Pinocchio function, number of state arrays)}``."""
        pin, model, data = self.reference.pin, self.reference.model, self.reference.data
        d = self.dynamics

        def crba(q):
            return pin.crba(model, data, q)

        def coriolis(q, v):
            return pin.computeCoriolisMatrix(model, data, q, v)

        def gravity(q):
            return pin.computeGeneralizedGravity(model, data, q)

        def rnea(q, v, a):
            return pin.rnea(model, data, q, v, a)

        def aba(q, v, tau):
            return pin.aba(model, data, q, v, tau)

        return {"M": (d.M, crba, 1), "C": (d.C, coriolis, 2), "g": (d.g, gravity, 1),
                "tau": (d.tau, rnea, 3), "ddq": (d.ddq, aba, 3)}

    def _armdyn_arrays(self, quantity, count=None):
        arrays = (self.q, self.dq, self.tau if quantity == "ddq" else self.ddq)
        used = self.functions()[quantity][2]
        return tuple(a[:count] if count is not None else a for a in arrays[:used])

    def _pinocchio_arrays(self, quantity):
        q, v, a, tau = self.pinocchio_states()
        arrays = (q, v, tau if quantity == "ddq" else a)
        return arrays[:self.functions()[quantity][2]]

    def per_call(self, calls: int, warmup: int) -> dict:
        count = min(PER_CALL_STATES, self.states)
        results = {}
        for quantity, (ours, theirs, _) in self.functions().items():
            mine = [tuple(np.array(x) for x in row)
                    for row in zip(*self._armdyn_arrays(quantity, count))]
            pins = list(zip(*(a[:count] for a in self._pinocchio_arrays(quantity))))
            candidates = {"armdyn": (ours, mine), "pinocchio": (theirs, pins)}
            kernel = self._kernel_call(quantity, mine)
            if kernel is not None:
                candidates["armdyn_kernel"] = kernel
            timed = compare_per_call(candidates, calls=calls, warmup=warmup)
            results[quantity] = {
                "pinocchio_function": PINOCCHIO_FUNCTIONS[quantity],
                "armdyn": timed["armdyn"], "pinocchio": timed["pinocchio"],
                "armdyn_kernel": timed.get("armdyn_kernel"),
                "ratio": ratio(timed["armdyn"].median, timed["pinocchio"].median)}
        return results

    def _kernel_call(self, quantity: str, rows: list):
        """The compiled kernel alone on preallocated outputs (no checks), or None.

        Shows how much of a call is the Python around the kernel. Reaches into the
        compiled module, whose calling convention is private: one function per quantity,
        ``M(q, out)``, ``C(q, dq, out)``, ...
        """
        kernels = getattr(self.dynamics, "_kernels", None)
        if self.dynamics.backend != "c" or kernels is None:
            return None
        shape = (self.dynamics.dof,) * (2 if quantity in ("M", "C") else 1)
        function = getattr(kernels, quantity, None)
        if callable(function):
            return function, [row + (np.empty(shape),) for row in rows]
        return None

    def batched(self, sizes, repeats: int) -> dict:
        results = {quantity: [] for quantity in QUANTITIES}
        for quantity, (ours, theirs, _) in self.functions().items():
            pins = list(zip(*self._pinocchio_arrays(quantity)))
            for size in sizes:
                # Smaller batches are cheap: more repeats there keep a hiccup of the machine
                # from becoming the median.
                count = min(repeats * max(1, BATCH_REPEAT_STATES // size), 5 * repeats)
                arrays = self._armdyn_arrays(quantity, size)
                loop = pins[:size]
                warm = loop[:min(size, 100)]
                batch = functools.partial(ours, *arrays)
                timed = compare_batched({
                    "armdyn": (batch, batch),
                    "pinocchio": (functools.partial(_loop_seconds, theirs, loop),
                                  functools.partial(_loop_seconds, theirs, warm)),
                }, states=size, repeats=count)
                results[quantity].append({
                    "N": int(size), "armdyn": timed["armdyn"], "pinocchio_loop": timed["pinocchio"],
                    "ratio": ratio(timed["armdyn"].median, timed["pinocchio"].median)})
        return results


# --------------------------------------------------------------------------- builds


_BUILD_SCRIPT = r"""
import json, resource, sys, time


def peak_kib():
    # This process's own peak RSS (VmHWM). Not ru_maxrss: after exec that also holds the
    # peak of the parent's memory the process was spawned from (vfork shares it).
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


start = time.perf_counter()
import armdyn
imported = time.perf_counter()
memory_imported = peak_kib()
path, base, tip, mode = json.loads(sys.argv[1])
if mode == "build":
    # A first load parses the URDF with yourdfpy: its import is timed apart to show its share.
    # A cached load reads the chain from the cache and never imports it.
    import yourdfpy  # noqa: F401
parser_imported = time.perf_counter()
arm = armdyn.load_urdf(path, base=base, tip=tip)
loaded = time.perf_counter()
memory_loaded = peak_kib()
dynamics = arm.dynamics()
built = time.perf_counter()
out = {"import_s": imported - start, "urdf_parser_import_s": parser_imported - imported,
       "load_urdf_s": loaded - imported, "dynamics_s": built - loaded,
       "from_cache": dynamics.from_cache, "backend": dynamics.backend, "dof": dynamics.dof,
       "timings": dynamics.timings, "maxrss_imported_kb": memory_imported,
       "maxrss_loaded_kb": memory_loaded, "maxrss_self_kb": peak_kib(),
       "maxrss_children_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}
if mode == "build" and dynamics.backend == "c":
    # Where compile time goes: code generation (redone here, warm) vs the C compiler.
    from armdyn.compiled.c_source import c_sources
    from armdyn.symbolic.equations import derive
    derivation = derive(arm.chain, dynamics.method)  # the method the model was built with
    again = time.perf_counter()
    c_sources(derivation, vector=True)
    out["codegen_s"] = time.perf_counter() - again
print(json.dumps(out))
"""


def _child(path: Path, base, tip, cache: Path, mode: str) -> dict:
    """Run the build/load script in a fresh interpreter with ``ARMDYN_CACHE_DIR=cache``."""
    environment = dict(os.environ, ARMDYN_CACHE_DIR=str(cache))
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", _BUILD_SCRIPT,
                           json.dumps([str(path), base, tip, mode])],
                          capture_output=True, text=True, env=environment, check=False)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise ArmdynError(f"{path}: benchmark child process failed ({mode}):\n"
                          f"{done.stderr[-2000:]}")
    result = json.loads(done.stdout.strip().splitlines()[-1])
    result["process_wall_s"] = wall
    return result


def measure_build(path: Path, base: str | None, tip: str | None, cache: Path) -> dict:
    """URDF → compiled functions in a fresh process with the empty cache folder ``cache``.

    Returns seconds of ``import armdyn``, ``load_urdf`` (of which the import of the URDF
    parser, yourdfpy, is also given apart), derivation, compilation (code generation and
    the C compiler; ``codegen`` alone, measured again after), and the total from URDF to
    compiled functions (``load_urdf`` + ``dynamics()``).

    Memory, in MB: the peak resident set of the Python process (``VmHWM``: interpreter
    and imports included; also after ``import armdyn`` and after ``load_urdf``), and
    ``ru_maxrss`` of its largest child process (``RUSAGE_CHILDREN``), which is the
    larger of the compiler's peak and the Python process's size when it started the
    compiler (the kernel counts the memory a child is spawned from). The two overlap
    in time, so their sum bounds the peak of derivation and compilation from above.
    """
    if cache.exists() and any(cache.iterdir()):
        raise ArmdynError(f"{cache}: the build cache must be empty")
    child = _child(path, base, tip, cache, "build")
    if child["from_cache"]:
        raise ArmdynError(f"{path}: the build came from a cache that should be empty")
    timings = child["timings"]
    mb = 1 / 1024  # VmHWM and ru_maxrss are in KiB
    build = {
        "import_armdyn_s": child["import_s"],
        "load_urdf_s": child["load_urdf_s"],
        "urdf_parser_import_s": child["urdf_parser_import_s"],
        "derive_s": timings["derive"],
        "compile_s": timings["compile"],
        "codegen_s": child.get("codegen_s"),
        "other_s": child["dynamics_s"] - timings["derive"] - timings["compile"],
        "total_s": child["load_urdf_s"] + child["dynamics_s"],
        "process_wall_s": child["process_wall_s"],
        "backend": child["backend"],
        "memory": {
            "method": "Python: VmHWM of the build process; compiler: getrusage RUSAGE_CHILDREN "
                      "ru_maxrss (max of the compiler's peak and the Python process it was "
                      "spawned from); bound: their sum",
            "python_after_import_mb": child["maxrss_imported_kb"] * mb,
            "python_after_load_urdf_mb": child["maxrss_loaded_kb"] * mb,
            "python_peak_mb": child["maxrss_self_kb"] * mb,
            "compiler_peak_mb": child["maxrss_children_kb"] * mb,
            "peak_bound_mb": (child["maxrss_self_kb"] + child["maxrss_children_kb"]) * mb,
        },
    }
    if build["codegen_s"] is not None:
        build["c_compiler_s"] = max(build["compile_s"] - build["codegen_s"], 0.0)
    return build


def measure_cached_load(path: Path, base: str | None, tip: str | None, cache: Path) -> dict:
    """``load_urdf(...).dynamics()`` in a fresh process whose cache holds the model."""
    child = _child(path, base, tip, cache, "load")
    if not child["from_cache"]:
        raise ArmdynError(f"{path}: the cached load rebuilt the model (did armdyn's source "
                          "change since the build? its cache key includes the code version)")
    return {"import_armdyn_s": child["import_s"], "load_urdf_s": child["load_urdf_s"],
            "urdf_parser_import_s": child["urdf_parser_import_s"],
            "dynamics_s": child["dynamics_s"],
            "total_s": child["load_urdf_s"] + child["dynamics_s"],
            "process_wall_s": child["process_wall_s"]}


@contextlib.contextmanager
def _cache_at(folder: Path):
    """Point armdyn's cache at ``folder`` for the block."""
    saved = os.environ.get("ARMDYN_CACHE_DIR")
    os.environ["ARMDYN_CACHE_DIR"] = str(folder)
    try:
        yield
    finally:
        if saved is None:
            os.environ.pop("ARMDYN_CACHE_DIR", None)
        else:
            os.environ["ARMDYN_CACHE_DIR"] = saved


def _pinocchio_model_seconds(arm) -> float:
    """Best of three: Pinocchio's model of the same chain (parse, reduce, create data)."""
    from armdyn.checks.validate import PinocchioReference

    best = math.inf
    for _ in range(3):
        start = time.perf_counter()
        PinocchioReference(arm)
        best = min(best, time.perf_counter() - start)
    return best


# --------------------------------------------------------------------------- one model


def benchmark_model(spec: ModelSpec, config: Config, batch_sizes=None, progress=None) -> dict:
    """Every figure for one arm (see the module docstring); JSON-ready except Timings."""
    from armdyn.arm import load_urdf
    from armdyn.compiled.build import compile_dynamics

    say = progress or (lambda message: None)
    sizes = tuple(batch_sizes if batch_sizes is not None else config.batch_sizes)
    scratch = Path(tempfile.mkdtemp(prefix="armdyn-bench-"))
    try:
        cache = scratch / "cache"
        cache.mkdir()
        say(f"{spec.name}: building with an empty cache")
        build = measure_build(spec.path, spec.base, spec.tip, cache)
        say(f"{spec.name}: cached load")
        cached = measure_cached_load(spec.path, spec.base, spec.tip, cache)
        arm = load_urdf(spec.path, base=spec.base, tip=spec.tip)
        with _cache_at(cache):
            dynamics = compile_dynamics(arm.chain)
        pinocchio_model_s = _pinocchio_model_seconds(arm)
        say(f"{spec.name}: per-call timings")
        workload = _Workload(arm, dynamics, max(max(sizes), PER_CALL_STATES))
        per_call = workload.per_call(config.calls, config.warmup)
        say(f"{spec.name}: batched timings (N = {', '.join(str(s) for s in sizes)})")
        batched = workload.batched(sizes, config.batch_repeats)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return {
        "name": spec.name, "source": str(spec.path), "robot": arm.chain.robot_name,
        "base": arm.chain.base, "tip": arm.chain.tip, "dof": arm.dof,
        "joint_names": list(arm.joint_names), "urdf_sha256": arm.urdf_sha256,
        "backend": dynamics.backend, "method": getattr(dynamics, "method", None),
        "build": build, "cached_load": cached,
        "pinocchio_model_s": pinocchio_model_s, "per_call": per_call, "batched": batched,
        "build_target_s": spec.build_target_s,
    }


# --------------------------------------------------------------------------- targets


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


# --------------------------------------------------------------------------- whole runs


DESIGN_ARM_URDF = Path(__file__).resolve().parents[1] / "urdf" / "design_arm.urdf"


def generated_model(joints: int, folder: Path, build_target_s: float | None = None) -> ModelSpec:
    """A :func:`general_urdf` arm (seed 0), written to ``folder`` for the child processes."""
    path = Path(folder) / f"general_{joints}dof.urdf"
    path.write_text(general_urdf(joints, seed=0))
    return ModelSpec(f"general_{joints}dof", path, build_target_s=build_target_s)


def default_models(folder: Path) -> list[ModelSpec]:
    """The robots of issue #5: the design arm, UR5, Panda (to panda_hand), general 7-DoF.

    Args:
        folder: where the generated arm's URDF is written.
    """
    from armdyn.urdf.example_robots import DEFAULT_TIPS, robot_urdf

    # The design arm's URDF lives in the repository (urdf/), not in an installed package.
    design = ([ModelSpec("design_arm", DESIGN_ARM_URDF, build_target_s=TARGET_BUILD_SMALL_S)]
              if DESIGN_ARM_URDF.exists() else [])
    if not design:
        print(f"armdyn bench: {DESIGN_ARM_URDF} not found (run from the repository to include "
              "the arm of the design)", file=sys.stderr)
    return design + [
        ModelSpec("ur5", robot_urdf("ur5"), build_target_s=TARGET_BUILD_SMALL_S),
        ModelSpec("panda", robot_urdf("panda"), tip=DEFAULT_TIPS["panda"],
                  build_target_s=TARGET_BUILD_7DOF_S),
        generated_model(7, folder, build_target_s=TARGET_BUILD_7DOF_S),
    ]


def benchmark_suite(models: list[ModelSpec] | None = None, config: Config = Config(),
                    scaling: bool = True, progress=None) -> dict:
    """Benchmark ``models`` (default: :func:`default_models`) and the scaling chains.

    Returns the JSON document (schema ``armdyn.bench/1``) as a dict; Timings are
    already converted.
    """
    started = time.perf_counter()
    source = source_fingerprint()
    folder = Path(tempfile.mkdtemp(prefix="armdyn-bench-urdf-"))
    try:
        if models is None:
            models = default_models(folder)
        robots = [benchmark_model(spec, config, progress=progress) for spec in models]
        scaled = []
        if scaling:
            for joints in config.scaling_joints:
                spec = generated_model(joints, folder)
                scaled.append(benchmark_model(spec, config, batch_sizes=(config.scaling_batch,),
                                              progress=progress))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    for robot in robots:
        robot["targets"] = check_targets(robot)
    for model in robots + scaled:
        if model["source"].startswith(str(folder)):
            model["source"] = f"armdyn.bench.general_urdf({model['dof']}, seed=0)"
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
        "targets": [target for robot in robots for target in robot["targets"]],
        "armdyn_git": git_revision(),
        "armdyn_source_sha256": source,
        "source_changed_during_run": source_fingerprint() != source,
        "elapsed_s": time.perf_counter() - started,
    }
    return _jsonable(document)


def _jsonable(value):
    if isinstance(value, Timing):
        return value.to_json()
    if isinstance(value, dict):
        return {key: _jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(item) for item in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    return value


# --------------------------------------------------------------------------- reports


def _us(value: float) -> str:
    return f"{value:.3g}" if value < 100 else f"{value:.0f}"


def _spread(timing: dict) -> str:
    return f"{_us(timing['median_us'])} [{_us(timing['p25_us'])}–{_us(timing['p75_us'])}]"


def _number(value) -> str:
    if isinstance(value, str):
        return value
    return f"{value:.3g}"


def markdown(document: dict) -> str:
    """The results as markdown tables (per call, batched, build, scaling, targets)."""
    machine, versions = document["machine"], document["versions"]
    lines = [
        f"armdyn {versions.get('armdyn', __version__)}{_revision_note(document)} vs Pinocchio "
        f"{versions.get('pinocchio', '?')} ({document['mode']} run, {document['created']}): "
        f"{machine['cpu']}, {machine['cores']} cores, Python {machine['python']}, "
        f"NumPy {versions.get('numpy', '?')}, SymEngine {versions.get('symengine', '?')}, "
        f"{machine.get('c_compiler') or 'no C compiler'} {machine.get('c_flags', '')}.",
        "Times are medians [quartiles] in µs; ratio = armdyn / Pinocchio (below 1: armdyn "
        "faster). Pinocchio is called from Python on its own coordinates; armdyn's batches "
        f"run on {machine.get('batch_threads', 1)} thread(s), the Pinocchio loop on one.",
        "",
    ]
    if document.get("source_changed_during_run"):
        lines[1:1] = ["**armdyn's source changed during this run: figures may mix versions.**"]
    robots = document["robots"]
    if robots:
        sizes = [entry["N"] for entry in robots[0]["batched"]["tau"]]
        lines += ["**Per call and batched**", "",
                  "| robot | n | quantity | armdyn µs/call | Pinocchio µs/call | ratio | "
                  "armdyn kernel only µs/call | "
                  + " | ".join(f"armdyn µs/state N={size:.0e}" for size in sizes)
                  + f" | Pinocchio loop µs/state N={sizes[-1]:.0e} | batched / Pinocchio "
                  "per call |",
                  "|---|---|---|---|---|---|---|" + "---|" * len(sizes) + "---|---|"]
        for robot in robots:
            for quantity in QUANTITIES:
                call = robot["per_call"][quantity]
                rows = robot["batched"][quantity]
                pin = call["pinocchio"]["median_us"]
                lines.append(
                    f"| {robot['name']} | {robot['dof']} | {quantity} vs "
                    f"`{call['pinocchio_function']}` | {_spread(call['armdyn'])} | "
                    f"{_spread(call['pinocchio'])} | {_number(call['ratio'])} | "
                    f"{_kernel_cell(call)} | "
                    + " | ".join(_us(row["armdyn"]["median_us"]) for row in rows)
                    + f" | {_us(rows[-1]['pinocchio_loop']['median_us'])} | "
                    f"{_number(ratio(rows[-1]['armdyn']['median_us'], pin))} |")
        lines += ["", "**Build** (fresh process, empty cache; seconds; memory in MB)", "",
                  "| robot | n | load_urdf (yourdfpy import) | derive | compile (codegen + cc) "
                  "| URDF → compiled | cached load: load_urdf + dynamics (import armdyn) "
                  "| Python peak | compiler peak | Pinocchio model |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        lines += [_build_row(robot) for robot in robots]
    scaling = document.get("scaling") or []
    if scaling:
        size = scaling[0]["batched"]["tau"][0]["N"]
        lines += ["", f"**Scaling** (generated general chains; µs per call, batched at "
                  f"N={size:.0e} in µs per state; ratio armdyn / Pinocchio)", "",
                  "| n | derive s | compile s | cached load s | peak MB (Python + cc) | "
                  "M | C | g | tau | ddq | batched tau | Pinocchio loop rnea |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for model in scaling:
            cells = []
            for quantity in QUANTITIES:
                call = model["per_call"][quantity]
                cells.append(f"{_us(call['armdyn']['median_us'])} / "
                             f"{_us(call['pinocchio']['median_us'])} "
                             f"({_number(call['ratio'])})")
            row = model["batched"]["tau"][0]
            build = model["build"]
            lines.append(
                f"| {model['dof']} | {build['derive_s']:.3f} | {build['compile_s']:.2f} | "
                f"{model['cached_load']['total_s']:.2f} | "
                f"{build['memory']['python_peak_mb']:.0f} + "
                f"{build['memory']['compiler_peak_mb']:.0f} | " + " | ".join(cells)
                + f" | {_us(row['armdyn']['median_us'])} | "
                f"{_us(row['pinocchio_loop']['median_us'])} |")
    targets = document.get("targets") or []
    if targets:
        lines += ["", "**Targets** (goals of issue #5, not tests)", "",
                  "| goal | robot | measured | target | measured / target | |",
                  "|---|---|---|---|---|---|"]
        for target in targets:
            lines.append(
                f"| {target['goal']} | {target['robot']} | {_number(target['measured'])} "
                f"{target['unit']} | {target['threshold']:g} {target['unit']} | "
                f"{_number(target['ratio_to_target'])} | "
                f"{'met' if target['met'] else '**missed**'} |")
    return "\n".join(lines) + "\n"


def _revision_note(document: dict) -> str:
    revision = document.get("armdyn_git")
    if not revision:
        return ""
    return f" (git {revision[:10]}{'+dirty' if revision.endswith('+dirty') else ''})"


def _kernel_cell(call: dict) -> str:
    kernel = call.get("armdyn_kernel")
    return _us(kernel["median_us"]) if kernel else "–"


def _build_row(robot: dict) -> str:
    build, cached, memory = robot["build"], robot["cached_load"], robot["build"]["memory"]
    compile_cell = f"{build['compile_s']:.2f}"
    if build.get("codegen_s") is not None:
        compile_cell += f" ({build['codegen_s']:.2f} + {build['c_compiler_s']:.2f})"
    return (f"| {robot['name']} | {robot['dof']} | {build['load_urdf_s']:.2f} "
            f"({build['urdf_parser_import_s']:.2f}) | "
            f"{build['derive_s']:.3f} | {compile_cell} | {build['total_s']:.2f} | "
            f"{cached['total_s']:.2f} = {cached['load_urdf_s']:.2f} + "
            f"{cached['dynamics_s']:.3f} ({cached['import_armdyn_s']:.2f}) | "
            f"{memory['python_peak_mb']:.0f} | {memory['compiler_peak_mb']:.0f} | "
            f"{robot['pinocchio_model_s'] * 1e3:.1f} ms |")


def _matplotlib():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise MissingDependencyError("plots need matplotlib: pip install 'armdyn[bench]' "
                                     "(or pip install matplotlib)") from exc
    return plt


PLOT_FILES = ("time_vs_joints.png", "batch_vs_N.png")


def plot(document: dict, folder: str | os.PathLike) -> list[Path]:
    """Write ``time_vs_joints.png`` (from the scaling chains) and ``batch_vs_N.png``.

    Raises:
        MissingDependencyError: matplotlib is not installed.
    """
    plt = _matplotlib()
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    colours = dict(zip(QUANTITIES, ("C0", "C1", "C2", "C3", "C4")))
    title = (f"{document['machine']['cpu']}, {document['machine']['cores']} cores; armdyn "
             f"{document['versions'].get('armdyn')} vs Pinocchio "
             f"{document['versions'].get('pinocchio')}")

    scaling = document.get("scaling") or []
    if scaling:
        joints = [model["dof"] for model in scaling]
        figure, axes = plt.subplots(2, 3, figsize=(15, 8.5))
        for axis, quantity in zip(axes.flat, QUANTITIES):
            for library, style, key in (("armdyn", "-o", "armdyn"),
                                        ("Pinocchio", "--s", "pinocchio")):
                timings = [model["per_call"][quantity][key] for model in scaling]
                _errorbar(axis, joints, timings, style, f"{library} per call")
            _errorbar(axis, joints, [m["batched"][quantity][0]["armdyn"] for m in scaling], "-^",
                      f"armdyn batched, per state (N={scaling[0]['batched'][quantity][0]['N']})")
            _errorbar(axis, joints,
                      [m["batched"][quantity][0]["pinocchio_loop"] for m in scaling], "--v",
                      "Pinocchio Python loop, per state")
            _style_joints_axis(axis, f"{quantity} vs pinocchio.{PINOCCHIO_FUNCTIONS[quantity]}",
                               "µs", joints)
        axis = axes.flat[5]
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
        figure.suptitle(f"Time against number of joints (generated general chains)\n{title}",
                        fontsize=10)
        figure.tight_layout()
        path = folder / PLOT_FILES[0]
        figure.savefig(path, dpi=110)
        plt.close(figure)
        written.append(path)

    robots = document.get("robots") or []
    if robots:
        columns = min(len(robots), 2)
        rows = math.ceil(len(robots) / columns)
        figure, axes = plt.subplots(rows, columns, figsize=(7 * columns, 4.8 * rows),
                                    squeeze=False)
        for axis, robot in zip(axes.flat, robots):
            for quantity in QUANTITIES:
                entries = robot["batched"][quantity]
                sizes = [entry["N"] for entry in entries]
                axis.plot(sizes, [e["armdyn"]["median_us"] for e in entries], "-o",
                          color=colours[quantity], label=f"armdyn {quantity}")
                axis.plot(sizes, [e["pinocchio_loop"]["median_us"] for e in entries], "--s",
                          color=colours[quantity], alpha=0.6,
                          label=f"Pinocchio loop {PINOCCHIO_FUNCTIONS[quantity]}")
            rnea = robot["per_call"]["tau"]["pinocchio"]["median_us"]
            axis.axhline(TARGET_BATCH_TAU_RATIO * rnea, color=colours["tau"], linestyle=":",
                         label=f"target for tau: {TARGET_BATCH_TAU_RATIO:g} × rnea per call")
            axis.set_xscale("log")
            axis.set_yscale("log")
            axis.set_xlabel("N states")
            axis.set_ylabel("µs per state")
            axis.set_title(f"{robot['name']} ({robot['dof']} joints)")
            axis.grid(True, which="both", alpha=0.3)
        for axis in list(axes.flat)[len(robots):]:
            axis.set_visible(False)
        handles, labels = axes.flat[0].get_legend_handles_labels()
        figure.legend(handles, labels, loc="lower center", ncol=4, fontsize=8)
        figure.suptitle(f"Batched time per state against N (solid: armdyn, one call on N states;"
                        f" dashed: Python loop over Pinocchio)\n{title}", fontsize=10)
        figure.tight_layout(rect=(0, 0.1, 1, 1))
        path = folder / PLOT_FILES[1]
        figure.savefig(path, dpi=110)
        plt.close(figure)
        written.append(path)
    return written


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
