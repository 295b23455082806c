"""C (and g) of method "fast", organised from spatial velocities and composite bodies.

It must stay the Christoffel C (Ṁ = C + Cᵀ, C_ij = Σ_k Γ_ijk dq_k): checked against method
"christoffel" entry by entry, against Pinocchio's ``computeCoriolisMatrix`` at validation's
default tolerances (revolute, prismatic and continuous joints, a 12-joint general arm), Ṁ − 2C
skew on arms with prismatic joints and on a long chain, its operation count growing as n², not
n³, and that of g (from the same composite bodies) as n. Closed forms are in
test_closed_forms.py, the other identities in test_lagrangian_identities.py.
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
from armdyn.codegen.c_source import kernel_operations
from armdyn.symbolic.equations import derive
from conftest import REPO, arm_of, random_states

MIXED = REPO / "tests" / "data" / "mixed_joints.urdf"
# Round-off is ~1e-15 relative to the terms that cancel, ~ M dq² (as test_lagrangian_identities).
EXACT_RTOL = 1e-12
FD_STEP = 1e-6
FD_RTOL = 1e-7


@lru_cache(maxsize=None)
def _arm(name: str):
    """The arms of this file: conftest's, the mixed-joint arm, generated general arms."""
    if name == "mixed_joints":  # revolute and prismatic joints, rotated inertial frames
        return armdyn.load_urdf(MIXED, tip="l4")
    if name.startswith("general_"):
        return general_arm(int(name.split("_")[1]), seed=3)
    return arm_of(name)


@lru_cache(maxsize=None)
def _dynamics(name: str):
    return _arm(name).dynamics()


def _states(name: str, count: int, seed: int):
    return random_states(_arm(name), count, seed)


@pytest.mark.parametrize("name", ["mixed_joints", "general_5", "planar_2r"])
def test_equals_christoffel_c(name):
    """Entry by entry the C of the Christoffel symbols of ∂M/∂q (small arms: that is slow)."""
    arm = _arm(name)
    reference = arm.dynamics(method="christoffel")
    q, dq, _ = _states(name, 20, seed=11)
    scale = np.abs(reference.M(q)).max() * max(1.0, np.abs(dq).max()) ** 2
    np.testing.assert_allclose(_dynamics(name).C(q, dq), reference.C(q, dq), rtol=0,
                               atol=EXACT_RTOL * scale, err_msg=name)


@pytest.mark.parametrize("name", ["ur5", "panda", "general_12", "mixed_joints",
                                  "double_pendulum_continuous"])
def test_matches_pinocchio_coriolis(name):
    """C and C·dq match Pinocchio's ``computeCoriolisMatrix`` at validation's tolerances."""
    arm = _arm(name)
    reference = PinocchioReference(arm)
    q, dq, _ = _states(name, 30, seed=12)
    ours = _dynamics(name).C(q, dq)
    theirs = np.array([reference.C(a, b) for a, b in zip(q, dq)])
    for current, expected in ((ours, theirs), (np.einsum("sij,sj->si", ours, dq),
                                               np.einsum("sij,sj->si", theirs, dq))):
        result = compare_states(current, expected, DEFAULT_RTOL, DEFAULT_ATOL, arm.joint_names)
        assert result.passed, (name, result)


@pytest.mark.parametrize("name", ["mixed_joints", "general_12"])
def test_mdot_minus_2c_skew(name):
    """Ṁ − 2C is skew-symmetric (Ṁ by central differences along dq)."""
    dynamics = _dynamics(name)
    q, dq, _ = _states(name, 20, seed=13)
    M_plus, M_minus = dynamics.M(q + FD_STEP * dq), dynamics.M(q - FD_STEP * dq)
    Mdot = (M_plus - M_minus) / (2 * FD_STEP)
    N = Mdot - 2 * dynamics.C(q, dq)
    scale = max(np.abs(Mdot).max(), np.abs(M_plus).max())
    np.testing.assert_allclose(N + np.swapaxes(N, 1, 2), 0, atol=FD_RTOL * scale, err_msg=name)


def test_operations_grow_as_n_squared():
    """Doubling the joints at most triples C's operations (n² organisation: ×4 at most, ~×2.5
    with the O(n) terms; the O(n³) Jacobian sums gave ×4.2 from 10 to 20 joints)."""
    counts = [kernel_operations(derive(general_arm(n, seed=0).chain), ("C",))["C"]
              for n in (10, 20)]
    assert counts[1] < 3 * counts[0], counts


def test_gravity_operations_grow_as_n():
    """g from the composite bodies: tripling the joints at most ×3.5 its operations (×3.1 from
    10 to 30 joints; summed over the Jacobian columns, O(n²), it was ×4.6)."""
    counts = [kernel_operations(derive(general_arm(n, seed=0).chain), ("g",))["g"]
              for n in (10, 30)]
    assert counts[1] < 3.5 * counts[0], counts
