"""``to_jax(values="compiled")`` and ``to_torch(values="compiled")``: the values from armdyn's
compiled model (one kernel call per batch), against the C model and Pinocchio, with any batch
shape and under jit/vmap; derivatives through the program against the analytic ones; a
parametric model's p; float32; states the kernels refuse; the frame functions."""

from __future__ import annotations

import functools
import time

import numpy as np
import pytest
from frameworks import (  # noqa: F401 (frameworks_loaded: autouse)
    MARKS,
    frameworks_loaded,
    function_arguments,
    jax,
    result_blocks,
    torch,
)

from armdyn.checks.parametric import parameter_references
from armdyn.checks.reference import PinocchioReference
from armdyn.errors import InputError, SingularMassMatrixError
from conftest import arm_of, random_states

pytestmark = MARKS

# The same kernels on both sides: the values are the C model's bit for bit; against
# Pinocchio round-off relative to each block's largest entry (ddq: times κ(M), below).
RTOL = 1e-12
# M⁻¹ and ∂ddq carry M's round-off times its condition number, as in test_python_exports.
CONDITION_FACTOR = 4.0
# Autodiff of the program against the analytic derivative kernels: both exact, different sums.
JACOBIAN_RTOL = 1e-10
# float32 results: the float64 values rounded once (half an ulp), relative to the block.
FLOAT32_RTOL = 1e-7
HOSTED = ("M", "C", "g", "tau", "ddq", "Minv", "tau_derivatives", "ddq_derivatives",
          "g_derivative", "regressor")
# A batch of 5000 states runs over the C model's thread pool or alone: it counts in
# pool_stats, which tells how many kernel calls a batch took.
POOLED = 5000
# A parametric model of the small arm: its last link's mass and gravity.
PARAMETERS = ("link2.mass", "gravity.z")


@functools.lru_cache(maxsize=None)
def hosted(robot: str, lang: str, parameters: tuple = ()):
    """(model, the functions with values="compiled"), once per session."""
    arm = arm_of(robot)
    dyn = arm.dynamics(parameters=list(parameters)) if parameters else arm.dynamics()
    return dyn, getattr(dyn, f"to_{lang}")(values="compiled")


def _numpy(value) -> tuple:
    return tuple(b.detach().numpy() if hasattr(b, "detach") else np.asarray(b)
                 for b in result_blocks(value))


def _worst(mine, theirs, rtol):
    worst = 0.0
    for a, b in zip(mine, theirs):
        assert a.shape == b.shape, (a.shape, b.shape)
        worst = max(worst, np.abs(a - b).max() / (rtol * max(np.abs(b).max(), 1e-300)))
    return worst


def _states(robot="design_arm", count=2, seed=3):
    """8 states (6 hand-picked, 2 random) of the arm, and τ at them."""
    q, dq, ddq = random_states(arm_of(robot), count, seed=seed)
    return q, dq, ddq, arm_of(robot).dynamics().tau(q, dq, ddq)


def test_values_option_is_checked():
    """values= other than "program" or "compiled": InputError naming both."""
    dyn = arm_of("planar_2r").dynamics()
    with pytest.raises(InputError, match="values='c'.*'program'.*'compiled'"):
        dyn.to_jax(values="c")
    with pytest.raises(InputError, match="values='host'"):
        dyn.to_torch(values="host")
    assert dyn.to_jax().__name__ == dyn.to_jax(values="program").__name__  # the default


def test_jax_values_are_the_compiled_models_for_every_batch_shape():
    """Every hosted function on states of batch shape (), (8,) and (2, 4): the C model's values
    bit for bit, under jit of vmap too (τ and its derivatives also under jit, vmap and vmap of
    jit); shapes and dtypes as the program's."""
    dyn, jx = hosted("design_arm", "jax")
    q, dq, ddq, tau = _states()
    for name in HOSTED:
        arguments = function_arguments(name, q, dq, ddq, tau)
        expected = result_blocks(getattr(dyn, name)(*arguments))
        function = getattr(jx, name)
        transformed = [function, jax.jit(jax.vmap(function))]
        if name in ("tau", "tau_derivatives"):  # each transformation compiles: two functions
            transformed += [jax.jit(function), jax.vmap(function), jax.vmap(jax.jit(function))]
        for got in (f(*arguments) for f in transformed):
            for mine, theirs in zip(_numpy(got), expected):
                np.testing.assert_array_equal(mine, theirs, err_msg=name)
        nested = _numpy(function(*(a.reshape(2, 4, -1) for a in arguments)))
        single = _numpy(function(*(a[5] for a in arguments)))
        program = jax.tree_util.tree_leaves(jax.eval_shape(getattr(jx.program, name),
                                                           *(a[5] for a in arguments)))
        for mine, one, theirs, printed in zip(nested, single, expected, program):
            np.testing.assert_array_equal(mine, theirs.reshape(2, 4, *theirs.shape[1:]))
            np.testing.assert_array_equal(one, theirs[5])
            assert one.shape == printed.shape and one.dtype == printed.dtype


