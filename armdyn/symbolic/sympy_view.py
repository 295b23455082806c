"""The derived model as SymPy matrices in q1..qn, dq1..dqn, for inspection and LaTeX.

The derivation keeps every intermediate quantity as a named symbol; here the program is
expanded back into closed-form expressions (``cos(q1)`` for ``c1``), entry by entry and only
on request: for general 7-DoF arms the expanded C is enormous, while M and g of small arms
stay readable. :func:`select_entries` turns ``armdyn derive``'s ``--quantity``/``--entry``
choices into the entries to expand.
"""

from __future__ import annotations

import re
import signal
import threading

import sympy

from armdyn.errors import UsageError
from armdyn.symbolic.equations import EquationsOfMotion

SYMBOLIC_QUANTITIES = ("M", "C", "g", "tau")
_VECTORS = ("g", "tau")


class SymbolicModel:
    """M(q), C(q, dq), g(q) and τ as SymPy matrices (expanded lazily, then kept).

    Attributes:
        derivation: the equations of motion it expands.
        q, dq, ddq: SymPy symbols q1..qn, dq1..dqn, ddq1..ddqn.
        parameters: a parametric model's parameters as real SymPy symbols named as in
            ``derivation.parameter_names`` (``m2``, ``link2.mass``); empty otherwise.
    """

    def __init__(self, derivation: EquationsOfMotion):
        self.derivation = derivation
        n = derivation.chain.dof
        self.q = sympy.symbols(f"q1:{n + 1}")
        self.dq = sympy.symbols(f"dq1:{n + 1}")
        self.ddq = sympy.symbols(f"ddq1:{n + 1}")
        self.parameters = tuple(sympy.Symbol(name, real=True)
                                for name in derivation.parameter_names)
        self._names = {sympy.Symbol(str(symbol)): named
                       for symbol, named in zip(derivation.parameters, self.parameters)}
        self._matrices: dict = {}

    def expand(self, expr) -> sympy.Expr:
        """A program expression as a SymPy expression of q, dq, ddq (and the parameters)."""
        expanded = sympy.sympify(self.derivation.program.expand(expr))
        return expanded.xreplace(self._names) if self._names else expanded

    def _matrix(self, name, rows):
        if name not in self._matrices:
            self._matrices[name] = sympy.Matrix([[self.expand(e) for e in row] for row in rows])
        return self._matrices[name]

    @property
    def M(self) -> sympy.Matrix:
        """Mass matrix, n × n."""
        return self._matrix("M", self.derivation.M)

    @property
    def C(self) -> sympy.Matrix:
        """Christoffel Coriolis matrix, n × n."""
        return self._matrix("C", self.derivation.C)

    @property
    def g(self) -> sympy.Matrix:
        """Gravity vector, n × 1."""
        return self._matrix("g", [[e] for e in self.derivation.g])

    @property
    def tau(self) -> sympy.Matrix:
        """τ = M ddq + C dq + g (+ fv dq + fc sign(dq) with friction), n × 1."""
        ddq = sympy.Matrix(self.ddq)
        dq = sympy.Matrix(self.dq)
        # in the derivation's dq1..dqn, which are SymPy's dq1..dqn once sympified
        friction = sympy.Matrix([sympy.sympify(e) for e in friction_terms(self.derivation)])
        return self.M * ddq + self.C * dq + self.g + friction

    @property
    def frames(self):
        """The chain's frames (:class:`armdyn.symbolic.frame_view.SymbolicFrames`), on use.

        The frames of a parametric model are those of the URDF's values.
        """
        if "frames" not in self._matrices:
            # a cycle otherwise: frame_view imports this module
            from armdyn.symbolic.frame_view import SymbolicFrames

            self._matrices["frames"] = SymbolicFrames(self.derivation.chain)
        return self._matrices["frames"]

    def placement(self, frame: str) -> sympy.Matrix:
        """The frame's 4 × 4 placement in the root frame, in q (:attr:`frames`)."""
        return self.frames.placement(frame)

    def jacobian(self, frame: str, reference: str = "local_world_aligned") -> sympy.Matrix:
        """The frame's 6 × n Jacobian, rows [linear; angular], in Pinocchio's reference."""
        return self.frames.jacobian(frame, reference)

    def velocity(self, frame: str, reference: str = "local_world_aligned") -> sympy.Matrix:
        """The frame's velocity J dq, 6 × 1."""
        return self.frames.velocity(frame, reference)

    def acceleration(self, frame: str, reference: str = "local_world_aligned",
                     classical: bool = True) -> sympy.Matrix:
        """The frame's acceleration J ddq + J̇ dq (classical) or spatial, 6 × 1."""
        return self.frames.acceleration(frame, reference, classical)

    def jacobian_dot(self, frame: str, reference: str = "local_world_aligned") -> sympy.Matrix:
        """The frame's J̇, 6 × n."""
        return self.frames.jacobian_dot(frame, reference)

    def entry(self, quantity: str, index: tuple) -> sympy.Expr:
        """One entry, 0-based: ``entry("M", (0, 1))``, ``entry("g", (2,))``.

        Only that entry is expanded, except for τ (built from the whole M and C).
        """
        if quantity == "tau":
            return self.tau[index[0]]
        rows = {"M": self.derivation.M, "C": self.derivation.C,
                "g": [[e] for e in self.derivation.g]}[quantity]
        return self.expand(rows[index[0]][index[1] if len(index) > 1 else 0])


