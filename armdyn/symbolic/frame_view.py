"""A chain's frames as SymPy matrices, and as straight-line code for ``armdyn derive --frame``.

The kinematics of :mod:`armdyn.symbolic.frames` expanded into closed forms in q1..qn,
dq1..dqn, ddq1..ddqn (``cos(q1)`` for ``c1``), per frame and quantity, on request; or written
as the program itself: ``c_i = cos(q_i)``, ``s_i = sin(q_i)``, each intermediate once, then
the entries.
"""

from __future__ import annotations

import numpy as np
import sympy

from armdyn.chain import Chain, Frame, link_frames
from armdyn.errors import FrameNotFoundError, InputError, one_line
from armdyn.symbolic.frames import REFERENCES, frame_expressions
from armdyn.symbolic.sympy_view import snap_round_off

# The quantities :class:`SymbolicFrames` has (besides the centre of mass): matrices of
# (4, 4), (6, n) and vectors of 6.
FRAME_QUANTITIES = ("placement", "jacobian", "velocity", "acceleration", "classical",
                    "jacobian_dot")


class SymbolicFrames:
    """Every frame's kinematics as SymPy matrices (derived per frame on first use, kept).

    Attributes:
        chain: the chain; frames: ``{name: Frame}`` in URDF order.
        q, dq, ddq: SymPy symbols q1..qn, dq1..dqn, ddq1..ddqn.
    """

    def __init__(self, chain: Chain):
        self.chain = chain
        self.frames = {frame.name: frame for frame in link_frames(chain)}
        n = chain.dof
        self.q = sympy.symbols(f"q1:{n + 1}")
        self.dq = sympy.symbols(f"dq1:{n + 1}")
        self.ddq = sympy.symbols(f"ddq1:{n + 1}")
        self._expressions: dict = {}
        self._matrices: dict = {}

    def frame(self, name) -> Frame:
        """The frame of a link name (FrameNotFoundError, naming the closest, if none)."""
        frame = self.frames.get(name) if isinstance(name, str) else None
        if frame is None:
            raise FrameNotFoundError(name, list(self.frames))
        return frame

    def expressions(self, name: str):
        """The frame's :class:`~armdyn.symbolic.frames.FrameExpressions` (a moving frame)."""
        frame = self.frame(name)
        if name not in self._expressions:
            self._expressions[name] = frame_expressions(self.chain, frame)
        return self._expressions[name]

    def program_values(self, name: str, quantity: str, reference: str | None):
        """The quantity as nested lists of program expressions (None: fixed to the world)."""
        if quantity not in FRAME_QUANTITIES:
            raise InputError(f"quantity={quantity!r}: give one of {', '.join(FRAME_QUANTITIES)}")
        if quantity != "placement" and reference not in REFERENCES:
            raise InputError(one_line(f"reference={reference!r}: not a reference frame; valid: "
                                      + ", ".join(repr(r) for r in REFERENCES)))
        if self.frame(name).body < 0:
            return None
        values = getattr(self.expressions(name), quantity)
        values = values if quantity == "placement" else values[reference]
        return values if quantity in ("placement", "jacobian", "jacobian_dot") else [
            [v] for v in values]

    def matrix(self, name: str, quantity: str, reference: str | None = None) -> sympy.Matrix:
        """One quantity of one frame as a SymPy matrix, expanded (and kept)."""
        key = (name, quantity, reference)
        if key not in self._matrices:
            values = self.program_values(name, quantity, reference)
            if values is None:  # fixed to the world: constant placement, no motion
                self._matrices[key] = self._fixed(self.frame(name), quantity)
            else:
                program = self.expressions(name).program
                self._matrices[key] = sympy.Matrix(
                    [[snap_round_off(sympy.sympify(program.expand(e))) for e in row]
                     for row in values])
        return self._matrices[key]

    def _fixed(self, frame: Frame, quantity: str) -> sympy.Matrix:
        if quantity == "placement":
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = frame.rotation, frame.translation
            return snap_round_off(sympy.Matrix(T.tolist()))
        columns = self.chain.dof if quantity in ("jacobian", "jacobian_dot") else 1
        return sympy.zeros(6, columns)

    def placement(self, frame: str) -> sympy.Matrix:
        """4 × 4 [[R, p], [0, 1]] of the frame in the root frame, in q."""
        return self.matrix(frame, "placement")

    def jacobian(self, frame: str, reference: str = "local_world_aligned") -> sympy.Matrix:
        """6 × n, rows [linear; angular], in Pinocchio's ``reference``."""
        return self.matrix(frame, "jacobian", reference)

    def velocity(self, frame: str, reference: str = "local_world_aligned") -> sympy.Matrix:
        """6 × 1, J dq."""
        return self.matrix(frame, "velocity", reference)

    def acceleration(self, frame: str, reference: str = "local_world_aligned",
                     classical: bool = True) -> sympy.Matrix:
        """6 × 1, J ddq + J̇ dq (classical) or the spatial acceleration (classical False)."""
        return self.matrix(frame, "classical" if classical else "acceleration", reference)

    def jacobian_dot(self, frame: str, reference: str = "local_world_aligned") -> sympy.Matrix:
        """6 × n, dJ/dt in ``reference``."""
        return self.matrix(frame, "jacobian_dot", reference)


