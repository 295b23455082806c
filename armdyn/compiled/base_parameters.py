"""The base parameters: the identifiable combinations β = K π of the inertial parameters.

Engine (numerical, then recognised): Y is stacked over a few hundred random states into W;
its columns, each scaled to unit norm, are taken in order (bodies base to tip, each body's
parameters in Pinocchio's order, then the joint columns) and a column is independent when it
is not in the span of the independent ones before it (Gram-Schmidt, twice, with a relative
tolerance). That order keeps the classical choice for revolute and prismatic joints: a body's
parameters that only act through its parent are regrouped into the parent's (Khalil's rules:
XX_{j-1} + YY_j + …, MX_{j-1} + d_j M_j, …). The numerical rank of W (SVD) must equal the
count. K is the least-squares solution of W_b K = W (W_b: the independent columns), exact 1
and 0 on them, so Y_b K = Y with Y_b = Y's independent columns.

Each other entry of K is recognised, where the geometry allows, as a small rational times a
monomial of degree ≤ 2 in the joint origins (``<joint>.origin.x`` …: joint j's origin in
body j − 1's frame, fixed joints folded in), or as a small rational: the candidate must also
give K's entry of the chain with every origin stretched at random, so coincidences of the
numbers (l = 1 m, l² = l) do not pass. Entries not recognised keep their float value.
Every relation is checked numerically: Y_b K = Y at states not used to find them.

Printing (the relations and :meth:`BaseParameters.shown_values`; K and β are not changed): K
comes from least squares on unit-norm columns, to about 1e-12 relative (≤ 1.2e-12 measured on
UR5 and Panda), so :data:`ROUND_OFF` = 1e-10 relative separates its round-off from the URDF's
numbers with a margin of 100. A coefficient not recognised is written as the shortest decimal
within ROUND_OFF of it (0.0002608225, where K holds 0.00026082250000031553: sums of products of
the URDF's decimals are decimals); a term whose effect on τ is below ROUND_OFF of the base
parameter's own column (|K_kj| ‖Y_j‖ ≤ ROUND_OFF ‖Y_b,k‖, over the stacked states) is left out;
a value β_k below ROUND_OFF of the parameters it combines (Σ_j |K_kj| s_j, s_j the size of
body j's parameters of that kind: its mass, its largest first moment, its largest inertia
entry; a joint term's own value) is shown as 0.
"""

from __future__ import annotations

import dataclasses
import itertools
from fractions import Fraction
from typing import TYPE_CHECKING, Union

import numpy as np

from armdyn.chain import Chain
from armdyn.compiled.regressors import Regressors
from armdyn.errors import InputError

if TYPE_CHECKING:
    from armdyn.compiled.floating_regressors import FloatingRegressors

# What the engine takes: a chain's regressors, or a floating chain's on its virtual chain's.
AnyRegressors = Union[Regressors, "FloatingRegressors"]

# States stacked; relative tolerance of the rank decisions; states of the final check.
SAMPLES = 300
RANK_TOLERANCE = 1e-9
CHECK_STATES = 20
# Relative round-off of K and β when they are printed (module description).
ROUND_OFF = 1e-10


