"""Identities every Lagrangian model must satisfy, on the compiled functions of every arm.

Properties (see STYLE.md): M symmetric positive definite, Ṁ − 2C skew, C(q, 0) = 0,
g = ∂V/∂q against an independent NumPy potential; the two derivation methods agree entry by
entry; the τ kernel is consistent with M, C and g. Closed forms are in test_closed_forms.py,
Pinocchio in test_validate.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import arm_of, dynamics_of, random_states

# Properties are checked on the arms of urdf/ and two real ones.
PROPERTY_ARMS = ("design_arm", "pendulum", "planar_2r", "ur5", "panda")
# Round-off of the compiled model is ~1e-15 relative; identities hold to that.
EXACT_RTOL = 1e-12
# Central differences with step 1e-6 have truncation error ~h² ~ 1e-12 times third
# derivatives and cancellation ~1e-16/h ~ 1e-10: so 1e-7 relative.
FD_STEP = 1e-6
FD_RTOL = 1e-7


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_mass_matrix_symmetric_positive_definite(name):
    """M(q) is symmetric positive definite at every sampled state."""
    arm = arm_of(name)
    q, _, _ = random_states(arm, 30)
    M = dynamics_of(name).M(q)
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), rtol=0, atol=1e-15 * np.abs(M).max())
    assert np.all(np.linalg.eigvalsh(M) > 0), f"{name}: M not positive definite"


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_mdot_minus_2c_is_skew(name):
    """Ṁ − 2C is skew-symmetric (Ṁ by central differences along dq): C is Christoffel's."""
    arm = arm_of(name)
    dynamics = dynamics_of(name)
    q, dq, _ = random_states(arm, 20, seed=1)
    M_plus, M_minus = dynamics.M(q + FD_STEP * dq), dynamics.M(q - FD_STEP * dq)
    Mdot = (M_plus - M_minus) / (2 * FD_STEP)
    N = Mdot - 2 * dynamics.C(q, dq)
    # Cancellation error of the difference scales with M itself (a constant M, as the
    # pendulum's, still differs by round-off between the two evaluations).
    scale = max(np.abs(Mdot).max(), np.abs(M_plus).max())
    np.testing.assert_allclose(N + np.swapaxes(N, 1, 2), 0, atol=FD_RTOL * scale,
                               err_msg=f"{name}")


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_coriolis_vanishes_at_rest(name):
    """C(q, 0) = 0 exactly."""
    arm = arm_of(name)
    q, dq, _ = random_states(arm, 10, seed=2)
    assert np.all(dynamics_of(name).C(q, np.zeros_like(dq)) == 0.0)


def _potential(chain, q):
    """V(q) = −Σ m_i g0·c_i(q), by plain NumPy forward kinematics (independent of derive)."""
    rotation, position = chain.base_rotation, chain.base_translation
    energy = 0.0
    for joint, body, angle in zip(chain.joints, chain.bodies, q):
        joint_rotation = rotation @ joint.origin_rotation
        position = position + rotation @ joint.origin_translation
        if joint.is_revolute:
            x, y, z = joint.axis
            k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
            rotation = joint_rotation @ (np.eye(3) + np.sin(angle) * k
                                         + (1 - np.cos(angle)) * k @ k)
        else:
            rotation = joint_rotation
            position = position + joint_rotation @ joint.axis * angle
        com = position + rotation @ body.inertia.com
        energy -= body.inertia.mass * chain.gravity @ com
    return energy


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_gravity_is_gradient_of_potential(name):
    """g(q) = ∂V/∂q, with V from an independent forward kinematics, by central differences."""
    arm = arm_of(name)
    q, _, _ = random_states(arm, 10, seed=3)
    g = dynamics_of(name).g(q)
    for s in range(q.shape[0]):
        gradient = np.empty(arm.dof)
        for k in range(arm.dof):
            step = np.zeros(arm.dof)
            step[k] = FD_STEP
            gradient[k] = (_potential(arm.chain, q[s] + step)
                           - _potential(arm.chain, q[s] - step)) / (2 * FD_STEP)
        np.testing.assert_allclose(g[s], gradient, rtol=FD_RTOL, atol=FD_RTOL * np.abs(g).max(),
                                   err_msg=f"{name} state {s}")


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_batch_equals_single_state(name):
    """A batch gives, state by state, exactly what single calls give."""
    arm = arm_of(name)
    dynamics = dynamics_of(name)
    q, dq, ddq = random_states(arm, 5, seed=4)
    tau = dynamics.tau(q, dq, ddq)
    for s in range(q.shape[0]):
        np.testing.assert_array_equal(dynamics.M(q[s]), dynamics.M(q)[s])
        np.testing.assert_array_equal(dynamics.C(q[s], dq[s]), dynamics.C(q, dq)[s])
        np.testing.assert_array_equal(dynamics.g(q[s]), dynamics.g(q)[s])
        np.testing.assert_array_equal(dynamics.tau(q[s], dq[s], ddq[s]), tau[s])
        np.testing.assert_array_equal(dynamics.ddq(q[s], dq[s], tau[s]),
                                      dynamics.ddq(q, dq, tau)[s])


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_forward_dynamics_inverts_inverse_dynamics(name):
    """ddq(q, dq, tau(q, dq, ddq)) = ddq."""
    arm = arm_of(name)
    dynamics = dynamics_of(name)
    q, dq, ddq = random_states(arm, 20, seed=5)
    np.testing.assert_allclose(dynamics.ddq(q, dq, dynamics.tau(q, dq, ddq)), ddq,
                               rtol=1e-9, atol=1e-9)


