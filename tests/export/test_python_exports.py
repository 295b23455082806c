"""The JAX, PyTorch and CasADi exports: every function against armdyn's C model and Pinocchio,
autodiff Jacobians against the analytic derivatives, a parametric model's gradient in p against
the regressor, the written module without armdyn, and bad input."""

from __future__ import annotations

import functools
import shutil
import subprocess
import sys

import numpy as np
import pytest
from frameworks import (  # noqa: F401 (frameworks_loaded: autouse)
    MARKS,
    ca,
    frameworks_loaded,
    function_arguments,
    jax,
    result_blocks,
    torch,
)

import armdyn
from armdyn.checks.parametric import parameter_references
from armdyn.checks.reference import PinocchioReference
from armdyn.description import Inertia, body_parameters
from armdyn.errors import InputError
from conftest import MIXED_ARMATURE, URDF_DIR, arm_of, random_states

pytestmark = MARKS

LANGS = ("jax", "torch", "casadi")
ROBOTS = ("design_arm", "ur5", "panda")
# JAX runs the printed programs op by op (about 5 µs of dispatch each): every arm for the
# model functions against Pinocchio, one (UR5) for all ten functions against the C model and
# for the long derivative programs (the printer is the same for every arm; PyTorch and
# CasADi take all three).
JAX_SKIPS = {("test_every_function_matches_the_c_model", "panda"),
             ("test_every_function_matches_the_c_model", "design_arm"),
             ("test_autodiff_jacobians_equal_the_analytic_derivatives", "panda"),
             ("test_autodiff_jacobians_equal_the_analytic_derivatives", "design_arm")}


# JAX's long cases left: slow tests, run by .ci/run as their own step (pytest -m slow). UR5's
# ten functions (~15 s: a jit compile each) are checked in the README's command on a 2-joint
# arm (JAX_SMALL: the same printer and recursion, compiled in a third of the time).
JAX_SLOW = {("test_autodiff_jacobians_equal_the_analytic_derivatives", "ur5"),
            ("test_every_function_matches_the_c_model", "ur5")}
JAX_SMALL = {"test_every_function_matches_the_c_model": "planar_2r"}


def _robots_for(test: str) -> list:
    small = [pytest.param("jax", JAX_SMALL[test])] if test in JAX_SMALL else []
    return small + [
        pytest.param(lang, robot, marks=pytest.mark.skip(
            reason="JAX's op-by-op cost: this arm is covered by PyTorch and CasADi here")
            if lang == "jax" and (test, robot) in JAX_SKIPS
            else pytest.mark.slow if lang == "jax" and (test, robot) in JAX_SLOW else ())
        for lang in LANGS for robot in ROBOTS]
# Both sides evaluate the same programs in float64: agreement is round-off (relative to each
# block's largest entry).
RTOL = 1e-12
# M⁻¹ and ∂ddq carry M's round-off times its condition number κ: max(RTOL, 4 ε κ), as in
# tests/compiled/test_parametric_derivatives.py.
CONDITION_FACTOR = 4.0
# Autodiff through the printed programs against the analytic derivative kernels: different
# operations, both exact, round-off of sums of many terms.
JACOBIAN_RTOL = 1e-10
FUNCTIONS = ("M", "C", "g", "tau", "ddq", "Minv", "tau_derivatives", "ddq_derivatives",
             "g_derivative", "regressor")
AMPLIFIED = ("ddq", "Minv", "ddq_derivatives")


# UR5's parametric model of these tests (its payload, centres of mass and gravity): one build
# and one module per language for the value, shape and naming checks alike.
UR5_PARAMETERS = ("tool0.mass", "*.com.*", "gravity.*")


@functools.lru_cache(maxsize=None)
def exported(robot: str, lang: str, parameters: tuple = ()):
    arm = arm_of(robot)
    dyn = arm.dynamics(parameters=list(parameters)) if parameters else arm.dynamics()
    return dyn, getattr(dyn, f"to_{lang}")()


