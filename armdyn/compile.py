"""Symbolic model → fast numeric functions, with shape checks and an on-disk cache.

Backends:

* ``"c"``: the generated C kernels (:mod:`armdyn.codegen`) compiled with the
  system C compiler into a small CPython extension that reads the input arrays'
  buffers directly and writes into a preallocated output (no per-call
  conversion), looping over a batch in C without the GIL.
* ``"numpy"``: the same straight-line program as vectorised NumPy code, when no
  C compiler is found (slower per call, no compilation).

The cache (``ARMDYN_CACHE_DIR``, default ``~/.cache/armdyn``; empty turns it off)
holds one folder per model, keyed by the chain's content (which the URDF bytes
and base/tip determine), the backend and the armdyn version. Entries are written
to a temporary folder and renamed into place, so concurrent builders never see a
half-written entry; an entry whose checksum or loading fails is rebuilt.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import uuid
import warnings
from pathlib import Path

import numpy as np

from . import __version__
from .chain import Chain
from .errors import ArmdynError, ArmdynWarning, InputError

# Bump when generated code changes, so old cache entries are not reused.
CODEGEN_VERSION = "2"
CACHE_FORMAT = 1
# gcc optimisation level, chosen by measurement (benchmarks/): on Panda's C kernel -O1
# compiles in about half the time of -O2 and runs within a few per cent of it; -O0 runs
# several times slower. No -ffast-math: it would reorder sums and cost accuracy.
C_FLAGS = ("-O1", "-fPIC", "-shared", "-std=gnu11", "-fno-math-errno")
BACKENDS = ("c", "numpy")
METHODS = ("fast", "christoffel")


def cache_dir() -> Path | None:
    """The cache folder, or None when ``ARMDYN_CACHE_DIR`` is set to the empty string."""
    value = os.environ.get("ARMDYN_CACHE_DIR")
    if value is not None:
        return Path(value) if value.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "armdyn"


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


def find_c_compiler() -> str | None:
    """``$CC``, else Python's configured compiler, else ``cc``/``gcc``/``clang`` on PATH."""
    candidates = [os.environ.get("CC"), (sysconfig.get_config_var("CC") or "").split(" ")[0],
                  "cc", "gcc", "clang"]
    for candidate in candidates:
        if candidate and shutil.which(candidate):
            return shutil.which(candidate)
    return None


