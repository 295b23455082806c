"""Symbolic model → fast numeric functions, with shape checks and an on-disk cache.

Backends:

* ``"c"``: the generated C kernels (:mod:`armdyn.codegen`) compiled with the
  system C compiler into a small CPython extension that reads the input arrays'
  buffers directly and writes into a preallocated output (no per-call
  conversion), looping over a batch in C without the GIL, split over
  ``ARMDYN_THREADS`` threads.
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

from armdyn import __version__
from armdyn._files import cache_dir
from armdyn.chain import Chain
from armdyn.errors import ArmdynError, ArmdynWarning, InputError

# Bump when generated code changes, so old cache entries are not reused.
CODEGEN_VERSION = "8"
CACHE_FORMAT = 1
# gcc optimisation level, chosen by measurement (benchmarks/): on Panda's C kernel -O1
# compiles in about half the time of -O2 and runs within a few per cent of it; -O0 runs
# several times slower. No -ffast-math: it would reorder sums and cost accuracy.
C_FLAGS = ("-O1", "-fPIC", "-std=gnu11", "-fno-math-errno", "-pthread")
LINK_FLAGS = ("-shared", "-pthread")
BACKENDS = ("c", "llvm", "numpy")
# Batches evaluate two states per kernel call in GCC vector types (SSE2 on x86-64).
VECTOR_LANES = True
# A build that takes longer than this (seconds) tells a terminal user what it is doing.
PROGRESS_AFTER = 1.0
METHODS = ("fast", "christoffel")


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
        if np.iscomplexobj(value):
            raise InputError(f"{name} is complex; give real numbers (rad, m)")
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
        """The checked path: any array-like input, with errors that say what is wrong."""
        (checked, batch) = self._states(**dict(zip(names, values)))
        out = np.empty(batch + shape)
        code = getattr(self._kernels, kernel)(*checked, out)
        if code is None:  # pragma: no cover - _states made the buffers right
            raise ArmdynError(f"internal error: kernel {kernel} refused checked buffers")
        if code > 0:
            self._fail_non_finite(list(names), checked, code - 1)
        if code < 0:
            raise ArmdynError(f"M(q) is not positive definite at state {-code - 1}: "
                              "forward dynamics undefined (is a body massless?)")
        return out

    # -- the dynamics ----------------------------------------------------------------------
    # Each method first tries the kernel directly on a 1-D float64 array (the kernel checks
    # sizes and dtype itself and answers 0 only when all is right), so that a single call
    # costs little more than the arithmetic; anything else takes the checked path.

    def M(self, q):
        """Mass matrix, shape (n, n) or (N, n, n), kg·m² (revolute) / kg (prismatic)."""
        if type(q) is np.ndarray and q.ndim == 1:
            out = np.empty(self._square)
            if self._kernels.M(q, out) == 0:
                return out
        return self._run("M", self._square, ("q",), q)

    def C(self, q, dq):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n); C(q, dq)·dq is the bias."""
        if type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray and dq.ndim == 1:
            out = np.empty(self._square)
            if self._kernels.C(q, dq, out) == 0:
                return out
        return self._run("C", self._square, ("q", "dq"), q, dq)

    def g(self, q):
        """Generalised gravity, shape (n,) or (N, n), N·m or N."""
        if type(q) is np.ndarray and q.ndim == 1:
            out = np.empty(self._single)
            if self._kernels.g(q, out) == 0:
                return out
        return self._run("g", self._single, ("q",), q)

    def tau(self, q, dq, ddq):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n)."""
        if (type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray and dq.ndim == 1
                and type(ddq) is np.ndarray and ddq.ndim == 1):
            out = np.empty(self._single)
            if self._kernels.tau(q, dq, ddq, out) == 0:
                return out
        return self._run("tau", self._single, ("q", "dq", "ddq"), q, dq, ddq)

    def ddq(self, q, dq, tau):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n)."""
        if (type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray and dq.ndim == 1
                and type(tau) is np.ndarray and tau.ndim == 1):
            out = np.empty(self._single)
            if self._kernels.ddq(q, dq, tau, out) == 0:
                return out
        return self._run("ddq", self._single, ("q", "dq", "tau"), q, dq, tau)

    @property
    def symbolic(self):
        """The model as SymPy matrices (:class:`armdyn.symbolic.SymbolicModel`)."""
        if self._symbolic is None:
            from armdyn.symbolic.equations import derive
            from armdyn.symbolic.sympy_view import SymbolicModel

            self._symbolic = SymbolicModel(derive(self.chain, "christoffel"))
        return self._symbolic

    def __repr__(self) -> str:
        return (f"Dynamics({self.chain.robot_name!r}, {self.dof} dof, backend={self.backend!r}, "
                f"method={self.method!r})")