def test_jax_values_match_pinocchio():
    """M, C, g, τ (rnea) and ddq (aba) of jit(vmap(f)) against Pinocchio, state by state; a
    wrong state's reference is told apart."""
    arm = arm_of("design_arm")
    _, jx = hosted("design_arm", "jax")
    reference = PinocchioReference(arm)
    q, dq, ddq, _ = _states(seed=7)
    tau = np.array([reference.tau(*s) for s in zip(q, dq, ddq)])
    expected = {"M": [reference.M(x) for x in q], "C": [reference.C(*s) for s in zip(q, dq)],
                "g": [reference.g(x) for x in q], "tau": tau,
                "ddq": [reference.ddq(*s) for s in zip(q, dq, tau)]}
    kappa = max(np.linalg.cond(m) for m in expected["M"])
    for name, values in expected.items():
        (mine,) = _numpy(jax.jit(jax.vmap(getattr(jx, name)))(*function_arguments(name, q, dq, ddq,
                                                                         tau)))
        rtol = max(RTOL, CONDITION_FACTOR * np.finfo(float).eps * kappa) if name == "ddq" \
            else RTOL
        assert _worst((mine,), (np.array(values),), rtol) <= 1.0, name
    (wrong,) = _numpy(jx.M(q[::-1]))
    assert _worst((wrong,), (np.array(expected["M"]),), RTOL) > 1.0


def test_jax_batch_is_one_kernel_call():
    """jit(vmap(M)) and M of a (POOLED, n) batch call the compiled kernel once (the C model's
    batch count goes up by one), never once per state."""
    dyn, jx = hosted("design_arm", "jax")
    if dyn.pool_stats() is None:
        pytest.skip("the C backend counts its batches; this model's backend does not")
    q = np.random.default_rng(0).uniform(-1, 1, (POOLED, dyn.dof))

    def batches():
        stats = dyn.pool_stats()
        return stats["pooled"] + stats["alone"]

    fast = jax.jit(jax.vmap(jx.M))
    fast(q).block_until_ready()  # compiled
    before = batches()
    np.testing.assert_array_equal(np.asarray(fast(q)), dyn.M(q))  # and one by dyn itself
    assert batches() == before + 2


def test_jax_derivatives_are_the_programs_autodiff():
    """jit(vmap(jacfwd)) of τ and ddq (in q, dq, ddq/τ) equal tau_derivatives and
    ddq_derivatives; the Hessian of g (jacfwd of jacrev) the Jacobian of ∂g/∂q (small arm: the
    program's derivatives compile for each transformation)."""
    dyn, jx = hosted("planar_2r", "jax")
    q, dq, ddq, tau = (x[4:7] for x in _states("planar_2r", seed=11))
    for name, arguments in (("tau", (q, dq, ddq)), ("ddq", (q, dq, tau))):
        analytic = getattr(dyn, f"{name}_derivatives")(*arguments)
        function = getattr(jx, name)
        jacobians = _numpy(jax.jit(jax.vmap(jax.jacfwd(function, argnums=(0, 1, 2))))(
            *arguments))
        assert _worst(jacobians, analytic, JACOBIAN_RTOL) <= 1.0, name
    # second order, reverse over forward mode: the Hessian of g is the Jacobian of ∂g/∂q
    hessian = np.asarray(jax.hessian(lambda x: jx.g(x)[0])(q[0]))
    expected = np.asarray(jax.jacfwd(jx.g_derivative)(q[0]))[0]
    assert _worst((hessian,), (expected,), JACOBIAN_RTOL) <= 1.0
    assert np.abs(hessian).max() > 1.0  # g is not linear in q here


