"""The derivative kernels as C source: ∂τ/∂q, ∂τ/∂dq, ∂g/∂q, M⁻¹ and ∂ddq/∂(q, dq, τ).

The straight-line kernels (``dtauM`` for ∂τ/∂q, ∂τ/∂dq and M; ``Mb`` for M and the bias
τ(q, dq, 0); ``MbD``, M and the bias, then ∂τ/∂q and ∂τ/∂dq in two phases; ``dg``) come
from :func:`armdyn.symbolic.derivatives.derivative_outputs` through the same generators as
the model's (:func:`armdyn.compiled.c_source.c_kernel_variants`,
:func:`~armdyn.compiled.c_source.c_two_phase_kernel`); the rest is fixed C: a Cholesky
factorisation M = L Lᵀ, M⁻¹ from it, and ∂ddq/∂x = −M⁻¹ ∂τ/∂x at ddq = M⁻¹ (τ − τ(q, dq, 0)).
``tau_derivatives`` is one kernel; ``ddq_derivatives`` runs ``MbD`` with the solve for ddq
between its phases; ``Minv`` takes M from ``Mb`` (the same M to round-off).

Four public functions, each ``int <prefix><name>(const double *q, const double *dq,
const double *x, double *out)`` (a parametric model's with ``const double *p`` before
``out``) returning 0, or 1 when M is not positive definite:

* ``tau_derivatives(q, dq, ddq, out[3 n²])``: ∂τ/∂q, ∂τ/∂dq, M, each row-major;
* ``ddq_derivatives(q, dq, tau, out[3 n²])``: ∂ddq/∂q, ∂ddq/∂dq, M⁻¹;
* ``g_derivative(q, -, -, out[n²])``: ∂g/∂q;
* ``Minv(q, -, -, out[n²])``: M⁻¹.
"""

from __future__ import annotations

from armdyn.compiled.c_source import (
    P_ARGUMENT,
    PREPARED_MARK,
    VECTOR_PRELUDE,
    c_kernel_variants,
    c_two_phase_kernel,
    kernel_operations,
    kernel_statements,
    operations,
    parameter_plan,
    prepare_source,
)

# The public derivative functions, in the order of their Python methods.
DERIVATIVE_FUNCTIONS = ("tau_derivatives", "ddq_derivatives", "g_derivative", "Minv")
# Kernels with a two-state vector version in the extension -> the function that is all of it
# (the others solve with M between kernels, state by state).
PAIRED = {"dtauM": "tau_derivatives", "dg": "g_derivative"}


# The loops of M⁻¹ and of −M⁻¹ ∂τ are sums of independent rows: GCC vectorises them when
# asked (the extension is -O1), with the same sums in the same order, so the same bits;
# Panda's ddq_derivatives 1.43 -> 1.09 us. Not in an export, compiled with the user's flags.
VECTORISED = """\
#if defined(__GNUC__) && !defined(__clang__)
#define ARMDYN_VECTORISED __attribute__((optimize("O2", "tree-vectorize")))
#else
#define ARMDYN_VECTORISED
#endif
"""


def c_derivative_source(derivation, kernels: dict, prefix: str = "armdyn_",
                        storage: str = "") -> str:
    """C99 source of the derivative functions (``kernels`` from ``derivative_outputs``).

    The straight-line kernels are ``static`` (named ``<prefix>d_<kernel>``); the four public
    functions get ``storage``. A parametric model's functions take its prepared parameters
    ``const double *p`` before ``out``, from ``<prefix>prepare(p, e)`` (written here too,
    with :data:`~armdyn.compiled.c_source.PREPARED_MARK`), as its model's kernels do.
    """
    return c_derivative_sources(derivation, kernels, prefix, storage)[0]


