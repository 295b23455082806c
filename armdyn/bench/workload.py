"""The same states for armdyn and Pinocchio, and the calls that time them.

Pinocchio is called on its own coordinates (the mapping of armdyn's coordinates, done
once beforehand, is not timed): its best case from Python.
"""

from __future__ import annotations

import functools

import numpy as np

from armdyn.bench.timing import compare_batched, compare_per_call, loop_seconds, ratio
from armdyn.checks.validate import sample_states
from armdyn.compiled.dynamics import DERIVATIVE_QUANTITIES as DERIVATIVE_TABLE
from armdyn.compiled.dynamics import QUANTITIES as QUANTITY_TABLE

# The quantities timed against Pinocchio (every one of the table), each against
# PINOCCHIO_FUNCTIONS[name].
TIMED = tuple(quantity.name for quantity in QUANTITY_TABLE)
# The derivatives, timed when the workload is made with ``derivatives=True`` (M⁻¹ alone has
# no Pinocchio function of its own).
TIMED_DERIVATIVES = tuple(quantity.name for quantity in DERIVATIVE_TABLE
                          if quantity.name != "Minv")
PINOCCHIO_FUNCTIONS = {"M": "crba", "C": "computeCoriolisMatrix",
                       "g": "computeGeneralizedGravity", "tau": "rnea", "ddq": "aba",
                       "tau_derivatives": "computeRNEADerivatives",
                       "ddq_derivatives": "computeABADerivatives",
                       "g_derivative": "computeGeneralizedGravityDerivatives"}
# Quantities whose third argument is τ rather than ddq.
_TAKES_TAU = ("ddq", "ddq_derivatives")
_SHAPES = {quantity.name: quantity.shape for quantity in QUANTITY_TABLE + DERIVATIVE_TABLE}
# Batches of fewer states than this get proportionally more repeats (at most 5x).
BATCH_REPEAT_STATES = 100000
# States cycled through by the per-call loops.
PER_CALL_STATES = 64
STATE_SEED = 0