def friction_terms(derivation: EquationsOfMotion) -> list:
    """The friction fv_i dq_i + fc_i sign(dq_i) of the derivation's joint terms, per joint.

    SymEngine expressions of its dq (0 without friction); the armature is already in M.
    """
    import symengine  # deferred as the derivation's own import of it (about 65 ms)

    terms, n = derivation.joint_terms, derivation.chain.dof
    out = [symengine.Integer(0)] * n
    for i in range(n):
        if terms is not None and terms.viscous is not None and terms.viscous[i]:
            out[i] += symengine.Float(terms.viscous[i]) * derivation.dq[i]
        if terms is not None and terms.coulomb is not None and terms.coulomb[i]:
            out[i] += symengine.Float(terms.coulomb[i]) * symengine.sign(derivation.dq[i])
    return out


def select_entries(n: int, quantities=None, entries=None) -> list[tuple[str, tuple]]:
    """The (quantity, 0-based index) pairs ``armdyn derive`` prints.

    Args:
        n: degrees of freedom.
        quantities: names from :data:`SYMBOLIC_QUANTITIES`; None or empty: M and g, or only
            those that the ``entries`` fit (``I,J`` a matrix, ``I`` a vector).
        entries: 1-based ``"I,J"`` or ``"I"`` texts; None or empty: every entry.

    Raises:
        UsageError: an entry outside 1..n, or of a shape no chosen quantity has.
    """
    entries = entries or []
    chosen = list(quantities or [])
    if not chosen:
        arity = {len(e.split(",")) for e in entries}
        chosen = [q for q, size in (("M", 2), ("g", 1)) if not arity or size in arity]
        if not chosen:
            raise UsageError(f"entries={entries[0]!r}: give I for g or I,J for M (1-based)")
    selected = []
    for quantity in chosen:
        vector = quantity in _VECTORS
        if entries:
            indices = [_parse_entry(e, n, vector) for e in entries
                       if quantities or len(e.split(",")) == (1 if vector else 2)]
        else:
            indices = [(i,) for i in range(n)] if vector else [
                (i, j) for i in range(n) for j in range(n)]
        selected += [(quantity, index) for index in indices]
    return selected


def _parse_entry(text: str, size: int, vector: bool) -> tuple:
    try:
        parts = [int(p) for p in text.split(",")]
    except ValueError:
        raise UsageError(f"entries={text!r}: give 1-based indices like 1,2") from None
    if vector and len(parts) == 2 and parts[1] == 1:
        parts = parts[:1]
    if len(parts) != (1 if vector else 2) or not all(1 <= p <= size for p in parts):
        shape = f"i in 1..{size}" if vector else f"i,j in 1..{size}"
        raise UsageError(f"entries={text!r}: expected {shape}")
    return tuple(p - 1 for p in parts)


# Constants within this of 0 or ±1, relative to the entry's largest constant, are round-off
# (cos π/2 = 6.1e-17 from an rpy of π/2) and are snapped before expansion.
ROUND_OFF = 1e-15


def snap_round_off(expr, tolerance: float = ROUND_OFF):
    """``expr`` with its floats within ``tolerance`` × scale of 0 or ±1 made exact."""
    floats = [atom for atom in expr.atoms(sympy.Float)]
    if not floats:
        return expr
    scale = max(1.0, max(abs(float(f)) for f in floats))
    replace = {}
    for atom in floats:
        value = float(atom)
        if abs(value) < tolerance * scale:
            replace[atom] = sympy.Integer(0)
        elif abs(abs(value) - 1.0) < tolerance:
            replace[atom] = sympy.Integer(1 if value > 0 else -1)
    return expr.xreplace(replace) if replace else expr


