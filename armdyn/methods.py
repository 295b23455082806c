"""The derivation methods: one table, read by the symbolic stage and the compiled one.

``"fast"`` derives C and τ through the bodies' velocities and composite bodies
(:mod:`armdyn.symbolic.recursive`), ``"christoffel"`` compiles the Lagrangian sums as written.
Here, not in :mod:`armdyn.symbolic.equations`, so that a load from the cache checks a method
without importing SymEngine (about 65 ms).
"""

from __future__ import annotations

from armdyn.errors import InputError

__all__ = ["METHODS", "check_method"]

METHODS = ("fast", "christoffel")


def check_method(method: str) -> None:
    """Raise :class:`~armdyn.errors.InputError` (exit 2) unless ``method`` is in :data:`METHODS`."""
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; valid: {', '.join(METHODS)}")