def c_derivative_sources(derivation, kernels: dict, prefix: str = "armdyn_",
                         storage: str = "", vectorised: bool = False) -> tuple[str, str]:
    """C99 source of the derivative functions (``kernels`` from ``derivative_outputs``).

    The straight-line kernels are ``static`` (named ``<prefix>d_<kernel>``); the four public
    functions get ``storage``. A parametric model's functions take its prepared parameters
    ``const double *p`` before ``out``, from ``<prefix>prepare(p, e)`` (written here too,
    with :data:`~armdyn.compiled.c_source.PREPARED_MARK`), as its model's kernels do.
    ``vectorised`` (for the extension): the loops of M⁻¹ and the products are compiled
    vectorised by GCC (:data:`VECTORISED`), and a second translation unit is returned with
    ``<prefix>tau_derivatives_x2`` and ``<prefix>g_derivative_x2`` (:data:`PAIRED`), two
    consecutive states at once in GCC vector types (the model's two-state kernels' way), from
    the same elimination of common subexpressions as the scalar kernels; else the second is
    "".
    """
    parts = ["#include <math.h>\n"] + ([VECTORISED] if vectorised else [])
    plan = None
    if derivation.parameters:
        plan = parameter_plan(derivation, kernels)
        parts.append(PREPARED_MARK.format(plan.size))
        parts.append(prepare_source(derivation, plan, prefix, storage))
    n = derivation.chain.dof
    parametric = bool(derivation.parameters)
    paired = ["#include <math.h>\n", VECTOR_PRELUDE]
    for name, exprs in kernels.items():
        if name == "MbD":  # M and the bias, then ∂τ/∂q and ∂τ/∂dq at the ddq solved
            parts.append(c_two_phase_kernel(derivation, name, exprs, n * n + n, f"{prefix}d_",
                                            plan))
            continue
        if vectorised and name in PAIRED:
            variants = c_kernel_variants(derivation, name, f"{prefix}d_", "static ", (2,),
                                         exprs=exprs, plan=plan)
            paired += [variants[2], _paired_functions(name, len(exprs), n, prefix, storage,
                                                      plan.size if plan else 0)]
        else:
            parts.append(c_kernel_variants(derivation, name, f"{prefix}d_", "static ",
                                           exprs=exprs, plan=plan)[1])
    single = "" if vectorised else _C_SINGLE
    glue = ((single + _C_GLUE).replace("@N@", str(derivation.chain.dof))
            .replace("@P@", P_ARGUMENT if parametric else "")
            .replace("@p@", "p, " if parametric else "")
            .replace("armdyn_", prefix))
    if not vectorised:
        glue = glue.replace("ARMDYN_VECTORISED ", "")
    parts.append(glue.replace("\nint ", f"\n{storage}int "))
    return "\n".join(parts), "\n".join(paired) if vectorised else ""


def operation_counts(derivation, kernels: dict) -> dict[str, int]:
    """Arithmetic operations of each kernel after common-subexpression elimination.

    The model's kernels (:func:`armdyn.compiled.c_source.kernel_operations`: M, g, C, τ when
    it is its own, ddq when forward dynamics is a kernel of its own) and the derivative
    kernels (``dtauM``, ``Mb``, ``dtau``, ``dg``: see the module).
    """
    counts = kernel_operations(derivation)
    for name in kernels:
        counts[name] = operations(*kernel_statements(derivation, name, kernels[name]))
    return counts


def _paired_functions(kernel: str, width: int, n: int, prefix: str, storage: str,
                      prepared: int) -> str:
    """C of ``<function>_x2`` (two states) and ``<function>`` (one) of a :data:`PAIRED` kernel.

    ``width``: the kernel's outputs a state. Two states are the two-lane kernel's lanes; one
    state is both lanes, so that a batch's rows are a single call's results bit for bit (GCC
    contracts the multiply-adds of scalar and of vector code apart, not always alike).
    """
    function, p = f"{prefix}{PAIRED[kernel]}", P_ARGUMENT if prepared else ""
    lanes = "p2" if prepared else ""
    copy_p = (f"    double p2[2 * {prepared}];\n    for (int i = 0; i < {prepared}; ++i) "
              f"p2[i] = p2[{prepared} + i] = p[i];\n" if prepared else "")
    return f"""\
{storage}int {function}_x2(const double *q, const double *dq, const double *ddq, {p}double *out) {{
    {prefix}d_{kernel}_x2(q, dq, ddq, {"p, " if prepared else ""}out);
    return 0;
}}

{storage}int {function}(const double *q, const double *dq, const double *ddq, {p}double *out) {{
    double q2[2 * {n}], dq2[2 * {n}], ddq2[2 * {n}], out2[2 * {width}];
{copy_p}    for (int i = 0; i < {n}; ++i) {{
        q2[i] = q2[{n} + i] = q[i];
        dq2[i] = dq2[{n} + i] = dq[i];
        ddq2[i] = ddq2[{n} + i] = ddq[i];
    }}
    {prefix}d_{kernel}_x2(q2, dq2, ddq2, {lanes + ", " if prepared else ""}out2);
    for (int k = 0; k < {width}; ++k) out[k] = out2[k];
    return 0;
}}
"""


# Without two-lane kernels (an export): the functions that are one kernel each.
_C_SINGLE = """
int armdyn_tau_derivatives(const double *q, const double *dq, const double *ddq, @P@double *out) {
    armdyn_d_dtauM(q, dq, ddq, @p@out);
    return 0;
}

int armdyn_g_derivative(const double *q, const double *dq, const double *ddq, @P@double *out) {
    (void)dq; (void)ddq;
    armdyn_d_dg(q, q, q, @p@out);
    return 0;
}

"""

