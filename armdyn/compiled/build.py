"""Chain → :class:`~armdyn.compiled.dynamics.Dynamics`: kernels from the memo, the cache or a build.

A :class:`~armdyn.compiled.request.BuildRequest` names the kernels; :func:`load_kernels` finds
them in the in-process memo, else in the disk cache (:mod:`armdyn.compiled.disk_cache`), else
derives, generates and compiles them (:mod:`armdyn.compiled.artifacts`) and publishes them
into the cache. Threads asking for the same kernels at once build them once (a lock per key),
and so do processes (the cache entry's lock). The backend is chosen by
:mod:`armdyn.compiled.backend_choice`; slow builds say what they do
(:mod:`armdyn.compiled.progress`).
"""

from __future__ import annotations

import tempfile
import threading
import time
from pathlib import Path

from armdyn.chain import Chain, refuse_floating
from armdyn.compiled import artifacts, backend_choice
from armdyn.compiled.disk_cache import entry_lock, models_folder, read_entry, store, writable
from armdyn.compiled.dynamics import Dynamics, ParametricDynamics
from armdyn.compiled.mimic import MimicDynamics
from armdyn.compiled.progress import Progress
from armdyn.compiled.regressors import Regressors
from armdyn.compiled.request import BuildRequest
from armdyn.description import JointTerms, ParameterMap, ParameterSpace
from armdyn.errors import CompilationError, InputError

_loaded: dict[str, object] = {}  # in-process: cache key -> kernels
_locks: dict[str, threading.Lock] = {}  # cache key -> the lock its builders take in turn
_locks_guard = threading.Lock()


def compile_dynamics(chain: Chain, backend: str | None = None, method: str = "fast",
                     space: ParameterSpace | None = None, parameters=(),
                     joint_terms: JointTerms | None = None,
                     ) -> Dynamics | ParametricDynamics | MimicDynamics:
    """Derive (or load from the cache) and compile the dynamics of a chain.

    A chain with mimic joints gets a :class:`~armdyn.compiled.mimic.MimicDynamics` on the
    model of its independent joints (the cached model of the same robot loaded with
    ``mimic=False``).

    Threads and processes asking for the same model at once build it once. The result
    pickles as its build request and is loaded again, from the cache or by a new build, when
    unpickled (so it crosses to ``multiprocessing`` workers started with ``spawn``).

    Args:
        chain: the chain (``arm.chain``).
        backend: ``"c"``, ``"llvm"``, ``"numpy"``, or None for C when a compiler is found,
            else LLVM when SymEngine has it, else NumPy (with a :class:`FallbackWarning`; a C
            build that fails falls back the same way).
        method: ``"fast"`` (default: M and g by the Jacobian sums M = Σ (m Jvᵀ Jv + Jωᵀ I Jω)
            and g = −Σ m Jvᵀ g, the Christoffel C and τ organised through the Jacobians' time
            derivatives, :mod:`armdyn.symbolic.recursive`) or ``"christoffel"`` (C summed from
            Christoffel symbols of ∂M/∂q and τ = M ddq + C dq + g; slower to derive).
        space: the chain's parameters (:func:`armdyn.urdf.parameters.parameter_space`), needed
            with ``parameters``.
        parameters: names of ``space`` kept as symbols, or a
            :class:`~armdyn.urdf.parameter_map.ParameterMap` (a parameter file): the result
            is a :class:`~armdyn.compiled.dynamics.ParametricDynamics` whose functions take
            them as ``p``. Empty (default): every number is the URDF's.
        joint_terms: armature, viscous and Coulomb friction in the model
            (:class:`~armdyn.urdf.joint_terms.JointTerms`); None: rigid bodies only.

    Raises:
        BackendError: unknown backend, or no compiler / LLVM for the one asked.
        InputError: unknown method (as :func:`armdyn.symbolic.equations.derive`);
            ``parameters`` without ``space``.
        CompilationError: ``backend="c"`` and the C compiler or linker failed.
    """
    refuse_floating(chain, "compile_dynamics (arm.dynamics() builds a floating base's model)")
    if chain.mimic:
        if parameters or joint_terms:
            raise InputError("mimic joints: no parametric model and no joint terms yet; load "
                             "the arm with mimic=False for parameters= or joint_terms=")
        return MimicDynamics(chain, compile_dynamics(chain.independent(), backend, method))
    chosen = backend_choice.choose_backend(backend, method)
    if parameters:
        parameters, space = ParameterMap.chosen(parameters, space, "compile_dynamics: parameters=")
    request = BuildRequest(chain, chosen, method, "model", joint_terms or None,
                           space if parameters else None, parameters or None)
    try:
        return open_model(request)
    except CompilationError as exc:
        if backend is not None:
            raise
        backend_choice.warn_fallback(str(exc), backend_choice.fallback(), stacklevel=3)
    return compile_dynamics(chain, backend_choice.fallback(), method, space, parameters,
                            joint_terms)


