"""Base parameters: count = Pinocchio's numerical rank, Y_b K = Y, textbook relations."""

from __future__ import annotations

import numpy as np
import pytest
import sympy

import armdyn
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.cli import main
from armdyn.errors import InputError
from conftest import REPO, arm_of

MIXED = REPO / "tests" / "data" / "mixed_joints.urdf"


def _arm(name):
    return armdyn.load_urdf(MIXED, tip="l4") if name == "mixed" else arm_of(name)


def _pinocchio_stack(arm, reference, states, joint_columns=False):
    """Pinocchio's regressor stacked over states (armature, viscous, Coulomb columns added)."""
    pin, rows = reference.pin, []
    for q, dq, ddq in states:
        Y = np.atleast_2d(pin.computeJointTorqueRegressor(
            reference.model, reference.data, reference.to_q(q), reference.to_v(dq),
            reference.to_v(ddq)))[reference.v_index]
        if joint_columns:
            Y = np.hstack([Y, np.diag(ddq), np.diag(dq), np.diag(np.sign(dq))])
        rows.append(Y)
    return np.vstack(rows)


def _states(arm, count, seed):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, arm.dof), rng.normal(size=arm.dof),
             rng.normal(size=arm.dof)) for _ in range(count)]


@pytest.mark.parametrize("name", ["pendulum", "planar_2r", "double_pendulum_continuous",
                                  "ur5", "mixed"])
def test_count_is_pinocchios_numerical_rank(name):
    arm = _arm(name)
    base = arm.base_parameters()
    reference = PinocchioReference(arm)
    W = _pinocchio_stack(arm, reference, _states(arm, 200, 4))
    singular = np.linalg.svd(W, compute_uv=False)
    assert base.count == np.sum(singular > 1e-9 * singular[0])
    assert base.matrix.shape == (base.count, 10 * arm.dof)


def test_ur5_with_joint_terms():
    """UR5: 60 standard → 36 base; with armature, viscous and Coulomb columns 78 → 52."""
    arm = arm_of("ur5")
    assert arm.base_parameters().count == 36
    base = arm.base_parameters({"armature": 0.1, "viscous": 1.0, "coulomb": 2.0})
    W = _pinocchio_stack(arm, PinocchioReference(arm), _states(arm, 200, 6), joint_columns=True)
    singular = np.linalg.svd(W, compute_uv=False)
    assert (len(base.standard_names), base.count) == (78, 52)
    assert np.sum(singular > 1e-9 * singular[0]) == 52


@pytest.mark.parametrize("name", ["ur5", "mixed"])
def test_base_regressor_on_random_parameters(name):
    """Y_b K = Y, and Y_b β = Y π = Pinocchio's rnea for random π (and random states)."""
    arm = _arm(name)
    base = arm.base_parameters()
    reference = PinocchioReference(arm)
    pin, rng = reference.pin, np.random.default_rng(2)
    pi = rng.uniform(0.1, 1.0, 10 * arm.dof)
    for i, joint in enumerate(arm.joint_names):
        reference.model.inertias[joint_id(reference.model, joint, arm.source)] = \
            pin.Inertia.FromDynamicParameters(pi[10 * i:10 * i + 10])
    reference.data = reference.model.createData()
    dyn = arm.dynamics()
    for q, dq, ddq in _states(arm, 5, 9):
        Y, Y_b = dyn.regressor(q, dq, ddq), base.regressor(q, dq, ddq)
        np.testing.assert_allclose(Y_b @ base.matrix, Y, rtol=0, atol=1e-10)
        tau = reference.tau(q, dq, ddq)
        np.testing.assert_allclose(Y_b @ (base.matrix @ pi), tau, rtol=0, atol=1e-10)
        np.testing.assert_allclose(Y @ pi, tau, rtol=0, atol=1e-10)


def _relations(base) -> dict:
    return {str(eq.lhs): eq.rhs for eq in base.relations}


def test_planar_2r_textbook_relations():
    """ZZ1R = ZZ1 + l1² M2, MX1R = MX1 + l1 M2 (here about y: the arm moves in x-z)."""
    base = arm_of("planar_2r").base_parameters()
    s = sympy.Symbol
    l1 = s("joint2.origin.x")
    expected = {"link1.mxR": s("link1.mx") + l1 * s("link2.m"), "link1.mz": s("link1.mz"),
                "link1.IyyR": s("link1.Iyy") + l1 ** 2 * s("link2.m"), "link2.mx": s("link2.mx"),
                "link2.mz": s("link2.mz"), "link2.Iyy": s("link2.Iyy")}
    got = _relations(base)
    assert got.keys() == expected.keys()
    for name, rhs in expected.items():
        assert sympy.simplify(got[name] - rhs) == 0, name
    assert "link2.m" not in base.no_effect and "link1.Izz" in base.no_effect


def test_pendulum_relations():
    """About y with gravity along −z: only Iyy, m c_x and m c_z act."""
    base = arm_of("pendulum").base_parameters()
    assert _relations(base) == {name: sympy.Symbol(name)
                                for name in ("link1.mx", "link1.mz", "link1.Iyy")}
    np.testing.assert_allclose(base.values, [0.0, -1.0, 0.01 + 2.0 * 0.25])


def test_perturbed_relation_is_caught():
    base = arm_of("planar_2r").base_parameters()
    base.verify()
    base.matrix[0, np.flatnonzero(base.matrix[0])[-1]] *= 1.001
    with pytest.raises(InputError, match="relations fail"):
        base.verify()


def test_cli_base_parameters(capsys):
    assert main(["base-parameters", str(REPO / "urdf" / "planar_2r.urdf")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("6 base parameters of 20 standard")
    assert "link1.IyyR = joint2.origin.x**2*link2.m + link1.Iyy" in out
    assert main(["base-parameters", str(MIXED), "--tip", "l4", "--joint-terms",
                 "viscous,coulomb", "--format", "json"]) == 0
    assert '"standard": 48' in capsys.readouterr().out


def test_base_parameters_compile_the_regressor_alone(monkeypatch):
    """Arm.base_parameters builds the regressor's kernels only, never the model's M, C, g, τ;
    Y_b β is still τ."""
    from armdyn.compiled import build

    def refuse(request):
        raise AssertionError(f"the model was compiled ({request.part})")

    arm = armdyn.load_urdf(REPO / "urdf" / "planar_2r.urdf")  # a fresh Arm, no model yet
    loaded, requests = build.load_part, []

    def record(request):
        requests.append((request.part, request.backend, request.keep))
        return loaded(request)

    q, dq, ddq = np.array([0.3, -0.2]), np.array([1.0, 0.5]), np.array([-0.4, 2.0])
    with monkeypatch.context() as patch:
        patch.setattr(build, "open_model", refuse)
        patch.setattr(build, "load_part", record)
        base = arm.base_parameters()
        Yb = base.regressor(q, dq, ddq)
    assert base.count == 6 and not arm._dynamics
    # One compiled extension (Y; Y_b is its independent columns), and the stretched chain's
    # NumPy kernels for recognising the coefficients.
    assert [r for r in requests if r[1] != "numpy"] == [("regressor", "c", None)], requests
    np.testing.assert_array_equal(Yb, base.dynamics.regressor(q, dq, ddq)[:, base.independent])
    np.testing.assert_allclose(base.regressor(q, dq, ddq) @ base.values,
                               arm.dynamics().tau(q, dq, ddq), rtol=1e-12, atol=1e-12)