def evaluate(lang, function, arguments, shapes):
    """The function over a batch (N, n) as NumPy blocks of ``shapes`` (N, ...)."""
    if lang == "jax":
        return tuple(np.asarray(b) for b in result_blocks(function(*arguments)))
    if lang == "torch":
        return tuple(b.numpy() for b in result_blocks(function(*(torch.as_tensor(a)
                                                             for a in arguments))))
    # CasADi: the columns of a mapped Function, one state per column
    count = arguments[0].shape[0]
    mapped = function.map(count)
    results = result_blocks(mapped(*(a.T for a in arguments)))
    out = []
    for block, shape in zip(results, shapes):
        block = np.array(block)  # (rows, N cols) of the stacked per-state results
        rows = shape[0] if len(shape) > 0 else 1
        per_state = block.reshape(rows, count, -1).transpose(1, 0, 2)
        out.append(per_state.reshape((count, *shape)))
    return tuple(out)


def _worst(mine, theirs, rtol):
    worst = 0.0
    for a, b in zip(mine, theirs):
        assert a.shape == b.shape, (a.shape, b.shape)
        scale = max(np.abs(b).max(), 1e-300)
        worst = max(worst, np.abs(a - b).max() / (rtol * scale))
    return worst


@pytest.mark.parametrize(("lang", "robot"), _robots_for("test_every_function_matches_the_c_model"))
def test_every_function_matches_the_c_model(lang, robot):
    """Every function, batch of states, float64: the C model's values to round-off (M⁻¹ and
    ∂ddq within their condition number)."""
    dyn, ns = exported(robot, lang)
    q, dq, ddq = random_states(arm_of(robot), 2, seed=3)  # 6 hand-picked states, 2 random
    tau = dyn.tau(q, dq, ddq)
    kappa = max(np.linalg.cond(m) for m in dyn.M(q))
    for name in FUNCTIONS:
        arguments = function_arguments(name, q, dq, ddq, tau)
        theirs = result_blocks(getattr(dyn, name)(*arguments))
        mine = evaluate(lang, getattr(ns, name), arguments, [b.shape[1:] for b in theirs])
        rtol = max(RTOL, CONDITION_FACTOR * np.finfo(float).eps * kappa) \
            if name in AMPLIFIED else RTOL
        assert _worst(mine, theirs, rtol) <= 1.0, name


# JAX against Pinocchio on the design arm and Panda (~4.5 s each: jit compiles of 6- and
# 7-joint programs) in .ci/run's slow step; UR5 here, and PyTorch and CasADi (the same printed
# programs) on all three.
@pytest.mark.parametrize(("lang", "robot"), [
    pytest.param(lang, robot, marks=pytest.mark.slow if lang == "jax" and robot != "ur5" else ())
    for lang in LANGS for robot in ROBOTS])
def test_model_functions_match_pinocchio(lang, robot):
    """M, C, g, τ (rnea) and ddq (aba) against Pinocchio state by state; a wrong state's
    reference is told apart."""
    arm = arm_of(robot)
    dyn, ns = exported(robot, lang)
    reference = PinocchioReference(arm)
    q, dq, ddq = random_states(arm, 1, seed=7)
    tau = np.array([reference.tau(*s) for s in zip(q, dq, ddq)])
    expected = {"M": [reference.M(x) for x in q], "C": [reference.C(*s) for s in zip(q, dq)],
                "g": [reference.g(x) for x in q], "tau": tau,
                "ddq": [reference.ddq(*s) for s in zip(q, dq, tau)]}
    kappa = max(np.linalg.cond(m) for m in expected["M"])
    for name, values in expected.items():
        values = np.array(values)
        arguments = function_arguments(name, q, dq, ddq, tau)
        (mine,) = evaluate(lang, getattr(ns, name), arguments, [values.shape[1:]])
        rtol = max(RTOL, CONDITION_FACTOR * np.finfo(float).eps * kappa) \
            if name in AMPLIFIED else RTOL
        assert _worst((mine,), (values,), rtol) <= 1.0, name
    (wrong,) = evaluate(lang, ns.M, (q[::-1].copy(),), [expected["M"][0].shape])
    assert _worst((wrong,), (np.array(expected["M"]),), RTOL) > 1.0