@dataclasses.dataclass
class BaseParameters:
    """The base parameters of an arm's regressor (see the module's description).

    Attributes:
        names: the base parameters' names: the independent standard parameter, with ``R``
            appended when others are regrouped into it (``link2.IzzR``).
        standard_names: the standard parameters π (:meth:`armdyn.Arm.inertial_parameters`).
        matrix: K, shape (count, len(π)), with β = K π and Y_b K = Y.
        independent: indices into π of the independent columns (Y_b = Y[:, independent]).
        no_effect: names of the standard parameters whose column of Y is identically zero.
        relations: SymPy equations β_k = Σ K_kj π_j, coefficients exact where recognised,
            else the shortest decimal within :data:`ROUND_OFF`; round-off terms left out.
        values: β of the arm's own π (:meth:`shown_values`: round-off shown as 0).
        columns: the joint columns of Y.
        recognised: how many entries of K (besides the 1s) were recognised exactly, and of how
            many.
        dynamics: the regressors they were found from
            (:class:`~armdyn.compiled.regressors.Regressors`).
    """

    names: list
    standard_names: list
    matrix: np.ndarray
    independent: list
    no_effect: list
    relations: list
    values: np.ndarray
    columns: tuple
    recognised: tuple
    dynamics: AnyRegressors | None = dataclasses.field(repr=False, default=None)
    value_scales: np.ndarray | None = dataclasses.field(repr=False, default=None)

    @property
    def count(self) -> int:
        """Number of base parameters."""
        return len(self.names)

    def shown_values(self) -> np.ndarray:
        """β as printed: round-off values 0, the others as they are.

        A value within :data:`ROUND_OFF` of the size of the parameters it combines (module
        description) is round-off.
        """
        if self.value_scales is None:
            return self.values.copy()
        return np.where(np.abs(self.values) <= ROUND_OFF * self.value_scales, 0.0, self.values)

    def verify(self, seed: int = 1) -> None:
        """Check Y_b K = Y at random states (not those the relations were found from).

        Raises:
            InputError: a relation fails (naming the largest error).
        """
        dynamics = self._regressors()
        chain = dynamics.chain
        Q, dQ, ddQ = _states(dynamics, CHECK_STATES, seed)
        Y = dynamics.regressor(Q, dQ, ddQ, columns=self.columns)
        error = np.abs(Y[..., self.independent] @ self.matrix - Y).max()
        if error > 1e-9 * max(1.0, np.abs(Y).max()):
            raise InputError(f"{chain.source}: the base parameters' relations fail at random "
                             f"states (|Y_b K - Y| = {error:.3g})")

    def regressor(self, q, dq, ddq, out=None) -> np.ndarray:
        """Y_b(q, dq, ddq), shape (n, count) or (N, n, count), with Y_b K = Y, Y_b β = τ.

        The independent columns of Y, from Y's own kernel (no other kernel is built: an
        identification compiles one extension). Inputs as for
        :meth:`~armdyn.compiled.dynamics.Dynamics.tau`.
        """
        return self._regressors().selected(q, dq, ddq, self.columns, self.independent, out)

    def _regressors(self) -> AnyRegressors:
        """The regressors these were found from (``dynamics``), which Y_b and the check need."""
        if self.dynamics is None:
            raise InputError("these base parameters were made with dynamics=None: Y_b and "
                             "the check need the regressors they were found from (as "
                             "armdyn.compiled.base_parameters.base_parameters gives them)")
        return self.dynamics


def base_parameters(dynamics: AnyRegressors, pi: np.ndarray, standard_names: list, columns=(),
                    samples: int = SAMPLES, seed: int = 0) -> BaseParameters:
    """The :class:`BaseParameters` of an arm's regressor.

    Args:
        dynamics: its regressors (:func:`armdyn.compiled.build.open_regressors`; a
            :class:`~armdyn.compiled.dynamics.Dynamics` works too, through its own).
        pi: the standard parameters' values; standard_names: their names.
        columns: the regressor's joint columns.
        samples: random states stacked; seed: their seed.

    Raises:
        InputError: the numerical rank and the independent columns found disagree (the
            tolerance cannot separate them for this arm), or a relation fails its check.
    """
    dynamics = getattr(dynamics, "_regressors", dynamics)  # a Dynamics: its regressors
    chain = dynamics.chain
    states = _states(dynamics, samples, seed)
    W = _stacked(dynamics.regressor(*states, columns=columns))
    scale = np.linalg.norm(W, axis=0)
    zero = scale <= RANK_TOLERANCE * max(scale.max(), 1.0)
    independent = _independent(W, scale, zero)
    rank = _rank(W[:, ~zero] / scale[~zero])
    if rank != len(independent):
        raise InputError(f"{chain.source}: the regressor's numerical rank is {rank} but "
                         f"{len(independent)} columns were found independent; the base "
                         "parameters cannot be told apart at this tolerance")
    K = _coefficients(W, independent)
    stretched = _stretched(chain)
    backend = "numpy" if dynamics.backend == "c" else dynamics.backend  # built in ~0.1 s
    other = dynamics.of_chain(stretched, backend).regressor(*states, columns=tuple(columns))
    exact = _recognise(K, _coefficients(_stacked(other), independent), chain, stretched)
    names = [standard_names[j] + ("R" if np.count_nonzero(K[k]) > 1 else "")
             for k, j in enumerate(independent)]
    relations = _relations(names, standard_names, K, exact, scale[independent], scale)
    known = sum(1 for value in exact.values() if value is not None)
    base = BaseParameters(names, list(standard_names), K, independent,
                          [standard_names[j] for j in np.flatnonzero(zero)], relations,
                          K @ pi, tuple(columns), (known, len(exact)), dynamics,
                          np.abs(K) @ _parameter_scales(pi, getattr(dynamics, "bodies",
                                                                    chain.dof)))
    base.verify(seed + 1)
    return base


