"""The regressor, inertial and base parameters of a floating base against Pinocchio.

Pinocchio's ``computeJointTorqueRegressor`` of ``buildModelFromUrdf(path,
JointModelFreeFlyer())`` (joint 1 the free flyer, carrying the root link's inertia; its
parameters ``model.inertias[i].toDynamicParameters()``) on solo12 of example-robot-data and on
random floating trees (free flyer and planar base), at random states with unit quaternions.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.errors import InputError
from conftest import urdf_path
from trees.random_trees import random_tree

# Both sides are exact in double precision: of each quantity's largest entry.
RTOL = 1e-12
BASE = ('<link name="base"><inertial><origin xyz="0.02 -0.01 0.03" rpy="0.4 -0.2 0.7"/>'
        '<mass value="2.5"/><inertia ixx="0.02" ixy="0.002" ixz="-0.001" iyy="0.03" '
        'iyz="0.001" izz="0.04"/></inertial></link>')
ROOTS = {"free-flyer": pin.JointModelFreeFlyer, "planar": pin.JointModelPlanar}


def _close(actual, expected, what):
    scale = max(float(np.abs(expected).max()), 1.0)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=RTOL * scale, err_msg=what)


def _states(arm, count, seed):
    """Random states as (armdyn's q, v, a, Pinocchio's q): unit quaternions (or (cos θ,
    sin θ)), joints in ±2 (a continuous joint is its angle in armdyn's q, (cos, sin) in
    Pinocchio's, mapped by PinocchioReference.to_q)."""
    rng = np.random.default_rng(seed)
    reference = PinocchioReference(arm)
    k = arm.nq - arm.dof
    for _ in range(count):
        base = rng.normal(size=4 if k == 7 else 2)
        base = np.concatenate([rng.uniform(-1, 1, k - len(base)), base / np.linalg.norm(base)])
        q = np.concatenate([base, rng.uniform(-2, 2, arm.dof)])
        yield q, rng.normal(size=arm.nv), rng.normal(size=arm.nv), reference.to_q(q)


@pytest.fixture(scope="module")
def solo():
    path = urdf_path("solo12")
    arm = armdyn.load_urdf(path, root_joint="free-flyer")
    model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    return arm, arm.dynamics(), model, model.createData()


def test_solo12_regressor_is_pinocchios(solo):
    """Y (nv × 10 (n + 1)) equals computeJointTorqueRegressor entry by entry, π equals
    Pinocchio's parameters (the base link's first: joint 1's body), and Y π = rnea."""
    arm, dyn, model, data = solo
    pi, names = arm.inertial_parameters()
    theirs = np.concatenate([model.inertias[i].toDynamicParameters()
                             for i in range(1, model.njoints)])
    _close(pi, theirs, "inertial parameters")
    assert names[:4] == ["base_link.m", "base_link.mx", "base_link.my", "base_link.mz"]
    assert names[10] == "FL_SHOULDER.m" and len(names) == 10 * (arm.dof + 1)
    assert dyn.regressor_width() == 130
    for s, (q, v, a, qp) in enumerate(_states(arm, 5, 0)):
        Y = dyn.regressor(q, v, a)
        assert Y.shape == (18, 130)
        _close(Y, pin.computeJointTorqueRegressor(model, data, qp, v, a), f"Y, state {s}")
        _close(Y @ pi, pin.rnea(model, data, qp, v, a), f"Y pi, state {s}")
    batch = [np.array(x) for x in zip(*_states(arm, 3, 1))]
    Y = dyn.regressor(*batch[:3])
    assert Y.shape == (3, 18, 130)
    _close(Y[2], dyn.regressor(batch[0][2], batch[1][2], batch[2][2]), "a batch's last")


def test_solo12_base_parameters_on_a_free_flyer(solo):
    """As many base parameters as the rank of Pinocchio's stacked regressor; Y_b β = rnea;
    the base link's ten (the whole robot's mass, first moments and inertia) and each
    shoulder's four that a fixed base cannot move are among them: 94, against 68 fixed."""
    arm, _, model, data = solo
    base = arm.base_parameters()
    states = list(_states(arm, 40, 2))
    W = np.vstack([pin.computeJointTorqueRegressor(model, data, qp, v, a)
                   for _, v, a, qp in states])
    singular = np.linalg.svd(W, compute_uv=False)
    assert base.count == int(np.sum(singular > 1e-9 * singular[0])) == 94
    assert not base.no_effect
    assert base.names[0] == "base_link.mR"  # the total mass
    total = str(base.relations[0].rhs)
    assert all(f"{leg}_LOWER_LEG.m" in total for leg in ("FL", "FR", "HL", "HR"))
    for s, (q, v, a, qp) in enumerate(states[:4]):
        _close(base.regressor(q, v, a) @ base.values, pin.rnea(model, data, qp, v, a),
               f"Y_b beta, state {s}")
    fixed = armdyn.load_urdf(urdf_path("solo12")).base_parameters(backend="numpy")
    assert fixed.count == 68 and "FL_SHOULDER.m" in fixed.no_effect


@pytest.mark.parametrize("root_joint, joints, branching, seed", [
    ("free-flyer", 4, 3, 0), ("free-flyer", 6, 2, 3), ("planar", 5, 2, 1)])
def test_random_floating_trees_regressor_and_base_parameters(tmp_path, root_joint, joints,
                                                           branching, seed):
    """A random tree's Y on a free flyer or a planar base is Pinocchio's; its base
    parameters reproduce rnea and their count is the stacked regressor's rank."""
    urdf = tmp_path / "tree.urdf"
    urdf.write_text(random_tree(joints, branching, seed).replace('<link name="base"/>', BASE))
    arm = armdyn.load_urdf(urdf, root_joint=root_joint)
    dyn = arm.dynamics(backend="numpy")
    model = pin.buildModelFromUrdf(str(urdf), ROOTS[root_joint]())
    data = model.createData()
    assert list(model.names[2:]) == arm.joint_names
    pi, _ = arm.inertial_parameters()
    states = list(_states(arm, 30, seed))
    for s, (q, v, a, qp) in enumerate(states[:4]):
        theirs = pin.computeJointTorqueRegressor(model, data, qp, v, a)
        _close(dyn.regressor(q, v, a), theirs, f"Y, state {s}")
        _close(dyn.regressor(q, v, a) @ pi, pin.rnea(model, data, qp, v, a), f"Y pi {s}")
    base = arm.base_parameters(backend="numpy")
    W = np.vstack([pin.computeJointTorqueRegressor(model, data, qp, v, a)
                   for _, v, a, qp in states])
    singular = np.linalg.svd(W, compute_uv=False)
    assert base.count == int(np.sum(singular > 1e-9 * singular[0]))
    q, v, a, qp = states[-1]
    _close(base.regressor(q, v, a) @ base.values, pin.rnea(model, data, qp, v, a), "Y_b beta")


def test_a_floating_regressor_refuses_joint_columns_and_wrong_lengths(solo):
    """Joint columns of a floating base: one line; a q as long as v: says it looks like a v;
    a quaternion not of unit length: refused, never normalised."""
    arm, dyn, _, _ = solo
    q, v, a, _ = next(_states(arm, 1, 0))
    with pytest.raises(InputError, match=r"^regressor: joint columns .* of a floating base "
                       r"are not modelled yet"):
        dyn.regressor(q, v, a, columns="viscous")
    with pytest.raises(InputError, match=r"^inertial_parameters: joint columns"):
        arm.inertial_parameters(offset=True)
    with pytest.raises(InputError, match=r"q has 7 entries more than v.*looks like a v"):
        dyn.regressor(v, v, a)
    q = q.copy()
    q[3:7] *= 1.001  # one state of float64 arrays (the fast path) still refuses it
    with pytest.raises(InputError, match=r"base quaternion .* has norm"):
        dyn.regressor(q, v, a)
