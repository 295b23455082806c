"""``crosscheck``: armdyn against Pinocchio, iDynTree and MuJoCo, loading the same URDF.

Each engine loads the same bytes (:mod:`armdyn.checks.engines`), every joint off the chain
locked at 0, and is evaluated at the states of :func:`~armdyn.checks.states.sample_states`
mapped by joint name; M, g, C·dq and τ are compared with the rule of
:mod:`armdyn.checks.comparison` at ``validate``'s tolerances. An engine that refuses the file or
disagrees is explained in one line: which engine, which link, why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armdyn._version import __version__
from armdyn.chain import refuse_floating, refuse_mimic
from armdyn.checks.comparison import Comparison, compare_states
from armdyn.checks.engines import CROSSCHECKED, ENGINES
from armdyn.checks.junit import junit, suite_name
from armdyn.checks.states import sample_states
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL, check_tolerances
from armdyn.errors import InputError, URDFError

__all__ = ["CROSSCHECK_SCHEMA", "DEFAULT_CROSSCHECK_SAMPLES", "CrosscheckReport", "EngineResult",
           "crosscheck", "load_engine"]

CROSSCHECK_SCHEMA = "armdyn.crosscheck/1"
DEFAULT_CROSSCHECK_SAMPLES = 20


@dataclass
class EngineResult:
    """How one engine compared with armdyn.

    Attributes:
        engine: ``"pinocchio"``, ``"idyntree"`` or ``"mujoco"``; version: its version.
        comparisons: quantity name -> :class:`~armdyn.checks.comparison.Comparison` (empty when
            the engine refused the file).
        explanation: one line when the engine refused the file or disagreed, else ``""``.
    """

    engine: str
    version: str
    comparisons: dict = field(default_factory=dict)
    explanation: str = ""

    @property
    def passed(self) -> bool:
        """Loaded, and every quantity within tolerance."""
        return bool(self.comparisons) and all(c.passed for c in self.comparisons.values())


@dataclass
class CrosscheckReport:
    """Result of :func:`crosscheck`; ``passed`` when every engine loaded the file and agreed."""

    source: str
    robot: str
    base: str
    tip: str
    joint_names: list
    samples: int
    seed: int
    rtol: float
    atol: float
    engines: list
    span: str = ""  # what is modelled, as Chain.span says it

    @property
    def passed(self) -> bool:
        """Whether every engine loaded the file and agreed on every quantity."""
        return all(engine.passed for engine in self.engines)

    def table(self) -> str:
        """One line per engine and quantity, each failure explained, and a verdict."""
        span = self.span or f"{self.base} -> {self.tip}"
        lines = [f"armdyn {__version__} crosscheck: {self.robot} ({len(self.joint_names)} joints, "
                 f"{span}), {self.samples} random states + hand-picked "
                 f"(seed {self.seed}), tolerance {self.atol:.0e} + {self.rtol:.0e}*|ref|"]
        for engine in self.engines:
            label = f"{engine.engine} {engine.version}"
            if not engine.comparisons:
                lines.append(f"{label:<18}  REFUSED")
            for name, c in engine.comparisons.items():
                lines.append(f"{label:<18}  {name:<5} worst abs {c.max_abs:9.2e}  rel "
                             f"{c.max_rel:9.2e}  {'PASS' if c.passed else 'FAIL'}")
            if engine.explanation:
                lines.append(f"  {engine.explanation}")
        verdict = "PASS" if self.passed else "FAIL"
        names = ", ".join(e.engine for e in self.engines)
        lines.append(f"{verdict}: {self.source}: armdyn vs {names}"
                     + ("" if self.passed else ": " + "; ".join(
                         e.explanation for e in self.engines if not e.passed)))
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The schema ``armdyn.crosscheck/1``: inputs, and per engine its comparisons."""
        def row(c: Comparison) -> dict:
            return {"passed": c.passed, "max_abs_error": _plain(c.max_abs),
                    "max_rel_error": _plain(c.max_rel), "worst_state": c.worst_state,
                    "worst_entry": list(c.worst_entry), "worst_joints": list(c.worst_names)}

        return {"schema": CROSSCHECK_SCHEMA, "passed": self.passed,
                "inputs": {"urdf": self.source, "base": self.base, "tip": self.tip,
                           "samples": self.samples, "seed": self.seed, "rtol": self.rtol,
                           "atol": self.atol},
                "robot": self.robot, "joint_names": list(self.joint_names),
                "engines": [{"engine": e.engine, "version": e.version, "passed": e.passed,
                             "explanation": e.explanation,
                             "quantities": {k: row(c) for k, c in e.comparisons.items()}}
                            for e in self.engines]}

    def to_junit(self) -> str:
        """JUnit XML: a testcase per engine and quantity (one per refusing engine)."""
        cases = []
        for e in self.engines:
            if not e.comparisons:
                cases.append((f"{e.engine} loads the file", e.explanation, e.explanation))
            for name, c in e.comparisons.items():
                detail = (f"{name}: worst abs {c.max_abs:.3g}, rel {c.max_rel:.3g} at state "
                          f"{c.worst_state} entry {list(map(int, c.worst_entry))}")
                failure = None if c.passed else f"{e.explanation} ({detail})"
                cases.append((f"{name} vs {e.engine}", failure, detail))
        return junit(suite_name("crosscheck", self.robot, self.base, self.tip), cases)


