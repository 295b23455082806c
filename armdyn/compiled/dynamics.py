"""The runtime object users hold: compiled M, C, g, τ and forward dynamics with input checks."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from armdyn.chain import Chain
from armdyn.compiled.array_kernels import KernelSet
from armdyn.errors import BackendError, InputError, SingularMassMatrixError


class Quantity(NamedTuple):
    """One function of a :class:`Dynamics`.

    Attributes:
        name: the method's name (``"M"``, ``"C"``, ``"g"``, ``"tau"``, ``"ddq"``).
        inputs: the names of its arguments, in order.
        matrix: True for an (n, n) result, False for an (n,) one.
        meaning: what it computes, with units.
    """

    name: str
    inputs: tuple[str, ...]
    matrix: bool
    meaning: str

    def shape(self, dof: int) -> tuple[int, ...]:
        """The result's shape for one state."""
        return (dof, dof) if self.matrix else (dof,)


# Every quantity a Dynamics computes: validation, snapshots and benchmarks read this table.
QUANTITIES = (
    Quantity("M", ("q",), True, "mass matrix M(q), kg·m² (revolute) / kg (prismatic)"),
    Quantity("C", ("q", "dq"), True, "Christoffel Coriolis matrix C(q, dq); C·dq is the bias"),
    Quantity("g", ("q",), False, "generalised gravity g(q), N·m or N"),
    Quantity("tau", ("q", "dq", "ddq"), False, "inverse dynamics τ = M ddq + C dq + g"),
    Quantity("ddq", ("q", "dq", "tau"), False, "forward dynamics ddq = M⁻¹ (τ − C dq − g)"),
)
_BY_NAME = {quantity.name: quantity for quantity in QUANTITIES}


