"""Energy regressors: T = y_T(q, dq) π and V = y_V(q) π against Pinocchio's.

Pinocchio's ``computeKineticEnergyRegressor`` / ``computePotentialEnergyRegressor`` have 10
entries per joint of its reduced model, mapped to armdyn's by joint name. The potential
energy is compared on Pinocchio's model of the URDF as it stands (its root's frame), not the
reference translated to the first joint: V depends on where the arm is mounted.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import armdyn
from armdyn.bench.generated import general_arm
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.errors import InputError
from conftest import REPO, arm_of, random_states, urdf_path

ARMS = ("design_arm", "ur5", "panda", "double_pendulum_continuous")


def root_frame_reference(arm) -> PinocchioReference:
    """The reference with its first joint left where the URDF places it (not translated)."""
    reference = PinocchioReference(arm)
    pin = reference.pin
    full = pin.buildModelFromXML(arm.urdf_bytes.decode())
    lock = [joint_id(full, name, arm.source) for name in arm.chain.locked_joints]
    reference.model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    reference.data = reference.model.createData()
    return reference


def in_armdyn_order(reference, arm, row) -> np.ndarray:
    """Pinocchio's 10-entry blocks of a regressor row, in armdyn's joint order."""
    row = np.ravel(row)
    return np.concatenate([row[10 * (joint_id(reference.model, name, arm.source) - 1):][:10]
                           for name in arm.joint_names])


def _assert_matches_pinocchio(arm, dyn, count=6):
    reference = root_frame_reference(arm)
    pin, model, data = reference.pin, reference.model, reference.data
    pi, _ = arm.inertial_parameters()
    Q, dQ, _ = random_states(arm, count, seed=7)
    kinetic, potential = dyn.kinetic_energy_regressor(Q, dQ), dyn.potential_energy_regressor(Q)
    assert kinetic.shape == potential.shape == (len(Q), 10 * arm.dof)
    for s in range(len(Q)):
        q, v = reference.to_q(Q[s]), reference.to_v(dQ[s])
        y_T = dyn.kinetic_energy_regressor(Q[s], dQ[s])
        y_V = dyn.potential_energy_regressor(Q[s])
        np.testing.assert_array_equal(kinetic[s], y_T)
        np.testing.assert_array_equal(potential[s], y_V)
        for got, expected in ((y_T, pin.computeKineticEnergyRegressor(model, data, q, v)),
                              (y_V, pin.computePotentialEnergyRegressor(model, data, q))):
            expected = in_armdyn_order(reference, arm, expected)
            np.testing.assert_allclose(got, expected, rtol=0,
                                       atol=1e-12 * max(1.0, np.abs(expected).max()))
        T = 0.5 * dQ[s] @ dyn.M(Q[s]) @ dQ[s]
        np.testing.assert_allclose(y_T @ pi, T, rtol=0, atol=1e-12 * max(1.0, abs(T)))
        V = pin.computePotentialEnergy(model, data, q)
        np.testing.assert_allclose(y_V @ pi, V, rtol=0, atol=1e-12 * max(1.0, abs(V)))


@pytest.mark.parametrize("name", ARMS)
def test_energy_regressors_equal_pinocchio(name):
    arm = arm_of(name)
    _assert_matches_pinocchio(arm, arm.dynamics())


def test_energy_regressors_of_general_arms():
    """Prismatic and continuous joints, rotated inertial frames, fixed and locked branches."""
    arm = armdyn.load_urdf(REPO / "tests" / "data" / "mixed_joints.urdf", tip="l4")
    _assert_matches_pinocchio(arm, arm.dynamics(backend="numpy"))
    arm = general_arm(5, seed=2)
    _assert_matches_pinocchio(arm, arm.dynamics(backend="numpy"), count=3)


def test_potential_energy_of_an_arm_on_a_raised_base():
    """V is measured in the URDF root's frame also when the base link is above it."""
    arm = armdyn.load_urdf(urdf_path("ur5"), base="shoulder_link")
    assert arm.chain.base_translation[2] > 0.05
    _assert_matches_pinocchio(arm, arm.dynamics(backend="numpy"), count=3)