def frame_straight_line(chain: Chain, frame: str, quantities=("placement", "jacobian"),
                        reference: str = "local_world_aligned", language: str = "text"
                        ) -> list[str]:
    """A frame's quantities as straight-line code: inputs, intermediates, then the entries.

    Entries are ``placement[i,j]``, ``J[i,j]``, ``v[i]``, ``a[i]``, ``Jdot[i,j]`` (1-based);
    ``language``: ``"text"`` or ``"latex"``.
    """
    if language not in ("text", "latex"):
        raise InputError(f"language={language!r}: frames are written as 'text' or 'latex'")
    view = SymbolicFrames(chain)
    labels = {"placement": "placement", "jacobian": "J", "velocity": "v", "acceleration": "a",
              "classical": "a", "jacobian_dot": "Jdot"}
    outputs = []
    for quantity in quantities:
        values = view.program_values(frame, quantity, reference)
        if values is None:
            values = view.matrix(frame, quantity, reference).tolist()
        vector = quantity in ("velocity", "acceleration", "classical")
        for i, row in enumerate(values):
            for j, value in enumerate(row):
                index = f"{i + 1}" if vector else f"{i + 1},{j + 1}"
                outputs.append((f"{labels[quantity]}[{index}]", value))
    assignments: list[tuple[str, sympy.Expr]] = []
    if view.frame(frame).body >= 0:
        expressions = view.expressions(frame)
        program = expressions.program
        used = program.dependencies([e for _, e in outputs if not isinstance(e, sympy.Basic)])
        inputs = set().union(*(sympy.sympify(e).free_symbols for _, e in used + outputs))
        for i in range(chain.dof):
            for letter, function in (("c", sympy.cos), ("s", sympy.sin)):
                if sympy.Symbol(f"{letter}{i + 1}") in inputs:
                    assignments.append((f"{letter}{i + 1}", function(view.q[i])))
        assignments += [(str(symbol), snap_round_off(sympy.sympify(e))) for symbol, e in used]
    assignments += [(label, snap_round_off(sympy.sympify(e))) for label, e in outputs]
    header = [f"# {chain.robot_name}, frame {frame}: coordinates " + ", ".join(
        f"q{i + 1} = {name}" for i, name in enumerate(chain.joint_names))
        + (f"; reference {reference}" if set(quantities) - {"placement"} else "")]
    if language == "latex":
        return ["%" + line[1:] for line in header] + [
            f"{_latex_left(name)} = {sympy.latex(value)}" for name, value in assignments]
    return header + [f"{name} = {sympy.sstr(value)}" for name, value in assignments]


def _latex_left(name: str) -> str:
    if "[" in name:
        base, index = name[:-1].split("[")
        base = {"placement": "T", "Jdot": r"\dot{J}"}.get(base, base)
        return f"{base}_{{{index}}}"
    return sympy.latex(sympy.Symbol(name))


__all__ = ["FRAME_QUANTITIES", "SymbolicFrames", "frame_straight_line"]
