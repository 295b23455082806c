"""A derived program as source text: straight-line C kernels, or a NumPy module.

Each kernel (M, g, C, and τ when the equations of motion organise it on their own) becomes
its own function holding only the definitions it needs (:meth:`Program.dependencies
<armdyn.symbolic.program.Program.dependencies>`), after elimination of common
subexpressions, in an order where every use follows its definition. Constants are written
by :mod:`armdyn.codegen.printer` (17 significant digits). When τ is M ddq + C dq + g of the
other kernels, it is assembled in C from them, and forward dynamics ddq = M⁻¹ (τ − C dq − g)
is too (Cholesky), so no large kernel is compiled twice, unless the derivation has the
articulated-body algorithm and it costs fewer operations (:func:`forward_statements`): then
that is a kernel of its own.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Union

import symengine as se

from armdyn.codegen.printer import Printer
from armdyn.codegen.template import render
from armdyn.symbolic.equations import EquationsOfMotion
from armdyn.symbolic.regressor import RegressorProgram

# What the generators print: the equations of motion, or a program of other kernels shaped
# like them that names its kernels itself (the regressor, the energy regressors).
Program = Union[EquationsOfMotion, RegressorProgram]

# The kernels every model has; "tau" too when τ is not assembled from them
# (EquationsOfMotion.tau_from_terms is False).
KERNELS = ("M", "g", "C")


def outputs(derivation: Program) -> dict[str, list]:
    """The expressions each kernel returns, flattened row-major.

    A program of other outputs (:class:`~armdyn.symbolic.regressor.RegressorProgram`) names
    its kernels itself (``kernels``).
    """
    if isinstance(derivation, RegressorProgram):
        return dict(derivation.kernels)
    n = derivation.chain.dof
    kernels = {
        "M": [derivation.M[i][j] for i in range(n) for j in range(n)],
        "g": list(derivation.g),
        "C": [derivation.C[i][j] for i in range(n) for j in range(n)],
    }
    if not derivation.tau_from_terms:
        kernels["tau"] = list(derivation.tau)
    return kernels


def python_source(derivation: Program, kernels: dict | None = None) -> str:
    """A Python module with one function per kernel, vectorised over a batch axis.

    Each function takes q, dq, ddq as arrays of shape (n, N) and returns a list of
    arrays (or scalars broadcastable to N) in row-major output order. ``kernels``:
    ``{name: expressions}`` instead of :func:`outputs`.
    """
    printer = Printer("python")
    lines = ["import numpy as np", ""]
    arguments = "q, dq, ddq, p" if derivation.parameters else "q, dq, ddq"
    for kernel, exprs in (kernels or outputs(derivation)).items():
        lines.append(f"def {kernel}({arguments}):")
        lines.extend(_python_prologue(derivation))
        for symbol, expr in derivation.program.dependencies(exprs):
            lines.append(f"    {symbol.name} = {printer(expr)}")
        lines.append("    return [" + ", ".join(printer(se.sympify(e)) for e in exprs) + "]")
        lines.append("")
    return "\n".join(lines)


def _python_prologue(derivation: Program) -> list[str]:
    lines = []
    for i in range(derivation.chain.dof):
        if i in derivation.cos_sin:
            lines.append(f"    c{i + 1} = np.cos(q[{i}]); s{i + 1} = np.sin(q[{i}])")
        lines.append(f"    q{i + 1} = q[{i}]; dq{i + 1} = dq[{i}]; ddq{i + 1} = ddq[{i}]")
    lines += [f"    {symbol.name} = p[{k}]" for k, symbol in enumerate(derivation.parameters)]
    return lines


def kernel_statements(derivation: Program, kernel: str,
                      exprs: list | None = None) -> tuple[list, list]:
    """Straight-line statements ``(symbol, expr)`` and output expressions of one kernel.

    They are after common-subexpression elimination, in an order where every use follows its
    definition. ``exprs``: the kernel's outputs, when it is not one of :func:`outputs`.
    """
    exprs = [se.sympify(e) for e in (outputs(derivation)[kernel] if exprs is None else exprs)]
    definitions = derivation.program.dependencies(exprs)
    replacements, reduced = se.cse([e for _, e in definitions] + exprs)
    statements = list(replacements) + [(symbol, e) for (symbol, _), e in
                                       zip(definitions, reduced[:len(definitions)])]
    return _topological(statements), reduced[len(definitions):]


def kernel_operations(derivation: EquationsOfMotion,
                      kernels: Sequence[str] | None = None) -> dict[str, int]:
    """Arithmetic operations of each kernel after common-subexpression elimination.

    SymEngine's ``count_ops`` of the statements and outputs the kernel's C function
    evaluates; ``kernels``: names among :func:`outputs` and ``"ddq"`` when forward dynamics is
    a kernel of its own (:func:`forward_statements`; default: all of them).
    """
    prepared = {name: kernel_statements(derivation, name) for name in outputs(derivation)}
    forward = forward_statements(derivation, prepared)
    if forward is not None:
        prepared["ddq"] = forward
    return {name: operations(*prepared[name]) for name in kernels or prepared}


def operations(statements: list, results: list) -> int:
    """SymEngine's ``count_ops`` of a kernel's statements and outputs."""
    return (sum(se.count_ops(e) for _, e in statements)
            + sum(se.count_ops(se.sympify(e)) for e in results))


# Forward dynamics is the articulated-body kernel when that has at most this many times the
# operations of M, τ and a Cholesky solve (n³/3 + 2n²), which also compute every sine and
# cosine twice and call two kernels. Measured per call: the articulated-body kernel is
# faster on UR5 (0.97× the operations), Panda (1.07×), general arms of 12 joints and more
# (1.06× at 12, 0.73× at 30), slower on the general 7-DoF arm (1.12×).
ABA_OPERATIONS_RATIO = 1.08


def forward_statements(derivation: Program, prepared: dict) -> tuple | None:
    """The articulated-body kernel's statements and outputs (ddq, then the pivots), or None.

    None when the derivation has no articulated-body forward dynamics, or when it would
    cost more than the solve on M (:data:`ABA_OPERATIONS_RATIO`). ``prepared``: the
    statements and outputs of the kernels ``M`` and ``tau`` (:func:`kernel_statements`).
    """
    forward = getattr(derivation, "forward", None)
    if forward is None or "M" not in prepared or "tau" not in prepared:
        return None
    statements = kernel_statements(derivation, "aba", list(forward.ddq) + list(forward.pivots))
    n = derivation.chain.dof
    dense = operations(*prepared["M"]) + operations(*prepared["tau"]) + n ** 3 // 3 + 2 * n * n
    return statements if operations(*statements) <= ABA_OPERATIONS_RATIO * dense else None


def _topological(statements: list) -> list:
    """Order statements so that each follows those it uses (stable, iterative DFS)."""
    by_symbol = {symbol: i for i, (symbol, _) in enumerate(statements)}
    done = [False] * len(statements)
    ordered = []
    for start in range(len(statements)):
        if done[start]:
            continue
        stack = [(start, False)]
        while stack:
            i, expanded = stack.pop()
            if done[i]:
                continue
            if expanded:
                done[i] = True
                ordered.append(statements[i])
                continue
            stack.append((i, True))
            for symbol in statements[i][1].free_symbols:
                j = by_symbol.get(symbol)
                if j is not None and not done[j]:
                    stack.append((j, False))
    return ordered


# Statements per generated C function: gcc's register allocation grows faster than
# linearly with block size (one 420 kB function took 55 s at -O1), so kernels are split
# into chunks that exchange values through a workspace array. 100 rather than 200: on a
# general 30-joint arm gcc takes 10 % less time and the kernels run as fast (at 7 joints
# neither changes).
C_CHUNK = 100


def c_kernel_variants(derivation: Program, kernel: str, prefix: str = "armdyn_",
                      storage: str = "", lanes: tuple = (1,), plan: ParameterPlan | None = None,
                      exprs: list | None = None, statements: tuple | None = None) -> dict:
    """{lanes: C} for one kernel, from one elimination of common subexpressions.

    Lane 1 is ``void <prefix><kernel>(const double *q, const double *dq, const double *ddq,
    double *out)`` (q, dq, ddq of length n; out row-major), C99; a parametric model's kernels
    take ``const double *p`` (its k parameters) before ``out``.

    With 2 in ``lanes``, also ``<prefix><kernel>_x2`` with the same arguments, for two
    consecutive states at once (q[0..2n), out[0..2 width)) in GCC vector types: SSE2, which
    every x86-64 has, does both with one instruction per operation (not C99: for the
    compiled extension, not for export). ``exprs`` as for :func:`kernel_statements`.

    ``plan`` (:func:`parameter_plan`, parametric models) gives the statements, and which
    values the kernel reads from the prepared parameters instead of computing them;
    ``statements``: the kernel's :func:`kernel_statements`, when they are already known.
    """
    body, results, prologue = _kernel_parts(derivation, kernel, exprs, plan, statements)
    count = len(derivation.parameters)
    # Every value lives in a workspace slot w[k].
    slots = {symbol: f"w[{k}]" for k, symbol in
             enumerate([entry[0] for entry in prologue] + [symbol for symbol, _ in body])}
    scalar_text = Printer("c", slots)
    # cos and sin of a parameter inside the kernel: on two lanes, one call per lane.
    paired_text = Printer("c", slots, function_prefix=f"{VECTOR_TYPE}_")
    chunks = [body[i:i + C_CHUNK] for i in range(0, len(body), C_CHUNK)]
    variants = {}
    for width in lanes:
        lines = []
        name = f"{prefix}{kernel}" + ("" if width == 1 else f"_x{width}")
        value_type = "double" if width == 1 else VECTOR_TYPE
        text = scalar_text if width == 1 else paired_text
        for c, chunk in enumerate(chunks):
            lines.append(f"static void {name}_{c}({value_type} *restrict w) {{")
            lines += [f"    {slots[symbol]} = {text(expr)};" for symbol, expr in chunk]
            lines += ["}", ""]
        lines.append(f"{storage}void {name}(const double *q, const double *dq, "
                     f"const double *ddq, {P_ARGUMENT if count else ''}double *out) {{")
        lines.append(f"    {value_type} w[{max(len(slots), 1)}];")
        lines.append("    (void)q; (void)dq; (void)ddq;" + (" (void)p;" if count else ""))
        for symbol, form, i, stride in prologue:
            if width == 1:
                lines.append(f"    {slots[symbol]} = {form.format(i)};")
            else:
                lanes_text = ", ".join(form.format(lane * stride + i) for lane in range(width))
                lines.append(f"    {slots[symbol]} = ({value_type}){{{lanes_text}}};")
        lines += [f"    {name}_{c}(w);" for c in range(len(chunks))]
        for k, expr in enumerate(results):
            if width == 1:
                lines.append(f"    out[{k}] = {text(expr)};")
            else:
                lines.append(f"    {{ {value_type} r = {value_type}_of({text(expr)}); "
                             + " ".join(f"out[{lane * len(results) + k}] = r[{lane}];"
                                        for lane in range(width)) + " }")
        lines += ["}", ""]
        variants[width] = "\n".join(lines)
    return variants


def c_two_phase_kernel(derivation: Program, kernel: str, exprs: list, early: int,
                       prefix: str = "armdyn_", plan: ParameterPlan | None = None) -> str:
    """One kernel as two static C functions over one workspace, for a value solved between.

    ``<prefix><kernel>_early(q, dq, [p,] w, out)`` evaluates the first ``early`` outputs and
    every statement that does not depend on ddq; ``<prefix><kernel>_late(ddq, w, out)`` the
    other outputs, from the ddq the caller has computed meanwhile (forward dynamics' from the
    first outputs) and the values ``early`` left in ``w`` (``double w[<prefix><kernel>_size]``).
    One elimination of common subexpressions over all the outputs, so the second part reuses
    what the first computed. ``plan`` as for :func:`c_kernel_variants`.
    """
    statements, results, prologue = _kernel_parts(derivation, kernel, exprs, plan)
    late_inputs = set(derivation.ddq)
    late = set(late_inputs)
    phases: tuple[list, list] = ([], [])
    for symbol, expr in statements:
        second = bool(expr.free_symbols & late)
        if second:
            late.add(symbol)
        phases[second].append((symbol, expr))
    if any(se.sympify(e).free_symbols & late for e in results[:early]):
        raise ValueError(f"the first {early} outputs of {kernel} depend on ddq")
    slots = {symbol: f"w[{k}]" for k, symbol in
             enumerate([entry[0] for entry in prologue] + [symbol for symbol, _ in statements])}
    text = Printer("c", slots)
    name = f"{prefix}{kernel}"
    lines = [f"enum {{ {name}_size = {max(len(slots), 1)} }};", ""]
    for phase, chunk_name in ((phases[0], "early"), (phases[1], "late")):
        chunks = [phase[i:i + C_CHUNK] for i in range(0, len(phase), C_CHUNK)]
        for c, chunk in enumerate(chunks):
            lines.append(f"static void {name}_{chunk_name}_{c}(double *restrict w) {{")
            lines += [f"    {slots[symbol]} = {text(expr)};" for symbol, expr in chunk]
            lines += ["}", ""]
        if chunk_name == "early":
            p = P_ARGUMENT if derivation.parameters else ""
            lines += [f"static void {name}_early(const double *q, const double *dq, {p}"
                      "double *restrict w, double *out) {",
                      "    (void)q; (void)dq;" + (" (void)p;" if p else "")]
            lines += [f"    {slots[symbol]} = {form.format(i)};"
                      for symbol, form, i, _ in prologue if symbol not in late_inputs]
            outputs = range(early)
        else:
            lines += [f"static void {name}_late(const double *ddq, double *restrict w, "
                      "double *out) {", "    (void)ddq;"]
            lines += [f"    {slots[symbol]} = {form.format(i)};"
                      for symbol, form, i, _ in prologue if symbol in late_inputs]
            outputs = range(early, len(results))
        lines += [f"    {name}_{chunk_name}_{c}(w);" for c in range(len(chunks))]
        lines += [f"    out[{k - outputs.start}] = {text(results[k])};" for k in outputs]
        lines += ["}", ""]
    return "\n".join(lines)


def _kernel_parts(derivation: Program, kernel: str, exprs: list | None,
                  plan: ParameterPlan | None, statements: tuple | None = None
                  ) -> tuple[list, list, list]:
    """(statements, outputs, prologue) of one kernel: the prologue's inputs it uses only."""
    if plan is None:
        body, results = statements or kernel_statements(derivation, kernel, exprs)
        prologue = _prologue(derivation, len(derivation.parameters))
    else:
        body, results, read = plan.kernels[kernel]
        prologue = _prologue(derivation, plan.size) + [(symbol, "p[{}]", index, plan.size)
                                                       for symbol, index in read.items()]
    used = set().union(*(e.free_symbols for _, e in body),
                       *(se.sympify(e).free_symbols for e in results))
    return list(body), list(results), [entry for entry in prologue if entry[0] in used]


