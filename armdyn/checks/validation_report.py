"""The result of a validation: a ValidationReport of one QuantityResult per quantity.

One :class:`QuantityResult` per quantity compared with Pinocchio by
:func:`armdyn.checks.validate.validate` (or :func:`armdyn.compare`), gathered in a
:class:`ValidationReport` with its table, its JSON form ``armdyn.validate/1`` and JUnit XML.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from armdyn._version import __version__
from armdyn.checks.junit import junit, suite_name

__all__ = ["JSON_SCHEMA", "QuantityResult", "ValidationReport"]

JSON_SCHEMA = "armdyn.validate/1"


@dataclass(frozen=True)
class QuantityResult:
    """How one quantity compared over all states.

    Attributes:
        name: ``"M"``, ``"C"``, ``"C·dq"``, ``"g"``, ``"tau"`` or ``"ddq"``.
        reference: the Pinocchio computation it was compared with.
        max_abs_error: largest absolute difference over all entries and states.
        max_rel_error: largest per-state relative error.
        worst_sample: index (into the report's states) of the worst margin, or of the state
            where ``problem`` happened.
        passed: every state within ``atol + rtol * max|ref|``.
        note: what else the report says about it (a singular M, another factorisation of C).
        problem: why a user's model could not be compared (it raised, returned the wrong
            shape or non-finite numbers), with the state; empty when it was compared.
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
    problem: str = ""

    @property
    def entry(self) -> str:
        """The worst entry's 0-based indices as the JSON report lists them: ``[1]``, ``[0, 2]``."""
        return "[" + ", ".join(str(int(i)) for i in self.worst_entry) + "]"

    def detail(self) -> str:
        """One line on how it compared: the problem, or the worst error and where."""
        if self.problem:
            return f"{self.name}: {self.problem}"
        text = (f"{self.name}: worst abs error {self.max_abs_error:.3g}, rel "
                f"{self.max_rel_error:.3g}, at state {self.worst_sample} entry {self.entry}; "
                f"tolerance atol {self.atol:g} + rtol {self.rtol:g}*|ref|")
        return text + (f"; {self.note}" if self.note else "")


@dataclass
class ValidationReport:
    """Result of :func:`validate` and :func:`armdyn.compare`; ``passed``: every quantity matched.

    ``model`` names what was compared with Pinocchio: empty for armdyn's own compiled model, else
    the user's model (``armdyn compare``'s ``FILE.py:NAME``). ``allow_nonphysical``: the arm
    was loaded with non-physical inertias modelled as given (:func:`armdyn.load_urdf`).
    """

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
    xacro_args: dict = field(default_factory=dict)
    model: str = ""
    parameters: list = field(default_factory=list)
    joint_terms: dict = field(default_factory=dict)
    allow_nonphysical: bool = False
    frames: list = field(default_factory=list)
    span: str = ""  # what is modelled, as Chain.span says it

    @property
    def passed(self) -> bool:
        """Whether every quantity matched."""
        return all(q.passed for q in self.quantities)

    def failed(self) -> list:
        """Names of the quantities that did not match."""
        return [q.name for q in self.quantities if not q.passed]

    def table(self) -> str:
        """A readable table, the notes and a one-line verdict."""
        width = max([8] + [len(q.name) for q in self.quantities])
        header = (f"{'quantity':<{width}}  {'worst abs':>10}  {'worst rel':>10}  "
                  f"{'tolerance':>22}  result")
        subject = self.model or f"armdyn {__version__}"
        lines = [(f"{subject} vs Pinocchio {self.versions.get('pinocchio', '?')}: "
                  f"{self.robot} ({len(self.joint_names)} joints, "
                  f"{self.span or f'{self.base} -> {self.tip}'}), "
                  f"{self.states['q'].shape[0]} states (seed {self.seed})"
                  + (f", {len(self.parameters)} parameters sampled" if self.parameters else "")
                  + (f", joint terms {', '.join(self.joint_terms)}" if self.joint_terms else "")
                  + (", non-physical inertias allowed" if self.allow_nonphysical else "")),
                 header,
                 "-" * len(header)]
        for q in self.quantities:
            tolerance = f"{q.atol:.0e} + {q.rtol:.0e}*|ref|"
            verdict = "FAIL" if not q.passed else "PASS*" if q.note else "PASS"
            lines.append(f"{q.name:<{width}}  {q.max_abs_error:10.2e}  {q.max_rel_error:10.2e}  "
                         f"{tolerance:>22}  {verdict}")
        lines += [f"* {q.name}: {q.note}" for q in self.quantities if q.passed and q.note]
        if self.passed:
            lines.append(f"PASS: {self.source}: all {len(self.quantities)} quantities match "
                         "Pinocchio")
        else:
            worst = [q for q in self.quantities if not q.passed]
            detail = "; ".join(dict.fromkeys(  # a problem of C is also C·dq's: said once
                q.problem if q.problem else
                f"{q.name} off by {q.max_abs_error:.3g} (rel {q.max_rel_error:.3g}) at state "
                f"{q.worst_sample}, entry {q.entry}" + (f" ({q.note})" if q.note else "")
                for q in worst))
            lines.append(f"FAIL: {self.source}: {detail}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        """The documented schema ``armdyn.validate/1`` (docs/reference/formats.md)."""
        def state(i: int) -> dict:
            return {k: self.states[k][i].tolist() for k in ("q", "dq", "ddq", "tau")}

        return {
            "schema": JSON_SCHEMA,
            "passed": self.passed,
            "inputs": {"urdf": self.source, "urdf_sha256": self.urdf_sha256, "base": self.base,
                       "tip": self.tip, "xacro_args": dict(self.xacro_args),
                       "samples": self.samples, "seed": self.seed, "rtol": self.rtol,
                       "atol": self.atol, "parameters": list(self.parameters),
                       "joint_terms": {kind: list(values)
                                       for kind, values in self.joint_terms.items()},
                       "frames": list(self.frames),
                       **({"allow_nonphysical": True} if self.allow_nonphysical else {})},
            "model": self.model or "armdyn",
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
        cases = [(f"{q.name} vs {q.reference}", None if q.passed else q.detail(), q.detail())
                 for q in self.quantities]
        kind = "compare" if self.model else "validate"
        return junit(suite_name(kind, self.robot, self.base, self.tip, self.xacro_args), cases)


def _finite_or_str(value: float) -> float | str:
    return value if math.isfinite(value) else str(value)
