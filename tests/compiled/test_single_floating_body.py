"""A floating base with no actuated joint below it: one rigid floating body (a drone).

Real Pinocchio (``buildModelFromUrdf(path, JointModelFreeFlyer())`` or ``JointModelPlanar()``),
real URDFs: the quadrotors ``hector`` and ``iris`` of example-robot-data (their loaders use a
free flyer) and a generated one-link URDF with an offset, rotated inertial frame. With a free
flyer nv = 6, nq = 7: M is the body's 6 × 6 spatial inertia in its own frame, g the gravity
wrench, τ = M a + v ×* M v, ddq its inverse.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.cli import main
from armdyn.errors import ChainSelectionError
from armdyn.urdf import robot_urdf

# Both sides are exact in double precision: relative 1e-12 of each quantity's largest entry.
RTOL = 1e-12

ONE_LINK = ('<robot name="brick"><link name="brick"><inertial>'
            '<origin xyz="0.05 -0.02 0.11" rpy="0.4 -0.3 1.1"/><mass value="2.5"/>'
            '<inertia ixx="0.02" ixy="0.003" ixz="-0.001" iyy="0.035" iyz="0.002" izz="0.041"/>'
            '</inertial></link></robot>')

_ROOTS = {"free-flyer": pin.JointModelFreeFlyer, "planar": pin.JointModelPlanar}
_arms: dict = {}


def _load(name: str, root_joint: str):
    """``(arm, its dynamics, Pinocchio's model and data)``, once per session."""
    key = (name, root_joint)
    if key not in _arms:
        if name == "brick":
            arm = armdyn.load_urdf_string(ONE_LINK, source="brick.urdf", root_joint=root_joint)
            model = pin.buildModelFromXML(ONE_LINK, _ROOTS[root_joint]())
        else:
            path = robot_urdf(name)
            arm = armdyn.load_urdf(path, root_joint=root_joint)
            model = pin.buildModelFromUrdf(str(path), _ROOTS[root_joint]())
        _arms[key] = arm, arm.dynamics(), model, model.createData()
    return _arms[key]


@pytest.mark.parametrize("name, root_joint", [
    ("hector", "free-flyer"), ("iris", "free-flyer"), ("brick", "free-flyer"),
    ("brick", "planar"), ("hector", "planar")])
def test_one_floating_body_matches_pinocchio_at_random_states(rng, name, root_joint):
    """M, C·v, g, τ, ddq (and nle) of a body with no joint, entry by entry against Pinocchio."""
    arm, dyn, model, data = _load(name, root_joint)
    nq, nv = (7, 6) if root_joint == "free-flyer" else (4, 3)
    assert (arm.dof, arm.nq, arm.nv, arm.joint_names) == (0, nq, nv, [])
    assert (model.nq, model.nv) == (nq, nv)
    for sample in range(6):
        q = pin.randomConfiguration(model, -np.ones(nq), np.ones(nq))
        v, a = rng.uniform(-3, 3, nv), rng.uniform(-5, 5, nv)
        expected = {
            "M": pin.crba(model, data, q),
            "g": pin.computeGeneralizedGravity(model, data, q),
            "C·v": pin.rnea(model, data, q, v, np.zeros(nv))
            - pin.computeGeneralizedGravity(model, data, q),
            "nle": pin.nonLinearEffects(model, data, q, v),
            "tau": pin.rnea(model, data, q, v, a),
            "ddq": pin.aba(model, data, q, v, a),
        }
        got = {"M": dyn.M(q), "g": dyn.g(q), "C·v": dyn.C(q, v) @ v, "nle": dyn.nle(q, v),
               "tau": dyn.tau(q, v, a), "ddq": dyn.ddq(q, v, a)}
        for quantity, reference in expected.items():
            scale = max(np.max(np.abs(reference)), 1.0)
            np.testing.assert_allclose(got[quantity], reference, rtol=0, atol=RTOL * scale,
                                       err_msg=f"{name} {root_joint} {quantity} sample {sample}")
    np.testing.assert_array_equal(dyn.neutral(), pin.neutral(model))
    q0, q1 = (pin.randomConfiguration(model, -np.ones(nq), np.ones(nq)) for _ in range(2))
    np.testing.assert_allclose(dyn.difference(q0, q1), pin.difference(model, q0, q1),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(dyn.integrate(q0, v), pin.integrate(model, q0, v),
                               rtol=0, atol=1e-14)


def test_the_free_flyer_mass_matrix_is_the_bodys_spatial_inertia():
    """M of the one-link URDF is its 6 × 6 spatial inertia in the link frame, at any pose."""
    arm, dyn, model, _ = _load("brick", "free-flyer")
    assert arm.chain.base_inertia.mass == 2.5
    spatial = model.inertias[1].matrix()
    assert spatial[0, 0] == 2.5 and np.any(spatial[:3, 3:])  # the offset centre of mass
    q = pin.randomConfiguration(model, -np.ones(7), np.ones(7))
    np.testing.assert_allclose(dyn.M(q), spatial, rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["hector", "iris"])
def test_every_quantity_and_derivative_validates(name):
    """armdyn.validate on the quadrotor: every quantity and the tangent-space derivatives."""
    arm = _load(name, "free-flyer")[0]
    report = armdyn.validate(arm, samples=6, rtol=RTOL, atol=RTOL, derivatives=True)
    assert report.passed, report.table()
    assert {"M", "C·dq", "g", "tau", "ddq", "∂τ/∂q", "∂ddq/∂dq"} <= {
        quantity.name for quantity in report.quantities}


def test_validate_command_passes_a_quadrotor_on_a_free_flyer(capsys):
    """``armdyn validate --robot hector --root-joint free-flyer`` exits 0 (PASS)."""
    code = main(["validate", "--robot", "hector", "--root-joint", "free-flyer",
                 "--samples", "3"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "hector (0 joints" in out and "PASS" in out


def test_a_fixed_base_with_no_joint_is_still_refused_naming_the_free_flyer(capsys):
    """With a fixed base a body with no joint has nothing to model: one line, exit 2, that
    says root_joint='free-flyer' (--root-joint free-flyer) models it as a floating body."""
    with pytest.raises(ChainSelectionError) as caught:
        armdyn.load_urdf_string(ONE_LINK, source="brick.urdf")
    message = str(caught.value)
    assert message == ("brick.urdf: base link 'brick': has no actuated joint below it; choose "
                       "a base above the arm's joints, or root_joint='free-flyer' to model a "
                       "single floating body")
    assert main(["validate", "--robot", "iris"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "or --root-joint free-flyer to model a single floating body" in err


def test_inspect_shows_the_floating_body_and_no_joints(capsys):
    """``armdyn inspect --robot iris --root-joint free-flyer``: no joint rows, a line that says
    why, and the floating base's mass and centre of mass as body 0."""
    assert main(["inspect", "--robot", "iris", "--root-joint", "free-flyer"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert ": 0 joints, iris__base_link -> iris__base_link, moving mass 1.535 kg" in lines[0]
    assert lines[3] == "  (none: one rigid body on a free-flyer root joint)"
    assert lines[5].split()[:4] == ["0", "iris__base_link", "mass", "1.535"]
    assert lines[5].endswith("(the floating base, in its own frame)")


@pytest.mark.parametrize("name, root_joint", [("hector", "free-flyer"), ("brick", "planar")])
def test_the_llvm_backend_builds_a_floating_base(name, root_joint):
    """backend="llvm" on a floating base (planar too): a free flyer's virtual joints'
    coordinates are the number 0, not symbols, which SymEngine's Lambdify refused ("Input
    contains a non-symbol") for every free-flyer robot."""
    arm = _load(name, root_joint)[0]
    dyn = arm.dynamics(backend="llvm")
    assert dyn.backend == "llvm"
    report = armdyn.validate(arm, samples=4, rtol=RTOL, atol=RTOL, dynamics=dyn)
    assert report.passed, report.table()


def test_bench_refuses_a_root_joint_it_would_not_time(capsys):
    """``armdyn bench --root-joint free-flyer`` timed the fixed-base model (the option was
    dropped on the way): one usage line instead, naming the benchmark that times it."""
    assert main(["bench", "--robot", "hector", "--root-joint", "free-flyer"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--root-joint free-flyer is not timed by armdyn bench yet" in err
    assert "benchmarks/trees_timing.py" in err


@pytest.mark.parametrize("root_joint", ["free-flyer", "planar"])
def test_floating_dynamics_pickle_and_deep_copy(rng, root_joint):
    """A floating base's dynamics pickles and deep-copies (a free flyer's unpickled as a tuple
    before: its bound C entries were pickled as they are)."""
    import copy
    import pickle

    _, dyn, model, _ = _load("brick", root_joint)
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    v, a = rng.uniform(-2, 2, model.nv), rng.uniform(-2, 2, model.nv)
    for clone in (pickle.loads(pickle.dumps(dyn)), copy.deepcopy(dyn)):
        assert type(clone) is type(dyn) and (clone.nq, clone.nv) == (dyn.nq, dyn.nv)
        np.testing.assert_array_equal(clone.tau(q, v, a), dyn.tau(q, v, a))
        np.testing.assert_array_equal(clone.ddq(q, v, a), dyn.ddq(q, v, a))


def test_the_rotor_frames_of_a_drone_are_pinocchios():
    """iris on a free flyer: each rotor frame's placement and Jacobian (where its thrust acts)
    as Pinocchio's oMf and computeFrameJacobian (LOCAL_WORLD_ALIGNED)."""
    arm, dyn, model, data = _load("iris", "free-flyer")
    rotors = [frame for frame in dyn.frames if "rotor" in frame]
    assert len(rotors) == 4
    q = pin.randomConfiguration(model, -np.ones(7), np.ones(7))
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    for frame in rotors:
        index = model.getFrameId(frame)
        np.testing.assert_allclose(dyn.placement(q, frame), data.oMf[index].homogeneous,
                                   rtol=0, atol=1e-14, err_msg=frame)
        np.testing.assert_allclose(
            dyn.jacobian(q, frame),
            pin.computeFrameJacobian(model, data, q, index, pin.LOCAL_WORLD_ALIGNED),
            rtol=0, atol=1e-14, err_msg=frame)