class Dynamics:
    """Compiled M(q), C(q, dq), g(q), τ(q, dq, ddq) and forward dynamics of one arm.

    Every method takes one state (arrays of shape (n,)) or a batch (shape (N, n));
    q in rad (revolute, continuous) or m (prismatic), dq in rad/s or m/s, ddq in
    rad/s² or m/s², tau in N·m or N, all in ``joint_names`` order.

    Attributes:
        joint_names: coordinate order.
        dof: n.
        backend: ``"c"`` or ``"numpy"``.
        timings: seconds spent deriving, generating and compiling (0 when cached).
        from_cache: whether the compiled model came from the disk cache.
    """

    def __init__(self, chain: Chain, backend: str, kernels, timings: dict, from_cache: bool,
                 method: str = "fast"):
        self.chain = chain
        self.method = method
        self.joint_names = chain.joint_names
        self.dof = chain.dof
        self.backend = backend
        self.timings = timings
        self.from_cache = from_cache
        self._kernels = kernels
        self._symbolic = None
        self._single = (self.dof,)
        self._square = (self.dof, self.dof)

    # -- checks ----------------------------------------------------------------------------

    def _state(self, value, name: str):
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name} is not an array of numbers ({exc})") from None
        n = self.dof
        if array.ndim == 1 and array.shape[0] == n:
            return np.ascontiguousarray(array), ()
        if array.ndim == 2 and array.shape[1] == n:
            return np.ascontiguousarray(array), (array.shape[0],)
        raise InputError(f"{name} has shape {array.shape}; expected ({n},) or (N, {n}) for the "
                         f"joints {', '.join(self.joint_names)}")

    def _states(self, **arrays):
        checked, batch = [], None
        for name, value in arrays.items():
            array, shape = self._state(value, name)
            if batch is not None and shape != batch:
                first = next(iter(arrays))
                raise InputError(f"{name} has batch shape {shape} but {first} has {batch}; "
                                 "give them the same number of states")
            batch = shape
            checked.append(array)
        return checked, batch

    def _fail_non_finite(self, names, arrays, state):
        for name, array in zip(names, arrays):
            row = array.reshape(-1, self.dof)[state]
            if not np.all(np.isfinite(row)):
                where = f" (state {state})" if array.ndim == 2 else ""
                raise InputError(f"{name}{where} is not finite: {row.tolist()}")
        raise InputError(f"non-finite input at state {state}")

    def _run(self, kernel: str, shape: tuple, names: tuple, *values):
        # Fast path for the common call (one float64 state per argument): no conversions.
        if all(type(v) is np.ndarray and v.shape == self._single and v.dtype == np.float64
               and v.flags.c_contiguous for v in values):
            out = np.empty(shape)
            padded = values + (values[0],) * (3 - len(values))
            if self._kernels.run(kernel, padded[0], padded[1], padded[2], out) == 0:
                return out
        (checked, batch) = self._states(**dict(zip(names, values)))
        out = np.empty(batch + shape)
        padded = checked + [checked[0]] * (3 - len(checked))
        code = self._kernels.run(kernel, padded[0], padded[1], padded[2], out)
        if code > 0:
            self._fail_non_finite(list(names), checked, code - 1)
        if code < 0:
            raise ArmdynError(f"M(q) is not positive definite at state {-code - 1}: "
                              "forward dynamics undefined (is a body massless?)")
        return out

    # -- the dynamics ----------------------------------------------------------------------

    def M(self, q):
        """Mass matrix, shape (n, n) or (N, n, n), kg·m² (revolute) / kg (prismatic)."""
        return self._run("M", self._square, ("q",), q)

    def C(self, q, dq):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n); C(q, dq)·dq is the bias."""
        return self._run("C", self._square, ("q", "dq"), q, dq)

    def g(self, q):
        """Generalised gravity, shape (n,) or (N, n), N·m or N."""
        return self._run("g", self._single, ("q",), q)

    def tau(self, q, dq, ddq):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n)."""
        return self._run("tau", self._single, ("q", "dq", "ddq"), q, dq, ddq)

    def ddq(self, q, dq, tau):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n)."""
        return self._run("ddq", self._single, ("q", "dq", "tau"), q, dq, tau)

    @property
    def symbolic(self):
        """The model as SymPy matrices (:class:`armdyn.symbolic.SymbolicModel`)."""
        if self._symbolic is None:
            from .derive import derive
            from .symbolic import SymbolicModel

            self._symbolic = SymbolicModel(derive(self.chain))
        return self._symbolic

    def __repr__(self) -> str:
        return (f"Dynamics({self.chain.robot_name!r}, {self.dof} dof, backend={self.backend!r}, "
                f"method={self.method!r})")


# --------------------------------------------------------------------------- backends


class _NumpyKernels:
    """Runs the generated vectorised Python; same calling convention as the C module."""

    def __init__(self, source: str, dof: int):
        namespace: dict = {}
        exec(compile(source, "<armdyn generated>", "exec"), namespace)
        self.functions = {name: namespace[name] for name in ("M", "g", "C", "tau")
                          if name in namespace}
        self.dof = dof

    def _kernel(self, name, q, dq, ddq):
        n = self.dof
        columns = self.functions[name](q.T, dq.T, ddq.T)
        states = q.shape[0]
        return np.stack([np.broadcast_to(np.asarray(c, dtype=float), (states,)) for c in columns],
                        axis=-1)

    def _tau(self, q, dq, ddq):
        if "tau" in self.functions:
            return self._kernel("tau", q, dq, ddq)
        states, n = q.shape
        M = self._kernel("M", q, dq, ddq).reshape(states, n, n)
        C = self._kernel("C", q, dq, ddq).reshape(states, n, n)
        return (np.einsum("sij,sj->si", M, ddq) + np.einsum("sij,sj->si", C, dq)
                + self._kernel("g", q, dq, ddq))

    def run(self, name, q, dq, ddq, out):
        n = self.dof
        q2, dq2, ddq2 = (np.atleast_2d(a) for a in (q, dq, ddq))
        used = {"M": (q2,), "g": (q2,), "C": (q2, dq2), "tau": (q2, dq2, ddq2),
                "ddq": (q2, dq2, ddq2)}[name]
        finite = np.all(np.isfinite(np.stack(used)), axis=(0, 2))
        if not finite.all():
            return int(np.argmin(finite)) + 1
        states = q2.shape[0]
        if name in ("M", "C"):
            result = self._kernel(name, q2, dq2, ddq2).reshape(states, n, n)
        elif name == "g":
            result = self._kernel("g", q2, dq2, ddq2)
        else:
            if name == "tau":
                result = self._tau(q2, dq2, ddq2)
            else:
                M = self._kernel("M", q2, dq2, ddq2).reshape(states, n, n)
                bias = self._tau(q2, dq2, np.zeros_like(q2))
                try:
                    result = np.linalg.solve(M, (ddq2 - bias)[..., None])[..., 0]
                except np.linalg.LinAlgError:
                    return -1
        out[...] = result.reshape(out.shape)
        return 0


_C_WRAPPER = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

enum { DOF = @N@ };
typedef void (*kernel_fn)(const double *, const double *, const double *, double *);
typedef int (*solver_fn)(const double *, const double *, const double *, double *);

static int tau_adapter(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_tau(q, dq, ddq, out);
    return 0;
}
static int M_adapter(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_M(q, dq, ddq, out); return 0;
}
static int g_adapter(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_g(q, dq, ddq, out); return 0;
}
static int C_adapter(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_C(q, dq, ddq, out); return 0;
}

/* run(kernel, q, dq, ddq, out) -> 0 ok; 1 + s: state s has a non-finite input;
   -(1 + s): M not positive definite at state s. */
static PyObject *run(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 5) { PyErr_SetString(PyExc_TypeError, "run(kernel, q, dq, ddq, out)"); return NULL; }
    const char *name = PyUnicode_AsUTF8(args[0]);
    if (!name) return NULL;
    solver_fn fn; Py_ssize_t width; int inputs;
    if (!strcmp(name, "M")) { fn = M_adapter; width = DOF * DOF; inputs = 1; }
    else if (!strcmp(name, "g")) { fn = g_adapter; width = DOF; inputs = 1; }
    else if (!strcmp(name, "C")) { fn = C_adapter; width = DOF * DOF; inputs = 2; }
    else if (!strcmp(name, "tau")) { fn = tau_adapter; width = DOF; inputs = 3; }
    else if (!strcmp(name, "ddq")) { fn = armdyn_ddq; width = DOF; inputs = 3; }
    else { PyErr_Format(PyExc_ValueError, "unknown kernel %s", name); return NULL; }
    Py_buffer b[4];
    int got = 0;
    long long code = 0;
    PyObject *result = NULL;
    for (; got < 4; ++got) {
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (got == 3 ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(args[got + 1], &b[got], flags) < 0) goto done;
        if (b[got].itemsize != 8 || !b[got].format || strcmp(b[got].format, "d")) {
            ++got;
            PyErr_SetString(PyExc_TypeError, "float64 buffers expected");
            goto done;
        }
    }
    Py_ssize_t states = b[0].len / (8 * DOF);
    if (b[0].len != states * 8 * DOF || b[1].len != b[0].len || b[2].len != b[0].len
        || b[3].len != states * 8 * width) {
        PyErr_SetString(PyExc_ValueError, "buffer sizes do not match");
        goto done;
    }
    const double *q = b[0].buf, *dq = b[1].buf, *ddq = b[2].buf;
    double *out = b[3].buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t s = 0; s < states && code == 0; ++s) {
        for (int i = 0; i < DOF; ++i) {
            if (!isfinite(q[s * DOF + i]) || (inputs > 1 && !isfinite(dq[s * DOF + i]))
                || (inputs > 2 && !isfinite(ddq[s * DOF + i]))) {
                code = 1 + s;
                break;
            }
        }
        if (code) break;
        if (fn(q + s * DOF, dq + s * DOF, ddq + s * DOF, out + s * width)) code = -(1 + s);
    }
    Py_END_ALLOW_THREADS
    result = PyLong_FromLongLong(code);
done:
    for (int i = 0; i < got; ++i) PyBuffer_Release(&b[i]);
    return result;
}

static PyMethodDef methods[] = {
    {"run", (PyCFunction)(void (*)(void))run, METH_FASTCALL, "run(kernel, q, dq, ddq, out)"},
    {NULL, NULL, 0, NULL}};
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, methods};
PyMODINIT_FUNC PyInit_@MODULE@(void) { return PyModule_Create(&module); }
"""