def _prologue(derivation: Program, stride: int) -> list:
    """The kernel's inputs: (symbol, format of the C expression, index, values per lane).

    ``stride``: the parameters' values per lane (k, or the prepared parameters' size).
    """
    n = derivation.chain.dof
    prologue = []
    for i in range(n):
        if i in derivation.cos_sin:
            c_i, s_i = derivation.cos_sin[i]
            prologue += [(c_i, "cos(q[{}])", i, n), (s_i, "sin(q[{}])", i, n)]
        else:
            prologue.append((derivation.q[i], "q[{}]", i, n))
        prologue += [(derivation.dq[i], "dq[{}]", i, n), (derivation.ddq[i], "ddq[{}]", i, n)]
    return prologue + [(symbol, "p[{}]", j, stride)
                       for j, symbol in enumerate(derivation.parameters)]


@dataclass
class ParameterPlan:
    """What a parametric model computes once per parameter set, not once per state.

    The statements of each kernel that depend on the parameters alone are moved into
    ``<prefix>prepare(p, e)``, which writes the k parameters and then those values into the
    prepared parameters ``e`` (``size`` doubles); the kernels take ``e`` for ``p``. A batch
    with one parameter set prepares it once.

    Attributes:
        size: length of ``e``.
        kernels: {kernel: (statements left, outputs, {symbol: index into e})}.
        prepared: {kernel: [(symbol, expr)]} the statements moved, in order.
    """

    size: int
    kernels: dict
    prepared: dict


