"""Forward dynamics by the articulated-body algorithm (method "fast", C backend).

ddq(q, dq, τ) from the ABA kernel against Pinocchio's ``aba`` at validation's tolerances and
against the solve M⁻¹ (τ − τ(q, dq, 0)) of the model's own M and τ (joint terms included);
an arm whose M is singular everywhere falls back to the solve on M (test_validate.py checks
it reports the singular M); the kernel's operations grow as n.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

import armdyn
from armdyn.bench import general_arm
from armdyn.checks.comparison import compare_states
from armdyn.checks.reference import PinocchioReference
from armdyn.checks.validate import DEFAULT_ATOL, DEFAULT_RTOL
from armdyn.codegen.c_source import c_source, kernel_operations
from armdyn.symbolic.equations import derive
from armdyn.urdf.build import chain_from_string
from conftest import REPO, arm_of, random_states

MIXED = REPO / "tests" / "data" / "mixed_joints.urdf"


@lru_cache(maxsize=None)
def _arm(name: str):
    if name == "mixed_joints":  # a prismatic joint, rotated inertial frames
        return armdyn.load_urdf(MIXED, tip="l4")
    if name.startswith("general_"):  # seed 3: test_coriolis_spatial's general_12, built once
        return general_arm(int(name.split("_")[1]), seed=3)
    return arm_of(name)


def _torques(arm, dynamics, count, seed):
    q, dq, ddq = random_states(arm, count, seed)
    return q, dq, dynamics.tau(q, dq, ddq)


@pytest.mark.parametrize("name", ["ur5", "panda", "general_7", "general_12", "mixed_joints",
                                  "double_pendulum_continuous"])
def test_matches_pinocchio_aba(name):
    """ddq matches Pinocchio's ``aba`` at validation's tolerances (the general 7-DoF arm keeps
    the solve on M)."""
    arm = _arm(name)
    dynamics = arm.dynamics()
    reference = PinocchioReference(arm)
    q, dq, tau = _torques(arm, dynamics, 30, seed=21)
    expected = np.array([reference.ddq(a, b, c) for a, b, c in zip(q, dq, tau)])
    result = compare_states(dynamics.ddq(q, dq, tau), expected, DEFAULT_RTOL, DEFAULT_ATOL,
                     arm.joint_names)
    assert result.passed, (name, result)


@pytest.mark.parametrize("with_terms", [False, True])
def test_equals_solve_on_own_mass_matrix(with_terms):
    """ddq = M⁻¹ (τ − τ(q, dq, 0)) of the model's own M and τ, with armature and friction too."""
    arm = _arm("mixed_joints")
    terms = None
    if with_terms:  # the URDF's <dynamics> friction, and an armature on every joint
        terms = {"armature": list(np.linspace(0.05, 0.4, arm.dof)), "viscous": "urdf",
                 "coulomb": "urdf"}
    dynamics = arm.dynamics(joint_terms=terms)
    q, dq, tau = _torques(arm, dynamics, 20, seed=22)
    rhs = tau - dynamics.tau(q, dq, np.zeros_like(q))
    expected = np.linalg.solve(dynamics.M(q), rhs[..., None])[..., 0]
    np.testing.assert_allclose(dynamics.ddq(q, dq, tau), expected, rtol=1e-10,
                               atol=1e-10 * np.abs(expected).max())


def test_kernel_of_its_own_grows_as_n():
    """The C source has the ABA kernel, whose operations grow as n (×2.1 from 12 to 24 joints;
    M + τ + a Cholesky solve grow as n³ at length)."""
    derivations = [derive(general_arm(n, seed=0).chain) for n in (12, 24)]
    assert "armdyn_aba(" in c_source(derivations[0])
    counts = [kernel_operations(d, ("ddq",))["ddq"] for d in derivations]
    assert counts[1] < 2.5 * counts[0], counts


def test_chosen_by_operations():
    """The ABA kernel where it has at most ABA_OPERATIONS_RATIO times the operations of M, τ
    and the Cholesky solve (UR5, the mixed-joint arm), the solve where it has more (the
    general 7-DoF arm: 1.12×, measured slower per call)."""
    for arm, used in ((arm_of("ur5"), True), (_arm("mixed_joints"), True),
                      (general_arm(7, seed=0), False)):
        assert ("armdyn_aba(" in c_source(derive(arm.chain))) is used, arm.chain.robot_name


def test_singular_everywhere_falls_back_to_the_solve_on_m():
    """A last body that is a point mass on its joint's axis has D_n = 0 whatever the state:
    no ABA kernel (1 / 0), the solve on M instead."""
    text = (REPO / "urdf" / "planar_2r.urdf").read_text()
    start = text.index("<inertial>", text.index('<link name="link2"'))
    end = text.index("</inertial>", start) + len("</inertial>")
    point = ('<inertial><origin xyz="0 0 0"/><mass value="0.5"/>'
             '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>')
    chain = chain_from_string((text[:start] + point + text[end:]).encode(), source="point")
    derivation = derive(chain)
    assert derivation.forward is None
    assert "armdyn_aba(" not in c_source(derivation)