def test_gravity_is_the_gradient_of_the_potential():
    """g(q) = ∂V/∂q, by central differences of y_V(q) π."""
    arm = arm_of("ur5")
    dyn = arm.dynamics()
    pi, _ = arm.inertial_parameters()
    q = random_states(arm, 1, seed=4)[0][0]
    step = 1e-6
    gradient = [(dyn.potential_energy_regressor(q + step * e) @ pi
                 - dyn.potential_energy_regressor(q - step * e) @ pi) / (2 * step)
                for e in np.eye(arm.dof)]
    np.testing.assert_allclose(gradient, dyn.g(q), rtol=0, atol=1e-7)


@pytest.mark.parametrize("backend", ["numpy", "llvm"])
def test_array_backends_match_c(backend):
    if backend == "llvm" and not armdyn.compiled.array_kernels.have_llvm():
        pytest.skip("SymEngine without LLVM")
    arm = arm_of("design_arm")
    Q, dQ, _ = random_states(arm, 4, seed=5)
    c, other = arm.dynamics(backend="c"), arm.dynamics(backend=backend)
    np.testing.assert_allclose(other.kinetic_energy_regressor(Q, dQ),
                               c.kinetic_energy_regressor(Q, dQ), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(other.potential_energy_regressor(Q),
                               c.potential_energy_regressor(Q), rtol=1e-13, atol=1e-13)


def test_energy_regressor_inputs_are_checked():
    dyn = arm_of("design_arm").dynamics()
    n = dyn.dof
    with pytest.raises(InputError, match="shape"):
        dyn.kinetic_energy_regressor(np.zeros(n + 1), np.zeros(n + 1))
    with pytest.raises(InputError, match="not finite"):
        dyn.potential_energy_regressor([0.0, np.nan] + [0.0] * (n - 2))
    with pytest.raises(InputError, match="batch shape"):
        dyn.kinetic_energy_regressor(np.zeros((2, n)), np.zeros((3, n)))
    out = np.empty((2, 10 * n))
    assert dyn.potential_energy_regressor(np.zeros((2, n)), out=out) is out
    with pytest.raises(InputError, match="out"):
        dyn.kinetic_energy_regressor(np.zeros(n), np.zeros(n), out=np.empty(10 * n + 1))
    # Lists, broadcasting and a number for every joint, like the other functions.
    np.testing.assert_array_equal(dyn.kinetic_energy_regressor([0.1] * n, 1.0)[None],
                                  dyn.kinetic_energy_regressor(np.full((1, n), 0.1), 1.0))


def test_parametric_model_has_no_energy_regressors():
    """A parametric model is a sibling of Dynamics: it has no functions it cannot run."""
    arm = arm_of("planar_2r")
    dyn = arm.dynamics(parameters=["link2.mass"], backend="numpy")
    for name in ("potential_energy_regressor", "kinetic_energy_regressor", "regressor"):
        assert not hasattr(dyn, name), name


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_energy_regressors_have_kernels_of_their_own(backend):
    """y_T is a kernel of (q, dq) and y_V one of q alone (not the regressor's Y with dq as
    ddq): each writes its 10 n numbers, and they agree with the methods."""
    dyn = arm_of("planar_2r").dynamics(backend=backend)
    kernels = dyn.energy_kernels()
    q, dq = np.array([0.3, -0.4]), np.array([1.0, 2.0])
    kinetic, potential = np.empty(20), np.empty(20)
    assert kernels.T(q, dq, kinetic) == 0 and kernels.V(q, potential) == 0
    assert not hasattr(kernels, "Y")
    np.testing.assert_array_equal(kinetic, dyn.kinetic_energy_regressor(q, dq))
    np.testing.assert_array_equal(potential, dyn.potential_energy_regressor(q))


def test_energy_regressors_survive_pickling():
    dyn = arm_of("planar_2r").dynamics()
    copy = pickle.loads(pickle.dumps(dyn))
    q, dq = np.array([0.3, -0.4]), np.array([1.0, 2.0])
    np.testing.assert_array_equal(copy.kinetic_energy_regressor(q, dq),
                                  dyn.kinetic_energy_regressor(q, dq))
