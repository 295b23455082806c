"""What both compiled models share: chain, backend, timings, threads, views, pickling.

:class:`~armdyn.compiled.dynamics.Dynamics` and
:class:`~armdyn.compiled.dynamics.ParametricDynamics` are its subclasses, siblings of each
other; it composes the families of kernels both have (the model's functions and their
derivatives, :mod:`armdyn.compiled.families`).
"""

from __future__ import annotations

from armdyn.compiled import host_values, python_export
from armdyn.compiled.families import Derivatives, Loader, ModelFunctions
from armdyn.compiled.inputs import Inputs
from armdyn.compiled.quantities import DERIVATIVE_QUANTITIES, QUANTITIES
from armdyn.compiled.request import BuildRequest
from armdyn.errors import InputError

_NAMES = [quantity.name for quantity in (*QUANTITIES, *DERIVATIVE_QUANTITIES)]


class CompiledModel:
    """What both models share: the chain, the backend, timings, threads, pickling.

    Args:
        request: the model's build request (part ``"model"``).
        kernels: its kernel set.
        loader: loads the other families' kernels on first use.
        timings: seconds spent deriving, generating and compiling (0 when cached).
        from_cache: whether the kernels came from the disk cache.
    """

    # Whether the functions take parameters p before out.
    takes_parameters = False

    def __init__(self, request: BuildRequest, kernels, loader: Loader, timings: dict,
                 from_cache: bool, inputs: Inputs):
        self._request = request
        self._loader = loader
        self.chain = request.chain
        self.method = request.method
        self.backend = request.backend
        self.joint_terms = request.joint_terms
        self.joint_names = request.chain.joint_names
        self.dof = request.chain.dof
        self.timings = timings
        self.from_cache = from_cache
        self._symbolic = None
        self._inputs = inputs
        self._model = ModelFunctions(inputs, request, loader, kernels)
        self._fast = self._model.fast
        self._derivatives = Derivatives(inputs, request.derivatives(), loader,
                                        loaded=self._derivatives_loaded)

    def kernel_entry(self, name: str):
        """The compiled kernels' entry ``name`` (a C extension module's function), or None."""
        return getattr(self._model.kernels, name, None)

    def _record(self, timing: str, seconds: float) -> None:
        self.timings = {**self.timings, timing: seconds}

    def _derivatives_loaded(self, seconds: float) -> None:
        self._record("derivatives", seconds)

    def derivative_kernels(self):
        """The derivative functions' kernel set, built (or loaded from the cache) on first use.

        The seconds that took are ``timings["derivatives"]``.

        Raises:
            CompilationError: the C compiler failed on them.
        """
        return self._derivatives.kernels

    def unchecked(self, name: str):
        """The bare kernel of a quantity, without checks: ``kernel(*inputs, out) -> status``.

        For timing the arithmetic alone. Inputs and ``out`` must be float64 and C-contiguous
        (``out`` preallocated with the result's shape); the status code is that of
        :class:`~armdyn.compiled.array_kernels.KernelSet` (0 when done). A parametric
        model's take ``p`` (float64, (k,) or (N, k)) after the states, before ``out``.

        Raises:
            InputError: ``name`` is not one of :data:`QUANTITIES` or
                :data:`DERIVATIVE_QUANTITIES`.
        """
        if name not in _NAMES:
            raise InputError(f"unknown quantity {name!r}; valid: {', '.join(_NAMES)}")
        family = self._model if name in self._model._by_name else self._derivatives
        return family.unchecked(name)

    def set_threads(self, count: int) -> None:
        """Threads a large batch is split over (default ``ARMDYN_THREADS`` or the cores)."""
        self._model.kernels.set_threads(int(count))

    def pool_stats(self) -> dict | None:
        """Batches of the model's functions since loading: over the thread pool or alone.

        ``{"pooled", "alone", "waited", "workers"}``: batches large enough for threads that
        ran over the pool, that ran on the calling thread alone (no core free, backing off
        after a wait, or the pool busy with another call), that waited long for a worker;
        and the workers started. None for the array backends (no pool).
        """
        stats = getattr(self._model.kernels, "pool_stats", None)
        return stats() if stats else None

    def straight_line(self, quantities=("M", "C", "g"), language: str = "text") -> str:
        """The model as straight-line code, as ``armdyn derive`` prints it by default.

        Named intermediates (``c1 = cos(q1)``, ``t12 = …``), each once, then the entries: a
        few thousand operations for a 6-joint M where :attr:`symbolic` expands it into
        hundreds of thousands (slow to print and to lambdify).

        Args:
            quantities: of ``"M"``, ``"C"``, ``"g"``, ``"tau"`` (τ as M ddq + C dq + g).
            language: ``"text"``, ``"latex"``, or ``"python"`` (a module with one function of
                q, dq, ddq and, for a parametric model, the parameters at their nominal
                values by default).

        Raises:
            InputError: an unknown quantity or language.
        """
        # Deferred: SymPy takes about 0.5 s to import, and only this view needs it.
        from armdyn.symbolic.sympy_view import SYMBOLIC_QUANTITIES as SYMBOLIC
        from armdyn.symbolic.sympy_view import select_entries, straight_line

        chosen = [quantities] if isinstance(quantities, str) else list(quantities)
        unknown = [q for q in chosen if q not in SYMBOLIC] or ([] if chosen else [None])
        if unknown:
            raise InputError(f"straight_line: quantities={quantities!r}: give some of "
                             f"{', '.join(SYMBOLIC)}")
        if language not in ("text", "latex", "python"):
            raise InputError(f"straight_line: language={language!r}: give 'text', 'latex' or "
                             "'python'")
        parameters = self._request.parameters
        defaults = dict(zip(parameters.inputs, parameters.nominal)) if parameters else None
        lines = straight_line(self.symbolic, select_entries(self.dof, chosen), language,
                              defaults)
        return "\n".join(lines) + "\n"

    def to_jax(self, frames=None, *, values: str = "program"):
        """The model's functions for JAX: pure functions of jax arrays, ``p`` last.

        A module object with ``M, C, g, tau, ddq, Minv, tau_derivatives, ddq_derivatives,
        g_derivative, regressor``, each taking arrays of any leading batch shape (..., n); jit,
        vmap and grad work through them. float64 needs ``jax.config.update("jax_enable_x64",
        True)``. Generated on first use in a process (as ``armdyn export --lang jax`` writes
        it: :mod:`armdyn.compiled.python_export`).

        Args:
            frames: link names (``["tool0"]``) whose frame functions it has too:
                ``placement(q, frame)``, ``jacobian(q, frame, reference)``, ``velocity``,
                ``acceleration``, ``jacobian_dot``, and ``com``, ``com_jacobian``, as the
                model's methods; a parametric model's take ``p`` last (None: the nominal
                values) and it has no ``com`` yet.
            values: ``"program"`` (default): every function is the printed program, which
                runs wherever JAX does (GPU, TPU), serialises with ``jax.export`` and never
                leaves the device. ``"compiled"``: the values of M, C, g, tau, ddq, Minv,
                tau_derivatives, ddq_derivatives, g_derivative and (without parameters)
                regressor come from this compiled model on the host, one call of its batch
                kernel per ``jit``/``vmap`` batch (``jax.experimental.buffer_callback``, or
                ``jax.pure_callback`` off CPU), computed in float64 and cast to the inputs'
                dtype; their derivatives (``grad``, ``jacfwd``, ``hessian``) are ``jax.jvp``
                of the program (``jax.custom_jvp``), at the program's speed. A state with a
                non-finite input gives NaN; where M is not positive definite, ddq, Minv and
                ddq_derivatives are by an LU of M, as the program's (NaN if singular). With
                ``frames=``, the frame functions' values are the model's frame methods'.
                Not the default: a host callback cannot be exported with ``jax.export``,
                and on an accelerator it copies every batch to the host and back; on CPU it
                is several times faster for batches (the guide's "Speed").

        Raises:
            MissingDependencyError: JAX is not installed (``pip install 'armdyn[jax]'``).
            FrameNotFoundError: an unknown frame; InputError: ``frames`` not a list of names,
                or ``values`` not one of the two.
        """
        return self._framework("jax", frames, values)

    def to_torch(self, frames=None, *, values: str = "program"):
        """The model's functions for PyTorch: tensors of any leading batch shape, ``p`` last.

        As :meth:`to_jax`; autograd through every output, on the inputs' device.
        ``values="compiled"``: on CPU tensors of float32 or float64, the values of the same
        functions come from this compiled model (one ``torch.library.custom_op`` per function
        and model, zero-copy NumPy views; ``torch.compile`` traces it without a graph break,
        ``torch.func.vmap`` calls it once per batch), the gradients from
        ``torch.func.vjp`` of the program; other devices and dtypes take the program.

        Raises:
            MissingDependencyError: PyTorch is not installed (``pip install 'armdyn[torch]'``).
        """
        return self._framework("torch", frames, values)

    def _framework(self, lang: str, frames, values: str):
        host_values.check_values(values)
        program = python_export.namespace(self._request, lang, frames)
        return program if values == "program" else host_values.hosted(self, program, lang)

    def to_casadi(self, frames=None):
        """The model's functions as ``casadi.Function`` objects (SX), ``p`` last.

        As :meth:`to_jax`, with named inputs and outputs (column vectors); ``.map(N)`` for
        batches.

        Raises:
            MissingDependencyError: CasADi is not installed (``pip install 'armdyn[casadi]'``).
        """
        return python_export.namespace(self._request, "casadi", frames)

    @property
    def symbolic(self):
        """The model as SymPy matrices (:class:`armdyn.symbolic.sympy_view.SymbolicModel`).

        Expanded entry by entry on first use: for 6 joints and more that is slow (a UR5's M
        is about 840k operations expanded); :meth:`straight_line` is the compact form. A
        parametric model's parameters are real symbols named after them.
        """
        if self._symbolic is None:
            # Deferred: SymPy takes about 0.5 s to import, and only this view needs it.
            from armdyn.symbolic.equations import derive
            from armdyn.symbolic.sympy_view import SymbolicModel

            request = self._request
            self._symbolic = SymbolicModel(derive(self.chain, "christoffel", request.space,
                                                  request.parameters or ()))
        return self._symbolic

    def __reduce__(self):
        """Pickle (and deep-copy) as the build request, loaded again on the other side."""
        return _open_model, (self._loader, self._request)


def _open_model(loader, request: BuildRequest):
    """A model of ``request`` again (from the memo, the cache, or a build): unpickling."""
    return loader.model(request)
