"""Building the C extension: the compiler named by CC, failures, fallbacks, link flags, and
concurrent cold loads."""

from __future__ import annotations

import shutil
import stat
import sysconfig
import threading

import numpy as np
import pytest

import armdyn
from armdyn.compiled import build as compile_module
from armdyn.errors import BackendError, CompilationError, FallbackWarning
from conftest import arm_of, dynamics_of

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")

# A compiler wrapper that logs each command line, then fails or runs gcc as FAKECC_MODE says.
FAKE_CC = """#!/bin/sh
echo "$*" >> "$FAKECC_LOG"
unit=""
for arg in "$@"; do case "$arg" in *.c) unit=$(basename "$arg");; esac; done
case "$FAKECC_MODE" in
  fail-all) echo "$unit:1:1: error: boom" >&2; echo "second line" >&2; exit 1;;
  fail-wrapper)
    if [ "$unit" = wrapper.c ]; then echo "wrapper.c:1:1: error: boom" >&2; exit 1; fi
    if [ "$unit" = kernels_x2.c ]; then sleep 2; fi;;
  fail-link) if [ -z "$unit" ]; then echo "ld: error: boom" >&2; exit 1; fi;;
esac
for arg; do shift; case "$arg" in --from-cc*) ;; *) set -- "$@" "$arg";; esac; done
gcc "$@"
status=$?
touch "$FAKECC_LOG.done.$unit"
exit $status
"""


@pytest.fixture
def fake_cc(tmp_path, monkeypatch):
    """A fresh cache and memo, and CC pointing at the logging wrapper; returns its log."""
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(compile_module, "_loaded", {})
    script = tmp_path / "fakecc"
    script.write_text(FAKE_CC)
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    log = tmp_path / "cc.log"
    monkeypatch.setenv("FAKECC_LOG", str(log))
    monkeypatch.setenv("FAKECC_MODE", "pass")
    monkeypatch.setenv("CC", str(script))
    return log


def test_cc_is_split_like_a_shell_command(fake_cc, monkeypatch):
    """CC="wrapper --flag" (as in "ccache gcc", "gcc -m64") runs the wrapper with the flag."""
    monkeypatch.setenv("CC", f"{fake_cc.parent / 'fakecc'} --from-cc")
    dynamics = compile_module.compile_dynamics(arm_of("planar_2r").chain, backend="c")
    lines = fake_cc.read_text().splitlines()
    assert lines and all(line.startswith("--from-cc") for line in lines), lines
    np.testing.assert_allclose(dynamics.M([0.1, 0.2]), dynamics_of("planar_2r").M([0.1, 0.2]))


def test_unusable_cc_is_named_never_replaced(fake_cc, monkeypatch):
    """A CC that is not on PATH is a BackendError naming it when C was asked for, and a
    fallback warning naming it otherwise; gcc is never used in its place."""
    monkeypatch.setenv("CC", "armdyn-no-such-cc -m64")
    chain = arm_of("planar_2r").chain
    with pytest.raises(BackendError, match="CC='armdyn-no-such-cc -m64'"):
        compile_module.compile_dynamics(chain, backend="c")
    with pytest.warns(FallbackWarning, match="armdyn-no-such-cc"):
        dynamics = compile_module.compile_dynamics(chain)
    assert dynamics.backend in ("llvm", "numpy")


def test_failed_build_is_one_line_and_keeps_the_output(fake_cc, monkeypatch):
    """Asked for C, a failing compiler is a CompilationError of one line; the command and the
    compiler's full output are attributes (shown with -v)."""
    monkeypatch.setenv("FAKECC_MODE", "fail-all")
    with pytest.raises(CompilationError) as caught:
        compile_module.compile_dynamics(arm_of("planar_2r").chain, backend="c")
    error = caught.value
    assert "\n" not in str(error) and "boom" in str(error)
    assert "second line" in error.stderr and "fakecc" in error.command[0]


def test_failed_build_waits_for_its_other_compiler_jobs(fake_cc, monkeypatch):
    """When one translation unit fails, the others are waited for: no compiler is left
    running after the error."""
    monkeypatch.setenv("FAKECC_MODE", "fail-wrapper")
    with pytest.raises(CompilationError, match="wrapper.c"):
        compile_module.compile_dynamics(arm_of("planar_2r").chain, backend="c")
    assert (fake_cc.parent / "cc.log.done.kernels_x2.c").exists()


def test_failed_build_falls_back_with_a_warning(fake_cc, monkeypatch):
    """Without an explicit backend, a failed C build falls back to LLVM (or NumPy), warning."""
    monkeypatch.setenv("FAKECC_MODE", "fail-all")
    with pytest.warns(FallbackWarning, match="C compilation failed: .*boom: using the"):
        dynamics = compile_module.compile_dynamics(arm_of("planar_2r").chain)
    assert dynamics.backend in ("llvm", "numpy")
    np.testing.assert_allclose(dynamics.M([0.1, 0.2]), dynamics_of("planar_2r").M([0.1, 0.2]),
                               rtol=1e-13)