# --------------------------------------------------------------------------- backends


class _ArrayKernels:
    """Kernels evaluated by array code, with the C module's calling convention; subclasses
    give ``_kernel(name, q, dq, ddq) -> (N, width)`` for M, g, C (and τ if derived)."""

    def _tau(self, q, dq, ddq):
        if "tau" in self.functions:
            return self._kernel("tau", q, dq, ddq)
        states, n = q.shape
        M = self._kernel("M", q, dq, ddq).reshape(states, n, n)
        C = self._kernel("C", q, dq, ddq).reshape(states, n, n)
        return (np.einsum("sij,sj->si", M, ddq) + np.einsum("sij,sj->si", C, dq)
                + self._kernel("g", q, dq, ddq))

    def _call(self, name, inputs, out):
        n = self.dof
        if any(a.dtype != np.float64 or a.shape[-1:] != (n,) or a.shape != inputs[0].shape
               for a in inputs):
            return None
        arrays = [np.atleast_2d(a) for a in inputs]
        finite = np.all(np.isfinite(np.stack(arrays)), axis=(0, 2))
        if not finite.all():
            return int(np.argmin(finite)) + 1
        q2 = arrays[0]
        dq2 = arrays[1] if len(arrays) > 1 else q2
        ddq2 = arrays[2] if len(arrays) > 2 else q2
        states = q2.shape[0]
        if name in ("M", "C"):
            result = self._kernel(name, q2, dq2, ddq2).reshape(states, n, n)
        elif name == "g":
            result = self._kernel("g", q2, dq2, ddq2)
        elif name == "tau":
            result = self._tau(q2, dq2, ddq2)
        else:
            M = self._kernel("M", q2, dq2, ddq2).reshape(states, n, n)
            bias = self._tau(q2, dq2, np.zeros_like(q2))
            try:
                result = np.linalg.solve(M, (ddq2 - bias)[..., None])[..., 0]
            except np.linalg.LinAlgError:
                return -1
        if out.size != result.size:
            return None
        out[...] = result.reshape(out.shape)
        return 0

    def M(self, q, out):
        return self._call("M", (q,), out)

    def g(self, q, out):
        return self._call("g", (q,), out)

    def C(self, q, dq, out):
        return self._call("C", (q, dq), out)

    def tau(self, q, dq, ddq, out):
        return self._call("tau", (q, dq, ddq), out)

    def ddq(self, q, dq, tau, out):
        return self._call("ddq", (q, dq, tau), out)


class _LLVMKernels(_ArrayKernels):
    """SymEngine's LLVM ``Lambdify`` of the fully expanded kernels (no C compiler needed).

    Same calling convention as the C module; not cached on disk (it builds in well under
    a second for 6-7 joints).
    """

    def __init__(self, derivation):
        import symengine as se

        from armdyn.compiled.c_source import outputs

        inputs = list(derivation.q) + list(derivation.dq) + list(derivation.ddq)
        self.functions = {}
        for name, exprs in outputs(derivation).items():
            exprs = [derivation.program.expand(e) for e in exprs]
            self.functions[name] = se.Lambdify(inputs, exprs, backend="llvm", cse=True)
        self.dof = derivation.chain.dof

    def _kernel(self, name, q, dq, ddq):
        values = self.functions[name](np.concatenate([q, dq, ddq], axis=1))
        return np.asarray(values, dtype=float).reshape(q.shape[0], -1)