def test_jax_parametric_model_takes_p():
    """A parametric model (payload mass, gravity): τ, M and ddq at other values than the
    URDF's equal Pinocchio's on the URDF with them written in, for p of shape (k,), one set per
    state, and vmap over p alone; the gradient in p is the program's."""
    arm = arm_of("planar_2r")
    dyn, jx = hosted("planar_2r", "jax", PARAMETERS)
    references, values = parameter_references(arm, dyn.parameter_map, sets=3, seed=2)
    q, dq, ddq, _ = (x[:2] for x in _states("planar_2r", seed=9))
    for reference, p in zip(references[1:], values[1:]):
        expected = np.array([reference.tau(*s) for s in zip(q, dq, ddq)])
        for got in (jx.tau(q, dq, ddq, p), jx.tau(q, dq, ddq, np.stack([p, p])),
                    jax.jit(jax.vmap(jx.tau))(q, dq, ddq, np.stack([p, p]))):
            assert _worst(_numpy(got), (expected,), RTOL) <= 1.0
        (mass,) = _numpy(jx.M(q, p))
        assert _worst((mass,), (np.array([reference.M(x) for x in q]),), RTOL) <= 1.0
        np.testing.assert_array_equal(np.asarray(jx.ddq(q, dq, expected, p)),
                                      dyn.ddq(q, dq, expected, p))
    # vmap over p alone: each set with every state of the (2, n) batch
    (paired,) = _numpy(jax.vmap(jx.tau, in_axes=(None, None, None, 0))(q, dq, ddq, values))
    np.testing.assert_array_equal(paired, np.stack([dyn.tau(q, dq, ddq, p) for p in values]))
    assert np.asarray(jx.tau(q, dq, ddq)).shape == (2, arm.dof)  # p=None: nominal
    gradient = np.asarray(jax.jacfwd(jx.tau, argnums=3)(q[0], dq[0], ddq[0], values[1]))
    program = np.asarray(jax.jacfwd(jx.program.tau, argnums=3)(q[0], dq[0], ddq[0], values[1]))
    assert _worst((gradient,), (program,), JACOBIAN_RTOL) <= 1.0


def test_jax_float32_inputs_give_float32():
    """float32 states give float32 results: the float64 values rounded (closer to them than the
    program's float32 arithmetic)."""
    dyn, jx = hosted("design_arm", "jax")
    q, dq, ddq, _ = _states()
    for name, arguments in (("M", (q,)), ("tau", (q, dq, ddq))):
        single = [a.astype(np.float32) for a in arguments]
        (got,) = _numpy(jax.jit(getattr(jx, name))(*single))
        expected = getattr(dyn, name)(*(a.astype(float) for a in single))
        assert got.dtype == np.float32
        np.testing.assert_array_equal(got, expected.astype(np.float32))
        assert _worst((got.astype(float),), (expected,), FLOAT32_RTOL) <= 1.0
    _, small = hosted("planar_2r", "jax")
    gradient = jax.grad(lambda x: small.g(x).sum())(np.full(2, 0.3, np.float32))
    assert gradient.dtype == np.float32


def test_jax_refused_states_give_what_the_program_gives():
    """A state with a NaN input gives NaN (the others their values), under jit too, with no
    error; where M is not positive definite (a negative payload mass), ddq, M⁻¹ and the ddq
    derivatives are the program's (an LU of M), where the C model would refuse."""
    dyn, jx = hosted("design_arm", "jax")
    q, dq, ddq, tau = _states()
    q[3, 2] = np.nan
    for name in ("M", "tau", "ddq", "ddq_derivatives"):
        arguments = function_arguments(name, q, dq, ddq, tau)
        for block, expected in zip(_numpy(jax.jit(getattr(jx, name))(*arguments)),
                                   result_blocks(getattr(dyn, name)(*(a[:3] for a in arguments)))):
            assert np.isnan(block[3]).all(), name
            np.testing.assert_array_equal(block[:3], expected)
    heavy, jp = hosted("planar_2r", "jax", PARAMETERS)
    p = np.array([-40.0, -9.81])
    q, dq, _, tau = (x[:4] for x in _states("planar_2r"))
    refused = [s for s in range(4) if np.linalg.eigvalsh(heavy.M(q[s], p)).min() < 0]
    assert refused, "the negative mass makes M indefinite at some state"
    with pytest.raises(SingularMassMatrixError, match="not positive definite"):
        heavy.ddq(q, dq, tau, p)
    for name in ("ddq", "Minv", "ddq_derivatives"):
        arguments = (q,) if name == "Minv" else (q, dq, tau)
        mine = _numpy(getattr(jp, name)(*arguments, p))
        program = _numpy(getattr(jp.program, name)(*arguments, p))
        assert _worst(mine, program, 1e-9) <= 1.0, name


