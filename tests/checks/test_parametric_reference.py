"""Parametric kernels at random physical values against Pinocchio on the URDF with those
values written in (gravity and locked joints set on Pinocchio's model)."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.checks.parametric import parameter_references
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL, validate
from conftest import arm_of, random_states


def _worst(dyn, reference, p, arm, seed):
    q, dq, ddq = (s[:6] for s in random_states(arm, 6, seed=seed))
    worst = 0.0
    for s in range(6):
        ref = reference.evaluate(q[s], dq[s], ddq[s], np.zeros(arm.dof))
        for name, ours in (("M", dyn.M(q[s], p)), ("g", dyn.g(q[s], p)),
                           ("C", dyn.C(q[s], dq[s], p)), ("tau", dyn.tau(q[s], dq[s], ddq[s], p))):
            margin = np.abs(ours - ref[name]).max() / (DEFAULT_ATOL + DEFAULT_RTOL
                                                        * np.abs(ref[name]).max())
            worst = max(worst, margin)
    return worst


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_every_parameter_at_random_values_matches_pinocchio(robot):
    """All parameters (Panda: merged hand links, locked fingers, joint rpy, gravity)."""
    arm = arm_of(robot)
    dyn = arm.dynamics(parameters=["*"])
    references, values = parameter_references(arm, dyn.parameter_map, sets=3, seed=5)
    assert not np.allclose(values[1], values[0])
    for k, (reference, p) in enumerate(zip(references, values)):
        dyn.check_parameters(p)
        assert _worst(dyn, reference, p, arm, seed=k) <= 1.0
    # The check can fail: the values of one set against the reference of another.
    assert _worst(dyn, references[1], values[2], arm, seed=0) > 1.0


def test_validate_samples_parameter_values():
    arm = arm_of("design_arm")
    report = validate(arm, samples=12, parameters=["*.mass", "*.com.*", "*.origin.z",
                                                   "gravity.*"])
    assert report.passed, report.table()
    assert "parameters sampled" in report.table()
    # The derivatives too, each at its state's parameter set.
    assert {"∂τ/∂q", "∂τ/∂dq", "∂g/∂q", "∂ddq/∂q", "∂ddq/∂dq", "M⁻¹"} <= {
        result.name for result in report.quantities}
    assert report.states["p"].shape == (report.states["q"].shape[0], len(report.parameters))
    assert report.to_json()["inputs"]["parameters"] == report.parameters


def test_design_arm_parameter_file_matches_pinocchio():
    """The document's symbols (l_i, lc_i, m_i, a_i, b_i, c_i) at random values."""
    from conftest import URDF_DIR

    report = validate(arm_of("design_arm"), samples=12,
                      parameters=str(URDF_DIR / "design_arm.params.toml"))
    assert report.passed, report.table()
    assert "lc2" in report.parameters


def test_validate_compares_parametric_derivatives_at_each_states_parameters():
    """Derivatives at p (of the state's set), not at the nominal values: a wrong p fails."""
    arm = arm_of("design_arm")
    dyn = arm.dynamics(parameters=["*.mass"])
    report = validate(arm, samples=12, dynamics=dyn)
    assert report.passed, report.table()

    class NominalDerivatives:  # the same model, its derivatives always at the nominal values
        def __getattr__(self, name):
            return getattr(dyn, name)

        def tau_derivatives(self, q, dq, ddq, p=None):
            return dyn.tau_derivatives(q, dq, ddq)

    wrong = validate(arm, samples=12, dynamics=NominalDerivatives())
    failed = {result.name for result in wrong.quantities if not result.passed}
    assert failed == {"∂τ/∂q", "∂τ/∂dq"}, wrong.table()