def parameter_plan(derivation: Program, kernels: Iterable[str] | dict[str, list]
                   ) -> ParameterPlan:
    """The :class:`ParameterPlan` of a parametric model's kernels.

    ``kernels``: names of :func:`outputs`, or ``{name: expressions}`` of other kernels.
    """
    parameters = set(derivation.parameters)
    offset, plans, prepared = len(derivation.parameters), {}, {}
    for kernel in kernels:
        exprs = kernels[kernel] if isinstance(kernels, dict) else None
        statements, results = kernel_statements(derivation, kernel, exprs)
        moved: list = []
        left: list = []
        index: dict = {}
        for symbol, expr in statements:
            free = expr.free_symbols
            if free and free <= parameters | index.keys():
                index[symbol] = offset + len(moved)
                moved.append((symbol, expr))
            else:
                left.append((symbol, expr))
        offset += len(moved)
        plans[kernel], prepared[kernel] = (left, results, index), moved
    return ParameterPlan(max(offset, 1), plans, prepared)


def prepare_source(derivation: Program, plan: ParameterPlan, prefix: str,
                   storage: str) -> str:
    """C of ``<prefix>prepare(const double *p, double *e)`` (see :class:`ParameterPlan`)."""
    count = len(derivation.parameters)
    lines = [f"{storage}void {prefix}prepare(const double *p, double *e) {{",
             f"    for (int j = 0; j < {count}; ++j) e[j] = p[j];"]
    for kernel, moved in plan.prepared.items():
        names = {symbol: f"e[{j}]" for j, symbol in enumerate(derivation.parameters)}
        names.update({symbol: f"e[{i}]" for symbol, i in plan.kernels[kernel][2].items()})
        text = Printer("c", names)
        lines += [f"    {names[symbol]} = {text(expr)};" for symbol, expr in moved]
    return "\n".join(lines + ["}", ""])