def _autodiff(lang, function, arguments):
    """Jacobians of ``function`` (one state) with respect to each argument, NumPy."""
    if lang == "jax":
        return [np.asarray(j) for j in jax.jacfwd(function, argnums=tuple(
            range(len(arguments))))(*arguments)]
    if lang == "torch":
        return [j.numpy() for j in torch.autograd.functional.jacobian(
            function, tuple(torch.as_tensor(a) for a in arguments))]
    symbols = [ca.SX.sym(function.name_in(k), function.size1_in(k))
               for k in range(len(arguments))]
    output = function(*symbols)
    jacobian = ca.Function("J", symbols, [ca.jacobian(output, s) for s in symbols])
    return [np.array(j) for j in jacobian(*arguments)]


@pytest.mark.parametrize(("lang", "robot"),
                         _robots_for("test_autodiff_jacobians_equal_the_analytic_derivatives"))
def test_autodiff_jacobians_equal_the_analytic_derivatives(lang, robot):
    """jax.jacfwd / torch.autograd.functional.jacobian / casadi.jacobian of τ and ddq equal
    dyn.tau_derivatives and dyn.ddq_derivatives."""
    dyn, ns = exported(robot, lang)
    q, dq, ddq = (x[3:] for x in random_states(arm_of(robot), 1, seed=11))
    tau = dyn.tau(q, dq, ddq)
    for name, arguments in (("tau", (q, dq, ddq)), ("ddq", (q, dq, tau))):
        analytic = getattr(dyn, f"{name}_derivatives")
        if lang == "jax":  # all states in one op-by-op pass (vmap), not one pass per state
            batched = [np.asarray(j) for j in jax.vmap(jax.jacfwd(
                getattr(ns, name), argnums=(0, 1, 2)))(*arguments)]
        for s in range(q.shape[0]):
            jacobians = ([j[s] for j in batched] if lang == "jax"
                         else _autodiff(lang, getattr(ns, name), [a[s] for a in arguments]))
            assert _worst(jacobians, analytic(*(a[s] for a in arguments)),
                          JACOBIAN_RTOL) <= 1.0, (name, s)


def _mass_columns(arm, names):
    """∂π/∂m of each body's mass parameter: π is affine in m (c and I about c fixed)."""
    chain = arm.chain
    columns = np.zeros((10 * chain.dof, len(names)))
    for k, name in enumerate(names):
        i = [body.links[0] for body in chain.bodies].index(name.removesuffix(".mass"))
        inertia = chain.bodies[i].inertia
        columns[10 * i:10 * i + 10, k] = (body_parameters(Inertia(1.0, inertia.com,
                                                                  inertia.inertia))
                                          - body_parameters(Inertia(0.0, inertia.com,
                                                                    inertia.inertia)))
    return columns


@pytest.mark.parametrize("lang", LANGS)
def test_gradient_in_the_masses_is_the_regressor(lang):
    """∂τ/∂m of a parametric model (autodiff through p) equals Y ∂π/∂m, the plain model's
    regressor; p at other values than the URDF's. JAX on planar_2r (the printer's path is the
    same; its jit compiles of the 6-joint arm's derivatives took ~6 s)."""
    robot = "planar_2r" if lang == "jax" else "design_arm"
    arm = arm_of(robot)
    names = tuple(f"{body.links[0]}.mass" for body in arm.chain.bodies)
    dyn, ns = exported(robot, lang, names)
    regressor = arm.dynamics().regressor
    columns = _mass_columns(arm, names)
    q, dq, ddq = random_states(arm, 2, seed=5)  # hand-picked states (limits), then random
    p = dyn.nominal * np.linspace(0.7, 1.4, len(names))
    for s in (2, 3, 6, 7):
        (gradient,) = _autodiff(lang, ns.tau, (q[s], dq[s], ddq[s], p))[3:]
        expected = regressor(q[s], dq[s], ddq[s]) @ columns
        assert _worst((gradient,), (expected,), JACOBIAN_RTOL) <= 1.0, s
    assert _worst((gradient[:, ::-1],), (expected,), JACOBIAN_RTOL) > 1.0