def _tensors(*arrays):
    return tuple(torch.as_tensor(a) for a in arrays)


def test_torch_values_are_the_compiled_models_for_every_batch_shape():
    """Every hosted function on tensors of batch shape (), (8,) and (2, 4): the C model's
    values bit for bit, in float64 tensors, as torch.func.vmap gives them too."""
    dyn, tx = hosted("design_arm", "torch")
    q, dq, ddq, tau = _states()
    for name in HOSTED:
        arguments = function_arguments(name, q, dq, ddq, tau)
        expected = result_blocks(getattr(dyn, name)(*arguments))
        function = getattr(tx, name)
        for got in (function(*_tensors(*arguments)),
                    torch.func.vmap(function)(*_tensors(*arguments))):
            for mine, theirs in zip(_numpy(got), expected):
                np.testing.assert_array_equal(mine, theirs, err_msg=name)
        nested = _numpy(function(*_tensors(*(a.reshape(2, 4, -1) for a in arguments))))
        single = function(*_tensors(*(a[5] for a in arguments)))
        for mine, one, theirs in zip(nested, result_blocks(single), expected):
            np.testing.assert_array_equal(mine, theirs.reshape(2, 4, *theirs.shape[1:]))
            np.testing.assert_array_equal(one.numpy(), theirs[5])
            assert one.dtype == torch.float64


def test_torch_values_match_pinocchio_and_the_batch_is_one_call():
    """M, τ and ddq against Pinocchio state by state; a batch of POOLED states calls the C
    kernel once."""
    arm = arm_of("design_arm")
    dyn, tx = hosted("design_arm", "torch")
    reference = PinocchioReference(arm)
    q, dq, ddq, _ = _states(seed=7)
    tau = np.array([reference.tau(*s) for s in zip(q, dq, ddq)])
    for name, arguments, expected in (
            ("M", (q,), [reference.M(x) for x in q]), ("tau", (q, dq, ddq), tau),
            ("ddq", (q, dq, tau), [reference.ddq(*s) for s in zip(q, dq, tau)])):
        (mine,) = _numpy(getattr(tx, name)(*_tensors(*arguments)))
        kappa = max(np.linalg.cond(m) for m in dyn.M(q)) if name == "ddq" else 1.0
        rtol = max(RTOL, CONDITION_FACTOR * np.finfo(float).eps * kappa)
        assert _worst((mine,), (np.array(expected),), rtol) <= 1.0, name
    if dyn.pool_stats() is not None:
        many = torch.rand(POOLED, arm.dof, dtype=torch.float64)
        before = dyn.pool_stats()
        tx.tau(many, many, many)
        after = dyn.pool_stats()
        assert after["pooled"] + after["alone"] == before["pooled"] + before["alone"] + 1


def test_torch_autograd_is_the_programs():
    """gradcheck (finite differences of the compiled values against the backward, the
    program's vjp) of τ, ddq, M and a parametric τ in p; gradgradcheck of τ; the Jacobians of
    τ and ddq by torch.autograd.functional equal tau_derivatives and ddq_derivatives;
    torch.func.jacrev goes through the program."""
    dyn, tx = hosted("planar_2r", "torch")
    parametric, tp = hosted("planar_2r", "torch", PARAMETERS)
    q, dq, ddq, tau = (torch.tensor(x[4:6], requires_grad=True)
                       for x in _states("planar_2r", seed=13))
    assert torch.autograd.gradcheck(tx.tau, (q, dq, ddq))
    assert torch.autograd.gradcheck(tx.ddq, (q, dq, tau))
    assert torch.autograd.gradcheck(tx.M, (q,))
    p = torch.tensor(parametric.nominal * [1.3, 0.9], requires_grad=True)
    assert torch.autograd.gradcheck(tp.tau, (q, dq, ddq, p))
    assert torch.autograd.gradgradcheck(tx.tau, (q, dq, ddq))
    one = [x[0].detach() for x in (q, dq, ddq, tau)]
    for name, arguments in (("tau", one[:3]), ("ddq", (one[0], one[1], one[3]))):
        jacobians = _numpy(torch.autograd.functional.jacobian(getattr(tx, name),
                                                              tuple(arguments)))
        expected = getattr(dyn, f"{name}_derivatives")(*(a.numpy() for a in arguments))
        assert _worst(jacobians, expected, JACOBIAN_RTOL) <= 1.0, name
        reverse = _numpy(torch.func.jacrev(getattr(tx, name), argnums=(0, 1, 2))(*arguments))
        assert _worst(reverse, expected, JACOBIAN_RTOL) <= 1.0, name


