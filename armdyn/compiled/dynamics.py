"""The runtime object users hold: compiled M, C, g, τ and forward dynamics with input checks."""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from armdyn.chain import Chain
from armdyn.compiled.array_kernels import FastEntries, KernelSet
from armdyn.description import regressor_columns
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
_BY_NAME = {quantity.name: quantity for quantity in QUANTITIES}
_DERIVATIVES = {quantity.name: quantity for quantity in DERIVATIVE_QUANTITIES}


class Dynamics:
    """Compiled M(q), C(q, dq), g(q), τ(q, dq, ddq) and forward dynamics of one arm.

    Every method takes one state (arrays of shape (n,)) or a batch (shape (N, n));
    q in rad (revolute, continuous) or m (prismatic), dq in rad/s or m/s, ddq in
    rad/s² or m/s², tau in N·m or N, all in ``joint_names`` order. Arguments broadcast
    like NumPy: ``tau(Q, dq, 0)`` with Q of shape (N, n) uses the one dq for every state, and
    a number stands for every joint. ``out=`` takes a preallocated float64 array of the
    result's shape and returns it.

    The fastest call is float64 C-contiguous arrays, all of shape (n,) or all (N, n), with
    or without ``out`` (the compiled extension checks them and calls the kernel directly);
    anything else is converted and checked first, which costs a few µs a call (lists and
    tuples about five times the time of arrays for a 6-joint arm). Batches pay that once
    for all their states.

    A Dynamics pickles and deep-copies as its chain, backend and method, and is loaded again
    (from the cache, else by a new build) on the other side, so it can be sent to
    ``multiprocessing`` workers started with ``spawn``.

    Attributes:
        chain: the chain the model was derived from.
        method: the derivation method, ``"fast"`` or ``"christoffel"``.
        joint_names: coordinate order.
        dof: n.
        backend: ``"c"``, ``"llvm"`` or ``"numpy"``.
        joint_terms: armature and friction in the model
            (:class:`~armdyn.urdf.joint_terms.JointTerms`), or None: rigid bodies only.
        timings: seconds spent deriving, generating and compiling (0 when cached).
        from_cache: whether the compiled model came from the disk cache.
    """

    def __init__(self, chain: Chain, backend: str, kernels: KernelSet, timings: dict,
                 from_cache: bool, method: str = "fast", joint_terms=None, regressor=None,
                 derivatives=None, energy=None):
        self.chain = chain
        self.joint_terms = joint_terms
        # columns -> (kernels, seconds to build them): the regressor Y, built on first use
        self._load_regressor = regressor
        self._regressors = {}
        self.method = method
        self.joint_names = chain.joint_names
        self.dof = chain.dof
        self.backend = backend
        self.timings = timings
        self.from_cache = from_cache
        self._kernels = kernels
        self._fast = FastEntries(kernels, _BY_NAME)
        self._symbolic = None
        self._single = (self.dof,)
        self._square = (self.dof, self.dof)
        self._triple = (3, self.dof, self.dof)
        # () -> (kernels, seconds to build them): the derivative functions, loaded on first use
        self._load_derivatives = derivatives
        self._derivatives = None
        self._derivative_fast = None
        # () -> (kernels, seconds to build them): the energy regressors, built on first use
        self._load_energy = energy
        self._energy = None
        self._bind_methods(kernels)

    # Whether the methods of the quantities are bound to the extension's C callables (a
    # parametric model's take p, which the Python methods default to the nominal values).
    _binds_methods = True

    def _bind_methods(self, kernels) -> None:
        """M, C, g, tau, ddq as the extension's C callables, where it has them.

        Each answers from the fast entry when it takes the arguments, which saves the Python
        call around it (≈ 70 ns, a quarter of a 6-joint M); arguments it refuses go to the
        checked path, other call forms to the class's method (bound to this object), so
        results and errors are the method's.
        """
        bind = getattr(kernels, "bind", None)
        if bind is None or not self._binds_methods:
            return
        for quantity in QUANTITIES:
            shape = self._square if quantity.matrix else self._single
            checked = functools.partial(self._run, quantity.name, shape, quantity.inputs)
            method = getattr(type(self), quantity.name).__get__(self)
            callable_ = bind(quantity.name, method, checked)
            if callable_ is not None:
                setattr(self, quantity.name, callable_)

    # -- checks ----------------------------------------------------------------------------

    def _state(self, value, name: str):
        """``value`` as a float64 array of shape (n,) or (N, n) (a scalar: every joint)."""
        array = np.asarray(value)
        if array.dtype.kind == "c":
            raise InputError(f"{name} is complex; give real numbers (rad, m)")
        if array.dtype != np.float64:
            try:
                array = array.astype(float)
            except (TypeError, ValueError) as exc:
                raise InputError(f"{name} is not an array of numbers ({exc})") from None
        n = self.dof
        if array.ndim == 0:
            return np.full(n, float(array))
        if array.ndim in (1, 2) and array.shape[-1] == n:
            return array
        raise InputError(f"{name} has shape {array.shape}; expected ({n},) or (N, {n}) for the "
                         f"joints {', '.join(self.joint_names)} (or a number for all of them)")

    def _states(self, names, values):
        """The inputs as C-contiguous float64 arrays broadcast to one batch shape, like NumPy.

        A single state (n,) or a number goes with every state of a batch (N, n).
        """
        arrays = [self._state(value, name) for name, value in zip(names, values)]
        if all(a.shape == arrays[0].shape for a in arrays):  # no broadcasting needed
            return [np.ascontiguousarray(a) for a in arrays], arrays[0].shape[:-1]
        batch = ()
        for k, (name, array) in enumerate(zip(names, arrays)):
            try:
                batch = np.broadcast_shapes(batch, array.shape[:-1])
            except ValueError:
                raise InputError(f"{name} has batch shape {array.shape[:-1]} but "
                                 f"{', '.join(names[:k])} {'has' if k == 1 else 'have'} "
                                 f"{batch}; give them the same number of states, or one state "
                                 "for all") from None
        shape = batch + (self.dof,)
        return [np.ascontiguousarray(a if a.shape == shape else np.broadcast_to(a, shape))
                for a in arrays], batch

    def _fail_non_finite(self, names, arrays, state):
        for name, array in zip(names, arrays):
            row = array.reshape(-1, self.dof)[state]
            if not np.all(np.isfinite(row)):
                where = f" (state {state})" if array.ndim == 2 else ""
                raise InputError(f"{name}{where} is not finite: {row.tolist()}")
        raise InputError(f"non-finite input at state {state}")

    # Set by ParametricDynamics: whether the functions take parameters p before out.
    takes_parameters = False

    def _output(self, out, shape: tuple):
        """``out`` checked (or a new array); the error says which property is wrong."""
        if out is None:
            return np.empty(shape)
        wanted = f"give a writable C-contiguous float64 array of shape {shape}"
        if type(out) is not np.ndarray:
            hint = "" if self.takes_parameters else (
                " (this model has no parameters p; to pass them, build it with "
                "arm.dynamics(parameters=...))")
            kind = (f"{type(out).__name__} (an ndarray subclass)" if isinstance(out, np.ndarray)
                    else type(out).__name__)
            raise InputError(f"out is a {kind}; {wanted}{hint}")
        problems = []
        if out.dtype != np.float64:
            problems.append(f"its dtype is {out.dtype}, not float64")
        if out.shape != shape:
            problems.append(f"its shape is not {shape}")
        if not out.flags.c_contiguous:
            problems.append("it is Fortran-order (column-major)" if out.flags.f_contiguous
                            else "it is not contiguous (a strided view)")
        if not out.flags.writeable:
            problems.append("it is read-only")
        if problems:
            raise InputError(f"out is a {out.dtype} array of shape {out.shape}; "
                             f"{', '.join(problems)}: {wanted}")
        return out

    def _run(self, kernel: str, shape: tuple, names: tuple, values: tuple, out=None,
             kernels=None):
        """The checked path: any array-like input, with errors that say what is wrong."""
        checked, batch = self._states(names, values)
        out = self._output(out, batch + shape)
        code = getattr(kernels or self._kernels, kernel)(*checked, out)
        if code is None:  # pragma: no cover - _states made the buffers right
            raise BackendError(f"internal error: kernel {kernel} refused checked buffers")
        if code > 0:
            self._fail_non_finite(list(names), checked, code - 1)
        if code < 0:
            raise SingularMassMatrixError(f"M(q) is not positive definite at state {-code - 1}: "
                                          "forward dynamics undefined (is a body massless?)")
        return out

    # -- the dynamics ----------------------------------------------------------------------
    # Each method first calls the kernel set's fast entry (``M_fast`` ...: it checks the
    # arrays and allocates the result itself, and answers None unless every input is a
    # float64 C-contiguous array of shape (n,) or (N, n), all alike, out None or right, and
    # every state computed), so that a call costs little more than the arithmetic; anything
    # else takes the checked path, which converts, broadcasts and says what is wrong. The
    # calls are written out in each method on purpose: a shared helper taking *args costs
    # about 0.2 µs a call, as much as a single M.

    def M(self, q, out=None):
        """Mass matrix, shape (n, n) or (N, n, n), kg·m² (revolute) / kg (prismatic)."""
        result = self._fast.M(q, out)
        if result is None:
            return self._run("M", self._square, ("q",), (q,), out)
        return result

    def C(self, q, dq, out=None):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n); C(q, dq)·dq is the bias."""  # noqa: D402
        result = self._fast.C(q, dq, out)
        if result is None:
            return self._run("C", self._square, ("q", "dq"), (q, dq), out)
        return result

    def g(self, q, out=None):
        """Generalised gravity, shape (n,) or (N, n), N·m or N."""
        result = self._fast.g(q, out)
        if result is None:
            return self._run("g", self._single, ("q",), (q,), out)
        return result

    def tau(self, q, dq, ddq, out=None):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n)."""
        result = self._fast.tau(q, dq, ddq, out)
        if result is None:
            return self._run("tau", self._single, ("q", "dq", "ddq"), (q, dq, ddq), out)
        return result

    def ddq(self, q, dq, tau, out=None):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        result = self._fast.ddq(q, dq, tau, out)
        if result is None:
            return self._run("ddq", self._single, ("q", "dq", "tau"), (q, dq, tau), out)
        return result

    # -- derivatives ---------------------------------------------------------------------------
    # Same checks, broadcasting and fast path as above, on the derivative functions' kernels
    # (built when first asked for). The (3, n, n) results are returned as their three blocks.

    def derivative_kernels(self):
        """The derivative functions' kernel set, built (or loaded from the cache) on first use.

        The seconds that took are ``timings["derivatives"]``.

        Raises:
            BackendError: this Dynamics was made without a way to build them.
            CompilationError: the C compiler failed on them.
        """
        if self._derivatives is None:
            kernels = self._build_on_first_use(self._load_derivatives, "derivatives",
                                               "derivative kernels")
            self._derivative_fast = FastEntries(kernels, _DERIVATIVES)
            self._derivatives = kernels
            self._bind_derivatives(kernels)
        return self._derivatives

    def _derivative_entries(self) -> FastEntries:
        """The fast entries of :meth:`derivative_kernels` (built on first use)."""
        if self._derivative_fast is None:
            self.derivative_kernels()
        return self._derivative_fast

    def _bind_derivatives(self, kernels) -> None:
        """The derivative methods as the extension's C callables (as :meth:`_bind_methods`).

        Bound when the derivative kernels load, as M, C, g, τ and ddq are with the model.
        """
        bind = getattr(kernels, "bind", None)
        if bind is None or not self._binds_methods:
            return
        for quantity in DERIVATIVE_QUANTITIES:
            shape = self._triple if quantity.blocks == 3 else self._square
            checked = functools.partial(self._checked_derivative, quantity.name, shape,
                                        quantity.inputs)
            method = getattr(type(self), quantity.name).__get__(self)
            callable_ = bind(quantity.name, method, checked)
            if callable_ is not None:
                setattr(self, quantity.name, callable_)

    def _checked_derivative(self, name, shape, names, inputs, out):
        """The checked path of a derivative function (the blocks, for those of three)."""
        result = self._run(name, shape, names, inputs, out, kernels=self._derivatives)
        return _blocks(result) if shape == self._triple else result

    def tau_derivatives(self, q, dq, ddq, out=None):
        """∂τ/∂q, ∂τ/∂dq and ∂τ/∂ddq = M of τ(q, dq, ddq), each (n, n) or (N, n, n).

        Entry (i, k) of each is ∂τ_i/∂x_k (x = q in rad or m, dq, ddq). ``out``: a float64
        array of shape (3, n, n) or (N, 3, n, n), whose three blocks are returned.
        """
        blocks = (self._derivative_fast or self._derivative_entries()).tau_derivatives(
            q, dq, ddq, out)
        if blocks is None:
            return _blocks(self._run("tau_derivatives", self._triple, ("q", "dq", "ddq"),
                                     (q, dq, ddq), out, kernels=self._derivatives))
        return blocks

    def ddq_derivatives(self, q, dq, tau, out=None):
        """∂ddq/∂q, ∂ddq/∂dq and ∂ddq/∂τ = M⁻¹ of forward dynamics, each (n, n) or (N, n, n).

        ∂ddq/∂x = −M⁻¹ ∂τ/∂x at ddq = M⁻¹ (τ − C dq − g). ``out`` as for
        :meth:`tau_derivatives`.

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        blocks = (self._derivative_fast or self._derivative_entries()).ddq_derivatives(
            q, dq, tau, out)
        if blocks is None:
            return _blocks(self._run("ddq_derivatives", self._triple, ("q", "dq", "tau"),
                                     (q, dq, tau), out, kernels=self._derivatives))
        return blocks

    def g_derivative(self, q, out=None):
        """∂g/∂q, shape (n, n) or (N, n, n): entry (i, k) is ∂g_i/∂q_k."""
        result = (self._derivative_fast or self._derivative_entries()).g_derivative(q, out)
        if result is None:
            return self._run("g_derivative", self._square, ("q",), (q,), out,
                             kernels=self._derivatives)
        return result

    def Minv(self, q, out=None):
        """The inverse mass matrix M(q)⁻¹, shape (n, n) or (N, n, n).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        result = (self._derivative_fast or self._derivative_entries()).Minv(q, out)
        if result is None:
            return self._run("Minv", self._square, ("q",), (q,), out, kernels=self._derivatives)
        return result

    # -- linear in the parameters ------------------------------------------------------------

    def regressor_kernels(self, columns=None, keep=None):
        """The kernel set of Y with these joint columns, built (or loaded) on first use.

        Args:
            columns: kinds of :data:`armdyn.urdf.joint_terms.REGRESSOR_COLUMNS`; None: the
                model's joint terms. The seconds the build took are ``timings["regressor"]``.
            keep: indices of the columns computed, in order (None: all).

        Raises:
            BackendError: this Dynamics was made without a way to build them.
        """
        columns = self._columns(columns)
        key = (columns, None if keep is None else tuple(int(c) for c in keep))
        kernels = self._regressors.get(key)
        if kernels is None:
            if self._load_regressor is None:
                raise BackendError("this Dynamics was made without a regressor; compile it "
                                   "with armdyn.compile_dynamics")
            kernels, seconds = self._load_regressor(*key)
            self.timings = {**self.timings, "regressor": seconds}
            self._regressors[key] = kernels
        return kernels

    def _columns(self, columns) -> tuple:
        if columns is None:
            return tuple(self.joint_terms.kinds) if self.joint_terms else ()
        return regressor_columns(columns)

    def regressor_width(self, columns=None) -> int:
        """Columns of Y: 10 per body, then one per joint for each joint column."""
        return self.dof * (10 + len(self._columns(columns)))

    def regressor(self, q, dq, ddq, columns=None, out=None, keep=None):
        """The regressor Y(q, dq, ddq) with Y @ π = τ, shape (n, w) or (N, n, w).

        π is :meth:`armdyn.Arm.inertial_parameters`: per body, about its joint frame's origin
        in Pinocchio's order, [m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]; then one
        column per joint for each joint column: ddq_j (armature), dq_j (viscous), sign(dq_j)
        (Coulomb, sign(0) = 0), 1 (offset). w = 10 n + n · (joint columns).

        Args:
            q, dq, ddq: the state, as for :meth:`tau`.
            columns: joint columns (``"armature"``, ``"viscous"``, ``"coulomb"``,
                ``"offset"``); None: those of the model's joint terms.
            out: a preallocated float64 array of the result's shape.
            keep: indices of the columns to compute, in order (a kernel of its own, built on
                first use; the base parameters' Y_b); None: all.
        """
        if columns is None and self.joint_terms is None and keep is None:
            kernels = self._regressors.get(((), None)) or self.regressor_kernels(())
            shape = (self.dof, 10 * self.dof)
        else:
            kernels = self.regressor_kernels(columns, keep)
            shape = (self.dof, self.regressor_width(columns) if keep is None else len(keep))
        fast = getattr(kernels, "Y_fast", None)
        result = None if fast is None else fast(q, dq, ddq, out)
        if result is not None and result.shape[-2:] == shape:
            return result
        checked, batch = self._states(("q", "dq", "ddq"), (q, dq, ddq))
        out = self._output(out, batch + shape)
        code = kernels.Y(*checked, out)
        if code is None:  # pragma: no cover - _states made the buffers right
            raise BackendError("internal error: kernel Y refused checked buffers")
        if code > 0:
            self._fail_non_finite(["q", "dq", "ddq"], checked, code - 1)
        return out

    def energy_kernels(self):
        """The energy regressors' kernel set [y_T, y_V], built (or loaded) on first use.

        The seconds that took are ``timings["energy"]``.

        Raises:
            BackendError: this Dynamics was made without a way to build them.
        """
        if self._energy is None:
            self._energy = self._build_on_first_use(self._load_energy, "energy",
                                                    "energy regressors")
        return self._energy

    def _build_on_first_use(self, load, timing: str, what: str):
        """Kernels of ``load()``, its seconds recorded as ``timings[timing]``.

        Raises:
            BackendError: ``load`` is None: this Dynamics cannot build them.
        """
        if load is None:
            raise BackendError(f"{type(self).__name__} has no {what} (a parametric model's do "
                               "not take p): use a model without parameters, arm.dynamics()")
        kernels, seconds = load()
        self.timings = {**self.timings, timing: seconds}
        return kernels

    def _energy_rows(self, q, dq, out, row: int):
        """Row ``row`` of [y_T; y_V] (10 n numbers, or (N, 10 n)), into ``out`` if given."""
        kernels = self._energy or self.energy_kernels()
        width = 10 * self.dof
        if (out is None and type(q) is np.ndarray and q.ndim == 1 and type(dq) is np.ndarray
                and dq.ndim == 1):
            result = np.empty(2 * width)
            if kernels.Y(q, dq, dq, result) == 0:
                return result[row * width:(row + 1) * width]
        names = ("q", "dq") if row == 0 else ("q", "q")
        checked, batch = self._states(names, (q, dq))
        rows = np.empty(batch + (2, width))
        code = kernels.Y(checked[0], checked[1], checked[1], rows)
        if code is None:  # pragma: no cover - _states made the buffers right
            raise BackendError("internal error: the energy kernel refused checked buffers")
        if code > 0:
            self._fail_non_finite(list(names), checked, code - 1)
        if out is None:
            return np.ascontiguousarray(rows[..., row, :])
        out = self._output(out, batch + (width,))
        out[...] = rows[..., row, :]
        return out

    def kinetic_energy_regressor(self, q, dq, out=None):
        """y_T(q, dq) with y_T @ π = T = ½ dqᵀ M(q) dq, shape (10 n,) or (N, 10 n).

        π is :meth:`armdyn.Arm.inertial_parameters` (the bodies' ten parameters each, without
        joint terms). T in J; q, dq as for :meth:`tau`; ``out`` as for :meth:`regressor`.
        """
        return self._energy_rows(q, dq, out, 0)

    def potential_energy_regressor(self, q, out=None):
        """y_V(q) with y_V @ π = V, shape (10 n,) or (N, 10 n).

        V = −Σ m_i g0ᵀ c_i (J), c_i the centre of mass in the URDF root's frame: zero for
        mass at the root's origin, as Pinocchio's ``computePotentialEnergy``; g(q) = ∂V/∂q.
        Only the mass and first-moment entries (the first four of each body) are nonzero.
        """
        return self._energy_rows(q, q, out, 1)  # V does not depend on dq: q stands in for it

    # -- for benchmarks ----------------------------------------------------------------------

    def unchecked(self, name: str):
        """The bare kernel of a quantity, without checks: ``kernel(*inputs, out) -> status``.

        For timing the arithmetic alone. Inputs and ``out`` must be float64 and C-contiguous
        (``out`` preallocated with the result's shape); the status code is that of
        :class:`~armdyn.compiled.array_kernels.KernelSet` (0 when done).

        Raises:
            InputError: ``name`` is not one of :data:`QUANTITIES`.
        """
        if name in _DERIVATIVES:
            return getattr(self.derivative_kernels(), name)
        if name not in _BY_NAME:
            raise InputError(f"unknown quantity {name!r}; valid: "
                             f"{', '.join([*_BY_NAME, *_DERIVATIVES])}")
        return getattr(self._kernels, name)

    def set_threads(self, count: int) -> None:
        """Threads a large batch is split over (default ``ARMDYN_THREADS`` or the cores)."""
        self._kernels.set_threads(int(count))

    def pool_stats(self) -> dict | None:
        """Batches of the model's functions since loading: over the thread pool or alone.

        ``{"pooled", "alone", "waited", "workers"}``: batches large enough for threads that
        ran over the pool, that ran on the calling thread alone (no core free, backing off
        after a wait, or the pool busy with another call), that waited long for a worker;
        and the workers started. None for the array backends (no pool).
        """
        stats = getattr(self._kernels, "pool_stats", None)
        return stats() if stats else None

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