def _states(dynamics, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``count`` random states (q, dq, ddq), each (count, n), from ``seed``.

    The regressors' own ``random_states`` where they have them (a floating base's:
    :class:`armdyn.compiled.floating_regressors.FloatingRegressors`).
    """
    own = getattr(dynamics, "random_states", None)
    if own is not None:
        return own(count, seed)
    chain = dynamics.chain
    rng = np.random.default_rng(seed)
    n = chain.dof
    return (rng.uniform(-np.pi, np.pi, (count, n)), rng.normal(size=(count, n)),
            rng.normal(size=(count, n)))


def _stacked(Y: np.ndarray) -> np.ndarray:
    """Y of a batch of states stacked, shape (states · n, width)."""
    return Y.reshape(-1, Y.shape[-1])


def _independent(W: np.ndarray, scale: np.ndarray, zero: np.ndarray) -> list[int]:
    """Columns not in the span of the independent ones before them (in order)."""
    basis: list[np.ndarray] = []
    kept = []
    for j in range(W.shape[1]):
        if zero[j]:
            continue
        v = W[:, j] / scale[j]
        for _ in range(2):  # Gram-Schmidt twice: orthogonal to working precision
            for b in basis:
                v = v - (b @ v) * b
        norm = np.linalg.norm(v)
        if norm > 1e3 * RANK_TOLERANCE:
            basis.append(v / norm)
            kept.append(j)
    return kept


def _rank(W: np.ndarray) -> int:
    singular = np.linalg.svd(W, compute_uv=False)
    return int(np.sum(singular > RANK_TOLERANCE * 1e3 * singular[0]))


def _coefficients(W: np.ndarray, independent: list[int]) -> np.ndarray:
    """K with W[:, independent] K = W (least squares), exactly 1 and 0 on the independent."""
    K = np.linalg.lstsq(W[:, independent], W, rcond=None)[0]
    K[np.abs(K) < 1e-10] = 0.0
    K[:, independent] = np.eye(len(independent))
    return K


def _stretched(chain: Chain) -> Chain:
    """The chain with every coordinate of every joint origin stretched at random."""
    rng = np.random.default_rng(7)
    joints = [dataclasses.replace(joint, origin_translation=joint.origin_translation
                                  * rng.uniform(0.6, 1.4, 3)) for joint in chain.joints]
    return dataclasses.replace(chain, joints=tuple(joints))


def _geometry(chain: Chain) -> list:
    """(name, value) of every non-zero joint-origin coordinate."""
    out = []
    for joint in chain.joints:
        for axis, value in zip("xyz", joint.origin_translation):
            if abs(value) > 1e-12:
                out.append((f"{joint.name}.origin.{axis}", float(value)))
    return out


_MULTIPLIERS = (Fraction(1), Fraction(-1), Fraction(2), Fraction(-2), Fraction(1, 2),
                Fraction(-1, 2))


def _candidates(chain: Chain) -> list[tuple]:
    """Monomials of degree 1 and 2 in the joint-origin coordinates, as tuples of names."""
    names = [name for name, _ in _geometry(chain)]
    return [(name,) for name in names] + list(itertools.combinations_with_replacement(names, 2))


def _recognise(K: np.ndarray, K_other: np.ndarray, chain: Chain, stretched: Chain) -> dict:
    """{(k, j): (Fraction, monomial) or None} for every entry of K besides the 1s."""
    values = dict(_geometry(chain))
    other = dict(_geometry(stretched))
    monomials = _candidates(chain)
    exact = {}
    for k, j in zip(*np.nonzero(K)):
        if K[k, j] == 1.0 and K_other[k, j] == 1.0 and np.count_nonzero(K[:, j]) == 1:
            continue
        exact[(k, j)] = _match(K[k, j], K_other[k, j], monomials, values, other)
    return exact


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-8 * max(1.0, abs(a), abs(b))


def _match(value, stretched, monomials, values, other):
    for monomial in monomials:
        here = float(np.prod([values[name] for name in monomial]))
        there = float(np.prod([other[name] for name in monomial]))
        for multiplier in _MULTIPLIERS:
            if _close(value, float(multiplier) * here) and _close(stretched,
                                                                  float(multiplier) * there):
                return multiplier, monomial
    rational = Fraction(value).limit_denominator(64)
    if _close(value, float(rational)) and _close(stretched, float(rational)):
        return rational, ()
    return None


def _parameter_scales(pi: np.ndarray, bodies: int) -> np.ndarray:
    """s_j: the size of each standard parameter's kind in its body (module description)."""
    scales = np.abs(pi).astype(float)
    for b in range(bodies):
        body = scales[10 * b:10 * b + 10]
        body[1:4], body[4:10] = body[1:4].max(), body[4:10].max()
    return scales