@pytest.mark.parametrize("lang", LANGS)
def test_parametric_functions_match_pinocchio_at_other_values(lang):
    """UR5 with its payload, centres of mass and gravity as p: τ, M and ddq at random physical
    values equal Pinocchio's on the URDF with those values written in."""
    arm = arm_of("ur5")
    dyn, ns = exported("ur5", lang, UR5_PARAMETERS)
    references, values = parameter_references(arm, dyn.parameter_map, sets=3, seed=2)
    q, dq, ddq = (x[-1:] for x in random_states(arm, 1, seed=9))  # a random state
    for reference, p in zip(references[1:], values[1:]):
        tau = reference.tau(q[0], dq[0], ddq[0])
        for name, arguments, expected in (
                ("tau", (q, dq, ddq), tau), ("M", (q,), reference.M(q[0])),
                ("ddq", (q, dq, tau[None]), reference.ddq(q[0], dq[0], tau))):
            batch = (*arguments, p[None])
            (mine,) = evaluate(lang, getattr(ns, name), batch, [expected.shape])
            assert _worst((mine[0],), (expected,), 1e-11) <= 1.0, name


def test_jax_jit_vmap_and_batches_agree():
    """jit(vmap(tau)) over a batch, tau of a (2, 3, n) batch and of one state give the same."""
    dyn, ns = exported("ur5", "jax")
    q, dq, ddq = (x[:6] for x in random_states(arm_of("ur5"), 1, seed=1))
    batched = jax.jit(jax.vmap(ns.tau))(q, dq, ddq)
    nested = ns.tau(q.reshape(2, 3, 6), dq.reshape(2, 3, 6), ddq.reshape(2, 3, 6))
    np.testing.assert_allclose(np.asarray(batched), dyn.tau(q, dq, ddq), rtol=1e-13, atol=1e-12)
    # jit compiles the program with XLA's own fusion: the last bits may differ
    np.testing.assert_allclose(np.asarray(nested).reshape(6, 6), np.asarray(batched),
                               rtol=1e-13, atol=1e-12)
    assert np.asarray(ns.M(q[0])).shape == (6, 6)


def test_jax_recursive_mass_matrix_and_tau_with_joint_terms():
    """JAX's M and τ of a serial chain are the recursion over the bodies (CRBA, RNEA by
    lax.scan): on an arm with prismatic and continuous joints, armature and friction, they
    equal the C model's to 1e-12 (one state, a (2, 3) batch, jit(vmap)); jacfwd of τ equals
    tau_derivatives to 1e-10; called outside jit, they are compiled once per shape."""
    import inspect

    arm = armdyn.load_urdf(URDF_DIR.parent / "tests" / "data" / "mixed_joints.urdf", tip="l4")
    terms = {"armature": MIXED_ARMATURE, "viscous": "urdf", "coulomb": "urdf"}
    dyn = arm.dynamics(joint_terms=terms)
    assert dyn.joint_terms.armature and dyn.joint_terms.coulomb
    ns = dyn.to_jax()
    assert "_crba(" in inspect.getsource(ns.M) and "_rnea(" in inspect.getsource(ns.tau)
    q, dq, ddq = (x[:6] for x in random_states(arm, 1, seed=21))
    dq[0, 1] = 0.0  # sign(0) = 0 in the Coulomb term
    for mine, theirs in ((ns.M(q), dyn.M(q)), (ns.tau(q, dq, ddq), dyn.tau(q, dq, ddq)),
                         (jax.jit(jax.vmap(ns.tau))(q, dq, ddq), dyn.tau(q, dq, ddq)),
                         (ns.M(q.reshape(2, 3, -1)), dyn.M(q).reshape(2, 3, arm.dof, arm.dof)),
                         (ns.M(q[0]), dyn.M(q[0]))):
        assert _worst((np.asarray(mine),), (theirs,), RTOL) <= 1.0
    derivatives = jax.jacfwd(ns.tau, argnums=(0, 1, 2))(q[1], dq[1], ddq[1])
    expected = dyn.tau_derivatives(q[1], dq[1], ddq[1])
    assert _worst(tuple(np.asarray(d) for d in derivatives), expected, JACOBIAN_RTOL) <= 1.0
    # the terms matter at these states (so the equality above checks that JAX has them)
    assert _worst((arm.dynamics().tau(q, dq, ddq),), (dyn.tau(q, dq, ddq),), RTOL) > 1.0
    # outside jit the recursion is compiled once per shape, not traced anew on each call
    before = ns._rnea._cache_size()
    ns.tau(q + 0.1, dq, ddq)
    ns.tau(q - 0.1, dq, ddq)
    assert ns._rnea._cache_size() == before


