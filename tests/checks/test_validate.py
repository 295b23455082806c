"""Validation against Pinocchio on every arm of urdf/ and on real example-robot-data arms."""

from __future__ import annotations

import json
from dataclasses import replace
from xml.etree import ElementTree

import numpy as np
import pytest

from armdyn.arm import Arm
from armdyn.chain import Chain
from armdyn.checks.reference import PinocchioReference
from armdyn.checks.states import sample_states
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL, JSON_SCHEMA, validate
from armdyn.compiled.build import compile_dynamics
from conftest import LOCAL_ARMS, REAL_ARMS, arm_of, dynamics_of

SAMPLES = 50
QUANTITY_NAMES = ["M", "C", "C·dq", "g", "tau", "ddq", "∂τ/∂q", "∂τ/∂dq", "∂g/∂q", "∂ddq/∂q",
                  "∂ddq/∂dq", "M⁻¹"]


@pytest.mark.parametrize("name", LOCAL_ARMS + tuple(REAL_ARMS))
def test_matches_pinocchio(name):
    """Every quantity matches Pinocchio at the default tolerances over ≥ 50 random states."""
    report = validate(arm_of(name), samples=SAMPLES, seed=7, dynamics=dynamics_of(name))
    assert [q.name for q in report.quantities] == QUANTITY_NAMES
    assert report.passed, report.table()
    assert report.states["q"].shape[0] >= SAMPLES
    assert (report.rtol, report.atol) == (DEFAULT_RTOL, DEFAULT_ATOL)


def _perturbed(arm: Arm, body: int, factor: float) -> Arm:
    bodies = list(arm.chain.bodies)
    inertia = bodies[body].inertia
    bodies[body] = replace(bodies[body], inertia=replace(inertia, mass=inertia.mass * factor))
    chain: Chain = replace(arm.chain, bodies=tuple(bodies))
    return Arm(chain, arm.urdf_bytes)


def test_perturbed_mass_is_reported():
    """One mass changed by 1e-6 relative is a mismatch, and the report names M (the wrong
    model on the NumPy backend: what is checked is the report, not a C build of it)."""
    arm = arm_of("ur5")
    wrong = compile_dynamics(_perturbed(arm, 2, 1 + 1e-6).chain, "numpy")
    report = validate(arm, samples=10, dynamics=wrong)
    assert not report.passed
    assert "M" in report.failed() and "tau" in report.failed()
    assert "FAIL" in report.table() and "M off by" in report.table()


def test_wrong_coriolis_alone_is_caught():
    """A model whose C alone is wrong (transposed) fails C and C·dq but not M or g."""
    arm = arm_of("planar_2r")
    good = dynamics_of("planar_2r")

    class TransposedC:
        def __getattr__(self, name):
            return getattr(good, name)

        def C(self, q, dq):
            return np.swapaxes(good.C(q, dq), -1, -2)

    report = validate(arm, samples=20, dynamics=TransposedC())
    failed = set(report.failed())
    assert {"C", "C·dq"} <= failed
    assert "M" not in failed and "g" not in failed


def test_states_reproducible_and_within_limits():
    """States come from the seed, include the hand-picked ones, and respect joint limits."""
    arm = arm_of("design_arm")
    a, b = sample_states(arm, 20, seed=3), sample_states(arm, 20, seed=3)
    for key in ("q", "dq", "ddq"):
        np.testing.assert_array_equal(a[key], b[key])
    assert not np.array_equal(a["q"], sample_states(arm, 20, seed=4)["q"])
    lower = np.array([j.lower for j in arm.chain.joints])
    upper = np.array([j.upper for j in arm.chain.joints])
    assert np.all(a["q"] >= lower) and np.all(a["q"] <= upper)
    assert np.all(a["q"][0] == 0) and np.all(a["dq"][0] == 0)     # zero state
    np.testing.assert_array_equal(a["q"][1], lower)                # lower limits, at rest
    np.testing.assert_array_equal(a["q"][2], upper)
    assert a["q"].shape == (26, 6)


