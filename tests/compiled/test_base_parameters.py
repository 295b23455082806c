"""Base parameters: count = Pinocchio's numerical rank, Y_b K = Y, textbook relations."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy

import armdyn
from armdyn.checks.reference import PinocchioReference, joint_id
from armdyn.cli import main
from armdyn.cli.base_parameters import render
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


def test_base_parameters_without_their_regressors_say_so():
    """Made with dynamics=None, Y_b and the check are one InputError, not an AttributeError."""
    import dataclasses

    bare = dataclasses.replace(arm_of("pendulum").base_parameters(), dynamics=None)
    with pytest.raises(InputError, match="dynamics=None"):
        bare.regressor(np.zeros(1), np.zeros(1), np.zeros(1))
    with pytest.raises(InputError, match="dynamics=None"):
        bare.verify()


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


# A spatial 2R arm (z, then y at an offset) with links named like ROS arms' (underscores);
# the forearm's inertial frame is turned by pi/2 about x, so its Iyz is the round-off of
# R I R^T (about 1e-18 of 0.03), while its Ixz (the given ixy, 1e-7) is the URDF's own.
SPATIAL_2R = """<robot name="spatial_2r">
  <link name="base_link"/>
  <joint name="shoulder_joint" type="revolute">
    <parent link="base_link"/><child link="upper_arm"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0.013 0.021 0.1"/><mass value="1.3"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.021" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm"/><child link="fore_arm"/><axis xyz="0 1 0"/>
    <origin xyz="0.13585 -0.1197 0.425"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/>
  </joint>
  <link name="fore_arm">
    <inertial><origin xyz="0.2 0 0" rpy="1.5707963267948966 0 0"/><mass value="0.7"/>
      <inertia ixx="0.01" ixy="1e-7" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
</robot>
"""


def _geometry_values(arm) -> dict:
    return {sympy.Symbol(f"{joint.name}.origin.{axis}"): float(value)
            for joint in arm.chain.joints for axis, value in zip("xyz", joint.origin_translation)}


@pytest.mark.parametrize("name", ["ur5", "design_arm"])
def test_printed_coefficients_are_the_decimals_and_reproduce_beta(name):
    """UR5 printed 0.00026082250000031553*forearm_link.m (issue 24, item 18): now the decimal
    0.0002608225 (0.01615², UR5's offsets 0.13585 − 0.1197), every printed number has at most
    11 significant digits, and the printed relations still give β from π to 1e-10."""
    arm = arm_of(name)
    base = arm.base_parameters()
    pi, names = arm.inertial_parameters()
    values = {**_geometry_values(arm), **{sympy.Symbol(n): v for n, v in zip(names, pi)}}
    for eq, beta, row in zip(base.relations, base.values, base.matrix):
        scale = np.abs(row) @ np.abs(pi)
        assert float(eq.rhs.xreplace(values)) == pytest.approx(beta, rel=0, abs=1e-10 * scale)
    out = render(base, "text")
    if name == "ur5":
        assert "+ 0.0002608225*forearm_link.m + 0.0323*forearm_link.my +" in out
    numbers = re.findall(r"(?<![\w.])\d+\.\d+(?:e-?\d+)?", out)
    assert numbers and max(len(n.split("e")[0].replace(".", "").lstrip("0"))
                           for n in numbers) <= 11, numbers


def test_round_off_values_are_shown_as_zero_and_real_small_ones_kept(tmp_path, capsys):
    """A value at round-off of its body's parameters prints [0] (JSON keeps it); 1e-7 stays."""
    urdf = tmp_path / "spatial_2r.urdf"
    urdf.write_text(SPATIAL_2R)
    base = armdyn.load_urdf(urdf).base_parameters()
    shown = dict(zip(base.names, base.shown_values()))
    exact = dict(zip(base.names, base.values))
    assert 0 < abs(exact["fore_arm.Iyz"]) < 1e-15 and shown["fore_arm.Iyz"] == 0
    assert shown["fore_arm.Ixz"] == exact["fore_arm.Ixz"] == pytest.approx(1e-7, rel=1e-9)
    assert main(["base-parameters", str(urdf)]) == 0
    out = capsys.readouterr().out
    assert "  fore_arm.Iyz = fore_arm.Iyz    [0]\n" in out
    assert "  fore_arm.Ixz = fore_arm.Ixz    [1e-07]\n" in out


def test_latex_names_are_upright_with_underscores_escaped_as_derive_does(tmp_path, capsys):
    """base-parameters --format latex wrote shoulder_{link.IzzR} (issue 24, item 4): now
    \\mathrm{upper\\_arm.IzzR}, the rule of derive --format latex (one function for both)."""
    urdf = tmp_path / "spatial_2r.urdf"
    urdf.write_text(SPATIAL_2R)
    assert main(["base-parameters", str(urdf), "--format", "latex"]) == 0
    out = capsys.readouterr().out
    assert r"\mathrm{upper\_arm.IzzR} &= " in out and r"\mathrm{fore\_arm.m}" in out
    # 0.13585² + 0.1197², not recognised as one monomial: its decimal
    assert (r"&= 2 \mathrm{elbow\_joint.origin.y} \mathrm{fore\_arm.my} + \mathrm{fore\_arm.Izz}"
            r" + 0.0327833125 \mathrm{fore\_arm.m} + \mathrm{upper\_arm.Izz} \\") in out
    assert "_{" not in out
    assert main(["derive", str(urdf), "-q", "g", "--format", "latex",
                 "--parameters", "fore_arm.mass"]) == 0
    assert r"\mathrm{fore\_arm.mass}" in capsys.readouterr().out


def test_round_off_terms_left_out_by_their_effect_on_tau():
    """A coefficient whose column's effect on τ is below ROUND_OFF of its base parameter's
    column is left out; the same coefficient on a column of full effect is kept as it is."""
    from armdyn.compiled.base_parameters import ROUND_OFF, _relations, shortest_decimal

    K = np.array([[1.0, 3e-10, 0.00026082250000031553]])
    exact = {(0, 1): None, (0, 2): None}
    names, standard = ["a.IzzR"], ["a.Izz", "b.m", "c.m"]
    small = _relations(names, standard, K, exact, [1.0], np.array([1.0, 0.1, 1.0]))[0].rhs
    full = _relations(names, standard, K, exact, [1.0], np.array([1.0, 1.0, 1.0]))[0].rhs
    assert str(small) == "a.Izz + 0.0002608225*c.m"
    assert str(full) == "a.Izz + 3.0e-10*b.m + 0.0002608225*c.m"
    assert shortest_decimal(0.1 + 3e-10) == "0.1000000003"  # 3e-9 relative: kept
    assert abs(float(shortest_decimal(1 / 3)) - 1 / 3) <= ROUND_OFF / 3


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
