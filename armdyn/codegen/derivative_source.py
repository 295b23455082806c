"""The derivative kernels as C source: ∂τ/∂q, ∂τ/∂dq, ∂g/∂q, M⁻¹ and ∂ddq/∂(q, dq, τ).

The straight-line kernels (``dtauM`` for ∂τ/∂q, ∂τ/∂dq and M; ``Mb`` for M and the bias
τ(q, dq, 0); ``MbD``, M and the bias, then ∂τ/∂q and ∂τ/∂dq in two phases; ``dg``) come
from :func:`armdyn.symbolic.derivatives.derivative_outputs` through the same generators as
the model's (:func:`armdyn.codegen.c_source.c_kernel_variants`,
:func:`~armdyn.codegen.c_source.c_two_phase_kernel`); the rest is fixed C, the templates
``derivatives_*.c``: a Cholesky factorisation M = L Lᵀ, M⁻¹ from it, and ∂ddq/∂x = −M⁻¹ ∂τ/∂x
at ddq = M⁻¹ (τ − τ(q, dq, 0)).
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

from armdyn.codegen.c_source import (
    MATH_INCLUDE,
    CSource,
    CTarget,
    c_kernel_variants,
    c_two_phase_kernel,
    kernel_operations,
    kernel_statements,
    operations,
    parameter_fields,
    parameter_plan,
    prepare_source,
    prepared_comment,
)
from armdyn.codegen.template import render
from armdyn.symbolic.equations import EquationsOfMotion

# The public derivative functions, in the order of their Python methods.
DERIVATIVE_FUNCTIONS = ("tau_derivatives", "ddq_derivatives", "g_derivative", "Minv")
# Kernels with a two-state vector version in the extension -> the function that is all of it
# (the others solve with M between kernels, state by state).
PAIRED = {"dtauM": "tau_derivatives", "dg": "g_derivative"}


def c_derivative_source(derivation: EquationsOfMotion, kernels: dict, prefix: str = "armdyn_",
                        storage: str = "") -> str:
    """C99 source of the derivative functions (``kernels`` from ``derivative_outputs``).

    The straight-line kernels are ``static`` (named ``<prefix>d_<kernel>``); the four public
    functions get ``storage``. A parametric model's functions take its prepared parameters
    ``const double *p`` before ``out``, from ``<prefix>prepare(p, e)`` (written here too),
    as its model's kernels do.
    """
    return c_derivative_program(derivation, kernels, CTarget(prefix, storage)).text()


def c_derivative_program(derivation: EquationsOfMotion, kernels: dict,
                         target: CTarget = CTarget()) -> CSource:
    """The derivative functions' C for ``target`` (``kernels`` from ``derivative_outputs``).

    The straight-line kernels are ``static`` (named ``<prefix>d_<kernel>``); the four public
    functions get ``target.storage``. A parametric model's functions take its prepared
    parameters ``const double *p`` before ``out``, from ``<prefix>prepare(p, e)`` (written
    here too), as its model's kernels do. ``target.vector`` (for the extension): the loops of
    M⁻¹ and the products are compiled vectorised by GCC (template
    ``derivatives_vectorised.h``), and the second translation unit has
    ``<prefix>tau_derivatives_x2`` and ``<prefix>g_derivative_x2`` (:data:`PAIRED`), two
    consecutive states at once in GCC vector types (the model's two-state kernels' way), from
    the same elimination of common subexpressions as the scalar kernels.
    """
    prefix, storage, vectorised = target.prefix, target.storage, target.vector
    parts = [render("derivatives_vectorised.h")] if vectorised else []
    plan = None
    if derivation.parameters:
        plan = parameter_plan(derivation, kernels)
        parts.append(prepared_comment(plan.size))
        parts.append(prepare_source(derivation, plan, prefix, storage))
    n = derivation.chain.dof
    paired = [MATH_INCLUDE, render("kernels_vector.h")]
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
    fields = {"n": n, "prefix": prefix, "storage": storage,
              "vectorised": "ARMDYN_VECTORISED " if vectorised else "",
              **parameter_fields(bool(derivation.parameters))}
    single = "" if vectorised else render("derivatives_single.c", **fields)
    parts.append(single + render("derivatives_solve.c", **fields))
    return CSource("\n".join(parts), "\n".join(paired) if vectorised else "",
                   plan.size if plan else 0, tuple(kernels))


def operation_counts(derivation: EquationsOfMotion, kernels: dict) -> dict[str, int]:
    """Arithmetic operations of each kernel after common-subexpression elimination.

    The model's kernels (:func:`armdyn.codegen.c_source.kernel_operations`: M, g, C, τ when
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
    copy_p = render("derivatives_paired_parameters.c", prepared=prepared) if prepared else ""
    return render("derivatives_paired.c", storage=storage, prefix=prefix, kernel=kernel,
                  function=f"{prefix}{PAIRED[kernel]}", n=n, width=width, copy_p=copy_p,
                  p2_pass="p2, " if prepared else "", **parameter_fields(bool(prepared)))