# The parameters' argument of a parametric model's kernels.
P_ARGUMENT = "const double *p, "

# GCC's vector of two doubles (its operations and casts: the template kernels_vector.h).
VECTOR_TYPE = "armdyn_v2"


@dataclass(frozen=True)
class CTarget:
    """How one C target names and links the kernels' functions.

    Attributes:
        prefix: of every function's name (``armdyn_`` in the extension, the export's own).
        storage: before the public functions: ``""``, or ``"static "`` to keep them private
            to their file (an export's kernels, behind its public functions).
        vector: also the two-state kernels ``<prefix><kernel>_x2`` (GCC vector types: for
            the extension, not C99), as a second translation unit.
    """

    prefix: str = "armdyn_"
    storage: str = ""
    vector: bool = False


@dataclass(frozen=True)
class CSource:
    """The C of a program's kernels, and what the code around them needs to know of it.

    Attributes:
        body: the kernels and the functions built on them, after the file's includes.
        paired: the two-state kernels' translation unit (complete), or ``""``.
        prepared: values of the prepared parameters (``<prefix>prepare``), 0 when the program
            has no parameters.
        kernels: the kernels' names (each has a two-state version when ``paired``).
    """

    body: str
    paired: str
    prepared: int
    kernels: tuple[str, ...]

    def text(self) -> str:
        """The scalar kernels as a complete translation unit."""
        return MATH_INCLUDE + "\n" + self.body


