"""Compiled functions: shapes, input checks, backends, and the on-disk cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import armdyn
from armdyn._files import cache_dir
from armdyn.compiled import backend_choice, progress
from armdyn.compiled import build as compile_module
from armdyn.compiled.c_extension import batch_threads
from armdyn.compiled.request import chain_fingerprint
from armdyn.errors import InputError
from conftest import arm_of, dynamics_of, random_states, urdf_path


def test_shapes_single_and_batch():
    """One state (n,) gives (n, n)/(n,); a batch (N, n) gives (N, n, n)/(N, n)."""
    dynamics = dynamics_of("design_arm")
    n = dynamics.dof
    q = np.zeros(n)
    assert dynamics.M(q).shape == (n, n)
    assert dynamics.C(q, q).shape == (n, n)
    assert dynamics.g(q).shape == (n,)
    assert dynamics.tau(q, q, q).shape == (n,)
    assert dynamics.ddq(q, q, q).shape == (n,)
    Q = np.zeros((4, n))
    assert dynamics.M(Q).shape == (4, n, n)
    assert dynamics.C(Q, Q).shape == (4, n, n)
    assert dynamics.g(Q).shape == (4, n)
    assert dynamics.tau(Q, Q, Q).shape == (4, n)
    assert dynamics.ddq(Q, Q, Q).shape == (4, n)
    assert dynamics.M(np.zeros((0, n))).shape == (0, n, n)


@pytest.mark.parametrize("call, match", [
    (lambda d: d.M(np.zeros(5)), r"q has shape \(5,\); expected \(6,\) or \(N, 6\)"),
    (lambda d: d.M(np.zeros((2, 3, 6))), r"q has shape \(2, 3, 6\)"),
    (lambda d: d.C(np.zeros((2, 6)), np.zeros((3, 6))), r"dq has batch shape \(3,\)"),
    (lambda d: d.tau(np.zeros((2, 6)), np.zeros(6), np.zeros((3, 6))), r"ddq has batch shape"),
    (lambda d: d.g([[0, 0, 0, 0, 0, "x"]]), r"q is not an array of numbers"),
    (lambda d: d.g([0, 0, np.nan, 0, 0, 0]), r"q is not finite"),
    (lambda d: d.M(np.zeros(6) + 1j), r"q is complex"),
    (lambda d: d.C(np.zeros((3, 6)), np.array([[0.0] * 6, [0.0] * 6, [0, np.inf, 0, 0, 0, 0]])),
     r"dq \(state 2\) is not finite"),
    (lambda d: d.ddq(np.zeros(6), np.zeros(6), [0, 0, 0, 0, 0, -np.inf]), r"tau is not finite"),
])
def test_bad_input_is_a_clear_error(call, match):
    """Wrong shapes and non-finite values raise InputError naming the argument."""
    with pytest.raises(InputError, match=match):
        call(dynamics_of("design_arm"))


def test_joint_order_in_error_message():
    """A wrong shape tells which joints the columns are."""
    with pytest.raises(InputError, match="joint1, joint2, joint3"):
        dynamics_of("design_arm").g(np.zeros(2))


def test_numpy_backend_equals_c_backend():
    """The NumPy fallback computes the same model as the compiled C kernels."""
    arm = arm_of("ur5")
    fast, slow = arm.dynamics("c"), arm.dynamics("numpy")
    assert (fast.backend, slow.backend) == ("c", "numpy")
    q, dq, ddq = random_states(arm, 7)
    np.testing.assert_allclose(slow.M(q), fast.M(q), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(slow.C(q, dq), fast.C(q, dq), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(slow.g(q), fast.g(q), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(slow.tau(q, dq, ddq), fast.tau(q, dq, ddq), rtol=1e-13,
                               atol=1e-13)
    np.testing.assert_allclose(slow.ddq(q, dq, ddq), fast.ddq(q, dq, ddq), rtol=1e-10,
                               atol=1e-10)
    np.testing.assert_allclose(slow.M(q[0]), fast.M(q[0]), rtol=1e-13, atol=1e-14)
    with pytest.raises(InputError, match="q is not finite"):
        slow.g(np.full(6, np.nan))


def test_llvm_backend_equals_c_backend():
    """SymEngine's LLVM backend computes the same model as the C kernels."""
    arm = arm_of("panda")
    fast, llvm = arm.dynamics("c"), arm.dynamics("llvm")
    q, dq, ddq = random_states(arm, 7)
    np.testing.assert_allclose(llvm.M(q), fast.M(q), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(llvm.C(q[0], dq[0]), fast.C(q[0], dq[0]), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(llvm.tau(q, dq, ddq), fast.tau(q, dq, ddq), rtol=1e-13,
                               atol=1e-12)


@pytest.mark.parametrize("have_llvm, expected", [(True, "llvm"), (False, "numpy")])
def test_fallback_without_compiler_warns_which_path(monkeypatch, have_llvm, expected):
    """With no C compiler, armdyn falls back to LLVM, then NumPy, and warns which it uses."""
    reference = dynamics_of("planar_2r").M([0.0, 0.0])  # before the compiler "goes missing"
    monkeypatch.setattr(compile_module, "_loaded", {})
    monkeypatch.setattr(backend_choice, "find_c_compiler", lambda: None)
    monkeypatch.setattr(backend_choice, "_have_llvm", lambda: have_llvm)
    with pytest.warns(armdyn.ArmdynWarning, match=f"no C compiler found.*{expected} backend"):
        dynamics = compile_module.compile_dynamics(arm_of("planar_2r").chain)
    assert dynamics.backend == expected
    np.testing.assert_allclose(dynamics.M([0.0, 0.0]), reference)


def test_unknown_backend():
    """An unknown backend name is an error listing the valid ones."""
    with pytest.raises(armdyn.ArmdynError, match="valid: c, llvm, numpy"):
        arm_of("pendulum").dynamics("fortran")


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    """A fresh cache folder, and no in-process memo, for one test."""
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(compile_module, "_loaded", {})
    return tmp_path / "cache"


def test_cache_round_trip(private_cache, monkeypatch):
    """A second load comes from disk, with the same results, without deriving again."""
    first = armdyn.load_urdf(urdf_path("planar_2r")).dynamics()
    assert not first.from_cache
    entries = list((private_cache / "models").iterdir())
    assert len(entries) == 1 and (entries[0] / "meta.json").exists()
    monkeypatch.setattr(compile_module, "_loaded", {})
    from armdyn.symbolic import equations as derive_module

    def fail(chain):
        raise AssertionError("derived again despite the cache")

    monkeypatch.setattr(derive_module, "derive", fail)
    second = armdyn.load_urdf(urdf_path("planar_2r")).dynamics()
    assert second.from_cache
    q = np.array([0.3, 0.2])
    np.testing.assert_array_equal(first.M(q), second.M(q))


def test_cache_key_follows_the_model(private_cache):
    """Another base/tip or URDF content gives another entry; the same gives the same (a
    2-joint arm: a 6-joint one cost 4 s of gcc for the same check)."""
    armdyn.load_urdf(urdf_path("planar_2r")).dynamics()
    armdyn.load_urdf(urdf_path("planar_2r"), tip="link1").dynamics()
    assert len(list((private_cache / "models").iterdir())) == 2


@pytest.mark.parametrize("damage", ["artifact", "meta", "format"])
def test_corrupt_cache_entry_is_rebuilt(private_cache, monkeypatch, damage):
    """A corrupt or stale entry is rebuilt, never trusted, and results stay right."""
    arm = armdyn.load_urdf(urdf_path("planar_2r"))
    reference = arm.dynamics().M([0.1, 0.2])
    (entry,) = (private_cache / "models").iterdir()
    meta = json.loads((entry / "meta.json").read_text())
    if damage == "artifact":
        (entry / meta["artifact"]).write_bytes(b"\x7fELF garbage")
    elif damage == "meta":
        (entry / "meta.json").write_text("{not json")
    else:
        meta["format"] = 999
        (entry / "meta.json").write_text(json.dumps(meta))
    monkeypatch.setattr(compile_module, "_loaded", {})
    rebuilt = armdyn.load_urdf(urdf_path("planar_2r")).dynamics()
    assert not rebuilt.from_cache
    np.testing.assert_array_equal(rebuilt.M([0.1, 0.2]), reference)


def test_empty_cache_dir_turns_cache_off(tmp_path, monkeypatch):
    """ARMDYN_CACHE_DIR='' builds in a temporary folder and writes nothing."""
    monkeypatch.setenv("ARMDYN_CACHE_DIR", "")
    monkeypatch.setattr(compile_module, "_loaded", {})
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    dynamics = armdyn.load_urdf(urdf_path("pendulum")).dynamics()
    assert not dynamics.from_cache
    assert cache_dir() is None
    assert list(tmp_path.iterdir()) == []
    np.testing.assert_allclose(dynamics.M([0.0]), [[0.51]], rtol=1e-15)


def test_concurrent_builders_share_one_entry(tmp_path):
    """Several processes deriving the same arm at once all succeed; one entry remains."""
    script = textwrap.dedent(f"""
        import armdyn, numpy as np
        d = armdyn.load_urdf({str(urdf_path('planar_2r'))!r}).dynamics()
        print(repr(float(d.M(np.array([0.3, 0.4]))[0, 1])))
    """)
    env = {**os.environ, "ARMDYN_CACHE_DIR": str(tmp_path / "cache")}
    workers = [subprocess.Popen([sys.executable, "-c", script], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
               for _ in range(4)]
    outputs = [worker.communicate(timeout=300) for worker in workers]
    assert all(worker.returncode == 0 for worker in workers), outputs
    assert len({out for out, _ in outputs}) == 1
    models = tmp_path / "cache" / "models"
    entries = [p for p in models.iterdir() if not p.name.startswith(".")]
    assert len(entries) == 1
    assert not [p for p in models.iterdir() if p.name.startswith(".")]


def test_symbolic_view_uses_documented_symbols():
    """dynamics().symbolic has SymPy matrices M, C, g in q1..qn, dq1..dqn."""
    import sympy

    model = dynamics_of("planar_2r").symbolic
    assert isinstance(model.M, sympy.Matrix) and model.M.shape == (2, 2)
    assert model.C.shape == (2, 2) and model.g.shape == (2, 1)
    # Unsimplified, M holds cos²q1 + sin²q1; simplified, only q2 is left, as for any 2R arm.
    assert model.M.applyfunc(sympy.trigsimp).free_symbols == {sympy.Symbol("q2")}
    assert model.C.free_symbols <= {sympy.Symbol(s) for s in ("q1", "q2", "dq1", "dq2")}


class _Terminal:
    """A stand-in for a terminal's stderr."""

    def __init__(self):
        self.text = ""

    def isatty(self):
        return True

    def write(self, text):
        self.text += text

    def flush(self):
        pass


@pytest.mark.parametrize("terminal", [True, False])
def test_progress_on_a_terminal_only(private_cache, monkeypatch, terminal):
    """A slow build says what it is doing on stderr when that is a terminal, else nothing."""
    import io
    import time

    stream = _Terminal() if terminal else io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(progress, "PROGRESS_AFTER", 0.0)
    armdyn.load_urdf(urdf_path("planar_2r")).dynamics()
    time.sleep(0.05)  # let the timer thread finish writing
    text = stream.text if terminal else stream.getvalue()
    if terminal:
        assert "armdyn: planar_2r (2 joints):" in text
    else:
        assert text == ""


def test_cached_chain_skips_parsing_and_keeps_warnings(private_cache, monkeypatch, tmp_path):
    """A second load of the same bytes reads the chain from the cache (no yourdfpy), equal to
    the parsed one, replays the first load's warnings, and a corrupt entry is parsed again."""
    import warnings

    from armdyn.urdf import build as urdf_module

    text = urdf_path("planar_2r").read_text().replace('<axis xyz="0.0 1.0 0.0"/>',
                                                      '<axis xyz="0 2 0"/>', 1)
    assert '<axis xyz="0 2 0"/>' in text
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    with pytest.warns(armdyn.ArmdynWarning, match="normalised"):
        first = armdyn.load_urdf(path).chain
    monkeypatch.setattr(urdf_module, "_yourdfpy_robot", lambda *a: pytest.fail("parsed again"))
    with pytest.warns(armdyn.ArmdynWarning, match="normalised"):
        second = armdyn.load_urdf(path).chain
    assert chain_fingerprint(first) == chain_fingerprint(second)
    assert second.joint_names == first.joint_names and second.source == str(path)
    (entry,) = (private_cache / "chains").iterdir()
    entry.write_text("{broken")
    monkeypatch.undo()
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(private_cache))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        third = armdyn.load_urdf(path).chain
    assert chain_fingerprint(third) == chain_fingerprint(first)


def test_cached_chain_edited_is_not_trusted(private_cache, monkeypatch):
    """An edited chain entry (a mass doubled by hand) fails its checksum and is parsed again;
    base=None and base="None" do not share an entry."""
    import json as json_module

    first = armdyn.load_urdf(urdf_path("planar_2r")).chain
    (entry,) = (private_cache / "chains").iterdir()
    stored = json_module.loads(entry.read_text())
    stored["chain"]["bodies"][0]["inertia"]["mass"] *= 2
    entry.write_text(json_module.dumps(stored))
    again = armdyn.load_urdf(urdf_path("planar_2r")).chain
    assert again.bodies[0].inertia.mass == first.bodies[0].inertia.mass
    with pytest.raises(armdyn.URDFError, match="base link 'None'"):
        armdyn.load_urdf(urdf_path("planar_2r"), base="None")


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_large_batches_over_threads_and_vector_pairs(threads):
    """A batch big enough to be split over threads, of odd size (two-state vector kernels
    plus a single remainder), gives exactly the single-state results; a non-finite value
    deep in the batch is reported at its own state."""
    arm = arm_of("ur5")
    dynamics = arm.dynamics()
    dynamics.set_threads(threads)
    try:
        rng = np.random.default_rng(3)
        q, dq, ddq = (rng.uniform(-2, 2, size=(1001, 6)) for _ in range(3))
        tau, M, C = dynamics.tau(q, dq, ddq), dynamics.M(q), dynamics.C(q, dq)
        for s in (0, 1, 500, 999, 1000):
            np.testing.assert_array_equal(tau[s], dynamics.tau(q[s], dq[s], ddq[s]))
            np.testing.assert_array_equal(M[s], dynamics.M(q[s]))
            np.testing.assert_array_equal(C[s], dynamics.C(q[s], dq[s]))
        dq[777, 3] = np.nan
        with pytest.raises(InputError, match=r"dq \(state 777\) is not finite"):
            dynamics.tau(q, dq, ddq)
    finally:
        dynamics.set_threads(batch_threads())


def test_parameter_names_without_their_space_are_an_input_error():
    """Parameter names given without the chain's parameters (space=) are an InputError naming
    the argument, from the derivation and from compile_dynamics, before anything is built."""
    from armdyn.compiled.build import compile_dynamics
    from armdyn.symbolic.equations import derive

    chain = arm_of("planar_2r").chain
    with pytest.raises(InputError, match=r"names= needs .* space="):
        derive(chain, names=["link2.mass"])
    with pytest.raises(InputError, match=r"parameters= needs .* space="):
        compile_dynamics(chain, parameters=["link2.mass"])