def _build_c(derivation, folder: Path, module: str, compiler: str) -> Path:
    from .codegen import c_source

    source = c_source(derivation) + _C_WRAPPER.replace("@N@", str(derivation.chain.dof)).replace(
        "@MODULE@", module)
    source_path = folder / "model.c"
    source_path.write_text(source)
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    target = folder / f"{module}{suffix}"
    include = sysconfig.get_paths()["include"]
    command = [compiler, *C_FLAGS, f"-I{include}", str(source_path), "-o", str(target), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise ArmdynError(f"C compilation failed ({' '.join(command)}):\n{done.stderr[-2000:]}")
    return target


def _load_extension(path: Path, module: str):
    spec = importlib.util.spec_from_file_location(module, path)
    extension = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(extension)
    return extension


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class _Progress:
    """Tells a terminal user what is happening when a derivation takes over a second."""

    def __init__(self, what: str):
        self.what = what
        self.stage = "deriving"
        self.shown = False
        self._timer = None
        if sys.stderr is not None and hasattr(sys.stderr, "isatty") and sys.stderr.isatty():
            self._timer = threading.Timer(1.0, self._show)
            self._timer.daemon = True
            self._timer.start()

    def _show(self):
        self.shown = True
        print(f"armdyn: {self.what}: {self.stage}...", file=sys.stderr, flush=True)

    def set(self, stage: str):
        self.stage = stage
        if self.shown:
            self._show()

    def close(self):
        if self._timer is not None:
            self._timer.cancel()


_loaded: dict[str, object] = {}  # in-process: fingerprint+backend -> kernels


def _derivation(chain: Chain, method: str):
    if method == "fast":
        from .fast import derive_fast

        return derive_fast(chain)
    from .derive import derive

    return derive(chain)


def compile_dynamics(arm_or_chain, backend: str | None = None,
                     method: str = "fast") -> Dynamics:
    """Derive (or load from the cache) and compile the dynamics of an arm or chain.

    Args:
        backend: ``"c"``, ``"numpy"``, or None for C when a compiler is found.
        method: ``"fast"`` (default: M and g by the design's eqs. 2 and 16, the Christoffel
            C and τ organised through the Jacobians' time derivatives, :mod:`armdyn.fast`)
            or ``"christoffel"`` (C summed from Christoffel symbols of ∂M/∂q, eqs. 13-14,
            and τ = M ddq + C dq + g, as the design document writes it; slower).
    """
    chain = arm_or_chain if isinstance(arm_or_chain, Chain) else arm_or_chain.chain
    if backend is None:
        backend = "c" if find_c_compiler() else "numpy"
        if backend == "numpy":
            warnings.warn("no C compiler found (set CC, or install gcc): using the NumPy backend, "
                          "which is much slower per call", ArmdynWarning, stacklevel=3)
    if backend not in BACKENDS:
        raise ArmdynError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if method not in METHODS:
        raise ArmdynError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
    compiler = find_c_compiler() if backend == "c" else None
    if backend == "c" and compiler is None:
        raise ArmdynError("backend 'c' needs a C compiler: set CC or install gcc")

    key = hashlib.sha256(f"{chain_fingerprint(chain)}|{backend}|{method}|{__version__}|"
                         f"{CODEGEN_VERSION}|"
                         f"{sys.implementation.cache_tag}|{sysconfig.get_platform()}".encode()
                         ).hexdigest()
    if key in _loaded:
        return Dynamics(chain, backend, _loaded[key], {"derive": 0.0, "compile": 0.0}, True,
                        method)
    root = cache_dir()
    if root is not None:
        kernels = _from_cache(root / key, key, backend, chain.dof)
        if kernels is not None:
            _loaded[key] = kernels
            return Dynamics(chain, backend, kernels, {"derive": 0.0, "compile": 0.0}, True,
                            method)

    progress = _Progress(f"{chain.robot_name} ({chain.dof} joints)")
    try:
        start = time.perf_counter()
        derivation = _derivation(chain, method)
        derived = time.perf_counter()
        progress.set("generating and compiling code" if backend == "c" else "generating code")
        with tempfile.TemporaryDirectory(prefix="armdyn-build-",
                                         dir=_writable(root)) as scratch:
            folder = Path(scratch) / "entry"
            folder.mkdir()
            kernels = _build(derivation, folder, key, backend, compiler, chain)
            timings = {"derive": derived - start, "compile": time.perf_counter() - derived}
            if root is not None:
                _store(folder, root / key, timings)
    finally:
        progress.close()
    _loaded[key] = kernels
    return Dynamics(chain, backend, kernels, timings, False, method)


def _module_name(key: str) -> str:
    return f"armdyn_model_{key[:20]}"


def _build(derivation, folder: Path, key: str, backend: str, compiler, chain):
    if backend == "c":
        artifact = _build_c(derivation, folder, _module_name(key), compiler)
        kernels = _load_extension(artifact, _module_name(key))
    else:
        from .codegen import python_source

        artifact = folder / "model.py"
        artifact.write_text(python_source(derivation))
        kernels = _NumpyKernels(artifact.read_text(), chain.dof)
    meta = {"format": CACHE_FORMAT, "armdyn": __version__, "backend": backend,
            "dof": chain.dof, "joint_names": chain.joint_names, "artifact": artifact.name,
            "sha256": _file_sha256(artifact), "source": chain.source}
    (folder / "meta.json").write_text(json.dumps(meta, indent=1))
    return kernels


def _writable(root: Path | None) -> str | None:
    if root is None:
        return None
    try:
        root.mkdir(parents=True, exist_ok=True)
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


def _from_cache(entry: Path, key: str, backend: str, dof: int):
    """Kernels from a cache entry, or None (the entry is then removed) if it is unusable."""
    meta_path = entry / "meta.json"
    if not meta_path.exists():
        return None
    try:
        meta = json.loads(meta_path.read_text())
        artifact = entry / meta["artifact"]
        if (meta.get("format") != CACHE_FORMAT or meta.get("backend") != backend
                or meta.get("dof") != dof or _file_sha256(artifact) != meta["sha256"]):
            raise ValueError("stale or corrupt entry")
        if backend == "c":
            return _load_extension(artifact, _module_name(key))
        return _NumpyKernels(artifact.read_text(), dof)
    except Exception:  # any problem with an entry: rebuild, never trust it
        trash = entry.parent / f".trash.{entry.name}.{uuid.uuid4().hex}"
        try:
            os.replace(entry, trash)
            shutil.rmtree(trash, ignore_errors=True)
        except OSError:
            pass
        return None