class _NumpyKernels(_ArrayKernels):
    """Runs the generated vectorised Python; same calling convention as the C module."""

    def __init__(self, source: str, dof: int):
        namespace: dict = {}
        exec(compile(source, "<armdyn generated>", "exec"), namespace)
        self.functions = {name: namespace[name] for name in ("M", "g", "C", "tau")
                          if name in namespace}
        self.dof = dof

    def _kernel(self, name, q, dq, ddq):
        columns = self.functions[name](q.T, dq.T, ddq.T)
        states = q.shape[0]
        return np.stack([np.broadcast_to(np.asarray(c, dtype=float), (states,)) for c in columns],
                        axis=-1)


_C_WRAPPER = r"""
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <pthread.h>
#include <string.h>

enum { DOF = @N@ };
/* Batches of at least this many states are split over threads (measured on UR5: starting
   a thread costs about as much as 300 states). */
enum { PARALLEL_MIN = 512, MAX_THREADS = 64 };
static int threads = 1;

typedef int (*kernel_fn)(const double *, const double *, const double *, double *);

static int M_k(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_M(q, dq, ddq, out); return 0;
}
static int g_k(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_g(q, dq, ddq, out); return 0;
}
static int C_k(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_C(q, dq, ddq, out); return 0;
}
static int tau_k(const double *q, const double *dq, const double *ddq, double *out) {
    armdyn_tau(q, dq, ddq, out); return 0;
}
/* Two states at once, where the kernel has a vector version (@X2@). */
#define PAIR(name) \
    static int name##_k2(const double *q, const double *dq, const double *ddq, double *out) { \
        armdyn_##name##_x2(q, dq, ddq, out); return 0; }
@PAIRS@

typedef struct {
    kernel_fn fn, fn2;
    int inputs;
    Py_ssize_t width, begin, end;
    const double *in[3];
    double *out;
    long long code; /* 0, or 1 + s (non-finite input at state s), or -(1 + s) (M not PD) */
} job_t;

static void *work(void *arg) {
    job_t *job = arg;
    for (Py_ssize_t s = job->begin; s < job->end;) {
        Py_ssize_t step = job->fn2 && s + 1 < job->end ? 2 : 1;
        for (Py_ssize_t t = s; t < s + step; ++t)
            for (int a = 0; a < job->inputs; ++a)
                for (int i = 0; i < DOF; ++i)
                    if (!isfinite(job->in[a][t * DOF + i])) { job->code = 1 + t; return NULL; }
        const double *q = job->in[0] + s * DOF;
        const double *dq = job->inputs > 1 ? job->in[1] + s * DOF : q;
        const double *ddq = job->inputs > 2 ? job->in[2] + s * DOF : q;
        if ((step == 2 ? job->fn2 : job->fn)(q, dq, ddq, job->out + s * job->width)) {
            job->code = -(1 + s);
            return NULL;
        }
        s += step;
    }
    return NULL;
}

/* kernel(in..., out) -> 0 ok; 1 + s: non-finite input at state s; -(1 + s): M not
   positive definite at state s; None: the buffers are not float64, C-contiguous, of
   matching sizes (the caller then checks them itself and says what is wrong). */
static PyObject *call(kernel_fn fn, kernel_fn fn2, int inputs, Py_ssize_t width,
                      PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != inputs + 1) {
        PyErr_SetString(PyExc_TypeError, "wrong number of arguments");
        return NULL;
    }
    Py_buffer b[4];
    int got = 0, ok = 1;
    for (; got <= inputs; ++got) {
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (got == inputs ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(args[got], &b[got], flags) < 0) { PyErr_Clear(); ok = 0; break; }
        if (b[got].itemsize != 8 || !b[got].format || strcmp(b[got].format, "d")) {
            ++got; ok = 0; break;
        }
    }
    Py_ssize_t states = ok ? b[0].len / (8 * DOF) : 0;
    if (ok) {
        if (b[0].len != states * 8 * DOF || b[inputs].len != states * 8 * width) ok = 0;
        for (int a = 1; a < inputs; ++a) if (b[a].len != b[0].len) ok = 0;
    }
    long long code = 0;
    if (ok) {
        int count = states >= PARALLEL_MIN ? threads : 1;
        if (count > states) count = (int)states;
        if (count < 1) count = 1;
        job_t jobs[MAX_THREADS];
        pthread_t ids[MAX_THREADS];
        int started[MAX_THREADS] = {0};
        Py_BEGIN_ALLOW_THREADS
        for (int t = 0; t < count; ++t) {
            job_t *job = &jobs[t];
            job->fn = fn; job->fn2 = fn2; job->inputs = inputs; job->width = width; job->code = 0;
            job->begin = states * t / count; job->end = states * (t + 1) / count;
            for (int a = 0; a < inputs; ++a) job->in[a] = b[a].buf;
            job->out = b[inputs].buf;
            if (t > 0) started[t] = pthread_create(&ids[t], NULL, work, job) == 0;
        }
        for (int t = 1; t < count; ++t) if (!started[t]) work(&jobs[t]);
        work(&jobs[0]);
        for (int t = 1; t < count; ++t) if (started[t]) pthread_join(ids[t], NULL);
        Py_END_ALLOW_THREADS
        /* Report the failure at the earliest state (chunks are in order). */
        for (int t = 0; t < count && !code; ++t) code = jobs[t].code;
    }
    for (int i = 0; i < got; ++i) PyBuffer_Release(&b[i]);
    if (!ok) Py_RETURN_NONE;
    return PyLong_FromLongLong(code);
}

static PyObject *py_M(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(M_k, @M2@, 1, DOF * DOF, args, n);
}
static PyObject *py_g(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(g_k, @g2@, 1, DOF, args, n);
}
static PyObject *py_C(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(C_k, @C2@, 2, DOF * DOF, args, n);
}
static PyObject *py_tau(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(tau_k, @tau2@, 3, DOF, args, n);
}
static PyObject *py_ddq(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(armdyn_ddq, NULL, 3, DOF, args, n);
}
static PyObject *py_set_threads(PyObject *self, PyObject *arg) {
    (void)self;
    long value = PyLong_AsLong(arg);
    if (value == -1 && PyErr_Occurred()) return NULL;
    threads = value < 1 ? 1 : value > MAX_THREADS ? MAX_THREADS : (int)value;
    Py_RETURN_NONE;
}

#define FAST(name, doc) {#name, (PyCFunction)(void (*)(void))py_##name, METH_FASTCALL, doc}
static PyMethodDef methods[] = {
    FAST(M, "M(q, out)"), FAST(g, "g(q, out)"), FAST(C, "C(q, dq, out)"),
    FAST(tau, "tau(q, dq, ddq, out)"), FAST(ddq, "ddq(q, dq, tau, out)"),
    {"set_threads", py_set_threads, METH_O, "threads for batches"},
    {NULL, NULL, 0, NULL}};
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, methods};
PyMODINIT_FUNC PyInit_@MODULE@(void) { return PyModule_Create(&module); }
"""


