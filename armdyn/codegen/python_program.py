"""A straight-line program as one Python function, the same text for JAX, PyTorch and CasADi.

A :class:`Kernel` names some outputs of a program (M, or ∂τ/∂q, ∂τ/∂dq and M) and the
arguments they are functions of. :func:`function_text` prints it as

    def M(q, p=None):
        q, = _states(q=q)
        c1 = jnp.cos(q[..., 0]); s1 = jnp.sin(q[..., 0])
        t0 = ...
        return _stack([t12, t13, ...], q, (6, 6))

the statements after common-subexpression elimination, in an order where every use follows
its definition (the C kernels' own, :func:`armdyn.codegen.c_source.kernel_statements`);
``_states`` (checks the inputs) and ``_stack`` (builds the result's array of shape batch +
block) are the template's (:mod:`armdyn.codegen.templates`). Each entry of an
input is an array of the batch's shape (JAX, PyTorch) or an SX scalar (CasADi), so the same
arithmetic serves all three.
"""

from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from armdyn.codegen.c_source import kernel_statements
from armdyn.codegen.printer import Printer, number_text
from armdyn.codegen.targets import Target


class TargetPrinter(Printer):
    """Python expression text with the target's elementary functions (``jnp.cos``...)."""

    def __init__(self, target: Target, names: dict | None = None):
        super().__init__("python", names)
        self.target = target

    def print(self, expr, parent: int) -> str:
        """``expr`` as text, parenthesised for an operand of precedence ``parent``."""
        kind = type(expr).__name__
        if kind in ("cos", "sin", "tan", "sign"):
            argument = expr.args[0]
            if argument.is_Number:  # torch.cos(0.5) is refused: a float is no tensor
                return self.print(se.Float(float(expr)), parent)
            return f"{self.target.functions[kind]}({self.print(argument, 0)})"
        return super().print(expr, parent)


@dataclass(frozen=True)
class Kernel:
    """Outputs of a program as one function.

    Attributes:
        name: the function's name.
        arguments: its array arguments, ``("q", "dq", "ddq")`` or ``("q", "dq", "tau")`` (the
            program's ``ddq`` symbols stand for the third), then ``"p"`` for a parametric one.
        blocks: ``(name, shape, expressions)`` of each result, the expressions row-major.
        doc: the function's docstring (one paragraph).
    """

    name: str
    arguments: tuple
    blocks: tuple
    doc: str


def _prologue(source, kernel: Kernel, target: Target, used: frozenset) -> list[str]:
    """Lines reading the inputs the statements use: ``c1 = jnp.cos(q[..., 0])``, ``p0 = ...``."""
    third = kernel.arguments[2] if len(kernel.arguments) > 2 and kernel.arguments[2] != "p" \
        else "ddq"
    lines = []

    def entry(array, i):
        return target.entry.format(array=array, i=i)

    for i in range(source.chain.dof):
        if i in source.cos_sin:
            c_i, s_i = source.cos_sin[i]
            for symbol, function in ((c_i, "cos"), (s_i, "sin")):
                if symbol in used:
                    lines.append(f"{symbol.name} = {target.functions[function]}"
                                 f"({entry('q', i)})")
        for symbol, array in ((source.q[i], "q"), (source.dq[i], "dq"),
                              (source.ddq[i], third)):
            if symbol in used:
                lines.append(f"{symbol.name} = {entry(array, i)}")
    lines += [f"{symbol.name} = {entry('p', j)}"
              for j, symbol in enumerate(source.parameters) if symbol in used]
    return lines


@dataclass(frozen=True)
class Prepared:
    """A kernel's statements after elimination, its results, and the symbols they use."""

    statements: list
    results: list
    used: frozenset


def prepare(source, kernel: Kernel) -> Prepared:
    """The :class:`Prepared` statements of a kernel, the same for every target."""
    exprs = [e for _, _, block in kernel.blocks for e in block]
    found, results = kernel_statements(source, kernel.name, exprs)
    used = frozenset().union(*(e.free_symbols for _, e in found),
                             *(se.sympify(e).free_symbols for e in results))
    return Prepared(found, results, used)


def function_text(source, kernel: Kernel, target: Target,
                  prepared: Prepared | None = None) -> str:
    """The Python function of ``kernel`` (see the module) for ``target``.

    ``source``: the program's derivation (:class:`~armdyn.symbolic.EquationsOfMotion`, or a
    regressor's program), whose ``q``, ``dq``, ``ddq``, ``cos_sin`` and ``parameters`` are
    the inputs; ``prepared``: its :func:`prepare` (default: computed here).
    """
    prepared = prepared or prepare(source, kernel)
    text = TargetPrinter(target)
    states = [a for a in kernel.arguments if a != "p"]
    lines = [f"def {target.prefix}{kernel.name}({signature(kernel.arguments, target)}):",
             f'    """{kernel.doc}"""',
             f"    {', '.join(states)}, = _states({', '.join(f'{a}={a}' for a in states)})"]
    if "p" in kernel.arguments:
        lines.append(f"    p = _parameters(p, {states[0]})")
    lines += [f"    {line}" for line in _prologue(source, kernel, target, prepared.used)]
    lines += _statement_lines(prepared, text, target)
    returned, start, results = [], 0, prepared.results
    for _, shape, block in kernel.blocks:
        entries = ", ".join(_entry_text(text, e) for e in results[start:start + len(block)])
        returned.append(f"_stack([{entries}], {states[0]}, {tuple(shape)!r})")
        start += len(block)
    lines.append("    return " + ", ".join(returned))
    return "\n".join(lines) + "\n"


def _statement_lines(prepared: Prepared, text: TargetPrinter, target: Target) -> list[str]:
    """The statements, with the target's barrier after every ``target.barrier_every``.

    A barrier line ``t3, t7 = _barrier((t3, t7))`` passes the values of the chunk before it
    that later statements or the results use: XLA then computes them once, where without it
    one fusion of the whole program recomputes shared values in each use (Panda's τ: 10 ms a
    state instead of µs).
    """
    found = prepared.statements
    every = target.barrier_every
    if not every or len(found) <= every:
        return [f"    {symbol.name} = {text(expr)}" for symbol, expr in found]
    last_use: dict = {}
    for position, (_, expr) in enumerate(found):
        for symbol in expr.free_symbols:
            last_use[symbol] = position
    for expr in prepared.results:
        for symbol in se.sympify(expr).free_symbols:
            last_use[symbol] = len(found)
    lines = []
    for start in range(0, len(found), every):
        chunk = found[start:start + every]
        lines += [f"    {symbol.name} = {text(expr)}" for symbol, expr in chunk]
        end = start + len(chunk) - 1
        live = [symbol.name for symbol, _ in chunk if last_use.get(symbol, -1) > end]
        if live and end < len(found) - 1:
            lines.append(f"    {', '.join(live)}, = _barrier(({', '.join(live)},))")
    return lines


def _entry_text(text: TargetPrinter, expr) -> str:
    expr = se.sympify(expr)
    return number_text(expr) if expr.is_Number else text(expr)


def signature(arguments, target: Target) -> str:
    """The argument list of a function: the states, then ``p`` with the target's default."""
    return ", ".join(a + (target.parameter_default if a == "p" else "") for a in arguments)