def straight_line(model: SymbolicModel, entries, language: str = "text",
                  defaults=None) -> list[str]:
    """The entries as straight-line code: named intermediates, then the entries.

    The form of customised symbolic models in the robotics literature (``t12 = c2*l2 + …``):
    inputs ``c_i = cos(q_i)``, ``s_i = sin(q_i)``, then each intermediate once, in order. An
    intermediate family (``c``, ``s``, ``t``) whose name a parameter symbol takes is written
    with a doubled letter (``cc2``), so no printed name means two things.

    Args:
        model: the symbolic model.
        entries: ``(quantity, index)`` pairs (:func:`select_entries`); τ is written as
            M ddq + C dq + g of its entries.
        language: ``"text"`` (SymPy's text), ``"latex"`` or ``"python"`` (a runnable module:
            one function of q, dq, ddq and the parameters returning the entries).
        defaults: ``{parameter name: nominal value}``, the python function's defaults.
    """
    derivation = model.derivation
    rows = {"M": derivation.M, "C": derivation.C, "g": [[e] for e in derivation.g]}
    outputs = []
    for quantity, index in entries:
        if quantity == "tau":
            i, n = index[0], derivation.chain.dof
            expr = (sum((derivation.M[i][j] * derivation.ddq[j] + derivation.C[i][j]
                         * derivation.dq[j] for j in range(n)), 0) + derivation.g[i]
                    + friction_terms(derivation)[i])
        else:
            expr = rows[quantity][index[0]][index[1] if len(index) > 1 else 0]
        outputs.append((_label(quantity, index), expr))
    definitions = derivation.program.dependencies([e for _, e in outputs])
    internal = [f"{c}{i + 1}" for i in sorted(derivation.cos_sin) for c in "cs"]
    writer = Writer(model, language, internal + [str(s) for s, _ in definitions])
    assignments = []
    for i in sorted(derivation.cos_sin):
        assignments += [(writer.internal(f"c{i + 1}"), sympy.cos(model.q[i])),
                        (writer.internal(f"s{i + 1}"), sympy.sin(model.q[i]))]
    for symbol, definition in definitions + outputs:
        name = symbol if isinstance(symbol, str) else writer.internal(str(symbol))
        assignments.append((name, snap_round_off(writer.replaced(sympy.sympify(definition)))))
    return writer.notes() + writer.lines(assignments, [label for label, _ in outputs],
                                         entries, defaults)


def _label(quantity: str, index: tuple) -> str:
    return f"{quantity}[{','.join(str(k + 1) for k in index)}]"


def latex_names(symbols) -> dict:
    r"""LaTeX names of ``symbols`` for ``sympy.latex(..., symbol_names=...)``.

    A name that is not letters then digits (those, ``m2``, ``c1``, keep SymPy's subscripts) is
    upright with ``_`` escaped, ``\mathrm{upper\_arm.mass}``, not SymPy's ``upper_{arm.mass}``:
    the one rule of ``armdyn derive`` and ``armdyn base-parameters``.
    """
    return {symbol: r"\mathrm{" + str(symbol).replace("_", r"\_") + "}" for symbol in symbols
            if not re.fullmatch(r"[A-Za-z]+\d*", str(symbol))}


