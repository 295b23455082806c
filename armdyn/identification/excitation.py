"""Excitation trajectories: periodic Fourier series optimised for the base regressor.

Each joint follows a finite Fourier series (Swevers, Ganseman, De Schutter and Van Brussel,
"Optimal robot excitation and identification", IEEE Trans. Robotics and Automation, 1997)::

    q_j(t)   = q0_j + Σ_k a_jk / (ω k) sin(ω k t) − b_jk / (ω k) cos(ω k t)
    dq_j(t)  = Σ_k a_jk cos(ω k t) + b_jk sin(ω k t)
    ddq_j(t) = Σ_k −a_jk ω k sin(ω k t) + b_jk ω k cos(ω k t)

with ω = 2π f the base frequency and k = 1..K harmonics: periodic (the measurement can be
averaged over periods) and band-limited to K f (the low-pass filter of the measurements need
not touch it). The coefficients (a, b, q0) are chosen to minimise the condition number of the
base regressor Y_b stacked over one period, subject to the joint limits at every point of a
fine grid: lower ≤ q ≤ upper (:data:`POSITION_MARGIN` inside), |dq| ≤ the URDF's velocity
limit (:data:`DEFAULT_VELOCITY` when it gives none), |ddq| ≤ an acceleration limit when one is
given. The limits are linear in the coefficients; the condition number is minimised by SciPy's
SLSQP from a random start drawn from the seed, so the same seed gives the same trajectory.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from armdyn.errors import InputError, MissingDependencyError
from armdyn.identification.data import Measurements, measurements
from armdyn.identification.terms import DEFAULT_TERMS, base_of

__all__ = ["DEFAULT_VELOCITY", "Excitation", "excite", "fourier"]

DEFAULT_VELOCITY = 1.0  # rad/s or m/s, for a joint whose URDF gives no velocity limit
POSITION_MARGIN = 0.05  # of the joint's range, kept free at each end
CONTINUOUS_RANGE = math.pi  # a continuous joint moves within ±π
# Points per period of the condition number's regressor and of the limits' grid.
OBJECTIVE_POINTS = 100
LIMIT_POINTS = 400
SMALLEST_EIGENVALUE = 1e-300  # of WᵀW, where round-off leaves a rank-deficient W's at <= 0


@dataclasses.dataclass(frozen=True)
class Excitation:
    """An optimised excitation trajectory, sampled.

    Attributes:
        t: times, shape (N,), s; q, dq, ddq: shape (N, n), in ``joint_names`` order.
        a, b: the Fourier coefficients, shape (n, K), rad/s (m/s); q0: offsets, shape (n,).
        base_frequency: f, Hz; condition_number: of Y_b over one period.
        joint_names: the chain's joints; seed: of the start of the optimisation.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    a: np.ndarray
    b: np.ndarray
    q0: np.ndarray
    base_frequency: float
    condition_number: float
    joint_names: tuple
    seed: int

    def measurements(self) -> Measurements:
        """The trajectory as :class:`~armdyn.identification.data.Measurements` (no τ)."""
        return measurements(self.t, self.q, None, self.dq, self.ddq, self.joint_names,
                            "<excitation>")

    def to_csv(self, path):
        """Write t, q, dq, ddq per joint as CSV (:func:`armdyn.identification.data.read_csv`)."""
        return self.measurements().to_csv(path)


def fourier(a: np.ndarray, b: np.ndarray, q0: np.ndarray, omega: float, t: np.ndarray):
    """q, dq, ddq of the Fourier series (module description) at times t, each (len(t), n)."""
    k = omega * np.arange(1, a.shape[1] + 1)
    phase = np.outer(t, k)
    sine, cosine = np.sin(phase), np.cos(phase)
    q = q0 + (sine / k) @ a.T - (cosine / k) @ b.T
    return q, cosine @ a.T + sine @ b.T, (cosine * k) @ b.T - (sine * k) @ a.T