def test_links_with_the_flags_python_uses_for_extensions(fake_cc, monkeypatch):
    """The link step takes its flags from sysconfig's LDSHARED (macOS: -bundle -undefined
    dynamic_lookup, since Python's symbols come from the interpreter)."""
    original = sysconfig.get_config_var
    macos = "clang -bundle -undefined dynamic_lookup -arch arm64"
    monkeypatch.setattr(sysconfig, "get_config_var",
                        lambda name: macos if name == "LDSHARED" else original(name))
    monkeypatch.setenv("FAKECC_MODE", "fail-link")
    with pytest.raises(CompilationError, match="linking failed"):
        compile_module.compile_dynamics(arm_of("planar_2r").chain, backend="c")
    (link,) = [line for line in fake_cc.read_text().splitlines() if " -c " not in line]
    assert "-bundle -undefined dynamic_lookup -arch arm64" in link and "clang" not in link


def test_concurrent_cold_loads_compile_once(fake_cc, monkeypatch):
    """Threads loading the same model at once build it once and share it."""
    chain = arm_of("planar_2r").chain
    results, errors = [], []

    def load():
        try:
            results.append(compile_module.compile_dynamics(chain, backend="c"))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=load) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors and len(results) == 4
    units = [line for line in fake_cc.read_text().splitlines() if "kernels.c" in line]
    assert len(units) == 1, units
    assert sum(not d.from_cache for d in results) == 1
    assert isinstance(results[0], armdyn.compiled.Dynamics)


def _heavier(tmp_path, factor: float):
    """planar_2r with its first link's mass multiplied (the same size and functions)."""
    from conftest import urdf_path

    text = urdf_path("planar_2r").read_text()
    assert text.count('<mass value="1.0"/>') == 1
    path = tmp_path / f"heavier_{factor}.urdf"
    path.write_text(text.replace('<mass value="1.0"/>', f'<mass value="{factor}"/>'))
    return armdyn.load_urdf(path)


def test_the_wrapper_is_compiled_once_for_models_of_one_size(fake_cc, tmp_path):
    """Two models of the same size and family compile wrapper.c once (its object is kept in
    the cache's objects/); both modules, of one name, load in one process and give their own
    M, Pinocchio's."""
    from armdyn.checks.reference import PinocchioReference

    arms = [arm_of("planar_2r"), _heavier(tmp_path, 2.0)]
    models = [compile_module.compile_dynamics(arm.chain, backend="c") for arm in arms]
    wrappers = [line for line in fake_cc.read_text().splitlines() if "wrapper.c" in line]
    assert len(wrappers) == 1, wrappers
    assert len(list((tmp_path / "cache" / "objects").iterdir())) == 1
    q = np.array([0.3, -0.7])
    for arm, model in zip(arms, models):
        np.testing.assert_allclose(model.M(q), PinocchioReference(arm).M(q), rtol=1e-12)
    assert not np.allclose(models[0].M(q), models[1].M(q))


def test_a_corrupt_kept_wrapper_object_is_compiled_again(fake_cc, tmp_path):
    """A kept object whose bytes changed (its checksum fails) is evicted and compiled again,
    never linked."""
    from armdyn.checks.reference import PinocchioReference

    compile_module.compile_dynamics(arm_of("planar_2r").chain, backend="c")
    (entry,) = (tmp_path / "cache" / "objects").iterdir()
    (entry / "unit.o").write_bytes(b"not an object file")
    arm = _heavier(tmp_path, 3.0)
    model = compile_module.compile_dynamics(arm.chain, backend="c")
    wrappers = [line for line in fake_cc.read_text().splitlines() if "wrapper.c" in line]
    assert len(wrappers) == 2, wrappers
    q = np.array([0.3, -0.7])
    np.testing.assert_allclose(model.M(q), PinocchioReference(arm).M(q), rtol=1e-12)


def test_a_module_loaded_again_from_its_file_leaves_the_others_alone(fake_cc):
    """A model loaded a second time from its cache file (the memo cleared, as the tests'
    fixtures do) gives the other models' modules back untouched: a parametric model made
    afterwards from the memo still takes p (CPython re-imports a single-phase extension it
    has seen at that file into whatever module its name finds in sys.modules)."""
    arm = arm_of("planar_2r")
    q = np.array([0.3, 0.4])
    compile_module.compile_dynamics(arm.chain, backend="c")  # built: loaded from scratch
    plain_keys = set(compile_module._loaded)
    for key in plain_keys:
        del compile_module._loaded[key]
    plain = compile_module.compile_dynamics(arm.chain, backend="c")  # its cache file
    expected = plain.g(q)
    space = arm.parameter_space
    heavier = compile_module.compile_dynamics(arm.chain, backend="c", space=space,
                                              parameters=["link2.mass"])
    wanted = heavier.g(q, [1.0])
    for key in plain_keys:
        del compile_module._loaded[key]
    again = compile_module.compile_dynamics(arm.chain, backend="c")  # that file again
    np.testing.assert_array_equal(again.g(q), expected)
    from_memo = compile_module.compile_dynamics(arm.chain, backend="c", space=space,
                                                parameters=["link2.mass"])
    np.testing.assert_array_equal(from_memo.g(q, [1.0]), wanted)
    np.testing.assert_array_equal(heavier.g(q, [1.0]), wanted)
    assert not np.array_equal(wanted, expected)