# Cholesky, inverse and the products of forward dynamics' derivatives (n = @N@).
_C_GLUE = """\
enum { armdyn_dn = @N@ };

/* M = L L^T in place (lower triangle), with 1 / L_jj on the diagonal (so that solving
   multiplies instead of dividing); 0, or 1 when M is not positive definite. */
static int armdyn_d_cholesky(double *m) {
    const int n = armdyn_dn;
    for (int j = 0; j < n; ++j) {
        double d = m[j * n + j];
        for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
        if (!(d > 0.0)) return 1;
        d = 1.0 / sqrt(d);
        m[j * n + j] = d;
        for (int i = j + 1; i < n; ++i) {
            double s = m[i * n + j];
            for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
            m[i * n + j] = s * d;
        }
    }
    return 0;
}

/* x = (L L^T)^-1 x in place (l from armdyn_d_cholesky). */
static void armdyn_d_solve(const double *l, double *x) {
    const int n = armdyn_dn;
    for (int i = 0; i < n; ++i) {
        double s = x[i];
        for (int k = 0; k < i; ++k) s -= l[i * n + k] * x[k];
        x[i] = s * l[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = x[i];
        for (int k = i + 1; k < n; ++k) s -= l[k * n + i] * x[k];
        x[i] = s * l[i * n + i];
    }
}

/* M^-1 (row-major) from its Cholesky factor: L Y = I, then L^T X = Y, a row at a time for
   every column at once (independent sums, where a column at a time is one chain of
   dependent operations; each entry is summed in the same order either way). Y is lower
   triangular: Y_ic = 0 for c > i. */
static ARMDYN_VECTORISED void armdyn_d_inverse(const double *l, double *out) {
    const int n = armdyn_dn;
    for (int i = 0; i < n; ++i) {
        for (int c = 0; c <= i; ++c) {
            double s = i == c ? 1.0 : 0.0;
            for (int k = c; k < i; ++k) s -= l[i * n + k] * out[k * n + c];
            out[i * n + c] = s * l[i * n + i];
        }
        for (int c = i + 1; c < n; ++c) out[i * n + c] = 0.0;
    }
    for (int i = n - 1; i >= 0; --i)
        for (int c = 0; c < n; ++c) {
            double s = out[i * n + c];
            for (int k = i + 1; k < n; ++k) s -= l[k * n + i] * out[k * n + c];
            out[i * n + c] = s * l[i * n + i];
        }
}

/* out = -M^-1 d for the two blocks of d, a row at a time (n independent sums; each in the
   order of j). */
static ARMDYN_VECTORISED void armdyn_d_products(const double *minv, const double *d,
                                                double *out) {
    const int n = armdyn_dn;
    for (int b = 0; b < 2; ++b)
        for (int i = 0; i < n; ++i) {
            double *row = out + b * n * n + i * n, s[armdyn_dn];
            for (int k = 0; k < n; ++k) s[k] = 0.0;
            for (int j = 0; j < n; ++j)
                for (int k = 0; k < n; ++k) s[k] += minv[i * n + j] * d[b * n * n + j * n + k];
            for (int k = 0; k < n; ++k) row[k] = -s[k];
        }
}

int armdyn_Minv(const double *q, const double *dq, const double *ddq, @P@double *out) {
    const int n = armdyn_dn;
    double mb[armdyn_dn * armdyn_dn + armdyn_dn], zero[armdyn_dn];
    (void)dq; (void)ddq;
    for (int i = 0; i < n; ++i) zero[i] = 0.0;
    armdyn_d_Mb(q, zero, zero, @p@mb);
    if (armdyn_d_cholesky(mb)) return 1;
    armdyn_d_inverse(mb, out);
    return 0;
}

int armdyn_ddq_derivatives(const double *q, const double *dq, const double *tau, @P@double *out) {
    const int n = armdyn_dn;
    double w[armdyn_d_MbD_size], mb[armdyn_dn * armdyn_dn + armdyn_dn], ddq[armdyn_dn];
    double d[2 * armdyn_dn * armdyn_dn];
    armdyn_d_MbD_early(q, dq, @p@w, mb);
    for (int i = 0; i < n; ++i) ddq[i] = tau[i] - mb[n * n + i];
    if (armdyn_d_cholesky(mb)) return 1;
    armdyn_d_solve(mb, ddq);
    armdyn_d_MbD_late(ddq, w, d);
    double *minv = out + 2 * n * n;
    armdyn_d_inverse(mb, minv);
    armdyn_d_products(minv, d, out);
    return 0;
}
"""