def test_continuous_joint_mapping():
    """A continuous joint is (cos θ, sin θ) in Pinocchio's q, mapped by joint name."""
    arm = arm_of("double_pendulum_continuous")
    reference = PinocchioReference(arm)
    assert reference.model.nq == 4 and reference.model.nv == 2
    q = reference.to_q(np.array([0.3, -1.2]))
    assert np.allclose(q, [np.cos(0.3), np.sin(0.3), np.cos(-1.2), np.sin(-1.2)])


def test_joints_mapped_by_name_not_position():
    """Pinocchio's joint order may differ from armdyn's: the mapping follows the names."""
    arm = arm_of("panda")
    reference = PinocchioReference(arm)
    names = [reference.model.names[i] for i in range(1, reference.model.njoints)]
    assert names == arm.joint_names  # same order here, and indices come from names:
    for i, joint in enumerate(arm.joint_names):
        assert reference.v_index[i] == reference.model.joints[
            reference.model.getJointId(joint)].idx_v


def test_json_report_schema():
    """to_json has the documented schema: inputs, sha256, versions, per-quantity results."""
    report = validate(arm_of("pendulum"), samples=5)
    data = json.loads(json.dumps(report.to_json()))
    assert data["schema"] == JSON_SCHEMA and data["passed"] is True
    assert data["inputs"]["urdf_sha256"] == arm_of("pendulum").urdf_sha256
    assert set(data["versions"]) >= {"armdyn", "pinocchio", "sympy", "symengine"}
    assert [q["name"] for q in data["quantities"]] == QUANTITY_NAMES
    first = data["quantities"][0]
    assert {"max_abs_error", "max_rel_error", "worst_sample", "passed", "worst_state"} <= set(
        first)
    assert len(first["worst_state"]["q"]) == 1


def test_junit_report_lists_each_quantity():
    """to_junit writes one testcase per quantity, with failures for mismatches."""
    arm = arm_of("planar_2r")
    wrong = compile_dynamics(_perturbed(arm, 1, 1.01).chain, "numpy")
    root = ElementTree.fromstring(validate(arm, samples=5, dynamics=wrong).to_junit())
    cases = root.findall(".//testcase")
    assert len(cases) == len(QUANTITY_NAMES)
    failed = [case.get("name").split(" ")[0] for case in cases
              if case.find("failure") is not None]
    assert "M" in failed and root.get("failures") == str(len(failed))


@pytest.mark.parametrize("name, backend", [("design_arm", "c"), ("panda", "numpy")])
def test_christoffel_method_matches_pinocchio(name, backend):
    """The design document's own organisation (Christoffel sums) also matches Pinocchio: in C
    on the design arm, and Panda's by the NumPy backend (the same program; its C model and
    derivatives took 14 s of compiling)."""
    arm = arm_of(name)
    report = validate(arm, samples=SAMPLES,
                      dynamics=arm.dynamics(method="christoffel", backend=backend))
    assert report.passed, report.table()


def test_joint_named_universe_is_mapped_by_name(tmp_path):
    """A URDF joint named like Pinocchio's root joint ("universe") still maps to itself."""
    import armdyn

    path = tmp_path / "universe.urdf"
    path.write_text(urdf_path_text("planar_2r").replace('"joint1"', '"universe"'))
    arm = armdyn.load_urdf(path)
    assert arm.joint_names[0] == "universe"
    assert validate(arm, samples=10).passed


def urdf_path_text(name):
    from conftest import urdf_path

    return urdf_path(name).read_text()


