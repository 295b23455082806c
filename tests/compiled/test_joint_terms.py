"""Armature, viscous and Coulomb friction in the model: against Pinocchio and closed forms.

Pinocchio's ``model.armature`` enters crba, rnea and aba; friction it has not, so that part is
checked against τ + fv dq + fc sign(dq) with sign(0) = 0.
"""

from __future__ import annotations

import numpy as np
import pytest

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.errors import InputError
from armdyn.urdf.joint_terms import JointTerms, left_out_note
from conftest import MIXED_ARMATURE, REPO, arm_of, random_states

MIXED = REPO / "tests" / "data" / "mixed_joints.urdf"


def _with_armature(arm, armature):
    reference = PinocchioReference(arm)
    reference.model.armature[reference.v_index] = armature
    reference.data = reference.model.createData()
    return reference


@pytest.mark.parametrize("method", ["fast", "christoffel"])
@pytest.mark.parametrize("name", ["ur5", "mixed"])
def test_armature_equals_pinocchio(name, method):
    arm = armdyn.load_urdf(MIXED, tip="l4") if name == "mixed" else arm_of(name)
    armature = np.linspace(0.05, 0.4, arm.dof)
    reference = _with_armature(arm, armature)
    dyn = arm.dynamics(method=method, joint_terms={"armature": armature})
    Q, dQ, ddQ = random_states(arm, 5, seed=8)
    for q, dq, ddq in zip(Q, dQ, ddQ):
        tau = reference.tau(q, dq, ddq)
        np.testing.assert_allclose(dyn.M(q), reference.M(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(dyn.tau(q, dq, ddq), tau, rtol=0,
                                   atol=1e-12 * max(1.0, np.abs(tau).max()))
        np.testing.assert_allclose(dyn.ddq(q, dq, tau), reference.ddq(q, dq, tau), rtol=0,
                                   atol=1e-9)
    # The rigid model is unchanged, and differs.
    assert not np.allclose(arm.dynamics(method=method).M(Q[0]), dyn.M(Q[0]))


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_friction_closed_form(backend):
    """τ + fv dq + fc sign(dq), values from the URDF's <dynamics>; sign(0) = 0."""
    arm = armdyn.load_urdf(MIXED, tip="l4")
    rigid = arm.dynamics(backend=backend)
    dyn = arm.dynamics(backend=backend, joint_terms="viscous,coulomb")
    assert dyn.joint_terms == JointTerms(viscous=(0.7, 2.0, 0.0, 0.0),
                                         coulomb=(1.5, 0.0, 0.0, 0.0))
    fv, fc = np.array(dyn.joint_terms.viscous), np.array(dyn.joint_terms.coulomb)
    q, ddq = np.array([0.1, 0.2, -0.3, 0.4]), np.array([1.0, -1.0, 0.5, 2.0])
    for dq in (np.array([0.5, -1.0, 2.0, 0.3]), np.array([-0.5, 1.0, 0.0, 0.0]), np.zeros(4)):
        expected = rigid.tau(q, dq, ddq) + fv * dq + fc * np.sign(dq)
        np.testing.assert_allclose(dyn.tau(q, dq, ddq), expected, rtol=0, atol=1e-13)
        np.testing.assert_allclose(dyn.ddq(q, dq, expected), ddq, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(dyn.tau(q, np.zeros(4), ddq), rigid.tau(q, np.zeros(4), ddq))


def test_regressor_of_joint_terms():
    """Y @ π = τ with the joint terms' columns and values appended."""
    arm = armdyn.load_urdf(MIXED, tip="l4")
    # the URDF's Coulomb friction given joint by joint (the model the other tests build)
    choice = {"armature": list(MIXED_ARMATURE), "viscous": "urdf", "coulomb": {"j1": 1.5}}
    dyn = arm.dynamics(joint_terms=choice)
    pi, names = arm.inertial_parameters(choice)
    assert names[40:] == [f"{j}.{kind}" for kind in ("armature", "viscous", "coulomb")
                          for j in arm.joint_names]
    Q, dQ, ddQ = random_states(arm, 6, seed=1)
    Y = dyn.regressor(Q, dQ, ddQ)
    assert Y.shape == (len(Q), 4, 52)
    np.testing.assert_allclose(np.einsum("sij,j->si", Y, pi), dyn.tau(Q, dQ, ddQ), rtol=0,
                               atol=1e-12)


def test_bad_joint_terms_are_refused():
    arm = armdyn.load_urdf(MIXED, tip="l4")
    with pytest.raises(InputError, match="armature has no URDF tag"):
        arm.dynamics(joint_terms="armature")
    with pytest.raises(InputError, match="unknown joint term 'damping'"):
        arm.dynamics(joint_terms={"damping": 1.0})
    with pytest.raises(InputError, match="has 3 values; give 4"):
        arm.dynamics(joint_terms={"viscous": [1, 2, 3]})
    with pytest.raises(InputError, match="give finite numbers"):
        arm.dynamics(joint_terms={"armature": [0.1, float("nan"), 0, 0]})
    with pytest.raises(InputError, match="give numbers"):
        arm.dynamics(joint_terms={"viscous": "lots"})
    with pytest.raises(InputError, match="unknown joint 'j9'"):
        arm.dynamics(joint_terms={"coulomb": {"j9": 1.0}})


def test_left_out_note():
    """inspect and validate say in one line what the rigid-body model leaves out."""
    arm = armdyn.load_urdf(MIXED, tip="l4")
    note = left_out_note(arm.chain, arm.urdf_bytes)
    assert "damping on j1, j2" in note and "friction on j1" in note and "\n" not in note
    assert left_out_note(arm.chain, arm.urdf_bytes, arm.joint_terms("viscous,coulomb")) is None
    assert left_out_note(arm_of("ur5").chain, arm_of("ur5").urdf_bytes) is None



@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_derivatives_with_joint_terms(backend):
    """∂τ/∂dq includes fv (∂ sign(dq)/∂dq = 0 away from dq = 0), ∂τ/∂ddq = M + diag(Ia)."""
    arm = armdyn.load_urdf(MIXED, tip="l4")
    dyn = arm.dynamics(backend=backend, joint_terms={"armature": list(MIXED_ARMATURE),
                                                     "viscous": "urdf", "coulomb": "urdf"})
    q, dq, ddq = np.array([0.1, 0.2, 0.3, 0.4]), np.array([0.5, -0.4, 0.3, 0.2]), np.ones(4)
    _, tau_dq, M = dyn.tau_derivatives(q, dq, ddq)
    h = 1e-6
    central = np.array([(dyn.tau(q, dq + h * e, ddq) - dyn.tau(q, dq - h * e, ddq)) / (2 * h)
                        for e in np.eye(4)]).T
    np.testing.assert_allclose(tau_dq, central, rtol=0, atol=1e-7)
    np.testing.assert_allclose(M, dyn.M(q), rtol=0, atol=1e-14)  # armature included
    np.testing.assert_allclose(np.diag(M - arm.dynamics(backend=backend).M(q)),
                               MIXED_ARMATURE, rtol=0, atol=1e-14)
    rigid = arm.dynamics(backend=backend)
    np.testing.assert_allclose(tau_dq - rigid.tau_derivatives(q, dq, ddq)[1],
                               np.diag(dyn.joint_terms.viscous), rtol=0, atol=1e-12)


def test_joint_terms_survive_pickling():
    import pickle

    arm = armdyn.load_urdf(MIXED, tip="l4")
    dyn = arm.dynamics(joint_terms="viscous,coulomb")
    clone = pickle.loads(pickle.dumps(dyn))
    assert clone.joint_terms == dyn.joint_terms
    q, dq = np.full(4, 0.2), np.array([1.0, -1.0, 0.5, 0.0])
    np.testing.assert_array_equal(clone.tau(q, dq, dq), dyn.tau(q, dq, dq))
    np.testing.assert_array_equal(clone.regressor(q, dq, dq), dyn.regressor(q, dq, dq))
