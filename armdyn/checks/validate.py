"""Comparison of armdyn's Lagrangian model with Pinocchio's recursive algorithms.

Pinocchio is built from the same URDF bytes and reduced to the chosen chain
(``buildReducedModel``: every actuated joint off the chain locked at 0, as armdyn
does). Coordinates are mapped by joint name, never by position; a continuous
joint's angle θ is (cos θ, sin θ) in Pinocchio's q.

Each quantity is compared state by state. With ``ref`` the reference and ``err``
the largest absolute difference of one state (max over entries), the state
passes when ``err <= atol + rtol * max|ref|``. The reported relative error is
``err / max(max|ref|, atol / rtol)``: relative to the size of the reference, down to
the size (``atol / rtol``) below which the absolute floor governs, so a state passes
roughly when its relative error is at most ``rtol``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from armdyn import __version__
from armdyn._provenance import versions
from armdyn.arm import Arm
from armdyn.chain import CONTINUOUS, PRISMATIC
from armdyn.errors import (
    ArmdynError,
    InputError,
    MissingDependencyError,
    URDFInertiaError,
    URDFStructureError,
)

# Both sides are exact in double precision (measured here: agreement to ~1e-15 relative
# on UR5, Panda, xArm7), so 1e-9 leaves six orders of magnitude for round-off, including
# forward dynamics where M's condition number (up to ~1e4 on these arms) amplifies it,
# while a model error as small as a 1e-6 relative change of one mass is still caught.
DEFAULT_RTOL = 1e-9
# Floor for quantities that are zero at a state (C at dq = 0, g of a horizontal pendulum):
# round-off there is ~1e-15 times the model's scale (masses ~1-20 kg, lengths ~1 m).
DEFAULT_ATOL = 1e-10
DEFAULT_SAMPLES = 100
DEFAULT_SEED = 0
# Velocity and acceleration ranges of random states (rad/s, rad/s² or m/s, m/s²),
# typical of arm motion; position ranges come from the joint limits.
VELOCITY_RANGE = 2.0
ACCELERATION_RANGE = 5.0
# Position range of joints without limits: continuous joints over a full turn; prismatic
# joints without limits over ±PRISMATIC_RANGE m.
PRISMATIC_RANGE = 1.0

JSON_SCHEMA = "armdyn.validate/1"

QUANTITIES = (
    ("M", "pinocchio.crba (upper triangle symmetrised)"),
    ("C", "pinocchio.computeCoriolisMatrix"),
    ("C·dq", "pinocchio.rnea(q, dq, 0) - computeGeneralizedGravity(q)"),
    ("g", "pinocchio.computeGeneralizedGravity"),
    ("tau", "pinocchio.rnea(q, dq, ddq)"),
    ("ddq", "pinocchio.aba(q, dq, tau)"),
)


@dataclass(frozen=True)
class QuantityResult:
    """How one quantity compared over all states.

    Attributes:
        name: ``"M"``, ``"C"``, ``"C·dq"``, ``"g"``, ``"tau"`` or ``"ddq"``.
        reference: the Pinocchio computation it was compared with.
        max_abs_error: largest absolute difference over all entries and states.
        max_rel_error: largest per-state relative error.
        worst_sample: index (into the report's states) of the worst margin.
        passed: every state within ``atol + rtol * max|ref|``.
    """

    name: str
    reference: str
    max_abs_error: float
    max_rel_error: float
    worst_sample: int
    worst_entry: tuple
    rtol: float
    atol: float
    passed: bool
    note: str = ""


@dataclass
class ValidationReport:
    """Result of :func:`validate`; ``passed`` is true when every quantity matched."""

    source: str
    robot: str
    base: str
    tip: str
    joint_names: list
    urdf_sha256: str
    samples: int
    seed: int
    rtol: float
    atol: float
    quantities: list
    states: dict = field(repr=False)
    versions: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(q.passed for q in self.quantities)

    def failed(self) -> list:
        return [q.name for q in self.quantities if not q.passed]

    def table(self) -> str:
        """A readable table and a one-line verdict."""
        header = f"{'quantity':<6}  {'worst abs':>10}  {'worst rel':>10}  {'tolerance':>22}  result"
        lines = [f"armdyn {__version__} vs Pinocchio {self.versions.get('pinocchio', '?')}: "
                 f"{self.robot} ({len(self.joint_names)} joints, {self.base} -> {self.tip}), "
                 f"{self.states['q'].shape[0]} states (seed {self.seed})", header,
                 "-" * len(header)]
        for q in self.quantities:
            tolerance = f"{q.atol:.0e} + {q.rtol:.0e}*|ref|"
            lines.append(f"{q.name:<6}  {q.max_abs_error:10.2e}  {q.max_rel_error:10.2e}  "
                         f"{tolerance:>22}  {'PASS' if q.passed else 'FAIL'}")
        if self.passed:
            lines.append(f"PASS: {self.source}: all {len(self.quantities)} quantities match "
                         "Pinocchio")
        else:
            worst = [q for q in self.quantities if not q.passed]
            detail = "; ".join(
                f"{q.name} off by {q.max_abs_error:.3g} (rel {q.max_rel_error:.3g}) at state "
                f"{q.worst_sample}, entry {q.worst_entry}" + (f" ({q.note})" if q.note else "")
                for q in worst)
            lines.append(f"FAIL: {self.source}: {detail}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The documented schema ``armdyn.validate/1`` (see README)."""
        def state(i):
            return {k: self.states[k][i].tolist() for k in ("q", "dq", "ddq", "tau")}

        return {
            "schema": JSON_SCHEMA,
            "passed": self.passed,
            "inputs": {"urdf": self.source, "urdf_sha256": self.urdf_sha256, "base": self.base,
                       "tip": self.tip, "samples": self.samples, "seed": self.seed,
                       "rtol": self.rtol, "atol": self.atol},
            "robot": self.robot,
            "joint_names": list(self.joint_names),
            "versions": dict(self.versions),
            "states": int(self.states["q"].shape[0]),
            "quantities": [
                {**{k: (_finite_or_str(v) if isinstance(v, float) else v)
                    for k, v in asdict(q).items()},
                 "worst_entry": list(q.worst_entry), "worst_state": state(q.worst_sample)}
                for q in self.quantities
            ],
        }

    def to_junit(self) -> str:
        """JUnit XML, one testcase per quantity."""
        suite = f"armdyn.validate.{self.robot}"
        failures = len(self.failed())
        lines = ['<?xml version="1.0" encoding="UTF-8"?>',
                 f'<testsuites tests="{len(self.quantities)}" failures="{failures}">',
                 f'  <testsuite name={quoteattr(suite)} tests="{len(self.quantities)}" '
                 f'failures="{failures}" errors="0">']
        for q in self.quantities:
            name = quoteattr(f"{q.name} vs {q.reference}")
            lines.append(f'    <testcase classname={quoteattr(suite)} name={name}>')
            message = (f"{q.name}: worst abs error {q.max_abs_error:.3g}, rel "
                       f"{q.max_rel_error:.3g}, at state {q.worst_sample} entry {q.worst_entry}; "
                       f"tolerance atol {q.atol:g} + rtol {q.rtol:g}*|ref|")
            if not q.passed:
                lines.append(f'      <failure message={quoteattr(message)}>'
                             f'{escape(message)}</failure>')
            else:
                lines.append(f'      <system-out>{escape(message)}</system-out>')
            lines.append('    </testcase>')
        lines += ['  </testsuite>', '</testsuites>', '']
        return "\n".join(lines)


def _finite_or_str(value: float):
    return value if math.isfinite(value) else str(value)


def _pinocchio():
    try:
        import pinocchio
    except ImportError as exc:
        raise MissingDependencyError(
            "validation needs Pinocchio: pip install pin") from exc
    return pinocchio


def _joint_id(model, name: str, arm: Arm) -> int:
    """The index of a URDF joint in Pinocchio's model, by name, never the root joint 0
    ("universe", which getJointId also answers for a URDF joint of that name)."""
    for index in range(1, model.njoints):
        if model.names[index] == name:
            return index
    raise URDFStructureError(arm.source, "joint", name, "is not in Pinocchio's model of the file",
                             "a URDF both armdyn and Pinocchio read the same way")


class PinocchioReference:
    """Pinocchio's model of the arm's chain, evaluated in armdyn's coordinates."""

    def __init__(self, arm: Arm):
        pin = _pinocchio()
        self.pin = pin
        try:
            # lxml decodes whatever encoding the file declares; Pinocchio takes text.
            from lxml import etree

            text = etree.tostring(etree.fromstring(arm.urdf_bytes), encoding="unicode")
            full = pin.buildModelFromXML(text)
        except Exception as exc:  # Pinocchio refuses what armdyn accepted: say so plainly
            raise URDFStructureError(arm.source, "robot", arm.chain.robot_name,
                                     f"Pinocchio could not build the model ({exc})",
                                     "a URDF both armdyn and Pinocchio accept") from exc
        lock = [_joint_id(full, name, arm) for name in arm.chain.locked_joints]
        for name in arm.joint_names:
            _joint_id(full, name, arm)
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
        self.data = self.model.createData()
        gravity = np.asarray(self.model.gravity.linear)
        if not np.array_equal(gravity, arm.chain.gravity):
            raise ArmdynError(f"Pinocchio's gravity {gravity} differs from armdyn's "
                              f"{arm.chain.gravity}")
        self.q_index, self.v_index, self.continuous = [], [], []
        for joint in arm.chain.joints:
            model_joint = self.model.joints[_joint_id(self.model, joint.name, arm)]
            self.q_index.append(model_joint.idx_q)
            self.v_index.append(model_joint.idx_v)
            self.continuous.append(model_joint.nq == 2)
        self.v_index = np.array(self.v_index)
        if self.model.nv != arm.dof:
            raise ArmdynError(f"{arm.source}: the reduced Pinocchio model has nv = "
                              f"{self.model.nv}, armdyn's chain {arm.dof} joints")

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's q of armdyn's coordinates (continuous joints as cos, sin)."""
        out = self.pin.neutral(self.model)
        for i, angle in enumerate(q):
            start = self.q_index[i]
            if self.continuous[i]:
                out[start:start + 2] = (math.cos(angle), math.sin(angle))
            else:
                out[start] = angle
        return out

    def tangent(self, v: np.ndarray) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.v_index] = v
        return out

    def evaluate(self, q, dq, ddq, tau) -> dict:
        """Reference values of every quantity at one state (armdyn's coordinate order)."""
        pin, model, data = self.pin, self.model, self.data
        qp, vp = self.configuration(q), self.tangent(dq)
        index = np.ix_(self.v_index, self.v_index)
        upper = np.triu(pin.crba(model, data, qp))
        M = (upper + np.triu(upper, 1).T)[index]
        C = pin.computeCoriolisMatrix(model, data, qp, vp)[index].copy()
        g = pin.computeGeneralizedGravity(model, data, qp)[self.v_index].copy()
        bias = pin.rnea(model, data, qp, vp, np.zeros(model.nv))[self.v_index] - g
        tau_ref = pin.rnea(model, data, qp, vp, self.tangent(ddq))[self.v_index].copy()
        ddq_ref = pin.aba(model, data, qp, vp, self.tangent(tau))[self.v_index].copy()
        return {"M": M, "C": C, "C·dq": bias, "g": g, "tau": tau_ref, "ddq": ddq_ref}


def sample_states(arm: Arm, samples: int, seed: int) -> dict:
    """Reproducible states within the joint limits, after a few hand-picked ones.

    The hand-picked states: all zero; every joint at its lower limit and at its upper
    limit (with dq = 0 and with dq at its range); random q with dq = 0. ``tau`` for
    forward dynamics is drawn in the range of the torques the random motions need.
    """
    n = arm.dof
    lower, upper = np.empty(n), np.empty(n)
    for i, joint in enumerate(arm.chain.joints):
        if joint.type == CONTINUOUS or joint.lower is None or joint.upper is None:
            span = PRISMATIC_RANGE if joint.type == PRISMATIC else math.pi
            lower[i], upper[i] = -span, span
        else:
            lower[i], upper[i] = joint.lower, joint.upper
    rng = np.random.default_rng(seed)
    v, a = VELOCITY_RANGE, ACCELERATION_RANGE
    ones = np.ones(n)
    picked_q = [np.zeros(n), lower, upper, lower, upper, rng.uniform(lower, upper)]
    picked_dq = [np.zeros(n), np.zeros(n), np.zeros(n), v * ones, -v * ones, np.zeros(n)]
    picked_ddq = [np.zeros(n), np.zeros(n), a * ones, -a * ones, np.zeros(n), a * ones]
    q = np.vstack(picked_q + [rng.uniform(lower, upper, size=(samples, n))])
    dq = np.vstack(picked_dq + [rng.uniform(-v, v, size=(samples, n))])
    ddq = np.vstack(picked_ddq + [rng.uniform(-a, a, size=(samples, n))])
    return {"q": q, "dq": dq, "ddq": ddq}


def validate(arm: Arm, samples: int = DEFAULT_SAMPLES, seed: int = DEFAULT_SEED,
             rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, dynamics=None,
             backend: str | None = None) -> ValidationReport:
    """Compare the arm's compiled model with Pinocchio at ``samples`` random states
    (plus hand-picked ones).

    Args:
        arm: from :func:`armdyn.load_urdf`.
        samples: number of random states.
        seed: seed of the random states.
        rtol, atol: a state passes when ``err <= atol + rtol * max|ref|``.
        dynamics: compiled model to check (default ``arm.dynamics(backend)``); tests pass a
            deliberately wrong one to see the check fail.
    """
    if samples < 0:
        raise InputError(f"samples must be >= 0, got {samples}")
    if not (rtol >= 0 and atol >= 0):
        raise InputError(f"tolerances must be >= 0, got rtol={rtol}, atol={atol}")
    _refuse_massless_joints(arm)
    reference = PinocchioReference(arm)
    dynamics = dynamics if dynamics is not None else arm.dynamics(backend)
    states = sample_states(arm, samples, seed)
    count = states["q"].shape[0]
    refs = {name: [] for name, _ in QUANTITIES}
    taus = np.empty((count, arm.dof))
    for s in range(count):
        # Forward dynamics is checked at the torque Pinocchio says this motion needs.
        taus[s] = reference.evaluate(states["q"][s], states["dq"][s], states["ddq"][s],
                                     np.zeros(arm.dof))["tau"]
        values = reference.evaluate(states["q"][s], states["dq"][s], states["ddq"][s], taus[s])
        for name in refs:
            refs[name].append(values[name])
    states["tau"] = taus
    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    C = dynamics.C(q, dq)
    ours = {"M": dynamics.M(q), "C": C, "C·dq": np.einsum("sij,sj->si", C, dq),
            "g": dynamics.g(q), "tau": dynamics.tau(q, dq, ddq), "ddq": _forward(dynamics, q, dq,
                                                                              taus)}
    results = [_compare(name, label, ours[name], np.array(refs[name]), rtol, atol)
               for name, label in QUANTITIES]
    results = [_explain_forward_dynamics(result, ours["M"]) for result in results]
    return ValidationReport(
        source=arm.source, robot=arm.chain.robot_name, base=arm.chain.base, tip=arm.chain.tip,
        joint_names=list(arm.joint_names), urdf_sha256=arm.urdf_sha256, samples=samples,
        seed=seed, rtol=rtol, atol=atol, quantities=results, states=states, versions=versions())


def _refuse_massless_joints(arm: Arm) -> None:
    """A joint that moves nothing with mass or inertia makes M singular: forward dynamics,
    and so the comparison with ABA, is undefined. Say which link, before computing."""
    bodies = arm.chain.bodies
    for j, joint in enumerate(arm.chain.joints):
        if all(b.inertia.mass == 0.0 and not np.any(b.inertia.inertia) for b in bodies[j:]):
            raise URDFInertiaError(
                arm.source, "link", joint.child,
                f"joint '{joint.name}' moves no mass or inertia (this link and all after it "
                "are massless), so M(q) is singular and forward dynamics is undefined",
                "give the link an <inertial>, or end the chain before it (--tip)")


def _forward(dynamics, q, dq, tau) -> np.ndarray:
    """Forward dynamics, NaN (a mismatch, explained in the report) where M is singular."""
    try:
        return dynamics.ddq(q, dq, tau)
    except ArmdynError:
        out = np.empty_like(q)
        for s in range(q.shape[0]):
            try:
                out[s] = dynamics.ddq(q[s], dq[s], tau[s])
            except ArmdynError:
                out[s] = np.nan
        return out


# Beyond this condition number of M, forward dynamics has no correct digits left to compare.
SINGULAR_CONDITION = 1e12


def _explain_forward_dynamics(result: QuantityResult, M: np.ndarray) -> QuantityResult:
    """A ddq mismatch where M is singular to working precision is the model's, not a bug of
    either library: say so in the report."""
    if result.name != "ddq" or result.passed:
        return result
    condition = float(np.linalg.cond(M[result.worst_sample]))
    if condition < SINGULAR_CONDITION:
        return result
    return replace(result, note=f"M is singular to working precision there (condition number "
                                f"{condition:.1e}): forward dynamics is undefined; a joint moves "
                                "almost no inertia")


def _compare(name, label, ours, refs, rtol, atol) -> QuantityResult:
    count = refs.shape[0]
    difference = np.abs(ours - refs).reshape(count, -1)
    error = difference.max(axis=1)
    scale = np.abs(refs).reshape(count, -1).max(axis=1)
    floor = atol / rtol if rtol > 0 else 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(error == 0, 0.0, error / np.maximum(scale, floor))
        margin = np.where(error == 0, 0.0, error / (atol + rtol * scale))
    margin = np.where(np.isnan(margin), np.inf, margin)  # NaN in our output never passes
    worst = int(np.argmax(margin))
    entry = np.unravel_index(int(np.argmax(difference[worst])), refs.shape[1:])
    return QuantityResult(
        name=name, reference=label, max_abs_error=float(np.nanmax(error) if not np.isnan(
            error).all() else np.nan),
        max_rel_error=float(np.max(relative)), worst_sample=worst,
        worst_entry=tuple(int(i) for i in entry), rtol=rtol, atol=atol,
        passed=bool(np.all(margin <= 1.0)))
