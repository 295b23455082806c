"""The generated C kernels as a CPython extension: compiler discovery, parallel build, loading.

The kernels (scalar and two-state vector versions, :mod:`armdyn.codegen.c_source`) and the
Python wrapper (``wrapper.c``, :mod:`armdyn.codegen.extension_source`) are separate translation
units compiled in parallel, then linked into one extension module (the wrapper uses NumPy's C
API, against the headers of the NumPy it is built with). Batches are split over ``ARMDYN_THREADS``
threads (default: the machine's cores), a persistent pool that takes chunks of states as
its threads get a core.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shlex
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from armdyn.codegen.template import template_bytes
from armdyn.compiled.disk_cache import objects_folder, read_entry, store, write_meta
from armdyn.errors import BackendError, CompilationError, InputError

if TYPE_CHECKING:  # SymEngine (65 ms) behind these: only builds import them
    from armdyn.codegen.extension_source import ExtensionSource
    from armdyn.symbolic.equations import EquationsOfMotion
    from armdyn.symbolic.regressor import RegressorProgram

# gcc optimisation level, chosen by measurement (benchmarks/): on Panda's C kernel -O1
# compiles in about half the time of -O2 and runs within a few per cent of it; -O0 runs
# several times slower. No -ffast-math: it would reorder sums and cost accuracy.
C_FLAGS = ("-O1", "-fPIC", "-std=gnu11", "-fno-math-errno", "-pthread")
# The VEX encoding of the same scalar and two-lane instructions, where the processor has AVX:
# no other instructions (no FMA, no wider vectors), so results are bit for bit those of SSE2,
# yet Panda's derivative kernels ran 2.2x faster with it (1.72 -> 0.77 us; SSE2's
# two-operand forms cost that on this code on a Xeon of the Sapphire Rapids generation).
AVX_FLAGS = ("-mavx",)


def c_flags() -> tuple[str, ...]:
    """The extension's compiler flags: :data:`C_FLAGS`, with :data:`AVX_FLAGS` where there is AVX.

    AVX: an x86-64 Linux machine whose processor (and kernel) has it.

    Part of the cache key (:func:`wrapper_fingerprint`), so that a cache shared with a
    machine without AVX is never loaded there.
    """
    return C_FLAGS + (AVX_FLAGS if "avx" in _cpu_flags() else ())


# The derivative kernels' unit, with GCC: -O2 without its vectoriser of straight-line code
# (which slowed these kernels by a quarter), and fused multiply-add where the processor has it
# (one rounding instead of two: results differ from the other functions' in the last bits,
# well inside the derivatives' tolerances). Measured per state on the general 7-DoF arm:
# tau_derivatives 1.45 -> 0.72 us, ddq_derivatives 2.31 -> 1.96; Panda 0.57 -> 0.51, 1.12 ->
# 0.99; either alone gains under 5 %. Compile time +25 %.
DERIVATIVE_FLAGS = ("-O2", "-fno-tree-slp-vectorize")
FMA_FLAGS = ("-mfma",)


def fma_flags(compiler: list[str]) -> tuple[str, ...]:
    """:data:`FMA_FLAGS` with GCC on a processor that has fused multiply-add, else none."""
    return FMA_FLAGS if _is_gcc(tuple(compiler)) and {"avx", "fma"} <= _cpu_flags() else ()


def derivative_flags(compiler: list[str]) -> tuple[str, ...]:
    """Flags after :func:`c_flags` for the derivative kernels' unit (none but with GCC)."""
    if not _is_gcc(tuple(compiler)):
        return ()
    return DERIVATIVE_FLAGS + (FMA_FLAGS if {"avx", "fma"} <= _cpu_flags() else ())


@functools.cache
def _is_gcc(compiler: tuple) -> bool:
    try:
        done = subprocess.run([*compiler, "--version"], capture_output=True, text=True,
                              timeout=30, check=False)
    except (OSError, subprocess.SubprocessError):
        return False
    text = done.stdout.lower()
    named = "gcc" in text or "free software" in text
    return done.returncode == 0 and "clang" not in text and named


@functools.cache
def _cpu_flags() -> frozenset:
    """The processor's feature flags on x86-64 Linux (/proc/cpuinfo), else none."""
    linux = sys.platform.startswith("linux")
    if not linux or platform.machine().lower() not in ("x86_64", "amd64"):
        return frozenset()
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("flags"):
                    return frozenset(line.split(":", 1)[1].split())
    except OSError:
        pass
    return frozenset()