class Dynamics:
    """Compiled M(q), C(q, dq), g(q), τ(q, dq, ddq) and forward dynamics of one arm.

    Every method takes one state (arrays of shape (n,)) or a batch (shape (N, n));
    q in rad (revolute, continuous) or m (prismatic), dq in rad/s or m/s, ddq in
    rad/s² or m/s², tau in N·m or N, all in ``joint_names`` order.

    Attributes:
        chain: the chain the model was derived from.
        method: the derivation method, ``"fast"`` or ``"christoffel"``.
        joint_names: coordinate order.
        dof: n.
        backend: ``"c"``, ``"llvm"`` or ``"numpy"``.
        timings: seconds spent deriving, generating and compiling (0 when cached).
        from_cache: whether the compiled model came from the disk cache.
    """

    def __init__(self, chain: Chain, backend: str, kernels: KernelSet, timings: dict,
                 from_cache: bool, method: str = "fast"):
        self.chain = chain
        self.method = method
        self.joint_names = chain.joint_names
        self.dof = chain.dof
        self.backend = backend
        self.timings = timings
        self.from_cache = from_cache
        self._kernels = kernels
        self._symbolic = None
        self._single = (self.dof,)
        self._square = (self.dof, self.dof)

    # -- checks ----------------------------------------------------------------------------

    def _state(self, value, name: str):
        if np.iscomplexobj(value):
            raise InputError(f"{name} is complex; give real numbers (rad, m)")
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name} is not an array of numbers ({exc})") from None
        n = self.dof
        if array.ndim == 1 and array.shape[0] == n:
            return np.ascontiguousarray(array), ()
        if array.ndim == 2 and array.shape[1] == n:
            return np.ascontiguousarray(array), (array.shape[0],)
        raise InputError(f"{name} has shape {array.shape}; expected ({n},) or (N, {n}) for the "
                         f"joints {', '.join(self.joint_names)}")

    def _states(self, **arrays):
        checked, batch = [], None
        for name, value in arrays.items():
            array, shape = self._state(value, name)
            if batch is not None and shape != batch:
                first = next(iter(arrays))
                raise InputError(f"{name} has batch shape {shape} but {first} has {batch}; "
                                 "give them the same number of states")
            batch = shape
            checked.append(array)
        return checked, batch

    def _fail_non_finite(self, names, arrays, state):
        for name, array in zip(names, arrays):
            row = array.reshape(-1, self.dof)[state]
            if not np.all(np.isfinite(row)):
                where = f" (state {state})" if array.ndim == 2 else ""
                raise InputError(f"{name}{where} is not finite: {row.tolist()}")
        raise InputError(f"non-finite input at state {state}")

    def _run(self, kernel: str, shape: tuple, names: tuple, *values):
        """The checked path: any array-like input, with errors that say what is wrong."""
        (checked, batch) = self._states(**dict(zip(names, values)))
        out = np.empty(batch + shape)
        code = getattr(self._kernels, kernel)(*checked, out)
        if code is None:  # pragma: no cover - _states made the buffers right
            raise BackendError(f"internal error: kernel {kernel} refused checked buffers")
        if code > 0:
            self._fail_non_finite(list(names), checked, code - 1)
        if code < 0:
            raise SingularMassMatrixError(f"M(q) is not positive definite at state {-code - 1}: "
                                          "forward dynamics undefined (is a body massless?)")
        return out

    # -- the dynamics ----------------------------------------------------------------------
    # Each method first tries the kernel directly on a 1-D float64 array (the kernel checks
    # sizes and dtype itself and answers 0 only when all is right), so that a single call
    # costs little more than the arithmetic; anything else takes the checked path. The fast
    # path is written out in each method on purpose: a shared helper taking *args costs about
    # 0.2 µs a call, a fifth of a single M.

    def M(self, q):
        """Mass matrix, shape (n, n) or (N, n, n), kg·m² (revolute) / kg (prismatic)."""
        if type(q) is np.ndarray and q.ndim == 1:
            out = np.empty(self._square)
            if self._kernels.M(q, out) == 0:
                return out
        return self._run("M", self._square, ("q",), q)

    def C(self, q, dq):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n); C(q, dq)·dq is the bias."""
        if type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray and dq.ndim == 1:
            out = np.empty(self._square)
            if self._kernels.C(q, dq, out) == 0:
                return out
        return self._run("C", self._square, ("q", "dq"), q, dq)

    def g(self, q):
        """Generalised gravity, shape (n,) or (N, n), N·m or N."""
        if type(q) is np.ndarray and q.ndim == 1:
            out = np.empty(self._single)
            if self._kernels.g(q, out) == 0:
                return out
        return self._run("g", self._single, ("q",), q)

    def tau(self, q, dq, ddq):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n)."""
        if (type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray and dq.ndim == 1
                and type(ddq) is np.ndarray and ddq.ndim == 1):
            out = np.empty(self._single)
            if self._kernels.tau(q, dq, ddq, out) == 0:
                return out
        return self._run("tau", self._single, ("q", "dq", "ddq"), q, dq, ddq)

    def ddq(self, q, dq, tau):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        if (type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray and dq.ndim == 1
                and type(tau) is np.ndarray and tau.ndim == 1):
            out = np.empty(self._single)
            if self._kernels.ddq(q, dq, tau, out) == 0:
                return out
        return self._run("ddq", self._single, ("q", "dq", "tau"), q, dq, tau)

    # -- for benchmarks ----------------------------------------------------------------------

    def unchecked(self, name: str):
        """The bare kernel of a quantity, without checks: ``kernel(*inputs, out) -> status``.

        For timing the arithmetic alone. Inputs and ``out`` must be float64 and C-contiguous
        (``out`` preallocated with the result's shape); the status code is that of
        :class:`~armdyn.compiled.array_kernels.KernelSet` (0 when done).

        Raises:
            InputError: ``name`` is not one of :data:`QUANTITIES`.
        """
        if name not in _BY_NAME:
            raise InputError(f"unknown quantity {name!r}; valid: {', '.join(_BY_NAME)}")
        return getattr(self._kernels, name)

    def set_threads(self, count: int) -> None:
        """Threads a large batch is split over (default ``ARMDYN_THREADS`` or the cores)."""
        self._kernels.set_threads(int(count))

    @property
    def symbolic(self):
        """The model as SymPy matrices (:class:`armdyn.symbolic.sympy_view.SymbolicModel`)."""
        if self._symbolic is None:
            # Deferred: SymPy takes about 0.5 s to import, and only this view needs it.
            from armdyn.symbolic.equations import derive
            from armdyn.symbolic.sympy_view import SymbolicModel

            self._symbolic = SymbolicModel(derive(self.chain, "christoffel"))
        return self._symbolic

    def __repr__(self) -> str:
        return (f"Dynamics({self.chain.robot_name!r}, {self.dof} dof, backend={self.backend!r}, "
                f"method={self.method!r})")