def test_singular_mass_matrix_fails_ddq_with_a_reason(tmp_path):
    """A last joint that spins a point mass on its own axis makes M singular: the report fails
    ddq and says why, instead of aborting (everything else still matches Pinocchio)."""
    import armdyn

    text = urdf_path_text("planar_2r")
    start = text.index("<inertial>", text.index('<link name="link2"'))
    end = text.index("</inertial>", start) + len("</inertial>")
    point = ('<inertial><origin xyz="0 0 0"/><mass value="0.5"/>'
             '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>')
    path = tmp_path / "point.urdf"
    path.write_text(text[:start] + point + text[end:])
    report = validate(armdyn.load_urdf(path), samples=5)
    assert report.failed() == ["ddq", "∂ddq/∂q", "∂ddq/∂dq", "M⁻¹"]
    assert all("singular" in q.note for q in report.quantities if not q.passed)
    assert "singular" in report.table()


def test_table_columns_line_up_and_entries_are_lists():
    """The header's column names end where their values end; entries print as ``[i]``/``[i, j]``
    (the JSON report's worst_entry), never as Python tuples ``(0,)``."""
    report = validate(arm_of("planar_2r"), samples=2)
    header, _, first = report.table().splitlines()[1:4]
    for name in ("worst abs", "worst rel", "tolerance"):
        end = header.index(name) + len(name)
        assert first[end - 1] != " " and (end == len(first) or first[end] == " "), (header, first)
    assert header.index("result") == first.index("PASS")
    junit = report.to_junit()
    assert "entry (" not in junit and ",)" not in junit
    g = next(q for q in report.quantities if q.name == "g")
    assert f"entry [{g.worst_entry[0]}];" in g.detail()


def _conditioned(condition: float, n: int = 4, seed: int = 0) -> np.ndarray:
    """A symmetric positive definite M of that condition number (random eigenvectors)."""
    rng = np.random.default_rng(seed)
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    return Q @ np.diag(np.geomspace(1.0, 1.0 / condition, n)) @ Q.T


JUDGED = "judged by the round-off of solving with M"


@pytest.mark.parametrize("condition, static, error, passed, note", [
    (10.0, False, 1e-6, False, ""),       # well conditioned: the bound hides nothing
    (1e13, False, 1e-5, True, JUDGED),    # within 4 ε cond(M) ≈ 9e-3
    (1e13, False, 1e-1, False, ""),       # beyond it: a real mismatch
    (1e17, False, 1e-3, False, "singular to working precision"),  # no digit defined: fails
    (1e13, True, 1e-3, True, JUDGED),     # ddq = 0 (τ = g): within 4 ε ‖M⁻¹‖ (|τ| + |nle|)
    (10.0, True, 1e-6, False, ""),        # ... which is tiny for a well-conditioned M
])
def test_forward_dynamics_is_judged_by_the_condition_number(condition, static, error, passed,
                                                            note):
    """ddq passes within the round-off of solving with M (4 ε cond(M) relative, and
    4 ε ‖M⁻¹‖ (|τ| + |nle|) absolute) per state, says so in its note, and still fails beyond
    it, or where M is singular to working precision (no digit defined)."""
    from armdyn.checks.validate import quantity_result

    M = np.array([np.eye(4), _conditioned(condition)])
    ddq = np.zeros((2, 4)) if static else np.ones((2, 4))
    gravity = np.full((2, 4), 30.0 if static else 0.0)  # static: τ = g = nle
    current = ddq.copy()
    current[1, 2] += error
    refs = {"M": M, "ddq": ddq, "tau": np.einsum("sij,sj->si", M, ddq) + gravity, "g": gravity,
            "C·dq": np.zeros((2, 4))}
    result = quantity_result("ddq", current, refs, 1e-9, 1e-10, ["a", "b", "c", "d"])
    assert result.passed is passed
    assert note in result.note
    if passed:
        assert "state 1: about 2 correct digits" in result.note
    # M itself is never judged by the condition number
    M_result = quantity_result("M", M + 1e-6, {"M": M}, 1e-9, 1e-10, ["a", "b", "c", "d"])
    assert not M_result.passed
