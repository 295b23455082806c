"""What the models that map their states onto another compiled model share.

A floating base (:mod:`armdyn.compiled.floating`: a fixed-base virtual chain) and mimic joints
(:mod:`armdyn.compiled.mimic`: the model of the independent joints) each hold the model they
map onto as ``model``: its build figures are theirs, and their inputs are checked alike.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from armdyn.errors import InputError

__all__ = ["MappedModel", "state_array"]


def state_array(value: Any, name: str, size: int,
                length_message: Callable[[str, tuple, int], str]) -> np.ndarray:
    """``value`` as a float array of shape (size,) or (N, size); a scalar fills a non-q input.

    Raises:
        InputError: None, not numbers, or another shape (``length_message(name, shape,
            size)`` says what was expected and why).
    """
    if value is None:
        raise InputError(f"{name} is None; give an array of numbers of shape ({size},) or "
                         f"(N, {size})")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} is not an array of numbers ({exc})") from None
    if array.ndim == 0 and name != "q":
        return np.full(size, float(array))
    if array.ndim in (1, 2) and array.shape[-1] == size:
        return array
    raise InputError(length_message(name, array.shape, size))


class MappedModel:
    """A model of ``chain`` computed by the compiled model ``model`` it maps its states onto.

    Holds the chain's coordinates (``joint_names``, ``dof``, ``nq``, ``nv``) and, from
    ``model``, its backend, method, joint terms and build figures.
    """

    model: Any

    def __init__(self, chain: Any, model: Any) -> None:
        self.chain = chain
        self.model = model
        self.joint_names = chain.joint_names
        self.dof = chain.dof
        self.nq, self.nv = chain.nq, chain.nv
        self.backend = model.backend
        self.method = model.method
        self.joint_terms = model.joint_terms

    @property
    def timings(self) -> dict:
        """Seconds spent deriving, generating and compiling the model mapped onto."""
        return self.model.timings

    @property
    def from_cache(self) -> bool:
        """Whether the compiled model came from the disk cache."""
        return self.model.from_cache
