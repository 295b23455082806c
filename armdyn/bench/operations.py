"""Arithmetic work of each compiled function, and the machine's limit for it.

* **Operations**: each straight-line C kernel's operations after common-subexpression
  elimination (SymEngine's ``count_ops`` of what the C function evaluates, as
  :func:`armdyn.codegen.derivative_source.operation_counts` counts them), plus the fixed C
  around them: τ assembled as M ddq + C dq + g where the derivation has no τ of its own
  (4 n² operations), forward dynamics' Cholesky factorisation and two triangular solves,
  and for ∂ddq the inverse from the factor (2 n³) and its two products (4 n³).
* **Peak**: the rate of simple double arithmetic of the machine, measured: a loop of
  independent chains of multiplications and of additions (scalar double, as the
  single-state kernels; compiled with armdyn's own flags, so without fused multiply-add),
  in operations per ns. A kernel's
  operations over its kernel-only time, as a fraction of that peak, is how far it is from its
  arithmetic limit; the kernel-only time still holds the call from Python (~0.1 µs) and the
  sines and cosines (one of each per joint, each counted as one operation but costing
  ~20-40), so the fraction is a lower bound on the kernel's efficiency; and ``count_ops``
  counts a subtraction as an addition and a negation (two operations where the machine does
  one), so a kernel rich in subtractions can show more than 100 %.
"""

from __future__ import annotations

import ctypes
import subprocess
import tempfile
import time
from pathlib import Path

from armdyn.compiled.c_extension import c_flags, compiler_command, link_flags
from armdyn.errors import BackendError, CompilationError

# Independent accumulators of the peak loop (half of them multiplied, half added to, as
# many as the 16 SSE registers hold beside the two constants): more than an add's and a
# multiply's latency times the arithmetic ports, so that the loop is bound by throughput.
CHAINS = 14
_PEAK_SOURCE = """\
double armdyn_peak(long iterations) {
    double a[%(chains)d];
    for (int k = 0; k < %(chains)d; ++k) a[k] = 1.0 + 1e-3 * k;
    const double m = 0.9999999, c = 1e-9;
    for (long i = 0; i < iterations; ++i) {
%(body)s
    }
    double s = 0.0;
    for (int k = 0; k < %(chains)d; ++k) s += a[k];
    return s;
}
"""


def quantity_operations(kernels: dict[str, int], dof: int) -> dict[str, int]:
    """Operations of each quantity's C function from its kernels' counts.

    Args:
        kernels: operations of the straight-line kernels (``M``, ``g``, ``C``, ``tau`` when
            the derivation has its own, ``ddq`` when forward dynamics is the articulated-body
            kernel; ``dtauM``, ``Mb``, ``MbD`` or ``dtau``, ``dg`` for the derivatives).
        dof: n.

    Returns:
        ``{quantity: operations}`` for M, C, g, tau, ddq (and tau_derivatives,
        ddq_derivatives, g_derivative when the derivative kernels are given).
    """
    n = dof
    M, C, g = kernels["M"], kernels["C"], kernels["g"]
    tau = kernels.get("tau", M + C + g + 4 * n * n)
    # Cholesky: per column j, 2 j for the diagonal, a square root, and 2 j + 1 below it.
    cholesky = sum(2 * j + 1 + (n - 1 - j) * (2 * j + 1) for j in range(n))
    solves = 2 * n * n
    solved = M + tau + n + cholesky + solves  # forward dynamics from M (the derivatives' too)
    counts = {"M": M, "C": C, "g": g, "tau": tau, "ddq": kernels.get("ddq", solved)}
    if "dtauM" in kernels and "dg" in kernels:
        counts["tau_derivatives"] = kernels["dtauM"]  # ∂τ/∂q, ∂τ/∂dq and M in one kernel
        counts["g_derivative"] = kernels["dg"]
        # M and the bias, ddq solved, ∂τ/∂q and ∂τ/∂dq there (one kernel in two phases, or
        # two), M⁻¹ (2 n³) and −M⁻¹ ∂τ (4 n³)
        fused = kernels.get("MbD") or kernels["Mb"] + kernels["dtau"]
        counts["ddq_derivatives"] = fused + n + cholesky + solves + 6 * n ** 3
    return counts


def peak_operations_per_ns(iterations: int = 500_000, repeats: int = 41) -> float:
    """Simple double arithmetic of the machine running it: operations per ns, best of ``repeats``.

    Many short loops (each ``iterations`` × 14 operations, under a millisecond), so that on a
    busy machine some run without being preempted.

    Raises:
        BackendError: no C compiler; CompilationError: it failed on the loop.
    """
    compiler = compiler_command()
    if compiler is None:
        raise BackendError("measuring the arithmetic peak needs a C compiler")
    body = "\n".join(f"        a[{k}] {'*' if k % 2 else '+'}= {'m' if k % 2 else 'c'};"
                     for k in range(CHAINS))
    with tempfile.TemporaryDirectory(prefix="armdyn-peak-") as folder:
        source, library = Path(folder) / "peak.c", Path(folder) / "peak.so"
        source.write_text(_PEAK_SOURCE % {"chains": CHAINS, "body": body})
        done = subprocess.run([*compiler, *c_flags(), *link_flags(), str(source), "-o",
                               str(library)], capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise CompilationError(f"the arithmetic peak loop did not compile: {done.stdout}"
                                   f"{done.stderr}"[:500], done.args, done.stdout + done.stderr)
        peak = ctypes.CDLL(str(library)).armdyn_peak
        peak.argtypes, peak.restype = [ctypes.c_long], ctypes.c_double
        best = float("inf")
        for _ in range(repeats):
            start = time.perf_counter()
            peak(iterations)
            best = min(best, time.perf_counter() - start)
    return CHAINS * iterations / (best * 1e9)


def fraction_of_peak(operations: int, kernel_us: float, peak_per_ns: float) -> float:
    """Operations per ns of a kernel (``kernel_us`` a call) over the peak rate."""
    return operations / (kernel_us * 1e3) / peak_per_ns