def test_gravity_is_pinocchios_default():
    """g0 = (0, 0, −9.81) m/s², the same as pinocchio.Model().gravity."""
    import pinocchio

    assert np.array_equal(arm_of("ur5").chain.gravity, pinocchio.Model().gravity.linear)


@pytest.mark.parametrize("name", PROPERTY_ARMS + ("xarm7", "double_pendulum_continuous"))
def test_fast_organisation_equals_christoffel(name):
    """The recursive method's C (Jacobian derivatives) and τ (d'Alembert on the Jacobians)
    equal the Christoffel C and M ddq + C dq + g, entry by entry.

    The Christoffel program is evaluated by the NumPy backend (a claim about the derivation,
    built in 0.3 s where C took 8 s on a 7-DoF arm); its C code is checked against Pinocchio
    in test_validate (design_arm) and test_joint_terms (UR5)."""
    arm = arm_of(name)
    fast = dynamics_of(name)
    reference = arm.dynamics(method="christoffel", backend="numpy")
    assert (fast.method, reference.method) == ("fast", "christoffel")
    q, dq, ddq = random_states(arm, 20, seed=6)
    # Round-off is relative to the size of the terms that cancel, ~ M dq²: use that scale
    # (the pendulum's C is exactly zero).
    M = reference.M(q)
    scale = np.abs(M).max() * max(1.0, np.abs(dq).max()) ** 2
    np.testing.assert_allclose(fast.C(q, dq), reference.C(q, dq), rtol=0,
                               atol=EXACT_RTOL * scale, err_msg=name)
    tau = reference.tau(q, dq, ddq)
    np.testing.assert_allclose(fast.tau(q, dq, ddq), tau, rtol=0,
                               atol=EXACT_RTOL * max(np.abs(tau).max(), scale), err_msg=name)
    np.testing.assert_allclose(fast.M(q), M, rtol=0, atol=EXACT_RTOL * np.abs(M).max())


@pytest.mark.parametrize("name", PROPERTY_ARMS)
def test_tau_kernel_consistent_with_M_C_g(name):
    """Pinocchio's own identities, on armdyn's separately generated kernels: column i of M is
    τ(q, dq, e_i) − τ(q, dq, 0), and τ(q, dq, 0) − g(q) = C(q, dq) dq."""
    arm = arm_of(name)
    dynamics = dynamics_of(name)
    q, dq, _ = random_states(arm, 10, seed=8)
    n = arm.dof
    bias = dynamics.tau(q, dq, np.zeros_like(q))
    M = dynamics.M(q)
    scale = max(np.abs(M).max(), np.abs(bias).max())
    for i in range(n):
        unit = np.zeros_like(q)
        unit[:, i] = 1.0
        np.testing.assert_allclose(dynamics.tau(q, dq, unit) - bias, M[:, :, i], rtol=0,
                                   atol=EXACT_RTOL * scale, err_msg=f"{name} column {i}")
    np.testing.assert_allclose(bias - dynamics.g(q),
                               np.einsum("sij,sj->si", dynamics.C(q, dq), dq), rtol=0,
                               atol=EXACT_RTOL * scale, err_msg=name)
