"""The regressor Y(q, dq, ddq) with Y π = τ: one kernel set per choice of columns.

Reachable without a compiled model (:func:`armdyn.compiled.build.open_regressors`, what
:meth:`armdyn.Arm.base_parameters` uses), and from one (``dyn.regressor``).
"""

from __future__ import annotations

import numpy as np

from armdyn.compiled.families import Loader
from armdyn.compiled.inputs import Inputs
from armdyn.compiled.request import BuildRequest
from armdyn.description import JointTerms, regressor_columns

_STATE = ("q", "dq", "ddq")


class Regressors:
    """The regressors Y of one chain, each kernel set built (or loaded) on first use.

    Args:
        request: the chain and backend (any part: the regressor's are derived from it).
        loader: loads kernels (:func:`armdyn.compiled.build.load_part`).
        joint_terms: the model's joint terms, whose kinds are the default columns.
        inputs: the argument checks (default: the chain's, without parameters).
        loaded: called with the seconds each build took.

    Attributes:
        chain, backend, dof: the chain, the backend, n.
    """

    def __init__(self, request: BuildRequest, loader: Loader,
                 joint_terms: JointTerms | None = None, inputs: Inputs | None = None,
                 loaded=None):
        self.chain = request.chain
        self.backend = request.backend
        self.dof = request.chain.dof
        self.joint_terms = joint_terms
        self._request = request
        self._loader = loader
        self._loaded = loaded
        self._inputs = inputs or Inputs.of_chain(request.chain)
        self._kernels: dict = {}

    def __reduce__(self):
        """Pickled as its request and loader: the kernels are loaded again when used."""
        return Regressors, (self._request, self._loader, self.joint_terms)

    def of_chain(self, chain, backend: str) -> Regressors:
        """The regressors of another chain (with this loader), e.g. a stretched copy."""
        return Regressors(BuildRequest(chain, backend), self._loader)

    def columns(self, columns=None) -> tuple:
        """The joint columns asked for (None: the kinds of the model's joint terms)."""
        if columns is None:
            return tuple(self.joint_terms.kinds) if self.joint_terms else ()
        return regressor_columns(columns)

    def kernels(self, columns=None, keep=None):
        """The kernel set of Y with these joint columns (``keep``: the columns computed)."""
        request = self._request.regressor(self.columns(columns), keep)
        key = (request.columns, request.keep)
        kernels = self._kernels.get(key)
        if kernels is None:
            kernels, seconds = self._loader(request)
            self._kernels[key] = kernels
            if self._loaded is not None:
                self._loaded(seconds)
        return kernels

    def width(self, columns=None) -> int:
        """Columns of Y: 10 per body, then one per joint for each joint column."""
        return self.dof * (10 + len(self.columns(columns)))

    def regressor(self, q, dq, ddq, columns=None, out=None, keep=None) -> np.ndarray:
        """Y(q, dq, ddq), shape (n, w) or (N, n, w) (see :meth:`armdyn.Dynamics.regressor`).

        Raises:
            InputError: a bad input, ``out`` or joint column, naming it.
        """
        if columns is None and self.joint_terms is None and keep is None:
            kernels = self._kernels.get(((), None)) or self.kernels(())
            shape = (self.dof, 10 * self.dof)
        else:
            kernels = self.kernels(columns, keep)
            shape = (self.dof, self.width(columns) if keep is None else len(keep))
        fast = getattr(kernels, "Y_fast", None)
        result = None if fast is None else fast(q, dq, ddq, out)
        if result is not None and result.shape[-2:] == shape:
            return result
        return self._inputs.run(kernels, "Y", shape, _STATE, (q, dq, ddq), out)

    def selected(self, q, dq, ddq, columns, keep, out=None) -> np.ndarray:
        """Columns ``keep`` of Y(q, dq, ddq) with these joint columns, from Y's own kernel.

        Shape (n, len(keep)) or (N, n, len(keep)): the base regressor Y_b, without a kernel
        of its own (:meth:`regressor` with ``keep`` builds one).
        """
        full = self.regressor(q, dq, ddq, columns)
        if out is None:
            return full[..., list(keep)]
        out = self._inputs.output(out, full.shape[:-1] + (len(keep),))
        np.take(full, list(keep), axis=-1, out=out)
        return out