# torch.compile imports torch.jit, which warns about itself
@pytest.mark.filterwarnings("ignore:`torch.jit.script_method` is deprecated:DeprecationWarning")
def test_torch_compile_traces_the_op_without_a_graph_break():
    """torch.compile(fullgraph=True) of a function of τ and M: the compiled values (the op is
    traced by its fake), and its backward the program's."""
    dyn, tx = hosted("planar_2r", "torch")
    q, dq, ddq, _ = (torch.tensor(x) for x in _states("planar_2r", seed=17))

    def energy_rate(q, dq, ddq):
        return (tx.tau(q, dq, ddq) * dq).sum(-1) + tx.M(q).diagonal(dim1=-2, dim2=-1).sum(-1)

    start = time.process_time()
    compiled = torch.compile(energy_rate, fullgraph=True)
    got = compiled(q, dq, ddq)
    seconds = time.process_time() - start
    np.testing.assert_array_equal(got.numpy(), energy_rate(q, dq, ddq).numpy())
    x = q.clone().requires_grad_()
    compiled(x, dq, ddq).sum().backward()
    expected = dyn.tau_derivatives(q.numpy(), dq.numpy(), ddq.numpy())[0]
    gradient = x.grad.numpy() - np.einsum("si,sij->sj", dq.numpy(), expected)
    mass = torch.func.vmap(torch.func.jacrev(lambda y: tx.program.M(y).trace()))(q)
    assert _worst((gradient,), (mass.numpy(),), JACOBIAN_RTOL) <= 1.0
    print(f"torch.compile of τ and M: {seconds:.1f} s of CPU")


def test_torch_parametric_float32_and_refused_states():
    """A parametric model's τ with p (k,) and one set per state equals Pinocchio's at those
    values; float32 tensors give float32 (the float64 values rounded); a NaN state gives NaN,
    the others their values; where the compiled model finds M indefinite, ddq is the
    program's."""
    arm = arm_of("planar_2r")
    parametric, tp = hosted("planar_2r", "torch", PARAMETERS)
    references, values = parameter_references(arm, parametric.parameter_map, sets=2, seed=2)
    q, dq, ddq, tau = (x[:3] for x in _states("planar_2r", seed=9))
    expected = np.array([references[1].tau(*s) for s in zip(q, dq, ddq)])
    for p in (values[1], np.tile(values[1], (3, 1))):
        (got,) = _numpy(tp.tau(*_tensors(q, dq, ddq, p)))
        assert _worst((got,), (expected,), RTOL) <= 1.0
    dyn, tx = hosted("design_arm", "torch")
    q, dq, ddq, tau = _states()
    single = tx.tau(*_tensors(*(a.astype(np.float32) for a in (q, dq, ddq))))
    assert single.dtype == torch.float32
    np.testing.assert_array_equal(single.numpy(), dyn.tau(*(a.astype(np.float32).astype(float)
                                                             for a in (q, dq, ddq))
                                                           ).astype(np.float32))
    dq[2, 0] = np.nan
    for block, theirs in zip(_numpy(tx.ddq_derivatives(*_tensors(q, dq, tau))),
                             dyn.ddq_derivatives(q[3:], dq[3:], tau[3:])):
        assert np.isnan(block[2]).all()
        np.testing.assert_array_equal(block[3:], theirs)
    q, dq, _, tau = (x[:4] for x in _states("planar_2r"))
    p = torch.tensor([-40.0, -9.81], dtype=torch.float64)
    mine = tp.ddq(*_tensors(q, dq, tau), p).numpy()
    program = tp.program.ddq(*_tensors(q, dq, tau), p).numpy()
    assert _worst((mine,), (program,), 1e-9) <= 1.0


