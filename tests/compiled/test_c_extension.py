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
