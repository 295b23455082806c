"""Symbolic equations of motion: a chain to M(q), C(q, dq), g(q) and τ as a straight-line program.

:func:`derive` runs one of two methods (Christoffel symbols, or the recursive organisation);
:class:`EquationsOfMotion` holds the result; :class:`Program` the code every output is
written in. The SymPy view (:mod:`armdyn.symbolic.sympy_view`) is not imported here: SymPy's
import costs ~0.3 s.
"""

from armdyn.symbolic.equations import METHODS, EquationsOfMotion, derive
from armdyn.symbolic.kinematics import Kinematics
from armdyn.symbolic.program import Program

__all__ = [
    "EquationsOfMotion",
    "Kinematics",
    "METHODS",
    "Program",
    "derive",
]
