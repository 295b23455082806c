"""Chain → :class:`~armdyn.compiled.dynamics.Dynamics`: backend choice, memo and cache.

The memo is in-process, the cache on disk.

Backends (:data:`BACKENDS`):

* ``"c"``: the generated C kernels (:mod:`armdyn.compiled.c_source`) compiled with the
  system C compiler into a small CPython extension that reads the input arrays'
  buffers directly and writes into a preallocated output (no per-call
  conversion), looping over a batch in C without the GIL, split over
  ``ARMDYN_THREADS`` threads (:mod:`armdyn.compiled.c_extension`).
* ``"llvm"``: SymEngine's LLVM ``Lambdify`` of the expanded kernels, the fallback
  when no C compiler is found.
* ``"numpy"``: the same straight-line program as vectorised NumPy code, the last
  resort (slower per call, no compilation).

The cache (``ARMDYN_CACHE_DIR``, default ``~/.cache/armdyn``; empty turns it off)
holds one folder per model under ``models/``, keyed by the chain's content (which
the URDF bytes and base/tip determine), the backend, the method and the armdyn
version (parsed chains are under ``chains/``, see :mod:`armdyn.arm`). Entries are written
to a temporary folder and renamed into place, so concurrent builders never see a
half-written entry; an entry whose checksum or loading fails is rebuilt.
"""

from __future__ import annotations

import copyreg
import functools
import hashlib
import json
import os
import shutil
import sys
import sysconfig
import tempfile
import threading
import time
import uuid
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from armdyn._files import cache_dir
from armdyn._version import __version__
from armdyn.chain import Chain
from armdyn.compiled.array_kernels import LLVMKernels, NumpyKernels, have_llvm
from armdyn.compiled.c_extension import (
    batch_threads,  # noqa: F401 - tests reset threads with it
    build_derivative_extension,
    build_extension,
    build_regressor_extension,
    compiler_command,
    find_c_compiler,
    load_extension,
    wrapper_fingerprint,
)
from armdyn.compiled.derivative_kernels import ArrayDerivatives
from armdyn.compiled.dynamics import Dynamics, ParametricDynamics
from armdyn.compiled.regressor_kernels import ArrayRegressor
from armdyn.description import JointTerms, ParameterMap, ParameterSpace
from armdyn.errors import BackendError, CompilationError, FallbackWarning
from armdyn.methods import check_method

# Bump when generated code changes, so old cache entries are not reused.
CODEGEN_VERSION = "14"
CACHE_FORMAT = 1
BACKENDS = ("c", "llvm", "numpy")
# A build that takes longer than this (seconds) tells the progress hook what it is doing.
PROGRESS_AFTER = 1.0
# What a cache entry holds (Part.name): the model's kernels, the derivative functions, the
# regressor or the energy regressors (built apart, when first asked for, so that M, C, g and τ
# cost nothing more).
PARTS = ("model", "derivatives", "regressor", "energy")


def chain_fingerprint(chain: Chain) -> str:
    """A hash of every number and name the dynamics depend on."""
    digest = hashlib.sha256()

    def add(value):
        if isinstance(value, np.ndarray):
            digest.update(np.ascontiguousarray(value, dtype=float).tobytes())
        else:
            digest.update(repr(value).encode())
        digest.update(b"|")

    add(chain.base_rotation)
    add(chain.base_translation)
    add(chain.gravity)
    for joint, body in zip(chain.joints, chain.bodies):
        for value in (joint.name, joint.type, joint.origin_rotation, joint.origin_translation,
                      joint.axis, body.inertia.mass, body.inertia.com, body.inertia.inertia):
            add(value)
    return digest.hexdigest()


# -- progress --------------------------------------------------------------------------------


def _terminal(line: str) -> None:
    """The default progress hook: the line on stderr, when that is a terminal."""
    if _on_terminal():
        sys.stderr.write(line + "\n")
        sys.stderr.flush()


_progress_hook: Callable[[str], None] | None = _terminal


def set_progress(hook: Callable[[str], None] | None) -> None:
    """Where slow builds report what they are doing (``"armdyn: ur5 (6 joints): deriving..."``).

    Args:
        hook: called with one line of text (from a timer thread); None turns progress off.
            The default writes to stderr when it is a terminal.
    """
    global _progress_hook
    _progress_hook = hook


