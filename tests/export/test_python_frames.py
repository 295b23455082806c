"""Frames and the parametric regressor in the JAX, PyTorch and CasADi exports: every frame
quantity against Pinocchio, autodiff against the exported Jacobians, Y(p) π = τ(p), and the
frames' bad input (armdyn.codegen.python_frames)."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest
from frameworks import MARKS, ca, frameworks_loaded, jax, torch  # noqa: F401 (autouse)

from armdyn.checks.parametric import sample_inputs
from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.description import body_parameters
from armdyn.errors import FrameNotFoundError, InputError
from conftest import arm_of, edited_reference, pinocchio_frames_at, random_states

pytestmark = MARKS

LANGS = ("jax", "torch", "casadi")
# The frame at the tip, one in the middle, and one fixed to the world (constant placement).
FRAMES = {"ur5": ("tool0", "forearm_link", "world"), "panda": ("panda_hand", "panda_link3",
                                                               "panda_link0")}
# Both sides are exact in double precision: round-off of a few dozen operations, relative to
# the size of the quantity (its largest entry, or 1), as tests/compiled/test_frames.py.
RTOL = 1e-12
# Autodiff through the printed programs against the printed Jacobians: different operations.
JACOBIAN_RTOL = 1e-10
REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD,
              "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


@functools.lru_cache(maxsize=None)
def exported(robot: str, lang: str):
    dyn = arm_of(robot).dynamics()
    return dyn, getattr(dyn, f"to_{lang}")(frames=list(FRAMES[robot]))


def call(lang, function, *arguments):
    """One state's result as NumPy."""
    if lang == "torch":
        return function(*(torch.as_tensor(np.array(a)) for a in arguments)).numpy()
    return np.asarray(function(*arguments))


def close(actual, expected, what: str, rtol=RTOL) -> None:
    expected = np.asarray(expected)
    actual = np.asarray(actual).reshape(expected.shape)
    scale = max(1.0, float(np.max(np.abs(expected))))
    error = float(np.max(np.abs(actual - expected)))
    assert error <= rtol * scale, f"{what}: error {error:.3g} (scale {scale:.3g})"


# JAX runs the printed frame programs op by op (7.6 s of CPU for Panda's): one arm (UR5) for
# JAX, both for PyTorch and CasADi (the printer is the same for every arm), as
# tests/export/test_python_exports.py does for the model's functions.
ROBOT_LANGS = [pytest.param(lang, robot, marks=pytest.mark.skip(
                   reason="JAX's op-by-op cost: this arm is covered by PyTorch and CasADi here")
                   if (lang, robot) == ("jax", "panda") else ())
               for lang in LANGS for robot in ("ur5", "panda")]


@pytest.mark.parametrize("lang, robot", ROBOT_LANGS)
def test_every_frame_quantity_matches_pinocchio(lang, robot):
    """Placement, Jacobian, velocity, spatial and classical acceleration and J̇ in the three
    references, the centre of mass and its Jacobian: Pinocchio's to 1e-12 relative."""
    arm = arm_of(robot)
    _, ns = exported(robot, lang)
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    Q, DQ, DDQ = (x[-2:] for x in random_states(arm, 2, seed=13))
    for s in range(2):
        q, dq, ddq = Q[s], DQ[s], DDQ[s]
        qp = pinocchio_frames_at(ref, q, dq, ddq)
        for frame in FRAMES[robot]:
            i = frame_id(model, frame)
            where = f"{lang} {robot} {frame} state {s}"
            close(call(lang, lambda x: ns.placement(x, frame), q), data.oMf[i].homogeneous,
                  f"placement {where}")
            for name, rf in REFERENCES.items():
                close(call(lang, lambda x: ns.jacobian(x, frame, name), q),
                      np.asarray(pin.getFrameJacobian(model, data, i, rf))[:, ref.v_index],
                      f"jacobian {name} {where}")
                close(call(lang, lambda x, v: ns.velocity(x, v, frame, name), q, dq),
                      pin.getFrameVelocity(model, data, i, rf).vector, f"velocity {name} {where}")
                close(call(lang, lambda x, v, a: ns.acceleration(x, v, a, frame, name,
                                                                 classical=False), q, dq, ddq),
                      pin.getFrameAcceleration(model, data, i, rf).vector,
                      f"spatial acceleration {name} {where}")
                close(call(lang, lambda x, v, a: ns.acceleration(x, v, a, frame, name), q, dq,
                           ddq),
                      pin.getFrameClassicalAcceleration(model, data, i, rf).vector,
                      f"classical acceleration {name} {where}")
                close(call(lang, lambda x, v: ns.jacobian_dot(x, v, frame, name), q, dq),
                      np.asarray(pin.getFrameJacobianTimeVariation(model, data, i, rf))[
                          :, ref.v_index], f"jacobian_dot {name} {where}")
        close(call(lang, ns.com, q), pin.centerOfMass(model, data, qp), f"com {lang} {s}")
        close(call(lang, ns.com_jacobian, q),
              np.asarray(pin.jacobianCenterOfMass(model, data, qp))[:, ref.v_index],
              f"com_jacobian {lang} {s}")
    # the last state's reference told apart from another state's placement
    i = frame_id(model, FRAMES[robot][0])
    with pytest.raises(AssertionError, match="placement"):
        close(call(lang, lambda x: ns.placement(x, FRAMES[robot][0]), Q[0]),
              data.oMf[i].homogeneous, "placement")