def log_condition(W: np.ndarray) -> float:
    """Natural log of cond W = √cond WᵀW, from WᵀW's eigenvalues (far cheaper than W's SVD).

    A Gram matrix without a positive smallest eigenvalue (W rank-deficient: round-off leaves
    it at 0 or slightly negative) counts as :data:`SMALLEST_EIGENVALUE`; the logarithms are
    taken apart, so a large W over it stays finite (their ratio would overflow).
    """
    eigenvalues = np.linalg.eigvalsh(W.T @ W)
    largest = max(float(eigenvalues[-1]), SMALLEST_EIGENVALUE)
    return 0.5 * (math.log(largest) - math.log(max(float(eigenvalues[0]), SMALLEST_EIGENVALUE)))


def excite(arm, duration: float | None = None, rate: float = 100.0, harmonics: int = 5,
           base_frequency: float = 0.1, seed: int = 0, joint_terms=DEFAULT_TERMS,
           acceleration=None, iterations: int = 100, backend: str | None = None
           ) -> Excitation:
    """An excitation trajectory for identifying ``arm`` (see the module's description).

    Args:
        arm: the :class:`~armdyn.arm.Arm`.
        duration: seconds sampled (default one period, 1 / base_frequency).
        rate: samples per second, Hz.
        harmonics: K; base_frequency: f, Hz.
        seed: seed of the optimisation's random start.
        joint_terms: joint columns of the base regressor whose condition number is minimised
            (``armature``, ``viscous``, ``coulomb``, ``offset``).
        acceleration: |ddq| limit, one number or one per joint (rad/s², m/s²); None: none.
        iterations: most SLSQP iterations.
        backend: the compiled regressor's backend (None: the fastest available).

    Raises:
        InputError: an option out of range.
        MissingDependencyError: SciPy is not installed (``pip install 'armdyn[identify]'``).
    """
    _check_options(duration, rate, harmonics, base_frequency, seed, iterations)
    base = base_of(arm, joint_terms, backend)
    omega = 2 * math.pi * base_frequency
    limits = _limits(arm, acceleration)
    grid = np.arange(LIMIT_POINTS) / (LIMIT_POINTS * base_frequency)
    points = np.arange(OBJECTIVE_POINTS) / (OBJECTIVE_POINTS * base_frequency)
    shape = (arm.dof, harmonics)
    G, h = _limit_constraints(limits, omega, grid, shape)

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        size = arm.dof * harmonics
        return x[:size].reshape(shape), x[size:2 * size].reshape(shape), x[2 * size:]

    def cost(x):
        return log_condition(base.regressor(*fourier(*unpack(x), omega, points))
                             .reshape(-1, base.count))

    x = _optimised(cost, _start(arm.dof, harmonics, seed, limits, G, h), G, h, iterations)
    times = np.arange(round((duration or 1 / base_frequency) * rate)) / rate
    q, dq, ddq = fourier(*unpack(x), omega, times)
    return Excitation(times, q, dq, ddq, *unpack(x), base_frequency, math.exp(cost(x)),
                      tuple(arm.joint_names), seed)


def _check_options(duration, rate, harmonics, base_frequency, seed, iterations) -> None:
    checks = [("duration", duration, duration is None or 0 < duration < math.inf, "> 0 s"),
              ("rate", rate, 0 < rate < math.inf, "> 0 Hz"),
              ("harmonics", harmonics, isinstance(harmonics, int) and harmonics >= 1,
               "a whole number >= 1"),
              ("base_frequency", base_frequency, 0 < base_frequency < rate / 2,
               "> 0 Hz and below half the rate"),
              ("seed", seed, isinstance(seed, int) and seed >= 0, "a whole number >= 0"),
              ("iterations", iterations, isinstance(iterations, int) and iterations >= 0,
               "a whole number >= 0")]
    for name, value, ok, valid in checks:
        if not ok:
            raise InputError(f"excitation: {name} = {value!r}; give {valid}")
    if duration is not None and round(duration * rate) < 2:
        raise InputError(f"excitation: duration {duration} s at {rate} Hz is fewer than two "
                         "samples; give a longer duration")