class _Progress:
    """Tells the progress hook what is happening when a build takes over a second."""

    def __init__(self, what: str):
        self.what = what
        self.stage = "deriving"
        self.shown = False
        self._hook = _progress_hook
        self._timer = None
        if self._hook is not None and (self._hook is not _terminal or _on_terminal()):
            self._timer = threading.Timer(PROGRESS_AFTER, self._show)
            self._timer.daemon = True
            self._timer.start()

    def _show(self):
        self.shown = True
        self._hook(f"armdyn: {self.what}: {self.stage}...")

    def set(self, stage: str):
        self.stage = stage
        if self.shown:
            self._show()

    def close(self):
        if self._timer is not None:
            self._timer.cancel()


def _on_terminal() -> bool:
    stream = sys.stderr
    return stream is not None and hasattr(stream, "isatty") and stream.isatty()


# -- backend choice --------------------------------------------------------------------------

_loaded: dict[str, object] = {}  # in-process: cache key -> kernels
_locks: dict[str, threading.Lock] = {}  # cache key -> the lock its builders take in turn
_locks_guard = threading.Lock()


def _have_llvm() -> bool:
    return have_llvm()


class Part(NamedTuple):
    """What a cache entry holds: the model, its derivative functions, or the regressor Y.

    Attributes:
        name: ``"model"``, ``"derivatives"`` or ``"regressor"`` (the last two built apart,
            when first asked for, so that M, C, g and τ cost nothing more).
        terms: the model's :class:`~armdyn.urdf.joint_terms.JointTerms` (of the model and of
            its derivatives), or the regressor's
            (joint columns, kinds of :data:`armdyn.urdf.joint_terms.REGRESSOR_COLUMNS`;
            the indices of the columns kept, or None for all).
    """

    name: str = "model"
    terms: object = None


MODEL = Part()


def _derivation(chain: Chain, method: str, space=None, parameters=None, part: Part = MODEL):
    # deferred: SymEngine's import costs ~65 ms
    from armdyn.symbolic.energy import derive_energy_regressors
    from armdyn.symbolic.equations import derive
    from armdyn.symbolic.regressor import derive_regressor

    if part.name == "energy":
        return derive_energy_regressors(chain)
    if part.name == "regressor":
        columns, keep = part.terms
        return derive_regressor(chain, columns, keep)
    return derive(chain, method, space, parameters, joint_terms=part.terms)


def _fallback() -> str:
    return "llvm" if _have_llvm() else "numpy"


def _warn_fallback(problem: str, backend: str, stacklevel: int = 4) -> None:
    engine = "SymEngine's LLVM" if backend == "llvm" else "NumPy"
    warnings.warn(f"{problem}: using the {backend} backend ({engine}), which is slower per call",
                  FallbackWarning, stacklevel=stacklevel)


def _compiler_problem() -> str | None:
    """Why the C backend cannot be used, or None when it can."""
    try:
        compiler_command()
    except BackendError as exc:
        return str(exc)
    return None if find_c_compiler() else "no C compiler found (set CC, or install gcc)"


def _choose_backend(backend: str | None, method: str) -> str:
    """The backend to use; raises :class:`BackendError` for one that cannot be used."""
    check_method(method)  # InputError (exit 2), as derive's
    if backend is None:
        problem = _compiler_problem()
        if problem is None:
            return "c"
        _warn_fallback(problem, _fallback())
        return _fallback()
    if backend not in BACKENDS:
        raise BackendError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "c" and (compiler_command() is None or find_c_compiler() is None):
        raise BackendError("backend 'c' needs a C compiler: set CC or install gcc")
    if backend == "llvm" and not _have_llvm():
        raise BackendError("backend 'llvm' needs a SymEngine built with LLVM")
    return backend