class Workload:
    """The same states for armdyn and Pinocchio, and the calls that time them.

    Args:
        arm: the :class:`armdyn.Arm` (its URDF also builds Pinocchio's model).
        dynamics: its compiled :class:`armdyn.Dynamics`.
        states: number of states drawn (as ``armdyn validate`` draws them, seed ``STATE_SEED``).
        derivatives: also time :data:`TIMED_DERIVATIVES`.
    """

    def __init__(self, arm, dynamics, states: int, derivatives: bool = False):
        # Deferred: Pinocchio's import costs ~0.2 s, which `armdyn bench --help` need not pay.
        from armdyn.checks.validate import PinocchioReference

        self.reference = PinocchioReference(arm)
        self.dynamics = dynamics
        drawn = sample_states(arm, max(states - 6, 0), STATE_SEED)
        self.q, self.dq, self.ddq = (np.ascontiguousarray(drawn[k][:states])
                                     for k in ("q", "dq", "ddq"))
        self.tau = dynamics.tau(self.q, self.dq, self.ddq)
        self.states = states
        self.derivatives = derivatives
        self._pinocchio_states = None

    def pinocchio_states(self):
        """Per-state arguments in Pinocchio's coordinates: (q, v, a, tau) lists."""
        if self._pinocchio_states is None:
            ref = self.reference
            self._pinocchio_states = (
                [ref.to_q(q) for q in self.q], [ref.to_v(v) for v in self.dq],
                [ref.to_v(a) for a in self.ddq], [ref.to_v(t) for t in self.tau])
        return self._pinocchio_states

    def functions(self):
        """``{quantity: (armdyn function, Pinocchio function, number of state arrays)}``."""
        pin, model, data = self.reference.pin, self.reference.model, self.reference.data
        d = self.dynamics
        d.derivative_kernels()  # built, and its methods bound: what calls get from the first

        def crba(q):
            return pin.crba(model, data, q)

        def coriolis(q, v):
            return pin.computeCoriolisMatrix(model, data, q, v)

        def gravity(q):
            return pin.computeGeneralizedGravity(model, data, q)

        def rnea(q, v, a):
            return pin.rnea(model, data, q, v, a)

        def aba(q, v, tau):
            return pin.aba(model, data, q, v, tau)

        functions = {"M": (d.M, crba, 1), "C": (d.C, coriolis, 2), "g": (d.g, gravity, 1),
                     "tau": (d.tau, rnea, 3), "ddq": (d.ddq, aba, 3)}
        if self.derivatives:
            functions.update(self._derivative_functions())
        return functions

    def _derivative_functions(self) -> dict:
        pin, model, data = self.reference.pin, self.reference.model, self.reference.data
        d = self.dynamics
        d.derivative_kernels()  # built, and its methods bound: what calls get from the first

        def rnea_derivatives(q, v, a):
            return pin.computeRNEADerivatives(model, data, q, v, a)

        def aba_derivatives(q, v, tau):
            return pin.computeABADerivatives(model, data, q, v, tau)

        def gravity_derivatives(q):
            return pin.computeGeneralizedGravityDerivatives(model, data, q)

        return {"tau_derivatives": (d.tau_derivatives, rnea_derivatives, 3),
                "ddq_derivatives": (d.ddq_derivatives, aba_derivatives, 3),
                "g_derivative": (d.g_derivative, gravity_derivatives, 1)}

    def armdyn_arrays(self, quantity, count=None):
        """The state arrays ``quantity`` takes (the first ``count`` states; None: all)."""
        arrays = (self.q, self.dq, self.tau if quantity in _TAKES_TAU else self.ddq)
        used = self.functions()[quantity][2]
        return tuple(a[:count] if count is not None else a for a in arrays[:used])

    def _pinocchio_arrays(self, quantity):
        q, v, a, tau = self.pinocchio_states()
        arrays = (q, v, tau if quantity in _TAKES_TAU else a)
        return arrays[:self.functions()[quantity][2]]

    def per_call(self, calls: int, warmup: int) -> dict:
        """Per-call figures of every quantity: ``{quantity: {armdyn, pinocchio, ratio, ...}}``."""
        count = min(PER_CALL_STATES, self.states)
        results = {}
        for quantity, (ours, theirs, _) in self.functions().items():
            mine = [tuple(np.array(x) for x in row)
                    for row in zip(*self.armdyn_arrays(quantity, count))]
            pins = list(zip(*(a[:count] for a in self._pinocchio_arrays(quantity))))
            candidates = {"armdyn": (ours, mine), "pinocchio": (theirs, pins)}
            kernel = self._kernel_call(quantity, mine)
            if kernel is not None:
                candidates["armdyn_kernel"] = kernel
            timed = compare_per_call(candidates, calls=calls, warmup=warmup)
            results[quantity] = {
                "pinocchio_function": PINOCCHIO_FUNCTIONS[quantity],
                "armdyn": timed["armdyn"], "pinocchio": timed["pinocchio"],
                "armdyn_kernel": timed.get("armdyn_kernel"),
                "ratio": ratio(timed["armdyn"].median, timed["pinocchio"].median)}
        return results

    def _kernel_call(self, quantity: str, rows: list):
        """The compiled C function alone on preallocated outputs, or None.

        Shows how much of a call is the Python method around it: the extension's fast entry
        (``M_fast(q, out)``, ...: its checks on the arrays, no allocation), else the bare
        kernel of :meth:`armdyn.Dynamics.unchecked`.
        """
        if self.dynamics.backend != "c":
            return None
        shape = _SHAPES[quantity](self.dynamics.dof)
        function = self.dynamics.unchecked(quantity)
        function = getattr(function.__self__, f"{quantity}_fast", function)
        return function, [row + (np.empty(shape),) for row in rows]

    def batched(self, sizes, repeats: int) -> dict:
        """Batched figures: ``{quantity: [{N, armdyn, pinocchio_loop, ratio}, ...]}``."""
        results: dict[str, list[dict]] = {quantity: [] for quantity in self.functions()}
        for quantity, (ours, theirs, _) in self.functions().items():
            pins = list(zip(*self._pinocchio_arrays(quantity)))
            for size in sizes:
                # Smaller batches are cheap: more repeats there keep a hiccup of the machine
                # from becoming the median.
                count = min(repeats * max(1, BATCH_REPEAT_STATES // size), 5 * repeats)
                arrays = self.armdyn_arrays(quantity, size)
                loop = pins[:size]
                warm = loop[:min(size, 100)]
                batch = functools.partial(ours, *arrays)
                timed = compare_batched({
                    "armdyn": (batch, batch),
                    "pinocchio": (functools.partial(loop_seconds, theirs, loop),
                                  functools.partial(loop_seconds, theirs, warm)),
                }, states=size, repeats=count)
                results[quantity].append({
                    "N": int(size), "armdyn": timed["armdyn"], "pinocchio_loop": timed["pinocchio"],
                    "ratio": ratio(timed["armdyn"].median, timed["pinocchio"].median)})
        return results