def test_float32_inputs_compute_in_float32():
    """With x64 enabled, float32 states give float32 results (JAX, PyTorch), as documented."""
    _, jax_ns = exported("ur5", "jax")
    _, torch_ns = exported("ur5", "torch")
    q = np.full(6, 0.3, dtype=np.float32)
    assert jax_ns.M(q).dtype == np.float32
    assert torch_ns.tau(*(torch.as_tensor(q),) * 3).dtype == torch.float32
    assert jax_ns.M(q.astype(float)).dtype == np.float64


@pytest.mark.parametrize("lang", ("jax", "torch"))
def test_wrong_shapes_and_dtypes_are_refused(lang):
    """A state of the wrong length, states of different shapes or dtypes, p of a wrong shape:
    armdyn's InputError naming the argument, never a broadcast."""
    _, ns = exported("ur5", lang)
    dyn, parametric = exported("ur5", lang, UR5_PARAMETERS)
    convert = torch.as_tensor if lang == "torch" else jax.numpy.asarray
    q = convert(np.zeros(6))
    with pytest.raises(InputError, match=r"q: shape \(5,\); give shape \(\.\.\., 6\)"):
        ns.M(convert(np.zeros(5)))
    with pytest.raises(InputError, match="dq: shape .*is not q's"):
        ns.C(q, convert(np.zeros((3, 6))))
    with pytest.raises(InputError, match="ddq: dtype .*float32"):
        ns.tau(q, q, convert(np.zeros(6, dtype=np.float32)))
    with pytest.raises(InputError, match=rf"p: shape \(3,\); give \({len(dyn.parameters)},\)"):
        parametric.tau(q, q, q, convert(np.zeros(3)))
    assert parametric.tau(q, q, q).shape == (6,)  # p=None: the nominal values


def test_casadi_functions_have_named_inputs_and_outputs():
    """The CasADi functions are SX Functions with the argument names; a parametric one takes p
    last; a wrong size is CasADi's own error."""
    _, ns = exported("ur5", "casadi")
    _, parametric = exported("ur5", "casadi", UR5_PARAMETERS)
    assert ns.tau.name_in() == ["q", "dq", "ddq"] and ns.tau.name_out() == ["tau"]
    assert ns.tau_derivatives.name_out() == ["dtau_dq", "dtau_ddq", "M"]
    assert parametric.ddq.name_in() == ["q", "dq", "tau", "p"]
    assert ns.M.is_a("SXFunction")
    with pytest.raises(RuntimeError, match="dimension mismatch|mismatching shape"):
        ns.M(np.zeros(5))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="CasADi's jit here runs gcc")
def test_casadi_fast_calls():
    """FastCall (the Function's buffer) of the plain and of the compiled (jit) Function gives
    the C model's τ and C in place, for each new state written into its inputs; the compiled
    Function is still SX (its jacobian is the analytic ∂τ/∂q); a wrong buffer is refused."""
    dyn, ns = exported("ur5", "casadi")
    q, dq, ddq = (x[-2:] for x in random_states(arm_of("ur5"), 2, seed=23))
    for function in (ns.tau, ns.compiled(ns.tau)):
        fast = ns.FastCall(function, [np.zeros(6) for _ in range(3)], [np.zeros(6)])
        for s in range(2):
            for target, value in zip(fast.inputs, (q[s], dq[s], ddq[s])):
                target[:] = value
            fast()
            np.testing.assert_allclose(fast.outputs[0], dyn.tau(q[s], dq[s], ddq[s]),
                                       rtol=RTOL, atol=RTOL * 100)
    compiled = ns.compiled(ns.C)
    out = np.zeros(36)
    ns.FastCall(compiled, [q[0].copy(), dq[0].copy()], [out])()
    np.testing.assert_allclose(out.reshape(6, 6).T, dyn.C(q[0], dq[0]), rtol=RTOL, atol=1e-12)
    assert not np.allclose(out.reshape(6, 6), dyn.C(q[0], dq[0]), rtol=RTOL, atol=1e-12)
    jitted = ns.compiled(ns.tau)
    assert jitted.is_a("SXFunction") and jitted.name_in() == ["q", "dq", "ddq"]
    x = ca.SX.sym("q", 6)
    jacobian = ca.Function("J", [x], [ca.jacobian(jitted(x, dq[0], ddq[0]), x)])
    np.testing.assert_allclose(np.array(jacobian(q[0])),
                               dyn.tau_derivatives(q[0], dq[0], ddq[0])[0], rtol=1e-10,
                               atol=1e-10)
    with pytest.raises(InputError, match=r"q: a buffer of format 'l', 48 bytes; give 6 "
                                         "contiguous float64 values"):
        ns.FastCall(ns.M, [np.zeros(6, dtype=np.int64)], [np.zeros(36)])
    with pytest.raises(InputError, match="M: a buffer .*288 bytes, read-only; give 36"):
        ns.FastCall(ns.M, [np.zeros(6)], [_read_only(36)])
    with pytest.raises(InputError, match="M: 2 inputs and 1 outputs; give 1 \\(q\\)"):
        ns.FastCall(ns.M, [np.zeros(6), np.zeros(6)], [np.zeros(36)])


