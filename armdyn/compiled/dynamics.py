"""The runtime objects users hold: a compiled model composed of families of kernels.

:class:`Dynamics` (every number the URDF's) and :class:`ParametricDynamics` (some numbers
inputs ``p``) are siblings over :class:`~armdyn.compiled.model.CompiledModel`: each
composes the families of :mod:`armdyn.compiled.families` and
:mod:`armdyn.compiled.regressors`, and has only the functions it can run.
"""

from __future__ import annotations

import math

import numpy as np

from armdyn.compiled.families import EnergyRegressors, Loader
from armdyn.compiled.frame_parametric import ParametricFrameMethods, with_wrenches
from armdyn.compiled.frames import FrameMethods, ddq_with_wrenches, tau_with_wrenches
from armdyn.compiled.inputs import Inputs
from armdyn.compiled.model import CompiledModel
from armdyn.compiled.quantities import DERIVATIVE_QUANTITIES, QUANTITIES, Quantity
from armdyn.compiled.regressors import Regressors
from armdyn.compiled.request import BuildRequest
from armdyn.errors import BackendError, InputError


class Dynamics(FrameMethods, CompiledModel):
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

    def __init__(self, request: BuildRequest, kernels, loader: Loader, timings: dict,
                 from_cache: bool):
        super().__init__(request, kernels, loader, timings, from_cache,
                         Inputs.of_chain(request.chain))
        self._regressors = Regressors(request, loader, request.joint_terms, self._inputs,
                                      loaded=lambda seconds: self._record("regressor", seconds))
        self._energy = EnergyRegressors(self._inputs, request.energy(), loader,
                                        loaded=lambda seconds: self._record("energy", seconds))
        self._model.bind(self)

    def _derivatives_loaded(self, seconds: float) -> None:
        super()._derivatives_loaded(seconds)
        self._derivatives.bind(self)  # as M, C, g, τ and ddq are with the model

    # -- the dynamics ----------------------------------------------------------------------
    # Each method first calls the kernel set's fast entry (``M_fast`` ...: it checks the
    # arrays and allocates the result itself, and answers None unless every input is a
    # float64 C-contiguous array of shape (n,) or (N, n), all alike, out None or right, and
    # every state computed), so that a call costs little more than the arithmetic; anything
    # else takes the checked path, which converts, broadcasts and says what is wrong. With
    # the C backend these methods are replaced per object by the extension's C callables
    # (``help(dyn.M)``), which do the same without the Python call. The calls are written
    # out in each method on purpose: a shared helper taking *args costs about 0.2 µs a call,
    # as much as a single M.

    def M(self, q, out=None):
        """Mass matrix, shape (n, n) or (N, n, n), kg·m² (revolute) / kg (prismatic)."""
        result = self._fast.M(q, out)
        return self._model.checked("M", (q,), out) if result is None else result

    def C(self, q, dq, out=None):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n); C(q, dq)·dq is the bias."""  # noqa: D402
        result = self._fast.C(q, dq, out)
        return self._model.checked("C", (q, dq), out) if result is None else result

    def g(self, q, out=None):
        """Generalised gravity, shape (n,) or (N, n), N·m or N."""
        result = self._fast.g(q, out)
        return self._model.checked("g", (q,), out) if result is None else result

    def tau(self, q, dq, ddq, out=None, *, wrenches=None, wrench_reference="local"):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n).

        ``wrenches``: ``{frame: w}``, w = [force (N); torque (N·m)] at the frame's origin, in
        the frame's axes (``wrench_reference="local_world_aligned"``: world axes), shape (6,)
        or (N, 6); then τ = M ddq + C dq + g − Σ J(frame)ᵀ w, as Pinocchio's ``rnea`` with
        ``fext`` (:func:`armdyn.compiled.frames.tau_with_wrenches`).
        """
        if wrenches is not None:
            if out is None and type(wrenches) is dict:  # the C kernels x − Jᵀ w, if built
                try:
                    table = self._frame_fast["wrench"][wrench_reference]
                    tau = self.tau(q, dq, ddq)
                    for name, wrench in wrenches.items():  # in place: τ is this call's own
                        tau = table[name](q, tau, wrench, tau)
                    if tau is not None:
                        return tau
                except (KeyError, TypeError):
                    pass
            return tau_with_wrenches(self, q, dq, ddq, wrenches, wrench_reference, out)
        result = self._fast.tau(q, dq, ddq, out)
        return self._model.checked("tau", (q, dq, ddq), out) if result is None else result

    def ddq(self, q, dq, tau, out=None, *, wrenches=None, wrench_reference="local"):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n).

        ``wrenches``, ``wrench_reference``: external wrenches on frames, as for :meth:`tau`;
        then ddq = M⁻¹ (τ + Σ Jᵀ w − C dq − g), as Pinocchio's ``aba`` with ``fext``.

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        if wrenches is not None:
            return ddq_with_wrenches(self, q, dq, tau, wrenches, wrench_reference, out)
        result = self._fast.ddq(q, dq, tau, out)
        return self._model.checked("ddq", (q, dq, tau), out) if result is None else result

    # -- derivatives (built when first asked for; the (3, n, n) results as three blocks) ----

    def tau_derivatives(self, q, dq, ddq, out=None):
        """∂τ/∂q, ∂τ/∂dq and ∂τ/∂ddq = M of τ(q, dq, ddq), each (n, n) or (N, n, n).

        Entry (i, k) of each is ∂τ_i/∂x_k (x = q in rad or m, dq, ddq). ``out``: a float64
        array of shape (3, n, n) or (N, 3, n, n), whose three blocks are returned.
        """
        result = self._derivatives.entries().tau_derivatives(q, dq, ddq, out)
        return (self._derivatives.checked("tau_derivatives", (q, dq, ddq), out)
                if result is None else result)

    def ddq_derivatives(self, q, dq, tau, out=None):
        """∂ddq/∂q, ∂ddq/∂dq and ∂ddq/∂τ = M⁻¹ of forward dynamics, each (n, n) or (N, n, n).

        ∂ddq/∂x = −M⁻¹ ∂τ/∂x at ddq = M⁻¹ (τ − C dq − g). ``out`` as for
        :meth:`tau_derivatives`.

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        result = self._derivatives.entries().ddq_derivatives(q, dq, tau, out)
        return (self._derivatives.checked("ddq_derivatives", (q, dq, tau), out)
                if result is None else result)

    def g_derivative(self, q, out=None):
        """∂g/∂q, shape (n, n) or (N, n, n): entry (i, k) is ∂g_i/∂q_k."""
        result = self._derivatives.entries().g_derivative(q, out)
        return self._derivatives.checked("g_derivative", (q,), out) if result is None else result

    def Minv(self, q, out=None):
        """The inverse mass matrix M(q)⁻¹, shape (n, n) or (N, n, n).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        result = self._derivatives.entries().Minv(q, out)
        return self._derivatives.checked("Minv", (q,), out) if result is None else result

    # -- linear in the parameters ------------------------------------------------------------

    def regressor_kernels(self, columns=None, keep=None):
        """The kernel set of Y with these joint columns, built (or loaded) on first use.

        Args:
            columns: kinds of :data:`armdyn.urdf.joint_terms.REGRESSOR_COLUMNS`; None: the
                model's joint terms. The seconds the build took are ``timings["regressor"]``.
            keep: indices of the columns computed, in order (None: all).
        """
        return self._regressors.kernels(columns, keep)

    def regressor_width(self, columns=None) -> int:
        """Columns of Y: 10 per body, then one per joint for each joint column."""
        return self._regressors.width(columns)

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
        return self._regressors.regressor(q, dq, ddq, columns, out, keep)

    def energy_kernels(self):
        """The energy regressors' kernel set (``T(q, dq, out)``, ``V(q, out)``), on first use.

        The seconds that took are ``timings["energy"]``.
        """
        return self._energy.kernels

    def kinetic_energy_regressor(self, q, dq, out=None):
        """y_T(q, dq) with y_T @ π = T = ½ dqᵀ M(q) dq, shape (10 n,) or (N, 10 n).

        π is :meth:`armdyn.Arm.inertial_parameters` (the bodies' ten parameters each, without
        joint terms). T in J; q, dq as for :meth:`tau`; ``out`` as for :meth:`regressor`.
        """
        result = self._energy.entries().T(q, dq, out)
        return self._energy.checked("T", (q, dq), out) if result is None else result

    def potential_energy_regressor(self, q, out=None):
        """y_V(q) with y_V @ π = V, shape (10 n,) or (N, 10 n).

        V = −Σ m_i g0ᵀ c_i (J), c_i the centre of mass in the URDF root's frame: zero for
        mass at the root's origin, as Pinocchio's ``computePotentialEnergy``; g(q) = ∂V/∂q.
        Only the mass and first-moment entries (the first four of each body) are nonzero.
        """
        result = self._energy.entries().V(q, out)
        return self._energy.checked("V", (q,), out) if result is None else result

    def __repr__(self) -> str:
        return (f"Dynamics({self.chain.robot_name!r}, {self.dof} dof, backend={self.backend!r}, "
                f"method={self.method!r})")


