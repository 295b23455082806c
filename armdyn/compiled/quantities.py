"""The functions a compiled model has: name, arguments, result shape, meaning."""

from __future__ import annotations

from typing import NamedTuple


class Quantity(NamedTuple):
    """One function of a :class:`~armdyn.compiled.dynamics.Dynamics`.

    Attributes:
        name: the method's name (``"M"``, ``"C"``, ``"g"``, ``"tau"``, ``"ddq"``).
        inputs: the names of its arguments, in order.
        matrix: True for an (n, n) result, False for an (n,) one.
        meaning: what it computes, with units.
        blocks: the (n, n) matrices of a result of several (``tau_derivatives``: 3).
    """

    name: str
    inputs: tuple[str, ...]
    matrix: bool
    meaning: str
    blocks: int = 1

    def shape(self, dof: int) -> tuple[int, ...]:
        """The result's shape for one state (``blocks`` matrices stacked when more than one)."""
        if self.blocks > 1:
            return (self.blocks, dof, dof)
        return (dof, dof) if self.matrix else (dof,)


# Every quantity a Dynamics computes: validation, snapshots and benchmarks read this table.
QUANTITIES = (
    Quantity("M", ("q",), True, "mass matrix M(q), kg·m² (revolute) / kg (prismatic)"),
    Quantity("C", ("q", "dq"), True, "Christoffel Coriolis matrix C(q, dq); C·dq is the bias"),
    Quantity("g", ("q",), False, "generalised gravity g(q), N·m or N"),
    Quantity("tau", ("q", "dq", "ddq"), False, "inverse dynamics τ = M ddq + C dq + g"),
    Quantity("ddq", ("q", "dq", "tau"), False, "forward dynamics ddq = M⁻¹ (τ − C dq − g)"),
)
# The derivative functions, built apart when first asked for (each is n × n per block).
DERIVATIVE_QUANTITIES = (
    Quantity("tau_derivatives", ("q", "dq", "ddq"), True,
             "∂τ/∂q, ∂τ/∂dq and ∂τ/∂ddq = M of inverse dynamics", blocks=3),
    Quantity("ddq_derivatives", ("q", "dq", "tau"), True,
             "∂ddq/∂q, ∂ddq/∂dq and ∂ddq/∂τ = M⁻¹ of forward dynamics", blocks=3),
    Quantity("g_derivative", ("q",), True, "∂g/∂q of generalised gravity"),
    Quantity("Minv", ("q",), True, "inverse mass matrix M(q)⁻¹"),
)