# Translation units of more lines than this (a general arm of ~25 joints and more) are compiled
# without dead-store elimination: the kernels keep every value in a workspace array read by
# later functions, so its stores are never dead, yet the passes took ~25 % of gcc's time
# (tree DSE and alias walking, general 30-joint arm); at 7 to 20 joints they make M and τ
# 1-5 % faster.
LARGE_UNIT_LINES = 10000
LARGE_UNIT_FLAGS = ("-fno-tree-dse", "-fno-dse")


def compiler_command() -> list[str] | None:
    """The C compiler as a command line, or None when there is none.

    ``CC`` split as a shell would (``ccache gcc``, ``gcc -m64``), else Python's configured
    compiler, else ``cc``/``gcc``/``clang`` on PATH.

    Raises:
        BackendError: ``CC`` is set but names no program on PATH (it is never replaced by
            another compiler).
    """
    cc = os.environ.get("CC", "")
    if cc.strip():
        try:
            words = shlex.split(cc)
        except ValueError as exc:
            raise BackendError(f"CC={cc!r} cannot be split into words ({exc}); give a "
                               "command such as 'gcc' or 'ccache gcc'") from None
        program = shutil.which(words[0])
        if program is None:
            raise BackendError(f"CC={cc!r}: {words[0]!r} is not a program on PATH; set CC to "
                               "an installed C compiler (gcc, clang) or unset it")
        return [program, *words[1:]]
    configured = (sysconfig.get_config_var("CC") or "").split(" ")[0]
    for candidate in (configured, "cc", "gcc", "clang"):
        found = shutil.which(candidate) if candidate else None
        if found:
            return [found]
    return None


def find_c_compiler() -> str | None:
    """The C compiler's program (see :func:`compiler_command`), or None if there is none."""
    try:
        command = compiler_command()
    except BackendError:
        return None
    return command[0] if command else None


def link_flags() -> list[str]:
    """The flags Python links its own extensions with.

    That is sysconfig's ``LDSHARED`` without its compiler: ``-shared`` on Linux, ``-bundle
    -undefined dynamic_lookup`` on macOS.
    """
    words = shlex.split(sysconfig.get_config_var("LDSHARED") or "")[1:]
    return [*(words or ["-shared"]), "-pthread"]


def batch_threads() -> int:
    """Threads for large batches: ``ARMDYN_THREADS``, default the machine's cores.

    Raises:
        InputError: ``ARMDYN_THREADS`` is not a whole number >= 1.
    """
    value = os.environ.get("ARMDYN_THREADS", "")
    if not value.strip():
        return max(1, os.cpu_count() or 1)
    try:
        count = int(value)
    except ValueError:
        count = 0
    if count < 1:
        raise InputError(f"ARMDYN_THREADS={value!r}: give a whole number >= 1 (or unset it "
                         "for one thread per core)")
    return count


@functools.cache
def wrapper_fingerprint() -> str:
    """A hash of ``wrapper.c``, the free flyer's part it includes, and the NumPy C-API generation.

    Part of the cache key of C builds, so that an entry built from another wrapper (or
    against NumPy 1's headers) is never loaded.
    """
    text = template_bytes("wrapper.c") + template_bytes("free_flyer.c")  # what it includes
    numpy_major = np.__version__.split(".")[0]
    flags = [*c_flags(), *DERIVATIVE_FLAGS, *("avx" in _cpu_flags(), "fma" in _cpu_flags())]
    return hashlib.sha256(text + f"|numpy {numpy_major}|{flags}".encode()).hexdigest()[:16]


def build_extension(derivation: EquationsOfMotion, folder: Path, module: str,
                    compiler: list[str]) -> Path:
    """Compile the kernels into the extension ``module`` in ``folder``; returns its path.

    Scalar kernels, two-state vector kernels and the wrapper are compiled in parallel, then
    linked (:func:`armdyn.codegen.extension_source.model_units`). A failure is reported once
    every compiler job has ended.

    Raises:
        CompilationError: the compiler or the linker failed.
    """
    from armdyn.codegen.extension_source import model_units  # SymEngine: 65 ms, builds only

    return compile_source(model_units(derivation, module), folder, compiler)