class Writer:
    r"""Names and assignments in one language (text, LaTeX, Python).

    Parameter symbols keep their names (dotted ones become identifiers ``link2_mass`` in
    Python and upright ``\mathrm{link2.mass}`` in LaTeX); an internal family (``c``, ``s``,
    ``t`` followed by digits) that a parameter's printed name falls in takes a doubled letter.

    Args:
        model: the symbolic model (its parameters).
        language: ``"text"``, ``"latex"`` or ``"python"``.
        internal: the internal names to be printed (``c1``, ``t12``, ...).
    """

    def __init__(self, model: SymbolicModel, language: str, internal=()):
        self.model = model
        self.language = language
        self._user = {}
        self._latex_names = latex_names(model.parameters) if language == "latex" else {}
        for symbol in model.parameters:
            if language == "python":
                self._user[symbol] = sympy.Symbol(str(symbol).replace(".", "_"), real=True)
        taken = {self._render(self._user.get(s, s)) for s in model.parameters}
        self._prefix: dict[str, str] = {}  # {letters of internal names: their printed prefix}
        for name in internal:
            base = name.rstrip("0123456789")  # internal names are letters, then digits
            prefix = self._prefix.get(base, base)
            while self._render(sympy.Symbol(prefix + name[len(base):])) in taken:
                prefix += base[0]
            self._prefix[base] = prefix
        self._internal = {sympy.Symbol(name): sympy.Symbol(self.internal(name))
                          for name in internal if self.internal(name) != name}

    def _render(self, symbol) -> str:
        if self.language == "latex":
            return sympy.latex(symbol, symbol_names=self._latex_names)
        return str(symbol)

    def internal(self, name: str) -> str:
        """The printed name of internal symbol ``name`` (``c2``, or ``cc2`` if ``c2`` is taken)."""
        base = name.rstrip("0123456789")
        return self._prefix.get(base, base) + name[len(base):]

    def replaced(self, expr):
        """``expr`` with program symbols and parameter symbols under their printed names."""
        names = {sympy.Symbol(str(s)): self._user.get(p, p)
                 for s, p in self.model._names.items()}
        return expr.xreplace({**self._internal, **names})

    def notes(self) -> list[str]:
        """Comment lines saying which internal names were changed, and why."""
        changed = [f"{base}1.. as {prefix}1.." for base, prefix in self._prefix.items()
                   if prefix != base]
        if not changed:
            return []
        mark = "%" if self.language == "latex" else "#"
        return [f"{mark} intermediates written {', '.join(changed)} (parameter symbols take "
                "the shorter names)"]

    def expression(self, value) -> str:
        """``value`` in the language."""
        if self.language == "latex":
            return sympy.latex(value, symbol_names=self._latex_names)
        if self.language == "python":
            return sympy.pycode(value.xreplace(self._user) if self._user else value)
        return sympy.sstr(value)

    def left(self, name: str) -> str:
        """The printed left side of an assignment (``M[1,1]``, ``t12``)."""
        entry = re.fullmatch(r"(\w+)\[([\d,]+)\]", name)
        if self.language == "python":
            return name.replace("[", "_").replace(",", "_").replace("]", "")
        if self.language == "latex":
            if entry:
                return f"{_LATEX_QUANTITY[entry.group(1)]}_{{{entry.group(2)}}}"
            return sympy.latex(sympy.Symbol(name))
        return name

    def lines(self, assignments, outputs, entries, defaults=None) -> list[str]:
        """``name = value`` lines; in Python a function returning the entries (``outputs``)."""
        body = [f"{self.left(name)} = {self.expression(value)}" for name, value in assignments]
        if self.language != "python":
            return body
        return self._function(body, outputs, {q for q, _ in entries}, defaults or {})

    def _function(self, body, outputs, quantities, defaults) -> list[str]:
        n = self.model.derivation.chain.dof
        inputs = list(self.model.q)
        if quantities & {"C", "tau"}:
            inputs += self.model.dq
        if "tau" in quantities:
            inputs += self.model.ddq
        arguments = [str(s) for s in inputs]
        mapping = []
        for symbol in self.model.parameters:
            name = str(self._user.get(symbol, symbol))
            default = defaults.get(str(symbol))
            arguments.append(name if default is None else f"{name}={default!r}")
            if name != str(symbol):
                mapping.append(f"{name} = {symbol}")
        header = ["import math", ""]
        if mapping:
            header.append("# parameter identifiers: " + ", ".join(mapping))
        signature = ", ".join(arguments[:len(inputs)])
        if len(arguments) > len(inputs):
            signature += ", *, " + ", ".join(arguments[len(inputs):])
        returned = ", ".join(f"{label!r}: {self.left(label)}" for label in outputs)
        return header + [
            f"def entries({signature}):",
            f'    """{", ".join(outputs)} of the {n}-DoF model, keyed by entry (1-based)."""',
            *("    " + line for line in body),
            f"    return {{{returned}}}"]


_LATEX_QUANTITY = {"M": "M", "C": "C", "g": "g", "tau": r"\tau"}


def simplified(expr, seconds: float):
    """``trigsimp`` of ``expr`` within ``seconds`` (main thread, Unix), else None.

    The expression's symbols are declared real first (the Christoffel form has no complex
    values), which lets SymPy simplify further.
    """
    real = {s: sympy.Symbol(s.name, real=True) for s in expr.free_symbols if not s.is_real}
    expr = expr.xreplace(real)
    if threading.current_thread() is not threading.main_thread() or not hasattr(
            signal, "setitimer"):
        return sympy.trigsimp(expr)

    def expire(signum, frame):
        raise TimeoutError

    previous = signal.signal(signal.SIGALRM, expire)
    try:
        signal.setitimer(signal.ITIMER_REAL, seconds)
        return sympy.trigsimp(expr)
    except TimeoutError:
        return None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
