"""A floating base (``root_joint="free-flyer"``) against Pinocchio's ``JointModelFreeFlyer``.

Real Pinocchio, real URDFs (solo12 and ANYmal of example-robot-data, the design arm on a
floating base; generated trees in ``tests/trees/test_floating_trees.py``), at random states
with random unit quaternions; the conventions are Pinocchio's exactly (q = [x, y, z, qx, qy,
qz, qw, joints], v = [linear, angular velocity in the base frame, dq]).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.chain_json import chain_from_dict, chain_to_dict
from armdyn.checks.reference import PinocchioReference
from armdyn.compiled import floating
from armdyn.errors import InputError
from conftest import urdf_path

# Both sides are exact in double precision: relative 1e-12 of each quantity's largest entry
# (M⁻¹ and the forward-dynamics derivatives carry M's condition number, ~1e3 on solo12).
RTOL = 1e-12
ATOL = 1e-12

_arms: dict = {}


def floating_arm(name: str, root_joint: str = "free-flyer"):
    """A robot (local or example-robot-data) on a free flyer, loaded once per session.

    ``"design_arm"``: the design arm with a mass on its base link, which has none in the file
    (a massless base makes M singular: turning the base about joint 1's axis and turning
    joint 1 move the same bodies).
    """
    key = (name, root_joint)
    if key not in _arms:
        if name == "design_arm":
            text = urdf_path(name).read_text().replace(
                '<link name="base_link"/>',
                '<link name="base_link"><inertial><origin xyz="0.01 -0.02 0.03" rpy="0.3 0.2 '
                '0.1"/><mass value="4.0"/><inertia ixx="0.03" ixy="0.001" ixz="0" iyy="0.04" '
                'iyz="0.002" izz="0.05"/></inertial></link>')
            assert "<mass value=\"4.0\"/>" in text
            _arms[key] = armdyn.load_urdf_string(text, source="design_arm_floating.urdf",
                                                 root_joint=root_joint)
        else:
            _arms[key] = armdyn.load_urdf(urdf_path(name), root_joint=root_joint)
    return _arms[key]


def _check(arm, derivatives: bool = False, samples: int = 10):
    report = armdyn.validate(arm, samples=samples, rtol=RTOL, atol=ATOL,
                             derivatives=derivatives)
    assert report.passed, report.table()
    return report


@pytest.mark.slow  # solo12's derivative kernels: ~24 s of CPU (.ci/run: pytest -m slow)
def test_solo12_every_quantity_and_derivative_matches_pinocchio():
    """solo12 on a free flyer: M, C, C·v, g, τ, ddq and the tangent-space derivatives."""
    arm = floating_arm("solo12")
    assert (arm.nq, arm.nv, arm.dof) == (19, 18, 12)
    report = _check(arm, derivatives=True)
    assert {"M", "C·dq", "tau", "ddq", "∂τ/∂q", "∂ddq/∂dq"} <= {
        q.name for q in report.quantities}


def test_anymal_matches_pinocchio():
    """ANYmal (its loader's free flyer): M, C, g, τ and ddq."""
    _check(floating_arm("anymal"))


def test_serial_arm_on_a_floating_base_matches_pinocchio():
    """The design arm with its base link floating (a serial chain on a free flyer)."""
    arm = floating_arm("design_arm")
    assert arm.chain.base_inertia.mass == 4.0
    _check(arm, derivatives=True)


def test_entries_are_pinocchios_at_a_random_unit_quaternion(rng):
    """The functions themselves (not only the report): rnea, aba, nonLinearEffects, crba."""
    arm = floating_arm("solo12")
    dyn = arm.dynamics()
    reference = PinocchioReference(arm)
    model, data = reference.model, reference.data
    quaternion = rng.normal(size=4)
    q = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion),
                        rng.uniform(-1, 1, arm.dof)])
    v, a = rng.uniform(-2, 2, arm.nv), rng.uniform(-5, 5, arm.nv)
    qp, vp, ap = reference.to_q(q), reference.to_v(v), reference.to_v(a)
    scale = np.max(np.abs(pin.rnea(model, data, qp, vp, ap)))
    np.testing.assert_allclose(dyn.tau(q, v, a), pin.rnea(model, data, qp, vp, ap)[
        reference.v_index], rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(dyn.nle(q, v), pin.nonLinearEffects(model, data, qp, vp)[
        reference.v_index], rtol=0, atol=RTOL * scale)
    np.testing.assert_allclose(dyn.M(q), reference.M(q), rtol=0, atol=1e-14)
    # A batch (the checked path) gives the single states' results (the fast path).
    batch = dyn.tau(np.stack([q, q]), v, np.stack([a, 0 * a]))
    np.testing.assert_allclose(batch[0], dyn.tau(q, v, a), rtol=0, atol=1e-13)
    np.testing.assert_allclose(batch[1], dyn.nle(q, v), rtol=0, atol=1e-13)
    for name, args in (("M", (q,)), ("g", (q,)), ("nle", (q, v)), ("C", (q, v)),
                       ("ddq", (q, v, a))):
        single = getattr(dyn, name)(*args)
        together = getattr(dyn, name)(*(np.stack([x, x]) for x in args))
        np.testing.assert_allclose(together[1], single, rtol=0, atol=1e-12, err_msg=name)
    bad = q.copy()
    bad[9] = np.nan  # a joint: said of q, not of the virtual chain's coordinates
    with pytest.raises(InputError, match=r"^q: nan at entry 9; give finite values$"):
        dyn.tau(bad, v, a)


@pytest.mark.parametrize("left_out, wrong", [
    ("velocity_product", {"tau", "ddq"}), ("_coriolis_correction", {"C", "C·dq"})])
def test_the_check_fails_without_the_base_corrections(monkeypatch, left_out, wrong):
    """The free flyer differs from the virtual chain by c(v) (τ, ddq) and Δ(v) (C): caught."""
    arm = floating_arm("design_arm")
    monkeypatch.setattr(floating, left_out, lambda v: np.zeros(v.shape + (
        (6,) if left_out == "_coriolis_correction" else ())))
    report = armdyn.validate(arm, samples=4, rtol=RTOL, atol=ATOL, derivatives=False)
    assert set(report.failed()) == wrong


@pytest.mark.parametrize("root_joint,backend", [("free-flyer", None), ("planar", "numpy")])
def test_neutral_integrate_difference_are_pinocchios(rng, root_joint, backend):
    """neutral, integrate (the SE(3) or SE(2) exponential) and difference (its logarithm) as
    Pinocchio's JointModelFreeFlyer and JointModelPlanar."""
    arm = floating_arm("design_arm", root_joint)  # no continuous joint: q is Pinocchio's q
    dyn = arm.dynamics(backend=backend)
    model = PinocchioReference(arm).model
    np.testing.assert_array_equal(dyn.neutral(), pin.neutral(model))
    for _ in range(5):
        q0, q1 = (pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
                  for _ in range(2))
        v = rng.uniform(-3, 3, arm.nv)
        np.testing.assert_allclose(dyn.integrate(q0, v), pin.integrate(model, q0, v),
                                   rtol=0, atol=1e-14)
        np.testing.assert_allclose(dyn.difference(q0, q1), pin.difference(model, q0, q1),
                                   rtol=0, atol=1e-12)
        # the same configuration (q and -q are the same orientation)
        back = dyn.integrate(q0, dyn.difference(q0, q1))
        np.testing.assert_allclose(pin.difference(model, q1, back), 0, rtol=0, atol=1e-12)
    small = np.full(arm.nv, 1e-9)  # the series near the identity
    np.testing.assert_allclose(dyn.difference(q0, pin.integrate(model, q0, small)), small,
                               rtol=1e-6, atol=0)


def test_a_quaternion_not_of_unit_length_is_refused():
    """Never normalised: one line naming q, the quaternion and its norm."""
    dyn = floating_arm("design_arm").dynamics()
    q = dyn.neutral()
    q[3:7] = (0.0, 0.0, 0.0, 1.1)
    with pytest.raises(InputError, match=r"^q: the base quaternion .* has norm 1\.1, not 1"):
        dyn.M(q)
    with pytest.raises(InputError, match=r"q \(state 1\): the base quaternion"):
        dyn.g(np.stack([dyn.neutral(), q]))


def test_wrong_lengths_say_nq_versus_nv():
    """q given as long as v (or v as long as q) says which was expected and why."""
    dyn = floating_arm("design_arm").dynamics()
    n = dyn.dof
    with pytest.raises(InputError, match=rf"^q has shape \({n + 6},\); expected \({n + 7},\) "
                                         r".*q has 7 entries more than v: q is \[x, y, z, qx"):
        dyn.M(np.zeros(n + 6))
    with pytest.raises(InputError, match=rf"^v has shape \({n + 7},\); expected \({n + 6},\) "
                                         r".*one entry fewer than q"):
        dyn.C(dyn.neutral(), np.zeros(n + 7))
    with pytest.raises(InputError, match=r"^ddq has shape \(3,\)"):
        dyn.tau(dyn.neutral(), 0.0, np.zeros(3))


def test_bad_root_joint_arguments_are_one_line_each():
    """An unknown root joint, a base other than the root, the Christoffel method."""
    with pytest.raises(InputError, match=r"root_joint='planer': not a root joint .* "
                                         r"'fixed', 'free-flyer', 'planar'"):
        armdyn.load_urdf(urdf_path("design_arm"), root_joint="planer")
    with pytest.raises(InputError, match=r"base='link2' with root_joint='free-flyer'"):
        armdyn.load_urdf(urdf_path("design_arm"), base="link2", root_joint="free-flyer")
    with pytest.raises(InputError, match=r"method='christoffel' with a floating base"):
        floating_arm("design_arm").dynamics(method="christoffel")


def test_chain_json_keeps_the_root_joint_and_old_chains_load_as_fixed():
    """A floating chain round-trips; a chain written before floating bases is fixed."""
    chain = floating_arm("design_arm").chain
    back = chain_from_dict(chain_to_dict(chain))
    assert back.root_joint == "free-flyer" and back.nq == chain.dof + 7
    np.testing.assert_array_equal(back.base_inertia.inertia, chain.base_inertia.inertia)
    fixed = armdyn.load_urdf(urdf_path("design_arm")).chain
    data = chain_to_dict(fixed)
    assert "root_joint" not in data and "base_inertia" not in data  # as before
    assert chain_from_dict(data).root_joint == "fixed" and fixed.nq == fixed.nv == fixed.dof


def test_validate_command_takes_root_joint(capsys):
    """``armdyn validate --root-joint free-flyer`` compares with the free-flyer model."""
    from armdyn.cli import main

    code = main(["validate", "--robot", "solo12", "--root-joint", "free-flyer",
                 "--samples", "2", "--no-derivatives"])
    assert code == 0, capsys.readouterr()
    assert main(["validate", str(urdf_path("design_arm")), "--root-joint", "planer"]) == 2
    assert "--root-joint planer: not a root joint" in capsys.readouterr().err


def _refused_calls(arm, tmp_path):
    from armdyn.checks.crosscheck import crosscheck
    from armdyn.compiled.build import compile_dynamics
    from armdyn.identification.pipeline import identify
    from armdyn.symbolic.equations import derive

    return {"crosscheck": lambda: crosscheck(arm),
            "identify": lambda: identify(arm, "measured.csv"),
            # snapshots, inertial and base parameters, the C export, compare and frames are
            # modelled (tests/checks/test_snapshot_floating.py, tests/compiled/
            # test_floating_regressor.py, tests/compiled/test_export_floating.py,
            # tests/checks/test_user_model_floating.py, tests/compiled/test_frame_floating.py)
            "derive": lambda: derive(arm.chain),
            "compile_dynamics": lambda: compile_dynamics(arm.chain)}


@pytest.mark.parametrize("what", ["crosscheck", "identify", "derive",
                                  "compile_dynamics"])
def test_fixed_base_features_refuse_a_floating_base(what, tmp_path):
    """Not silently the fixed base's result: one line naming the function and the fix."""
    call = _refused_calls(floating_arm("design_arm"), tmp_path)[what]
    with pytest.raises(InputError, match=rf"^{what}\b.*: not modelled for a floating base yet "
                                         r"\(root_joint='free-flyer'\); load the robot with "
                                         r"root_joint='fixed'"):
        call()


def test_a_floating_model_refuses_the_fixed_base_functions_it_has_not(tmp_path, capsys):
    """to_jax, symbolic, the energy regressors...: an AttributeError naming the function and
    the fix (hasattr is False), not Python's bare "no attribute"; the export command says it
    in one line (it said "derive: ...")."""
    from armdyn.cli import main

    dyn = floating_arm("design_arm").dynamics(backend="numpy")
    for name in ("to_jax", "to_casadi", "straight_line", "symbolic",
                 "kinetic_energy_regressor"):
        assert not hasattr(dyn, name)
        with pytest.raises(AttributeError, match=rf"^{name}: not modelled for a floating base "
                                                 r"yet \(root_joint='free-flyer'\)"):
            getattr(dyn, name)
    with pytest.raises(AttributeError, match=r"^no_such_thing$"):
        dyn.no_such_thing  # noqa: B018 - the attribute error itself
    code = main(["export", str(urdf_path("design_arm")), "--root-joint", "free-flyer",
                 "--lang", "casadi", "-o", str(tmp_path / "m.py")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("armdyn: error: the JAX, PyTorch and CasADi exports: "
                                        "not modelled for a floating base yet"), err
    assert not (tmp_path / "m.py").exists()


# --------------------------------------------------------------------------- planar


@pytest.mark.parametrize("name", ["solo12", "design_arm"])
def test_a_planar_base_matches_pinocchio(name):
    """``root_joint="planar"``: q = [x, y, cos θ, sin θ, …], every quantity and derivative."""
    arm = floating_arm(name, "planar")
    assert (arm.nq, arm.nv) == (arm.dof + 4, arm.dof + 3)
    report = armdyn.validate(arm, samples=8, rtol=RTOL, atol=ATOL,
                             dynamics=arm.dynamics(backend="numpy"))
    assert report.passed, report.table()


def test_planar_bad_inputs_are_one_line():
    """(cos θ, sin θ) not unit, q as long as v, gravity not along z."""
    import dataclasses

    arm = floating_arm("design_arm", "planar")
    dyn = arm.dynamics(backend="numpy")
    q = dyn.neutral()
    q[2:4] = (0.6, 0.7)
    with pytest.raises(InputError, match=r"^q: the base's q\[2:4\] = \[cos θ, sin θ\] = "
                                         r"\[0\.6, 0\.7\] has norm"):
        dyn.tau(q, 0.0, 0.0)
    with pytest.raises(InputError, match=r"q has one entry more than v: q is \[x, y, cos θ"):
        dyn.M(np.zeros(arm.nv))
    tilted = armdyn.Arm(dataclasses.replace(arm.chain, gravity=np.array([1.0, 0.0, -9.8])),
                        arm.urdf_bytes)
    with pytest.raises(InputError, match=r"gravity must be along z"):
        tilted.dynamics()


def test_one_free_flyer_state_is_one_c_call_with_the_methods_results_and_errors(rng):
    """M, g, nle, C, τ, ddq of one state: the extension's free-flyer entries, as the methods.

    The entries map the state in C (``bind_free_flyer``); the batch path maps it in NumPy:
    the same numbers. Calls they do not take (``out=``, lists, a quaternion to refuse, a
    non-finite entry) are the Python methods', with their messages.
    """
    arm = floating_arm("solo12")
    dyn = arm.dynamics()
    if dyn.backend != "c":
        pytest.skip("the free-flyer entries are the C extension's")
    quaternion = rng.normal(size=4)
    q = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion),
                        rng.uniform(-1, 1, arm.dof)])
    v, a = rng.uniform(-2, 2, arm.nv), rng.uniform(-5, 5, arm.nv)
    reference = PinocchioReference(arm)
    model, data = reference.model, reference.data
    qp, vp = reference.to_q(q), reference.to_v(v)
    pin.computeCoriolisMatrix(model, data, qp, vp)
    order = np.ix_(reference.v_index, reference.v_index)
    np.testing.assert_allclose(dyn.C(q, v), data.C[order], rtol=0, atol=1e-12)
    for name, args in (("M", (q,)), ("g", (q,)), ("nle", (q, v)), ("C", (q, v)),
                       ("tau", (q, v, a)), ("ddq", (q, v, a))):
        function = getattr(dyn, name)
        assert type(function).__name__ == "builtin_function_or_method", name
        method = getattr(type(dyn), name).__get__(dyn)
        batch = method(*(np.stack([x]) for x in args))[0]
        np.testing.assert_allclose(function(*args), batch, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(function(*(list(x) for x in args)), batch, rtol=0,
                                   atol=1e-12, err_msg=name)
        out = np.zeros_like(batch)
        assert function(*args, out=out) is out
    bad = q.copy()
    bad[3:7] = (0.0, 0.0, 0.0, 1.1)
    with pytest.raises(InputError, match=r"^q: the base quaternion .* has norm 1\.1"):
        dyn.tau(bad, v, a)
    v_bad = v.copy()
    v_bad[4] = np.inf
    with pytest.raises(InputError, match=r"^v: inf at entry 4; give finite values$"):
        dyn.nle(q, v_bad)
    with pytest.raises(InputError, match=r"q has 7 entries more than v"):
        dyn.g(np.zeros(arm.nv))