def compile_dynamics(chain: Chain, backend: str | None = None, method: str = "fast",
                     space: ParameterSpace | None = None, parameters=(),
                     joint_terms: JointTerms | None = None) -> Dynamics:
    """Derive (or load from the cache) and compile the dynamics of a chain.

    Threads asking for the same model at once build it once. The result pickles as
    (chain, backend, method) and is loaded again, from the cache or by a new build, when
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
        InputError: unknown method (as :func:`armdyn.symbolic.equations.derive`).
        CompilationError: ``backend="c"`` and the C compiler or linker failed.
    """
    chosen = _choose_backend(backend, method)
    if parameters and not isinstance(parameters, ParameterMap):
        parameters = ParameterMap.of_names(space, parameters)
    parameters = parameters or None
    part = Part("model", joint_terms or None)
    key = _cache_key(chain, chosen, method, space, parameters, part)
    with _lock_of(key):
        try:
            kernels, timings, from_cache = _kernels(chain, chosen, method, key, space, parameters,
                                                    part)
        except CompilationError as exc:
            if backend is not None:
                raise
            problem = str(exc)
        else:
            regressor = functools.partial(regressor_kernels, chain, chosen)
            derivatives = functools.partial(_derivatives, chain, chosen, method, part.terms,
                                            space, parameters)
            if parameters:
                return ParametricDynamics(chain, chosen, kernels, timings, from_cache, method,
                                          space, parameters, joint_terms=part.terms,
                                          regressor=regressor, derivatives=derivatives)
            return Dynamics(chain, chosen, kernels, timings, from_cache, method,
                            joint_terms=part.terms, regressor=regressor,
                            energy=functools.partial(energy_kernels, chain, chosen),
                            derivatives=derivatives)
    _warn_fallback(problem, _fallback(), stacklevel=3)
    return compile_dynamics(chain, _fallback(), method, space, parameters, joint_terms)


def _reduce_dynamics(dynamics: Dynamics):
    """Pickle a Dynamics as the arguments that load it again."""
    return compile_dynamics, (dynamics.chain, dynamics.backend, dynamics.method,
                              getattr(dynamics, "space", None),
                              getattr(dynamics, "parameter_map", None), dynamics.joint_terms)


copyreg.pickle(Dynamics, _reduce_dynamics)
copyreg.pickle(ParametricDynamics, _reduce_dynamics)


def _derivatives(chain: Chain, backend: str, method: str, joint_terms=None, space=None,
                 parameters=None):
    """(kernels, seconds) of the derivative functions: from the memo, the cache, or a build.

    With ``parameters`` (and their ``space``), those of the parametric model, taking p.
    """
    part = Part("derivatives", joint_terms)
    key = _cache_key(chain, backend, method, space, parameters, part)
    with _lock_of(key):
        kernels, timings, _ = _kernels(chain, backend, method, key, space, parameters, part)
    return kernels, timings["derive"] + timings["compile"]


def regressor_kernels(chain: Chain, backend: str, columns=(), keep=None):
    """(kernels, seconds) of the regressor Y with these joint columns: memo, cache or build.

    The kernels have ``Y(q, dq, ddq, out)`` with the calling convention of a
    :class:`~armdyn.compiled.array_kernels.KernelSet` (out: n × width per state); ``keep``:
    the indices of the columns computed, in order (None: all).
    """
    part = Part("regressor", (tuple(columns), None if keep is None else tuple(keep)))
    key = _cache_key(chain, backend, "fast", part=part)
    with _lock_of(key):
        kernels, timings, _ = _kernels(chain, backend, "fast", key, part=part)
    return kernels, timings["derive"] + timings["compile"]


def energy_kernels(chain: Chain, backend: str):
    """(kernels, seconds) of the energy regressors [y_T, y_V]: memo, cache or build.

    The kernels have ``Y(q, dq, ddq, out)`` (out: 20 n numbers per state, y_T then y_V;
    :mod:`armdyn.symbolic.energy`).
    """
    part = Part("energy")
    key = _cache_key(chain, backend, "fast", part=part)
    with _lock_of(key):
        kernels, timings, _ = _kernels(chain, backend, "fast", key, part=part)
    return kernels, timings["derive"] + timings["compile"]


def _lock_of(key: str) -> threading.Lock:
    with _locks_guard:
        return _locks.setdefault(key, threading.Lock())