def build_derivative_extension(derivation: EquationsOfMotion, kernels: dict, folder: Path,
                               module: str, compiler: list[str]) -> Path:
    """Compile the derivative functions into the extension ``module`` in ``folder``.

    ``kernels`` are :func:`armdyn.symbolic.derivatives.derivative_outputs`; the module has
    the methods ``tau_derivatives``, ``ddq_derivatives``, ``g_derivative`` and ``Minv``
    (:mod:`armdyn.codegen.derivative_source`), with the calling convention of the model's.

    Raises:
        CompilationError: the compiler or the linker failed.
    """
    from armdyn.codegen.extension_source import derivative_units  # SymEngine (65 ms): builds

    flags = derivative_flags(compiler)
    # derivatives_x2.c with the same flags: a pair's bits are two states' bits
    return compile_source(derivative_units(derivation, kernels, module), folder, compiler,
                          {"derivatives.c": flags, "derivatives_x2.c": flags})


def build_regressor_extension(program: RegressorProgram, folder: Path, module: str,
                              compiler: list[str]) -> Path:
    """Compile the regressor Y of a :class:`~armdyn.symbolic.regressor.RegressorProgram`.

    The module has the method ``Y(q, dq, ddq, out)`` (out: n × width per state, row-major),
    with the calling convention of the model's kernels and their batch machinery.

    Raises:
        CompilationError: the compiler or the linker failed.
    """
    from armdyn.codegen.extension_source import regressor_units  # SymEngine (65 ms): builds

    return compile_source(regressor_units(program, module), folder, compiler)


def build_energy_extension(program: RegressorProgram, folder: Path, module: str,
                           compiler: list[str]) -> Path:
    """Compile the energy regressors of :func:`armdyn.symbolic.energy.derive_energy_regressors`.

    ``program``: derived with ``split=True``. The module has the methods ``T(q, dq, out)``
    (y_T) and ``V(q, out)`` (y_V), 10 n numbers per state each, with the calling convention
    of the model's kernels and their batch machinery.

    Raises:
        CompilationError: the compiler or the linker failed.
    """
    from armdyn.codegen.extension_source import energy_units  # SymEngine (65 ms): builds only

    return compile_source(energy_units(program, module), folder, compiler)


# The unit every extension has, the same text for each (wrapper.c): its object depends only on
# its configuration header (the model's size and family; the module's name is the same for
# every model), so it is compiled once per configuration and kept in the cache (objects/).
# It was 0.28 s of gcc's CPU in every build (planar 2R: half of it; UR5: a seventh).
SHARED_UNITS = ("wrapper.c",)


def compile_source(source: ExtensionSource, folder: Path, compiler: list[str],
                   extra: dict | None = None) -> Path:
    """Write the headers of ``source`` into ``folder``, then :func:`compile_units` its units.

    The object of :data:`SHARED_UNITS` comes from the cache when a build with the same
    text, headers, compiler and flags made it (:func:`copy_shared_object`).
    """
    for name, text in source.headers.items():
        (folder / name).write_text(text)
    return compile_units(source.units, folder, source.config.module, compiler, extra,
                         shared={name: source.headers for name in SHARED_UNITS})


def compile_units(units: dict[str, str], folder: Path, module: str, compiler: list[str],
                  extra: dict | None = None, shared: dict | None = None) -> Path:
    """Write, compile (in parallel) and link C translation units into the extension ``module``.

    ``extra``: flags after :func:`c_flags` for some units, ``{name: flags}``. ``shared``:
    units whose object is the same for every module compiled with the same text and these
    headers, ``{name: {header: text}}``: taken from the cache's ``objects/`` when there,
    else compiled and kept there.

    Raises:
        CompilationError: the compiler or the linker failed.
    """
    includes = [f"-I{sysconfig.get_paths()['include']}", f"-I{np.get_include()}"]
    commands, kept = [], []
    for name, text in units.items():
        source = folder / name
        source.write_text(text)
        large = LARGE_UNIT_FLAGS if text.count("\n") > LARGE_UNIT_LINES else ()
        flags = [*compiler, *c_flags(), *(extra or {}).get(name, ()), *large, *includes]
        target = source.with_suffix(".o")
        if shared and name in shared:
            key = object_key(flags, text, shared[name])
            if copy_shared_object(key, target):
                continue
            kept.append((key, target))
        commands.append([*flags, "-c", str(source), "-o", str(target)])
    _run_all(commands, "C compilation")
    for key, target in kept:
        keep_shared_object(key, target)
    target = folder / f"{module}{importlib.machinery.EXTENSION_SUFFIXES[0]}"
    _run_all([[*compiler, *link_flags(), *(str((folder / n).with_suffix(".o")) for n in units),
               "-o", str(target), "-lm"]], "linking")
    return target