MATH_INCLUDE = "#include <math.h>\n"


def c_source(derivation: Program, prefix: str = "armdyn_", storage: str = "") -> str:
    """C99 source of the kernels, τ (``<prefix>tau``) and forward dynamics (``<prefix>ddq``).

    ``storage="static "`` keeps them private to the file.
    """
    return c_program_source(derivation, CTarget(prefix, storage)).text()


def c_program_source(derivation: Program, target: CTarget = CTarget(),
                     omit: tuple[str, ...] = ()) -> CSource:
    """The C of a program's kernels for ``target`` (but those named in ``omit``).

    With ``target.vector``, also the second translation unit, of the two-state kernels
    ``<prefix><kernel>_x2``, each kernel's statements derived once for both. The equations
    of motion also get τ assembled from M, C and g when they have no τ kernel (template
    ``kernels_tau.c``), and forward dynamics: the articulated-body kernel when it is cheaper
    (``kernels_ddq_aba.c``), else a Cholesky solve on M (``kernels_ddq_cholesky.c``).
    ``omit``: kernels a file would not call (a free flyer's export: g, when τ has a kernel).
    """
    prefix, storage = target.prefix, target.storage
    kernels = {name: v for name, v in outputs(derivation).items() if name not in omit}
    lanes = (1, 2) if target.vector else (1,)
    plan = parameter_plan(derivation, kernels) if derivation.parameters else None
    prepared = {} if plan else {kernel: kernel_statements(derivation, kernel)
                                for kernel in kernels}
    variants = [c_kernel_variants(derivation, kernel, prefix, storage, lanes, plan,
                                  statements=prepared.get(kernel)) for kernel in kernels]
    parts = []
    if plan is not None:
        parts.append(prepared_comment(plan.size))
        parts.append(prepare_source(derivation, plan, prefix, storage))
    parts += [v[1] for v in variants]
    paired = "" if not target.vector else "\n".join(
        [MATH_INCLUDE, render("kernels_vector.h")] + [v[2] for v in variants])
    fields = {"storage": storage, "prefix": prefix, "n": derivation.chain.dof,
              **parameter_fields(bool(derivation.parameters))}
    if "M" in kernels:  # the equations of motion (not another program's kernels)
        if "tau" not in kernels:
            parts.append(render("kernels_tau.c", **fields))
        forward = forward_statements(derivation, prepared)
        if forward is not None:
            parts.append(c_kernel_variants(derivation, "aba", prefix, "static ",
                                           statements=forward)[1])
        parts.append(render("kernels_ddq_cholesky.c" if forward is None
                            else "kernels_ddq_aba.c", **fields))
    return CSource("\n".join(parts), paired, plan.size if plan else 0, tuple(kernels))


def parameter_fields(parametric: bool) -> dict[str, str]:
    """The template fields of the parameters' argument: declared and passed, or nothing."""
    return {"p_decl": P_ARGUMENT if parametric else "", "p_pass": "p, " if parametric else ""}


def prepared_comment(size: int) -> str:
    """The comment before ``<prefix>prepare``, for a reader of the source."""
    return f"/* prepared parameters: {size} values */"