def _kernels(chain: Chain, backend: str, method: str, key: str, space=None, parameters=None,
             part: Part = MODEL):
    """(kernels, timings, from_cache): from the memo, the disk cache, or a new build."""
    if key in _loaded:
        return _loaded[key], {"derive": 0.0, "compile": 0.0}, True
    root = cache_dir() / "models" if cache_dir() is not None and backend != "llvm" else None
    count = len(parameters.inputs) if parameters else 0
    kernels = (_from_cache(root / key, key, backend, chain.dof, count, part.name)
               if root is not None else None)
    if kernels is not None:
        timings, from_cache = {"derive": 0.0, "compile": 0.0}, True
    elif backend == "llvm":  # not cached on disk: it builds in well under a second
        start = time.perf_counter()
        derivation = _derivation(chain, method, space, parameters, part)
        derived = time.perf_counter()
        kernels = _loaded_kernels(derivation, part.name)
        timings = {"derive": derived - start, "compile": time.perf_counter() - derived}
        from_cache = False
    else:
        (kernels, timings), from_cache = _build_and_store(chain, backend, method, key, root,
                                                          space, parameters, part), False
    _loaded[key] = kernels
    return kernels, timings, from_cache


def _cache_key(chain: Chain, backend: str, method: str, space=None, parameters=None,
               part: Part = MODEL) -> str:
    text = (f"{chain_fingerprint(chain)}|{backend}|{method}|{__version__}|{CODEGEN_VERSION}|"
            f"{sys.implementation.cache_tag}|{sysconfig.get_platform()}")
    if backend == "c":  # the wrapper (and NumPy's C API) the extension was built with
        text += f"|{wrapper_fingerprint()}"
    if part != MODEL:  # the derivatives, the regressor, or a model with joint terms
        text += f"|{part.name}" + (f"|{part.terms!r}" if part.terms else "")
    if parameters:
        # The names; the links one by one (the parametric model folds them again); what the
        # chain does not hold: inertial frames, locked joints' axes.
        extra = [list(parameters.inputs), [list(e) for e in parameters.expressions],
                 [[_part_key(part) for part in body.parts] for body in chain.bodies],
                 sorted((k, v.tolist()) for k, v in space.inertial_rotations.items()),
                 sorted((k, v.type, v.axis.tolist()) for k, v in space.locked.items())]
        text += "|" + json.dumps(extra)
    return hashlib.sha256(text.encode()).hexdigest()


def _part_key(part) -> list:
    """A link of a body as plain data (floats exact through repr)."""
    own = part.inertia
    return [part.link, part.joint, part.parent, repr(part.origin_rotation.tolist()),
            repr(part.origin_translation.tolist()), repr(float(own.mass)),
            repr(own.com.tolist()), repr(own.inertia.tolist())]


# -- building and the disk cache -------------------------------------------------------------


def _build_and_store(chain: Chain, backend: str, method: str, key: str, root: Path | None,
                     space=None, parameters=None, part: Part = MODEL):
    """Derive, generate and compile in a scratch folder, then publish it into the cache."""
    progress = _Progress(f"{chain.robot_name} ({chain.dof} joints)")
    try:
        start = time.perf_counter()
        derivation = _derivation(chain, method, space, parameters, part)
        derived = time.perf_counter()
        progress.set("generating and compiling code" if backend == "c" else "generating code")
        with tempfile.TemporaryDirectory(prefix="armdyn-build-",
                                         dir=_writable(root)) as scratch:
            folder = Path(scratch) / "entry"
            folder.mkdir()
            kernels = _build(derivation, folder, key, backend, chain, part.name)
            timings = {"derive": derived - start, "compile": time.perf_counter() - derived}
            if root is not None:
                _store(folder, root / key, timings)
    finally:
        progress.close()
    return kernels, timings


def _module_name(key: str) -> str:
    return f"armdyn_model_{key[:20]}"


def _derivative_outputs(derivation, backend: str) -> dict:
    # SymEngine (65 ms), imported by the derivation: builds only.
    from armdyn.symbolic.derivatives import derivative_outputs

    # C has the kernel of M, the bias and ∂τ in two phases; array code evaluates them apart.
    return derivative_outputs(derivation, fused=backend == "c")