@pytest.mark.parametrize("lang", ("jax", "casadi"))
def test_autodiff_of_the_frames_equals_their_jacobians(lang):
    """d position/dq, d velocity/d dq and d com/dq by autodiff equal the exported Jacobians;
    the derivative of the aligned Jacobian along dq is J̇ (jax.jvp; CasADi's jtimes)."""
    _, ns = exported("panda", lang)
    q, dq, _ = (x[-1] for x in random_states(arm_of("panda"), 1, seed=17))
    frame = "panda_hand"
    if lang == "jax":
        position = jax.jacfwd(lambda x: ns.placement(x, frame)[:3, 3])(q)
        moving = jax.jacfwd(lambda v: ns.velocity(q, v, frame, "world"), argnums=0)(dq)
        centre = jax.jacfwd(ns.com)(q)
        _, rate = jax.jvp(lambda x: ns.jacobian(x, frame), (q,), (dq,))
    else:
        x, v = ca.SX.sym("q", 7), ca.SX.sym("dq", 7)
        placement = ns.placement(x, frame)
        position = ca.Function("d", [x], [ca.jacobian(placement[:3, 3], x)])(q)
        moving = ca.Function("d", [x, v], [ca.jacobian(ns.velocity(x, v, frame, "world"),
                                                       v)])(q, dq)
        centre = ca.Function("d", [x], [ca.jacobian(ns.com(x), x)])(q)
        jac = ns.jacobian(x, frame)
        rate = ca.Function("d", [x, v], [ca.reshape(ca.jtimes(ca.vec(jac), x, v), 6, 7)])(q, dq)
    close(position, np.asarray(ns.jacobian(q, frame))[:3], "d position / dq", JACOBIAN_RTOL)
    close(moving, np.asarray(ns.jacobian(q, frame, "world")), "d velocity / d dq",
          JACOBIAN_RTOL)
    close(centre, ns.com_jacobian(q), "d com / dq", JACOBIAN_RTOL)
    close(rate, ns.jacobian_dot(q, dq, frame), "J dot", JACOBIAN_RTOL)


@pytest.mark.parametrize("lang", LANGS)
def test_parametric_regressor_takes_the_geometry_and_gravity(lang):
    """UR5 with a joint origin and gravity as p: Y(q, dq, ddq, p) π = τ(q, dq, ddq, p) at other
    values than the URDF's (π the URDF's bodies), Y(nominal) the C model's regressor."""
    arm = arm_of("ur5")
    parameters = ["wrist_2_joint.origin.z", "elbow_joint.origin.y", "gravity.*"]
    dyn = arm.dynamics(parameters=parameters)
    ns = getattr(dyn, f"to_{lang}")()
    pi = np.concatenate([body_parameters(body.inertia) for body in arm.chain.bodies])
    assert len(ns.REGRESSOR) == pi.size and ns.REGRESSOR[0].startswith("shoulder_link")
    q, dq, ddq = (x[-1] for x in random_states(arm, 1, seed=19))
    p = dyn.nominal + np.array([0.05, -0.03, 1.0, -2.0, 0.7])
    Y = call(lang, ns.regressor, q, dq, ddq, p).reshape(6, -1)
    close(Y @ pi, dyn.tau(q, dq, ddq, p), f"{lang}: Y(p) pi")
    nominal = call(lang, ns.regressor, q, dq, ddq, dyn.nominal).reshape(6, -1)
    close(nominal, arm.dynamics().regressor(q, dq, ddq), f"{lang}: Y(nominal)")
    with pytest.raises(AssertionError):
        close(nominal @ pi, dyn.tau(q, dq, ddq, p), "Y(nominal) pi at p")