def shortest_decimal(value: float, tolerance: float = ROUND_OFF) -> str:
    """The decimal of fewest significant digits within ``tolerance`` × |value| of ``value``."""
    for digits in range(1, 18):
        text = f"{value:.{digits}g}"
        if abs(float(text) - value) <= tolerance * abs(value):
            return text
    return repr(value)


def _decimal(value: float):
    """``value`` as a SymPy number printed as its :func:`shortest_decimal`."""
    import sympy  # deferred as in _relations (about 0.3 s)

    text = shortest_decimal(value)
    if float(text).is_integer():
        return sympy.Integer(int(float(text)))
    # 17 digits of the decimal (not the float's): SymPy prints it stripped, 0.0002608225*m
    return sympy.Float(text, 17)


def _relations(names, standard_names, K, exact, base_norms, column_norms) -> list:
    """SymPy equations β_k = Σ_j K_kj π_j, round-off left out (module description).

    ``base_norms``: ‖Y_b,k‖ of each base parameter's column; ``column_norms``: ‖Y_j‖.
    """
    import sympy  # deferred: SymPy takes about 0.3 s to import, and only this needs it

    symbol = {name: sympy.Symbol(name) for name in standard_names}
    equations = []
    for k, name in enumerate(names):
        total = sympy.Integer(0)
        for j in np.flatnonzero(K[k]):
            found = exact.get((k, int(j)), (Fraction(1), ()))
            if found is None:
                if abs(K[k, j]) * column_norms[j] <= ROUND_OFF * base_norms[k]:
                    continue
                coefficient = _decimal(float(K[k, j]))
            else:
                multiplier, monomial = found
                coefficient = sympy.Rational(multiplier.numerator, multiplier.denominator)
                for part in monomial:
                    coefficient *= sympy.Symbol(part)
            total += coefficient * symbol[standard_names[j]]
        equations.append(sympy.Eq(sympy.Symbol(name), total, evaluate=False))
    return equations
