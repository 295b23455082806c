"""Parametric models: kernels taking p on every backend, equal to the plain model at the
nominal values, broadcasting of p against the states, and their checks."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from armdyn.compiled.c_extension import batch_threads
from armdyn.compiled.dynamics import ParametricDynamics
from armdyn.errors import InputError
from conftest import arm_of, dynamics_of, random_states

# UR5's parameters of every test here that needs some of each kind (one model built for all).
SOME = ["*.mass", "gravity.*", "forearm_link.com.*", "wrist_1_joint.origin.*",
        "wrist_2_link.inertia.*"]


@pytest.mark.parametrize("backend", ["c", "llvm", "numpy"])
def test_nominal_values_give_the_plain_model(backend):
    """Without p, and with p = nominal, every function equals the non-parametric model."""
    arm = arm_of("ur5")
    plain = dynamics_of("ur5")
    dyn = arm.dynamics(backend, parameters=SOME)
    assert isinstance(dyn, ParametricDynamics)
    assert dyn.parameters == list(arm.parameter_space.select(SOME))
    assert dyn.nominal.shape == (len(dyn.parameters),)
    q, dq, ddq = (s[:8] for s in random_states(arm, 8, seed=3))
    for p in (None, dyn.nominal, np.tile(dyn.nominal, (8, 1))):
        extra = () if p is None else (p,)
        for name, args in (("M", (q,)), ("g", (q,)), ("C", (q, dq)), ("tau", (q, dq, ddq)),
                           ("ddq", (q, dq, ddq))):
            ours = getattr(dyn, name)(*args, *extra)
            theirs = getattr(plain, name)(*args)
            scale = 1.0 + np.abs(theirs).max()
            assert np.abs(ours - theirs).max() <= 1e-13 * scale, name
    single = dyn.tau(q[0], dq[0], ddq[0])  # the fast path, p omitted
    assert np.allclose(single, plain.tau(q[0], dq[0], ddq[0]), rtol=1e-13, atol=1e-13)


def test_parameters_change_the_model_and_broadcast():
    """A heavier payload changes g; p of shape (N, k) broadcasts against one state."""
    arm = arm_of("ur5")
    dyn = arm.dynamics(parameters=["wrist_3_link.mass", "gravity.z"])
    q = random_states(arm, 1, seed=1)[0][0]
    heavier = dyn.values(**{"wrist_3_link.mass": 5.0})
    assert not np.allclose(dyn.g(q, heavier), dyn.g(q))
    zero_gravity = dyn.values(**{"gravity.z": 0.0})
    assert np.abs(dyn.g(q, zero_gravity)).max() == 0.0
    sets = np.stack([dyn.nominal, heavier, zero_gravity])
    batch = dyn.g(q, sets)
    assert batch.shape == (3, 6)
    assert np.array_equal(batch[1], dyn.g(q, heavier))
    Q = np.stack([q, q, q])
    assert np.array_equal(dyn.g(Q, sets), batch)
    assert np.array_equal(dyn.g(Q, heavier), np.stack([dyn.g(q, heavier)] * 3))
    assert np.array_equal(dyn.M(q, list(heavier)), dyn.M(q, heavier))  # a list converts
    out = np.empty((3, 6))
    assert dyn.g(Q, sets, out=out) is out


def test_bad_p_is_refused_with_the_reason():
    arm = arm_of("ur5")
    dyn = arm.dynamics(parameters=["wrist_3_link.mass", "gravity.z"])
    q = np.zeros(6)
    with pytest.raises(InputError, match=r"p has shape \(3,\); expected \(2,\)"):
        dyn.g(q, [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="batch shape"):
        dyn.g(np.zeros((4, 6)), np.zeros((3, 2)))
    with pytest.raises(InputError, match="p .*not finite: gravity.z"):
        dyn.g(q, [1.0, np.nan])
    with pytest.raises(InputError, match="wrist_3_link.*negative"):
        dyn.check_parameters([-1.0, -9.81])
    dyn.check_parameters(dyn.nominal)
    with pytest.raises(InputError, match=r"set 1.*wrist_3_link"):
        dyn.check_parameters([[1.0, -9.81], [-2.0, -9.81]])
    with pytest.raises(InputError, match="closest: wrist_3_link.mass"):
        dyn.values(**{"wrist_3_link.mas": 1.0})


def test_parametric_model_pickles_with_its_parameters():
    arm = arm_of("ur5")
    dyn = arm.dynamics(parameters=SOME)
    copy = pickle.loads(pickle.dumps(dyn))
    assert copy.parameters == dyn.parameters
    q = np.full(6, 0.3)
    assert np.array_equal(copy.g(q, dyn.nominal * 2), dyn.g(q, dyn.nominal * 2))


def test_plain_model_is_unchanged():
    """Without parameters the result is the plain Dynamics (no p argument, same kernels)."""
    arm = arm_of("ur5")
    assert type(arm.dynamics()) is not ParametricDynamics
    assert arm.dynamics(parameters=[]) is arm.dynamics()


def test_docs_example_runs():
    """The parametric guide's first example, as written."""
    from conftest import REPO

    section = (REPO / "docs" / "guides" / "parametric.md").read_text()
    start = section.index("```python\n") + 10
    code = section[start:section.index("\n```", start)]
    namespace: dict = {}
    exec(compile(code, "parametric.md", "exec"), namespace)
    assert namespace["dyn"].parameters[0] == "tool0.mass"