def _plain(value: float):
    return value if np.isfinite(value) else str(value)


def load_engine(name: str, arm, **options):
    """One engine's model of the arm's chain (``options``: MuJoCo's compiler options).

    Raises:
        InputError: an unknown engine name.
        MissingDependencyError: the engine is not installed (names ``armdyn[engines]``).
        URDFError: the engine refuses the file.
    """
    if name == "pinocchio":
        from armdyn.checks.reference import PinocchioReference  # imports Pinocchio (~0.1 s)

        return _Pinocchio(PinocchioReference(arm))
    if name == "idyntree":
        from armdyn.checks.engine_idyntree import IDynTreeEngine  # optional, ~0.1 s

        return IDynTreeEngine(arm)
    if name == "mujoco":
        from armdyn.checks.engine_mujoco import MujocoEngine  # optional, ~0.1 s

        return MujocoEngine(arm, **options)
    raise InputError(f"unknown engine '{name}'; valid engines: {', '.join(ENGINES)}")


class _Pinocchio:
    """Pinocchio through armdyn's reference (the model ``validate`` uses)."""

    name = "Pinocchio"

    def __init__(self, reference):
        self.reference = reference
        self.version = reference.pin.__version__

    def evaluate(self, q, dq, ddq) -> dict:
        values = self.reference.evaluate(q, dq, ddq, np.zeros(len(q)))
        return {name: values[name] for name in CROSSCHECKED}


def crosscheck(arm, engines=ENGINES, samples: int = DEFAULT_CROSSCHECK_SAMPLES, seed: int = 0,
               rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
               backend: str | None = None, dynamics=None) -> CrosscheckReport:
    """Compare armdyn's compiled model with each engine at the same states.

    Args:
        arm: from :func:`armdyn.load_urdf`.
        engines: engine names (see :data:`~armdyn.checks.engines.ENGINES`).
        samples, seed: the random states (after the hand-picked ones).
        rtol, atol: a state passes when ``err <= atol + rtol * max|ref|``.
        backend: armdyn's compiled backend (``None``: the fastest available).
        dynamics: compiled model to check (default ``arm.dynamics(backend)``); tests pass a
            deliberately wrong one to see each engine disagree, and the line explaining it.

    Raises:
        InputError: negative samples or tolerances, an unknown engine.
        MissingDependencyError: an engine is not installed.
    """
    refuse_floating(arm.chain, "crosscheck")
    refuse_mimic(arm.chain, "crosscheck")
    if samples < 0:
        raise InputError(f"samples must be >= 0, got {samples}")
    check_tolerances(rtol, atol)
    unknown = [name for name in engines if name not in ENGINES]
    if unknown:
        raise InputError(f"unknown engine(s) {', '.join(unknown)}; valid: {', '.join(ENGINES)}")
    states = sample_states(arm, samples, seed)
    dynamics = dynamics if dynamics is not None else arm.dynamics(backend)
    ours = _armdyn_values(dynamics, states)
    results = [_engine_result(name, arm, states, ours, rtol, atol) for name in engines]
    return CrosscheckReport(source=arm.source, robot=arm.chain.robot_name, base=arm.chain.base,
                            tip=arm.chain.tip, span=arm.chain.span,
                            joint_names=list(arm.joint_names),
                            samples=samples, seed=seed, rtol=rtol, atol=atol, engines=results)