def test_frames_bad_input():
    """An unknown frame, frames not a list, a frame not exported, a bad reference and a
    non-bool classical: armdyn's errors naming the value and what is valid."""
    dyn, ns = exported("ur5", "jax")
    with pytest.raises(FrameNotFoundError, match="tool00"):
        dyn.to_jax(frames=["tool00"])
    with pytest.raises(InputError, match="frames=.*give a list of link names"):
        dyn.to_torch(frames="tool0")
    q = np.zeros(6)
    with pytest.raises(InputError, match="frame='ee_link': not a frame of this module; give "
                                         "one of tool0, forearm_link, world"):
        ns.placement(q, "ee_link")
    with pytest.raises(InputError, match="reference='base'"):
        ns.jacobian(q, "tool0", "base")
    with pytest.raises(InputError, match="classical=1"):
        ns.acceleration(q, q, q, "tool0", classical=1)
    _, casadi = exported("ur5", "casadi")
    function = casadi.frame_function("tool0", "jacobian", "local")
    assert function.name() == "tool0_jacobian_local" and function.name_in() == ["q"]


def test_export_command_writes_the_frames(tmp_path, capsys):
    """armdyn export --lang torch --frames: the module has them (its jacobian is the model's);
    with --parameters they take p last (a joint origin moves the jacobian as the parametric
    model's); an unknown frame is refused before writing."""
    from armdyn.cli import main

    path = tmp_path / "ur5_torch.py"
    assert main(["export", "--robot", "ur5", "--lang", "torch", "-o", str(path),
                 "--frames", "tool0"]) == 0
    assert "frames tool0" in capsys.readouterr().out
    namespace: dict = {}
    exec(compile(path.read_text(), str(path), "exec"), namespace)  # noqa: S102
    q = np.linspace(-0.4, 0.8, 6)
    close(namespace["jacobian"](torch.as_tensor(q), "tool0").numpy(),
          arm_of("ur5").dynamics().jacobian(q, "tool0"), "written jacobian")
    path = tmp_path / "x.py"
    assert main(["export", "--robot", "ur5", "--lang", "torch", "-o", str(path),
                 "--frames", "tool0", "--parameters", "wrist_2_joint.origin.z"]) == 0
    assert "functions take p (1) last; frames tool0" in capsys.readouterr().out
    namespace = {}
    exec(compile(path.read_text(), str(path), "exec"), namespace)  # noqa: S102
    dyn = arm_of("ur5").dynamics(parameters=["wrist_2_joint.origin.z"])
    p = dyn.nominal + 0.1
    close(namespace["jacobian"](torch.as_tensor(q), "tool0", "world", torch.as_tensor(p)).numpy(),
          dyn.jacobian(q, "tool0", "world", p), "written parametric jacobian")
    assert main(["export", "--robot", "ur5", "--lang", "jax", "-o", str(tmp_path / "y.py"),
                 "--frames", "nowhere"]) != 0
    assert not (tmp_path / "y.py").exists()


# Joint origins of a body's joint and of a fixed joint inside a body (tool0's), and gravity
# (which moves no frame): every frame function takes p last.
PARAMETRIC = ("elbow_joint.origin.y", "wrist_3_joint.origin.*",
              "wrist_3_link-tool0_fixed_joint.origin.*", "gravity.z")
# Central differences of step h against autodiff: truncation h² times the third derivative
# (placements of order 1 m) and round-off ε / h.
DIFFERENCE_STEP, DIFFERENCE_ATOL = 1e-5, 1e-8


@functools.lru_cache(maxsize=None)
def exported_parametric(lang: str):
    dyn = arm_of("ur5").dynamics(parameters=list(PARAMETRIC))
    return dyn, getattr(dyn, f"to_{lang}")(frames=["tool0", "forearm_link", "world"])