def batch_threads() -> int:
    """Threads for large batches: ``ARMDYN_THREADS``, default the machine's cores."""
    value = os.environ.get("ARMDYN_THREADS", "")
    try:
        return max(1, int(value)) if value.strip() else max(1, os.cpu_count() or 1)
    except ValueError:
        raise ArmdynError(f"ARMDYN_THREADS={value!r}: give a whole number >= 1") from None


def _build_c(derivation, folder: Path, module: str, compiler: str) -> Path:
    """Compile the kernels into the extension: scalar kernels, two-state vector kernels and
    the Python wrapper are separate translation units compiled in parallel, then linked."""
    from armdyn.compiled.c_source import KERNELS, c_sources, outputs

    paired = list(outputs(derivation)) if VECTOR_LANES else []
    wrapper = _C_WRAPPER.replace("@N@", str(derivation.chain.dof)).replace("@MODULE@", module)
    wrapper = wrapper.replace("@X2@", ", ".join(paired) or "none")
    wrapper = wrapper.replace("@PAIRS@", "\n".join(f"PAIR({name})" for name in paired))
    for name in ("M", "g", "C", "tau"):
        wrapper = wrapper.replace(f"@{name}2@", f"{name}_k2" if name in paired else "NULL")
    signature = "(const double *q, const double *dq, const double *ddq, double *out);"
    prototypes = [f"void armdyn_{name}{signature}" for name in (*KERNELS, "tau")]
    prototypes += [f"void armdyn_{name}_x2{signature}" for name in paired]
    prototypes.append("int armdyn_ddq(const double *q, const double *dq, const double *tau, "
                      "double *out);")
    wrapper = wrapper.replace("#include <Python.h>\n", "#include <Python.h>\n#include <math.h>\n"
                              + "\n".join(prototypes) + "\n", 1)
    scalar, vector = c_sources(derivation, vector=bool(paired))
    units = {"kernels.c": scalar, "wrapper.c": wrapper}
    if paired:
        units["kernels_x2.c"] = vector
    include = sysconfig.get_paths()["include"]
    jobs = []
    for name, text in units.items():
        source = folder / name
        source.write_text(text)
        command = [compiler, *C_FLAGS, f"-I{include}", "-c", str(source), "-o",
                   str(source.with_suffix(".o"))]
        jobs.append((command, subprocess.Popen(command, stdout=subprocess.PIPE,
                                               stderr=subprocess.PIPE, text=True)))
    target = folder / f"{module}{importlib.machinery.EXTENSION_SUFFIXES[0]}"
    link = [compiler, *LINK_FLAGS, *(str((folder / n).with_suffix(".o")) for n in units),
            "-o", str(target), "-lm"]
    for command, process in jobs:
        _, errors = process.communicate()
        if process.returncode != 0:
            raise ArmdynError(f"C compilation failed ({' '.join(command)}):\n{errors[-2000:]}")
    done = subprocess.run(link, capture_output=True, text=True)
    if done.returncode != 0:
        raise ArmdynError(f"linking failed ({' '.join(link)}):\n{done.stderr[-2000:]}")
    return target