def open_model(request: BuildRequest) -> Dynamics | ParametricDynamics:
    """The compiled model of a request (its part ``"model"``); how a Dynamics unpickles."""
    kernels, timings, from_cache = load_kernels(request)
    model = ParametricDynamics if request.parameters else Dynamics
    return model(request, kernels, LOADER, timings, from_cache)


def open_regressors(chain: Chain, backend: str | None = None) -> Regressors:
    """The regressors of a chain alone, without compiling its M, C, g and τ.

    Raises:
        BackendError: as for :func:`compile_dynamics`.
    """
    return Regressors(BuildRequest(chain, backend_choice.choose_backend(backend)), LOADER)


def load_part(request: BuildRequest):
    """(kernels, seconds to build them) of a request: the loader the models are given."""
    kernels, timings, _ = load_kernels(request)
    return kernels, timings["derive"] + timings["compile"]


class _Loader:
    """The loader models get (:class:`~armdyn.compiled.families.Loader`); one, by name."""

    def __call__(self, request: BuildRequest) -> tuple:
        return load_part(request)

    def model(self, request: BuildRequest):
        return open_model(request)

    def __reduce__(self):
        return "LOADER"  # pickled by reference: the module's one instance


LOADER = _Loader()


def _lock_of(key: str) -> threading.Lock:
    with _locks_guard:
        return _locks.setdefault(key, threading.Lock())


def load_kernels(request: BuildRequest):
    """(kernels, timings, from_cache): from the memo, the disk cache, or a new build."""
    key = request.key
    with _lock_of(key):
        if key in _loaded:
            return _loaded[key], {"derive": 0.0, "compile": 0.0}, True
        kernels, timings, from_cache = _find_or_build(request)
        _loaded[key] = kernels
    return kernels, timings, from_cache


def _find_or_build(request: BuildRequest):
    """Kernels not in the memo: from the disk (waiting for a process building them), or built."""
    if request.backend == "llvm":  # not cached on disk: it builds in well under a second
        start = time.perf_counter()
        program = artifacts.derivation(request)
        derived = time.perf_counter()
        kernels = artifacts.llvm_kernels(request, program)
        return kernels, {"derive": derived - start, "compile": time.perf_counter() - derived}, False
    root = models_folder()
    cached = _read(root, request)
    if cached is None:
        progress = Progress(request.describe())
        try:
            with entry_lock(root, request.key,
                            on_wait=lambda: progress.set("waiting for another process "
                                                         "building it")):
                cached = _read(root, request)  # built by that process meanwhile?
                if cached is None:
                    return (*_build_and_store(request, root, progress), False)
        finally:
            progress.close()
    return cached, {"derive": 0.0, "compile": 0.0}, True


def _read(root: Path | None, request: BuildRequest):
    if root is None:
        return None
    return read_entry(root / request.key, lambda meta: artifacts.entry_matches(request, meta),
                      lambda artifact: artifacts.load_artifact(request, artifact))


def _build_and_store(request: BuildRequest, root: Path | None, progress: Progress):
    """Derive, generate and compile in a scratch folder, then publish it into the cache."""
    progress.set("deriving")
    start = time.perf_counter()
    program = artifacts.derivation(request)
    derived = time.perf_counter()
    progress.set("generating and compiling code" if request.backend == "c"
                 else "generating code")
    with tempfile.TemporaryDirectory(prefix="armdyn-build-", dir=writable(root)) as scratch:
        folder = Path(scratch) / "entry"
        folder.mkdir()
        kernels = artifacts.build_artifact(request, program, folder)
        timings = {"derive": derived - start, "compile": time.perf_counter() - derived}
        if root is not None and writable(root):
            store(folder, root / request.key, timings)
    return kernels, timings