def _armdyn_values(dynamics, states) -> dict:
    q, dq, ddq = states["q"], states["dq"], states["ddq"]
    return {"M": dynamics.M(q), "g": dynamics.g(q),
            "C·dq": np.einsum("sij,sj->si", dynamics.C(q, dq), dq),
            "tau": dynamics.tau(q, dq, ddq)}


def engine_values(engine, states) -> dict:
    """Every quantity of one engine at every state, stacked (first axis: states)."""
    rows = [engine.evaluate(q, dq, ddq)
            for q, dq, ddq in zip(states["q"], states["dq"], states["ddq"])]
    return {name: np.array([row[name] for row in rows]) for name in CROSSCHECKED}


def _engine_result(name, arm, states, ours, rtol, atol) -> EngineResult:
    try:
        engine = load_engine(name, arm)
    except URDFError as exc:
        explanation = _refusal(name, arm, states, ours, exc, (rtol, atol))
        return EngineResult(name, _version_of(name), explanation=explanation)
    theirs = engine_values(engine, states)
    comparisons = {q: compare_states(ours[q], theirs[q], rtol, atol, arm.joint_names)
                   for q in CROSSCHECKED}
    result = EngineResult(name, engine.version, comparisons)
    if not result.passed:
        result.explanation = _disagreement(engine.name, arm, comparisons)
    return result


def _version_of(name: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version({"pinocchio": "pin"}.get(name, name))
    except PackageNotFoundError:
        return "?"


def _refusal(name: str, arm, states, ours, exc: URDFError,
             tolerance: tuple[float, float]) -> str:
    """One line: the engine refuses a link, why, and what its repair would change in M."""
    what = f"link '{exc.name}'" if exc.element == "link" else f"the file ({exc.element})"
    line = f"{name} refuses {what}: {exc.problem.removeprefix('MuJoCo refuses it: ')}"
    if exc.element == "link" and exc.name is not None:
        line += _where(arm, exc.name)
    if name != "mujoco":
        return line
    from armdyn.checks.engine_mujoco import fix_for  # optional, ~0.1 s (already loaded)

    fix = fix_for(exc.valid)
    if fix is None:
        return line
    options = ", ".join(f'{k}="{v}"' for k, v in fix[1].items())
    try:
        repaired = engine_values(load_engine(name, arm, compiler=fix[1]), states)
    except URDFError as again:
        return f"{line}; with {options} it still refuses ({again.problem})"
    change = compare_states(repaired["M"], ours["M"], 0.0, 0.0, arm.joint_names)
    if compare_states(repaired["M"], ours["M"], *tolerance, arm.joint_names).passed:
        return (f"{line}; with {options} it would load and M would not change (by "
                f"{change.max_rel:.1e}: the link does not move with the chain)")
    return (f"{line}; with {options} it would change M by {change.max_rel:.1e} (relative; "
            f"{change.max_abs:.1e} absolute at {'/'.join(change.worst_names)})")


def _where(arm, link: str) -> str:
    """Where the refused link is for armdyn: fixed to the world, or how far off a rigid body."""
    parts = {part.link: part for body in arm.chain.bodies for part in body.parts}
    if link not in parts:
        return " (the link does not move with the chain: armdyn leaves it out)"
    moments = np.linalg.eigvalsh(parts[link].inertia.inertia)
    trace = float(moments.sum())
    if trace <= 0.0:
        return ""
    excess = (moments[2] - moments[0] - moments[1]) / trace
    if excess <= 0.0:
        return ""
    return (f" (its largest principal moment exceeds the sum of the other two by {excess:.1e} of "
            "the trace, within the 1e-6 of the trace armdyn accepts as round-off)")


def _disagreement(engine: str, arm, comparisons: dict) -> str:
    """One line: which quantities differ, the farthest joint involved and the link it moves."""
    failed = {name: c for name, c in comparisons.items() if not c.passed}
    index = max(arm.joint_names.index(j) for c in failed.values() for j in c.joints) \
        if any(c.joints for c in failed.values()) else arm.dof - 1
    body = arm.chain.bodies[index]
    differs = ", ".join(f"{name} by {c.max_rel:.1e}" for name, c in failed.items())
    mass_terms = any(name in failed for name in ("M", "g"))
    why = ("the mass properties it moves are read differently (compare the <inertial> of "
           f"{', '.join(body.links)})" if mass_terms else
           "the velocity terms differ while M and g agree (a convention of C·dq)")
    return (f"{engine} disagrees: {differs}; the last joint involved is "
            f"'{arm.joint_names[index]}', moving link '{body.links[0]}': {why}")