@pytest.mark.slow  # Panda with 19 parameters built and exported: ~12 s of CPU
def test_exported_c_takes_p(tmp_path):
    """export --parameters: strict C99 whose functions take p, equal to the compiled model."""
    import ctypes
    import subprocess

    from armdyn.compiled.c_extension import find_c_compiler
    from armdyn.compiled.export import export_c

    if find_c_compiler() is None:
        pytest.skip("needs a C compiler")
    arm = arm_of("panda")
    names = ["*.mass", "panda_hand.com.*", "gravity.*", "panda_joint3.origin.*"]
    dyn = arm.dynamics(parameters=names)
    export_c(arm, tmp_path, "arm", parameters=names)
    library = tmp_path / "libarm.so"
    subprocess.run([find_c_compiler(), "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-O1", "-shared", "-fPIC", str(tmp_path / "arm.c"), "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(library))
    k = len(dyn.parameters)
    exported = [n.decode() for n in (ctypes.c_char_p * k).in_dll(lib, "arm_parameter_names")]
    assert exported == dyn.parameters
    assert list((ctypes.c_double * k).in_dll(lib, "arm_parameter_nominal")) == list(dyn.nominal)
    q, dq, ddq = (s[0] for s in random_states(arm, 1, seed=4))
    p = dyn.nominal * np.linspace(0.8, 1.2, k)
    pointer = ctypes.POINTER(ctypes.c_double)
    out = np.empty(7)
    lib.arm_tau(*(np.ascontiguousarray(a).ctypes.data_as(pointer) for a in (q, dq, ddq, p, out)))
    assert np.allclose(out, dyn.tau(q, dq, ddq, p), rtol=1e-12, atol=1e-12)


def test_large_batches_over_threads_prepare_each_set():
    """Per-state p and one shared p, over two threads and the two-state kernels, equal the
    state-by-state results."""
    arm = arm_of("ur5")
    dyn = arm.dynamics(parameters=SOME)
    q, dq, ddq = random_states(arm, 1100, seed=8)
    rng = np.random.default_rng(2)
    P = dyn.nominal * rng.uniform(0.5, 2.0, (q.shape[0], len(dyn.parameters)))
    dyn.set_threads(2)
    try:
        batch, shared = dyn.tau(q, dq, ddq, P), dyn.tau(q, dq, ddq, P[7])
    finally:
        dyn.set_threads(batch_threads())
    for s in (0, 1, 2, 549, 550, 1099):
        assert np.allclose(batch[s], dyn.tau(q[s], dq[s], ddq[s], P[s]), rtol=1e-13, atol=1e-12)
        assert np.allclose(shared[s], dyn.tau(q[s], dq[s], ddq[s], P[7]), rtol=1e-13,
                           atol=1e-12)
    P[600, 3] = np.inf
    with pytest.raises(InputError, match=r"p \(state 600\) is not finite"):
        dyn.tau(q, dq, ddq, P)


def test_cache_tells_apart_chains_that_fold_to_the_same_bodies():
    """Two URDFs whose bodies merge to the same numbers (one link, or two halves on a fixed
    joint) have one plain model, but "link2.mass" is the whole body in one, half in the other."""
    import armdyn
    from conftest import urdf_path

    whole = urdf_path("planar_2r").read_text()
    half = whole.replace('<mass value="0.5"/>', '<mass value="0.25"/>').replace(
        'ixx="0.001953125" ixy="0.0" ixz="0.0" iyy="0.0625" iyz="0.0" izz="0.0625"',
        'ixx="0.0009765625" ixy="0.0" ixz="0.0" iyy="0.03125" iyz="0.0" izz="0.03125"')
    half = half.replace("</robot>", """
  <joint name="fix" type="fixed"><parent link="link2"/><child link="half"/></joint>
  <link name="half"><inertial><origin xyz="0.25 0.0 0.0"/><mass value="0.25"/>
    <inertia ixx="0.0009765625" ixy="0.0" ixz="0.0" iyy="0.03125" iyz="0.0" izz="0.03125"/>
  </inertial></link>
</robot>""")
    arms = [armdyn.load_urdf_string(text) for text in (whole, half)]
    assert np.array_equal(arms[0].chain.bodies[1].inertia.inertia,
                          arms[1].chain.bodies[1].inertia.inertia)
    q = np.array([0.3, 0.4])
    assert np.array_equal(arms[0].dynamics().g(q), arms[1].dynamics().g(q))
    heavier = [arm.dynamics(parameters=["link2.mass"]).g(q, [1.0]) for arm in arms]
    assert not np.allclose(heavier[0], heavier[1])