def _build(derivation, folder: Path, key: str, backend: str, chain: Chain,
           part: str = "model"):
    exprs = _derivative_outputs(derivation, backend) if part == "derivatives" else None
    if backend == "c":
        module = _module_name(key)
        if part == "derivatives":
            artifact = build_derivative_extension(derivation, exprs, folder, module,
                                                  compiler_command())
        else:
            build = build_extension if part == "model" else build_regressor_extension
            artifact = build(derivation, folder, module, compiler_command())
    else:
        from armdyn.compiled.c_source import python_source  # SymEngine: 65 ms, builds only

        artifact = folder / "model.py"
        artifact.write_text(python_source(derivation, exprs))
    kernels = _load(artifact, key, backend, chain.dof, len(derivation.parameters), part)
    meta = {"format": CACHE_FORMAT, "armdyn": __version__, "backend": backend, "part": part,
            "dof": chain.dof, "joint_names": chain.joint_names, "artifact": artifact.name,
            "parameters": list(derivation.parameter_names),
            "sha256": _file_sha256(artifact), "source": chain.source}
    (folder / "meta.json").write_text(json.dumps(meta, indent=1))
    return kernels


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _writable(root: Path | None) -> str | None:
    """``root`` when a build folder can be made in it, else None (the system's temp folder)."""
    if root is None:
        return None
    try:
        root.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=".armdyn-probe-", dir=root)
        os.rmdir(probe)
        return str(root)
    except OSError:
        return None


def _store(folder: Path, entry: Path, timings: dict) -> None:
    """Move a finished build into the cache atomically; a concurrent winner is kept."""
    meta_path = folder / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["timings"] = timings
    meta_path.write_text(json.dumps(meta, indent=1))
    staged = entry.parent / f".{entry.name}.{uuid.uuid4().hex}"
    try:
        shutil.copytree(folder, staged)
        os.replace(staged, entry) if not entry.exists() else shutil.rmtree(staged)
    except OSError:
        # Another process renamed its identical entry first, or the cache is read-only.
        shutil.rmtree(staged, ignore_errors=True)


def _load(artifact: Path, key: str, backend: str, dof: int, count: int, part: str):
    """The kernels of a built artifact (an extension module, or generated NumPy code)."""
    if backend == "c":
        return load_extension(artifact, _module_name(key))
    return _array_kernels(NumpyKernels(artifact.read_text(), dof, count), part)


def _array_kernels(kernels, part: str):
    """Array kernels as the part's kernel set (derivatives, regressor: their own wrapper)."""
    if part == "derivatives":
        return ArrayDerivatives(kernels)
    return kernels if part == "model" else ArrayRegressor(kernels)


def _loaded_kernels(derivation, part: str):
    """The LLVM kernels of a derivation, as the part's kernel set."""
    exprs = _derivative_outputs(derivation, "llvm") if part == "derivatives" else None
    return _array_kernels(LLVMKernels(derivation, exprs), part)


def _from_cache(entry: Path, key: str, backend: str, dof: int, count: int = 0,
                part: str = "model"):
    """Kernels from a cache entry, or None (the entry is then evicted) if it is unusable."""
    meta_path = entry / "meta.json"
    if not meta_path.exists():
        return None
    try:
        meta = json.loads(meta_path.read_text())
        artifact = entry / meta["artifact"]
        if (meta.get("format") != CACHE_FORMAT or meta.get("backend") != backend
                or meta.get("dof") != dof or len(meta.get("parameters", ())) != count
                or meta.get("part", "model") != part
                or _file_sha256(artifact) != meta["sha256"]):
            raise ValueError("stale or corrupt entry")
        return _load(artifact, key, backend, dof, count, part)
    except Exception:  # any problem with an entry: rebuild, never trust it
        _evict(entry)
        return None


def _evict(entry: Path) -> None:
    """Remove a cache entry (renamed away first, so no reader sees it half-deleted)."""
    trash = entry.parent / f".trash.{entry.name}.{uuid.uuid4().hex}"
    try:
        os.replace(entry, trash)
        shutil.rmtree(trash, ignore_errors=True)
    except OSError:
        pass