class ParametricDynamics(Dynamics):
    """A :class:`Dynamics` whose URDF numbers named in ``parameters`` are inputs too.

    Every function takes them as its last argument ``p`` before ``out``: shape (k,) (one set
    for every state) or (N, k), broadcasting against the states like them; None (default)
    stands for :attr:`nominal`, the URDF's values. Values that make a body non-physical are
    not refused by the functions (they are evaluated as given); :meth:`check_parameters`
    tells. The bare kernels of :meth:`unchecked` take ``p`` (float64, (k,) or (N, k)) after
    the states and before ``out``.

    Attributes:
        parameters: the names of the entries of ``p``: URDF parameters
            (:mod:`armdyn.urdf.parameters`), or a parameter file's symbols.
        nominal: their nominal values (the URDF's, or the file's), float64 of shape (k,).
        space: every parameter of the chain with its URDF value.
        parameter_map: what the entries of ``p`` set
            (:class:`~armdyn.urdf.parameter_map.ParameterMap`).
    """

    _binds_methods = False

    def __init__(self, chain: Chain, backend: str, kernels: KernelSet, timings: dict,
                 from_cache: bool, method: str, space, parameter_map, joint_terms=None,
                 regressor=None, derivatives=None):
        super().__init__(chain, backend, kernels, timings, from_cache, method, joint_terms,
                         regressor, derivatives)
        self.space = space
        self.parameter_map = parameter_map
        self.takes_parameters = True
        self.parameters = list(parameter_map.inputs)
        self.nominal = np.array(parameter_map.nominal, dtype=float)
        self.nominal.setflags(write=False)

    def _parameter_values(self, p):
        """``p`` as float64 of shape (k,) or (N, k) (None: the nominal values)."""
        if p is None:
            return self.nominal
        k = len(self.parameters)
        try:
            array = np.asarray(p, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InputError(f"p is not an array of numbers ({exc})") from None
        if array.ndim in (1, 2) and array.shape[-1] == k:
            return np.ascontiguousarray(array)
        raise InputError(f"p has shape {array.shape}; expected ({k},) or (N, {k}) for the "
                         f"parameters {', '.join(self.parameters[:4])}"
                         + (", ..." if k > 4 else ""))

    def _run(self, kernel: str, shape: tuple, names: tuple, values: tuple, out=None, p=None,
             kernels=None):
        """The checked path with parameters: states and p broadcast against each other."""
        params = self._parameter_values(p)
        if params.ndim == 2:  # a batch of parameters: the states follow it
            values = values + (np.zeros((params.shape[0], self.dof)),)
            names = names + ("p",)
        checked, batch = self._states(names, values)
        if params.ndim == 2:
            checked = checked[:-1]
            if params.shape[0] != checked[0].reshape(-1, self.dof).shape[0]:
                raise InputError(f"p has {params.shape[0]} sets but the states have batch "
                                 f"shape {batch}; give one set, or one per state")
        out = self._output(out, batch + shape)
        code = getattr(kernels or self._kernels, kernel)(*checked, params, out)
        if code is None:  # pragma: no cover - the buffers were made right above
            raise BackendError(f"internal error: kernel {kernel} refused checked buffers")
        if code > 0:
            self._fail_non_finite_p(list(names), checked, params, code - 1)
        if code < 0:
            raise SingularMassMatrixError(f"M(q) is not positive definite at state {-code - 1}: "
                                          "forward dynamics undefined (is a body massless, or "
                                          "are the parameters non-physical?)")
        return out

    def _fail_non_finite_p(self, names, arrays, params, state):
        rows = params.reshape(-1, params.shape[-1])  # one set, or one per state
        row = rows[min(state, rows.shape[0] - 1)]
        if not np.all(np.isfinite(row)):
            bad = [name for name, v in zip(self.parameters, row) if not np.isfinite(v)]
            raise InputError(f"p (state {state}) is not finite: {', '.join(bad)}")
        self._fail_non_finite(names, arrays, state)

    # The fast entries as in Dynamics, with p (None: the nominal values) before out.

    def M(self, q, p=None, out=None):
        """Mass matrix, shape (n, n) or (N, n, n); ``p``: the parameters (None: nominal)."""
        result = self._fast.M(q, self.nominal if p is None else p, out)
        if result is None:
            return self._run("M", self._square, ("q",), (q,), out, p)
        return result

    def C(self, q, dq, p=None, out=None):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n), at parameters ``p``."""
        result = self._fast.C(q, dq, self.nominal if p is None else p, out)
        if result is None:
            return self._run("C", self._square, ("q", "dq"), (q, dq), out, p)
        return result

    def g(self, q, p=None, out=None):
        """Generalised gravity, shape (n,) or (N, n), at parameters ``p``."""
        result = self._fast.g(q, self.nominal if p is None else p, out)
        if result is None:
            return self._run("g", self._single, ("q",), (q,), out, p)
        return result

    def tau(self, q, dq, ddq, p=None, out=None):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n), at parameters ``p``."""
        result = self._fast.tau(q, dq, ddq, self.nominal if p is None else p, out)
        if result is None:
            return self._run("tau", self._single, ("q", "dq", "ddq"), (q, dq, ddq), out, p)
        return result

    def ddq(self, q, dq, tau, p=None, out=None):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n), at parameters ``p``.

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        result = self._fast.ddq(q, dq, tau, self.nominal if p is None else p, out)
        if result is None:
            return self._run("ddq", self._single, ("q", "dq", "tau"), (q, dq, tau), out, p)
        return result

    # -- derivatives, at parameters p ---------------------------------------------------------

    def tau_derivatives(self, q, dq, ddq, p=None, out=None):
        """∂τ/∂q, ∂τ/∂dq and M of τ(q, dq, ddq) at parameters ``p``, each (n, n) or (N, n, n).

        As :meth:`Dynamics.tau_derivatives`; ``p`` as for :meth:`tau` (None: nominal).
        """
        return _blocks(self._derivative("tau_derivatives", self._triple, ("q", "dq", "ddq"),
                                        (q, dq, ddq), p, out))

    def ddq_derivatives(self, q, dq, tau, p=None, out=None):
        """∂ddq/∂q, ∂ddq/∂dq and M⁻¹ of forward dynamics at parameters ``p``.

        As :meth:`Dynamics.ddq_derivatives`; ``p`` as for :meth:`tau` (None: nominal).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        return _blocks(self._derivative("ddq_derivatives", self._triple, ("q", "dq", "tau"),
                                        (q, dq, tau), p, out))

    def g_derivative(self, q, p=None, out=None):
        """∂g/∂q at parameters ``p``, shape (n, n) or (N, n, n)."""
        return self._derivative("g_derivative", self._square, ("q",), (q,), p, out)

    def Minv(self, q, p=None, out=None):
        """M(q)⁻¹ at parameters ``p``, shape (n, n) or (N, n, n).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        return self._derivative("Minv", self._square, ("q",), (q,), p, out)

    def _derivative(self, name, shape, names, inputs, p, out):
        """A derivative function: its fast entry, or else the checked path (built on first use)."""
        entries = self._derivative_fast or self._derivative_entries()
        result = getattr(entries, name)(*inputs, self.nominal if p is None else p, out)
        if result is None:
            result = self._run(name, shape, names, inputs, out, p, self._derivatives)
        return result

    def values(self, **named) -> np.ndarray:
        """``p`` with the nominal values except those given by name (``values(**{"a.mass": 2})``).

        Raises:
            InputError: a name is not one of :attr:`parameters`, or a value is not a finite
                number.
        """
        p = self.nominal.copy()
        for name, value in named.items():
            if name not in self.parameters:
                raise InputError(self.space.unknown_message(name, self.parameters))
            try:
                number = float(value)
            except (TypeError, ValueError):
                number = math.nan
            if not math.isfinite(number):
                nominal = self.nominal[self.parameters.index(name)]
                raise InputError(f"values: {name} = {value!r:.40} is not a finite number; give "
                                 f"one (nominal {nominal:g})")
            p[self.parameters.index(name)] = number
        return p

    def check_parameters(self, p) -> None:
        """Refuse parameter values that make a link non-physical.

        Raises:
            InputError: naming the link (and the set, for a batch): a negative mass, or an
                inertia tensor that is not positive semi-definite or whose principal moments
                fail the triangle inequality.
        """
        params = self._parameter_values(p)
        for index, row in enumerate(params.reshape(-1, len(self.parameters))):
            problem = self.space.non_physical(self.parameter_map.urdf_values(row))
            if problem:
                where = f" (set {index})" if params.ndim == 2 else ""
                raise InputError(f"p{where}: {problem}")

    @property
    def symbolic(self):
        """The model as SymPy matrices, parameters as the symbols ``p0, p1, …``."""
        if self._symbolic is None:
            # Deferred: SymPy takes about 0.5 s to import, and only this view needs it.
            from armdyn.symbolic.equations import derive
            from armdyn.symbolic.sympy_view import SymbolicModel

            self._symbolic = SymbolicModel(derive(self.chain, "christoffel", self.space,
                                                  self.parameter_map))
        return self._symbolic

    def __repr__(self) -> str:
        return (f"ParametricDynamics({self.chain.robot_name!r}, {self.dof} dof, "
                f"{len(self.parameters)} parameters, backend={self.backend!r})")


def _blocks(result):
    """The three blocks of a (3, n, n) or (N, 3, n, n) result, as views (a tuple: already)."""
    if isinstance(result, tuple):  # from the extension's fast entry
        return result
    return result[..., 0, :, :], result[..., 1, :, :], result[..., 2, :, :]