class ParametricDynamics(ParametricFrameMethods, CompiledModel):
    """A compiled model whose URDF numbers named in ``parameters`` are inputs too.

    As :class:`Dynamics`, but every function takes them as its last argument ``p`` before
    ``out``: shape (k,) (one set for every state) or (N, k), broadcasting against the states
    like them; None (default) stands for :attr:`nominal`, the URDF's values. Values that make
    a body non-physical are not refused by the functions (they are evaluated as given);
    :meth:`check_parameters` tells. The bare kernels of :meth:`unchecked` take ``p``
    (float64, (k,) or (N, k)) after the states and before ``out``. It has no regressors (they
    are linear in the inertial parameters themselves: use a model without parameters).

    Attributes:
        parameters: the names of the entries of ``p``: URDF parameters
            (:mod:`armdyn.urdf.parameters`), or a parameter file's symbols.
        nominal: their nominal values (the URDF's, or the file's), float64 of shape (k,).
        space: every parameter of the chain with its URDF value.
        parameter_map: what the entries of ``p`` set
            (:class:`~armdyn.urdf.parameter_map.ParameterMap`).
    """

    takes_parameters = True

    def __init__(self, request: BuildRequest, kernels, loader: Loader, timings: dict,
                 from_cache: bool):
        parameter_map, space = request.parameters, request.space
        if parameter_map is None or space is None:  # pragma: no cover - compile_dynamics
            raise BackendError("internal error: a parametric model's build request without "
                               "its parameters and their space")
        nominal = np.array(parameter_map.nominal, dtype=float)
        nominal.setflags(write=False)
        self.space = space
        self.parameter_map = parameter_map
        self.parameters = list(parameter_map.inputs)
        self.nominal = nominal
        super().__init__(request, kernels, loader, timings, from_cache,
                         Inputs.of_chain(request.chain, self.parameters, nominal))

    # The fast entries as in Dynamics, with p (None: the nominal values) before out.

    def M(self, q, p=None, out=None):
        """Mass matrix, shape (n, n) or (N, n, n); ``p``: the parameters (None: nominal)."""
        result = self._fast.M(q, self.nominal if p is None else p, out)
        return self._model.checked("M", (q,), out, p) if result is None else result

    def C(self, q, dq, p=None, out=None):
        """Christoffel Coriolis matrix, shape (n, n) or (N, n, n), at parameters ``p``."""
        result = self._fast.C(q, dq, self.nominal if p is None else p, out)
        return self._model.checked("C", (q, dq), out, p) if result is None else result

    def g(self, q, p=None, out=None):
        """Generalised gravity, shape (n,) or (N, n), at parameters ``p``."""
        result = self._fast.g(q, self.nominal if p is None else p, out)
        return self._model.checked("g", (q,), out, p) if result is None else result

    def tau(self, q, dq, ddq, p=None, out=None, *, wrenches=None, wrench_reference="local"):
        """Inverse dynamics τ = M ddq + C dq + g, shape (n,) or (N, n), at parameters ``p``.

        ``wrenches``, ``wrench_reference``: as for :meth:`Dynamics.tau`, τ − Σ J(frame, p)ᵀ w.
        """
        if wrenches is not None:
            return with_wrenches(self, ("q", "dq", "ddq"), (q, dq, ddq), wrenches,
                                 wrench_reference, p, out, self.tau, -1.0)
        result = self._fast.tau(q, dq, ddq, self.nominal if p is None else p, out)
        return self._model.checked("tau", (q, dq, ddq), out, p) if result is None else result

    def ddq(self, q, dq, tau, p=None, out=None, *, wrenches=None, wrench_reference="local"):
        """Forward dynamics ddq = M⁻¹ (τ − C dq − g), shape (n,) or (N, n), at parameters ``p``.

        ``wrenches``: as for :meth:`tau`; then M⁻¹ (τ + Σ J(frame, p)ᵀ w − C dq − g).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        if wrenches is not None:
            return with_wrenches(self, ("q", "dq", "tau"), (q, dq, tau), wrenches,
                                 wrench_reference, p, out, None, 1.0)
        result = self._fast.ddq(q, dq, tau, self.nominal if p is None else p, out)
        return self._model.checked("ddq", (q, dq, tau), out, p) if result is None else result

    # -- derivatives, at parameters p ---------------------------------------------------------

    def tau_derivatives(self, q, dq, ddq, p=None, out=None):
        """∂τ/∂q, ∂τ/∂dq and M of τ(q, dq, ddq) at parameters ``p``, each (n, n) or (N, n, n).

        As :meth:`Dynamics.tau_derivatives`; ``p`` as for :meth:`tau` (None: nominal).
        """
        return self._derivative("tau_derivatives", (q, dq, ddq), p, out)

    def ddq_derivatives(self, q, dq, tau, p=None, out=None):
        """∂ddq/∂q, ∂ddq/∂dq and M⁻¹ of forward dynamics at parameters ``p``.

        As :meth:`Dynamics.ddq_derivatives`; ``p`` as for :meth:`tau` (None: nominal).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        return self._derivative("ddq_derivatives", (q, dq, tau), p, out)

    def g_derivative(self, q, p=None, out=None):
        """∂g/∂q at parameters ``p``, shape (n, n) or (N, n, n)."""
        return self._derivative("g_derivative", (q,), p, out)

    def Minv(self, q, p=None, out=None):
        """M(q)⁻¹ at parameters ``p``, shape (n, n) or (N, n, n).

        Raises:
            SingularMassMatrixError: M(q) is not positive definite at a state.
        """
        return self._derivative("Minv", (q,), p, out)

    def _derivative(self, name: str, inputs: tuple, p, out):
        """A derivative function: its fast entry, or else the checked path (built on first use)."""
        entry = getattr(self._derivatives.entries(), name)
        result = entry(*inputs, self.nominal if p is None else p, out)
        return self._derivatives.checked(name, inputs, out, p) if result is None else result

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
        params = self._inputs.parameter_values(p)
        for index, row in enumerate(params.reshape(-1, len(self.parameters))):
            problem = self.space.non_physical(self.parameter_map.urdf_values(row))
            if problem:
                where = f" (set {index})" if params.ndim == 2 else ""
                raise InputError(f"p{where}: {problem}")

    def __repr__(self) -> str:
        return (f"ParametricDynamics({self.chain.robot_name!r}, {self.dof} dof, "
                f"{len(self.parameters)} parameters, backend={self.backend!r})")


__all__ = ["DERIVATIVE_QUANTITIES", "QUANTITIES", "CompiledModel", "Dynamics",
           "ParametricDynamics", "Quantity"]