@pytest.mark.parametrize("lang", LANGS)
def test_parametric_frames_match_pinocchio_at_other_values(lang):
    """A parametric model's frame functions at random joint origins: Pinocchio's on the URDF
    with those values written in and the compiled parametric model's, to 1e-12; p=None the
    nominal model's; the changed values do move the frames."""
    arm = arm_of("ur5")
    dyn, ns = exported_parametric(lang)
    plain = arm.dynamics()
    rng = np.random.default_rng(23)
    p = sample_inputs(arm, dyn.parameter_map, rng)
    ref = edited_reference(arm, dyn, p)
    model, data = ref.model, ref.data
    q, dq, ddq = rng.uniform(-2, 2, (3, arm.dof))
    pinocchio_frames_at(ref, q, dq, ddq)
    for frame in ("tool0", "forearm_link", "world"):
        i = frame_id(model, frame)
        where = f"{lang} {frame}"
        close(call(lang, lambda x, c: ns.placement(x, frame, c), q, p),
              data.oMf[i].homogeneous, f"placement {where}")
        close(call(lang, lambda x: ns.placement(x, frame), q), plain.placement(q, frame),
              f"nominal placement {where}")
        for name, rf in REFERENCES.items():
            J = np.asarray(pin.getFrameJacobian(model, data, i, rf))[:, ref.v_index]
            close(call(lang, lambda x, c: ns.jacobian(x, frame, name, c), q, p), J,
                  f"jacobian {name} {where}")
            close(call(lang, lambda x, v, c: ns.velocity(x, v, frame, name, c), q, dq, p),
                  pin.getFrameVelocity(model, data, i, rf).vector, f"velocity {name} {where}")
            for classical, expected in (
                    (False, pin.getFrameAcceleration(model, data, i, rf).vector),
                    (True, pin.getFrameClassicalAcceleration(model, data, i, rf).vector)):
                close(call(lang, lambda x, v, a, c: ns.acceleration(
                    x, v, a, frame, name, classical, c), q, dq, ddq, p), expected,
                    f"acceleration {name} classical={classical} {where}")
                close(call(lang, lambda x, v, a, c: ns.acceleration(
                    x, v, a, frame, name, classical, c), q, dq, ddq, p),
                    dyn.acceleration(q, dq, ddq, frame, name, classical, p),
                    f"acceleration {name} classical={classical} {where} (compiled)")
            close(call(lang, lambda x, v, c: ns.jacobian_dot(x, v, frame, name, c), q, dq, p),
                  np.asarray(pin.getFrameJacobianTimeVariation(model, data, i, rf))[
                      :, ref.v_index], f"jacobian_dot {name} {where}")
    with pytest.raises(AssertionError, match="placement"):  # p moves the tool
        close(call(lang, lambda x: ns.placement(x, "tool0"), q),
              data.oMf[frame_id(model, "tool0")].homogeneous, "placement")
    assert not hasattr(ns, "com")  # not with parameters (as the compiled model)


@pytest.mark.parametrize("lang", LANGS)
def test_autodiff_of_the_frames_in_p_equals_finite_differences(lang):
    """d placement / dp and d jacobian / dp of the tool by autodiff through p (jax.jacfwd,
    torch.autograd.functional.jacobian, CasADi jacobian) equal central differences of the
    compiled parametric model's frames."""
    arm = arm_of("ur5")
    dyn, ns = exported_parametric(lang)
    rng = np.random.default_rng(29)
    p = sample_inputs(arm, dyn.parameter_map, rng)
    q = rng.uniform(-2, 2, arm.dof)
    k = p.size

    def placement(x, c):
        return ns.placement(x, "tool0", c)

    def jacobian(x, c):
        return ns.jacobian(x, "tool0", "world", c)

    found = {}
    for name, function in (("placement", placement), ("jacobian", jacobian)):
        if lang == "jax":
            found[name] = np.asarray(jax.jacfwd(function, argnums=1)(q, p))
        elif lang == "torch":
            found[name] = torch.autograd.functional.jacobian(
                lambda c, f=function: f(torch.as_tensor(q), c), torch.as_tensor(p)).numpy()
        else:
            x, c = ca.SX.sym("q", arm.dof), ca.SX.sym("p", k)
            value = function(x, c)
            derivative = ca.Function("d", [x, c], [ca.jacobian(ca.vec(value.T), c)])(q, p)
            found[name] = np.asarray(derivative).reshape(*value.shape, k)
    h = DIFFERENCE_STEP
    for name, compiled in (("placement", lambda c: dyn.placement(q, "tool0", c)),
                           ("jacobian", lambda c: dyn.jacobian(q, "tool0", "world", c))):
        differences = np.stack([(compiled(p + h * e) - compiled(p - h * e)) / (2 * h)
                                for e in np.eye(k)], axis=-1)
        assert np.abs(found[name] - differences).max() <= DIFFERENCE_ATOL, name
        assert np.abs(differences).max() > 0.1, name  # the origins do move the tool