def _load_extension(path: Path, module: str):
    spec = importlib.util.spec_from_file_location(module, path)
    extension = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(extension)
    extension.set_threads(batch_threads())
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
            self._timer = threading.Timer(PROGRESS_AFTER, self._show)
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


def _have_llvm() -> bool:
    import symengine

    return bool(getattr(symengine, "have_llvm", False))


def _derivation(chain: Chain, method: str):
    from armdyn.symbolic.equations import derive  # deferred: SymEngine, only when building

    return derive(chain, method)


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
        backend = "c" if find_c_compiler() else "llvm" if _have_llvm() else "numpy"
        if backend != "c":
            warnings.warn(f"no C compiler found (set CC, or install gcc): using the {backend} "
                          "backend (" + ("SymEngine's LLVM" if backend == "llvm" else "NumPy")
                          + "), which is slower per call", ArmdynWarning, stacklevel=3)
    if backend not in BACKENDS:
        raise ArmdynError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if method not in METHODS:
        raise ArmdynError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
    compiler = find_c_compiler() if backend == "c" else None
    if backend == "c" and compiler is None:
        raise ArmdynError("backend 'c' needs a C compiler: set CC or install gcc")
    if backend == "llvm":
        if not _have_llvm():
            raise ArmdynError("backend 'llvm' needs a SymEngine built with LLVM")
        start = time.perf_counter()
        derivation = _derivation(chain, method)
        derived = time.perf_counter()
        kernels = _LLVMKernels(derivation)
        return Dynamics(chain, backend, kernels, {"derive": derived - start,
                                                  "compile": time.perf_counter() - derived},
                        False, method)

    key = hashlib.sha256(f"{chain_fingerprint(chain)}|{backend}|{method}|{__version__}|"
                         f"{CODEGEN_VERSION}|"
                         f"{sys.implementation.cache_tag}|{sysconfig.get_platform()}".encode()
                         ).hexdigest()
    if key in _loaded:
        return Dynamics(chain, backend, _loaded[key], {"derive": 0.0, "compile": 0.0}, True,
                        method)
    root = cache_dir() / "models" if cache_dir() is not None else None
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
        from armdyn.compiled.c_source import python_source

        artifact = folder / "model.py"
        artifact.write_text(python_source(derivation))
        kernels = _NumpyKernels(artifact.read_text(), chain.dof)
    meta = {"format": CACHE_FORMAT, "armdyn": __version__, "backend": backend,
            "dof": chain.dof, "joint_names": chain.joint_names, "artifact": artifact.name,
            "sha256": _file_sha256(artifact), "source": chain.source}
    (folder / "meta.json").write_text(json.dumps(meta, indent=1))
    return kernels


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