def object_key(command: list[str], text: str, headers: dict[str, str]) -> str:
    """The cache key of a shared unit's object.

    Its text, its headers, the command (compiler, flags, include folders), and the NumPy and
    Python it is built against; as for the models' entries, not the compiler's version (C
    objects of one ABI link together).
    """
    document = [text, sorted(headers.items()), command, np.__version__, sys.version,
                sysconfig.get_platform()]
    return hashlib.sha256(repr(document).encode()).hexdigest()[:32]


def copy_shared_object(key: str, target: Path) -> bool:
    """Copy the kept object ``key`` to ``target``; False when the cache has none (or is off)."""
    root = objects_folder()
    if root is None:
        return False
    found = read_entry(root / key, lambda meta: meta.get("key") == key, lambda path: path)
    if found is None:
        return False
    try:
        shutil.copyfile(found, target)
    except OSError:
        return False
    return True


def keep_shared_object(key: str, built: Path) -> None:
    """Keep a shared unit's object in the cache (nothing when the cache is off or read-only)."""
    root = objects_folder()
    if root is None:
        return
    try:
        with tempfile.TemporaryDirectory(prefix=".armdyn-object-", dir=root) as scratch:
            folder = Path(scratch)
            shutil.copyfile(built, folder / "unit.o")
            write_meta(folder, folder / "unit.o", {"key": key})
            store(folder, root / key, {})
    except OSError:  # only a cache: the build goes on without keeping it
        pass


def _run_all(commands: list[list[str]], what: str) -> None:
    """Run the commands in parallel and wait for all of them; raise for the first failure.

    Each job runs in a process group of its own, so that an interrupt stops the compiler
    driver and the programs it started (cc1, as) alike, never leaving one running.
    """
    processes: list[subprocess.Popen] = []
    try:
        for command in commands:
            with _interrupts_held():  # Ctrl-C between the fork and the append would orphan it
                processes.append(subprocess.Popen(command, stdout=subprocess.PIPE,
                                                  stderr=subprocess.STDOUT, text=True,
                                                  start_new_session=True))
        outputs = [process.communicate()[0] for process in processes]
    finally:  # an interrupt or a failed start: stop the jobs already running, never orphan them
        for process in processes:
            if process.poll() is None:
                _kill_group(process)
    for command, process, output in zip(commands, processes, outputs):
        if process.returncode != 0:
            raise CompilationError(f"{what} failed: {_summary(output, process.returncode)}",
                                   command, output)


@contextlib.contextmanager
def _interrupts_held():
    """SIGINT held back (delivered on leaving) where the platform allows it."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _kill_group(process: subprocess.Popen) -> None:
    """Kill a job started by :func:`_run_all` and everything in its process group."""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError, AttributeError):  # gone, or no killpg
        process.kill()
    process.wait()


def _summary(output: str, status: int) -> str:
    """The first error line of a compiler's output, on one line."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    errors = [line for line in lines if "error" in line.lower()]
    line = (errors or lines or [f"exit status {status}"])[0]
    return line if len(line) <= 200 else line[:197] + "..."


def import_name(path: Path, module: str) -> str:
    """The name the extension ``module`` at ``path`` is imported as (unique per file).

    ``module`` in a package named after the file: the symbol CPython looks its
    initialisation up by is ``module``'s (the part after the last dot).
    CPython keeps the single-phase extensions it has loaded by file and name; loaded from
    that file again (a model's memo cleared, its cache entry read once more), the module is
    rebuilt into ``sys.modules[name]``. Were that name ``armdyn_model`` for every file, it
    would overwrite the functions of the model loaded last with this file's.
    """
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:20]
    return f"armdyn_file_{digest}.{module}"


def load_extension(path: Path, module: str) -> ModuleType:
    """Import the built extension at ``path`` and set its batch threads.

    It is imported under a name of its own file (:func:`import_name`, which says why).

    Raises:
        BackendError: ``path`` is not an extension module Python can load.
    """
    spec = importlib.util.spec_from_file_location(import_name(path, module), path)
    if spec is None or spec.loader is None:
        raise BackendError(f"{path}: not an extension module Python can load; delete the "
                           "cache entry (ARMDYN_CACHE_DIR) to rebuild it")
    extension = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(extension)
    extension.set_threads(batch_threads())
    return extension