def _limits(arm, acceleration) -> dict:
    """Per joint: lower, upper (margin inside), velocity, acceleration (inf: none)."""
    lower, upper, velocity = [], [], []
    for joint in arm.chain.joints:
        low = -CONTINUOUS_RANGE if joint.lower is None else joint.lower
        high = CONTINUOUS_RANGE if joint.upper is None else joint.upper
        margin = POSITION_MARGIN * (high - low)
        lower.append(low + margin)
        upper.append(high - margin)
        velocity.append(joint.velocity if joint.velocity else DEFAULT_VELOCITY)
    limit = np.broadcast_to(np.inf if acceleration is None else
                            np.asarray(acceleration, dtype=float), (arm.dof,))
    if not np.all(limit > 0):
        raise InputError(f"excitation: acceleration limit {acceleration!r}; give numbers > 0 "
                         f"(one, or one per joint: {arm.dof})")
    return {"lower": np.array(lower), "upper": np.array(upper),
            "velocity": np.array(velocity), "acceleration": np.array(limit)}


def _limit_constraints(limits: dict, omega: float, grid: np.ndarray, shape) -> tuple:
    """G, h with G x <= h: the limits at the grid's times, linear in x = (a, b, q0)."""
    dof, harmonics = shape
    k = omega * np.arange(1, harmonics + 1)
    phase = np.outer(grid, k)
    sine, cosine = np.sin(phase), np.cos(phase)
    blocks = {"q": (sine / k, -cosine / k, 1.0), "dq": (cosine, sine, 0.0),
              "ddq": (-sine * k, cosine * k, 0.0)}
    bounds = {"q": (limits["upper"], -limits["lower"]), "dq": (limits["velocity"],) * 2,
              "ddq": (limits["acceleration"],) * 2}
    rows, rhs = [], []
    for kind, (on_a, on_b, on_q0) in blocks.items():
        for j in range(dof):
            if not math.isfinite(bounds[kind][0][j]):
                continue
            row = np.zeros((len(grid), 2 * dof * harmonics + dof))
            row[:, j * harmonics:(j + 1) * harmonics] = on_a
            row[:, (dof + j) * harmonics:(dof + j + 1) * harmonics] = on_b
            row[:, 2 * dof * harmonics + j] = on_q0
            rows += [row, -row]
            rhs += [np.full(len(grid), bounds[kind][0][j]), np.full(len(grid), bounds[kind][1][j])]
    return np.vstack(rows), np.concatenate(rhs)


def _start(dof: int, harmonics: int, seed: int, limits: dict, G, h) -> np.ndarray:
    """Random coefficients from the seed, scaled to 90 % of the largest feasible amplitude."""
    rng = np.random.default_rng(seed)
    centre = (limits["lower"] + limits["upper"]) / 2
    direction = np.concatenate([rng.standard_normal(2 * dof * harmonics), np.zeros(dof)])
    origin = np.concatenate([np.zeros(2 * dof * harmonics), centre])
    reach = G @ direction
    room = h - G @ origin
    scale = np.min(room[reach > 0] / reach[reach > 0])
    return origin + 0.9 * scale * direction


def _optimised(cost, start: np.ndarray, G, h, iterations: int) -> np.ndarray:
    """SLSQP from ``start`` under G x <= h; the start if the result breaks the limits."""
    if iterations == 0:
        return start
    try:
        from scipy.optimize import minimize  # optional (armdyn[identify]); ~0.3 s to import
    except ImportError as exc:
        raise MissingDependencyError("armdyn excite needs SciPy: pip install "
                                     "'armdyn[identify]'") from exc
    found = minimize(cost, start, method="SLSQP", jac="2-point",
                     constraints=[{"type": "ineq", "fun": lambda x: h - G @ x,
                                   "jac": lambda x: -G}],
                     options={"maxiter": iterations, "ftol": 1e-6})
    x = found.x
    if (G @ x - h).max() > 0:  # within SLSQP's tolerance only: back inside the limits
        x = _inside(x, start, G, h)
    return x if cost(x) <= cost(start) else start


def _inside(x: np.ndarray, start: np.ndarray, G, h) -> np.ndarray:
    """The point of the segment start → x furthest towards x that keeps G x <= h."""
    step = x - start
    reach = G @ step
    room = h - G @ start
    positive = reach > 0
    fraction = min(1.0, np.min(room[positive] / reach[positive])) if positive.any() else 1.0
    return start + fraction * (1 - 1e-9) * step