def _read_only(size):
    array = np.zeros(size)
    array.setflags(write=False)
    return array


def test_torch_outputs_follow_the_inputs_device_and_autograd():
    """Results on the inputs' device; backward through M reaches q."""
    _, ns = exported("ur5", "torch")
    q = torch.zeros(2, 6, dtype=torch.float64, requires_grad=True)
    mass = ns.M(q)
    assert mass.device == q.device and mass.shape == (2, 6, 6)
    mass.sum().backward()
    assert q.grad is not None and torch.isfinite(q.grad).all()


@pytest.mark.parametrize("lang", LANGS)
def test_written_module_runs_without_armdyn(lang, tmp_path):
    """armdyn export --lang writes a module that a process without armdyn, SymEngine and SymPy
    imports; its τ is the model's."""
    from armdyn.cli import main

    path = tmp_path / f"panda_{lang}.py"
    assert main(["export", "--robot", "panda", "--tip", "panda_hand", "--lang", lang,
                 "-o", str(path), "--parameters", "panda_hand.mass"]) == 0
    dyn = arm_of("panda").dynamics(parameters=["panda_hand.mass"])
    q, dq, ddq = (x[-1:] for x in random_states(arm_of("panda"), 1, seed=4))
    p = dyn.nominal * 1.5
    expected = dyn.tau(q[0], dq[0], ddq[0], p)
    call = {"jax": "np.asarray(m.tau(q, dq, ddq, p))",
            "torch": "m.tau(*(torch.as_tensor(a) for a in (q, dq, ddq, p))).numpy()",
            "casadi": "np.array(m.tau(q, dq, ddq, p)).ravel()"}[lang]
    script = f"""
import sys
for name in ("armdyn", "symengine", "sympy"):
    sys.modules[name] = None  # importing them fails
import importlib.util
import numpy as np
if {lang!r} == "jax":
    import jax
    jax.config.update("jax_enable_x64", True)
if {lang!r} == "torch":
    import torch
spec = importlib.util.spec_from_file_location("exported", {str(path)!r})
m = importlib.util.module_from_spec(spec)
spec.loader.exec_module(m)
q, dq, ddq, p = (np.array(v) for v in ({q[0].tolist()}, {dq[0].tolist()}, {ddq[0].tolist()},
                                        {p.tolist()}))
print(repr({call}.tolist()))
print(m.JOINT_NAMES, m.PARAMETERS)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    np.testing.assert_allclose(eval(lines[0]), expected, rtol=1e-12, atol=1e-12)
    assert "panda_joint7" in lines[1] and "panda_hand.mass" in lines[1]
    text = path.read_text()
    assert "panda_hand.mass" in text.split('"""')[1] and "panda_joint1" in text.split('"""')[1]


def test_a_missing_framework_names_its_extra(monkeypatch, capsys):
    """jax not importable: to_jax() raises MissingDependencyError naming armdyn[jax]; the
    command exits 4 with that line."""
    from armdyn.cli import main
    from armdyn.errors import MissingDependencyError

    monkeypatch.setitem(sys.modules, "jax", None)
    dyn = arm_of("planar_2r").dynamics()
    with pytest.raises(MissingDependencyError, match=r"pip install 'armdyn\[jax\]'"):
        dyn.to_jax()
    assert main(["export", str(URDF_DIR / "planar_2r.urdf"), "--lang", "jax", "-o", "x.py"]) == 4
    assert "armdyn[jax]" in capsys.readouterr().err