def test_jax_program_barrier_takes_values_of_the_parameters_alone():
    """The program's barrier (JAX) takes a value of p alone (shape (), one set for the batch)
    beside values of the batch's shape: the design arm's ddq with a payload mass for a batch
    of states failed there ("Cannot stack arrays with different numbers of dimensions")."""
    _, jx = hosted("planar_2r", "jax", PARAMETERS)
    batch, alone = jax.numpy.arange(4.0), jax.numpy.asarray(2.5)
    out = jx.program._barrier((batch, alone, batch * 2))
    assert [np.asarray(x).tolist() for x in out] == [[0, 1, 2, 3], [2.5] * 4, [0, 2, 4, 6]]


@pytest.mark.parametrize("lang", ("jax", "torch"))
def test_frame_functions_take_the_compiled_frames(lang):
    """With frames=: placement, jacobian, velocity, acceleration (classical and spatial),
    jacobian_dot, com and com_jacobian equal the compiled model's bit for bit; a NaN state
    gives NaN; the derivative of the position is the Jacobian's linear rows (the program's
    autodiff); a parametric model's placement moves with a joint origin in p."""
    arm = arm_of("planar_2r")
    dyn = arm.dynamics()
    ns = getattr(dyn, f"to_{lang}")(frames=["link2"], values="compiled")
    q, dq, ddq, _ = (x[:4] for x in _states("planar_2r", seed=19))
    convert = torch.as_tensor if lang == "torch" else np.asarray
    Q, DQ, DDQ = (convert(x) for x in (q, dq, ddq))
    for reference in ("world", "local", "local_world_aligned"):
        for mine, theirs in (
                (ns.placement(Q, "link2"), dyn.placement(q, "link2")),
                (ns.jacobian(Q, "link2", reference), dyn.jacobian(q, "link2", reference)),
                (ns.velocity(Q, DQ, "link2", reference),
                 dyn.velocity(q, dq, "link2", reference)),
                (ns.acceleration(Q, DQ, DDQ, "link2", reference),
                 dyn.acceleration(q, dq, ddq, "link2", reference)),
                (ns.acceleration(Q, DQ, DDQ, "link2", reference, False),
                 dyn.acceleration(q, dq, ddq, "link2", reference, False)),
                (ns.jacobian_dot(Q, DQ, "link2", reference),
                 dyn.jacobian_dot(q, dq, "link2", reference)),
                (ns.com(Q), dyn.com(q)), (ns.com_jacobian(Q), dyn.com_jacobian(q))):
            np.testing.assert_array_equal(_numpy(mine)[0], theirs, err_msg=reference)
    with pytest.raises(InputError, match="classical=3"):
        ns.acceleration(Q, DQ, DDQ, "link2", "world", classical=3)
    broken = q.copy()
    broken[1, 0] = np.nan
    (jacobian,) = _numpy(ns.jacobian(convert(broken), "link2"))
    assert np.isnan(jacobian[1]).all() and not np.isnan(jacobian[[0, 2, 3]]).any()
    if lang == "jax":
        position = jax.jacfwd(lambda x: ns.placement(x, "link2")[:3, 3])(q[0])
    else:
        position = torch.autograd.functional.jacobian(
            lambda x: ns.placement(x, "link2")[:3, 3], Q[0])
    np.testing.assert_allclose(_numpy(position)[0], dyn.jacobian(q[0], "link2")[:3],
                               rtol=JACOBIAN_RTOL, atol=1e-14)
    calibrated = arm.dynamics(parameters=["joint2.origin.x"])
    nc = getattr(calibrated, f"to_{lang}")(frames=["link2"], values="compiled")
    longer = calibrated.nominal + 0.1
    np.testing.assert_array_equal(_numpy(nc.placement(Q, "link2", convert(longer)))[0],
                                  calibrated.placement(q, "link2", longer))
    assert _worst(_numpy(nc.placement(Q, "link2", convert(longer))),
                  (calibrated.placement(q, "link2"),), RTOL) > 1.0  # p moves the frame
