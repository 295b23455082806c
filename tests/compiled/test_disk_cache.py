"""The disk cache: an unwritable folder is said once; processes building one model share it."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
import warnings

import pytest

import armdyn
from armdyn.compiled import build
from conftest import urdf_path


def _unwritable(kind: str, tmp_path):
    if kind == "below a regular file":
        (tmp_path / "file").write_text("not a folder")
        return tmp_path / "file" / "cache"
    if kind == "pseudo-filesystem":
        return f"/proc/armdyn-test-cache-{os.getpid()}"
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only folders: nothing to refuse it")
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o500)
    return folder


@pytest.mark.parametrize("kind", ["below a regular file", "pseudo-filesystem", "read-only"])
def test_unwritable_cache_folder_is_said_once(kind, tmp_path, monkeypatch):
    """A cache folder nothing can be written into warns, once, that every run builds again;
    the model is built and right all the same."""
    folder = _unwritable(kind, tmp_path)
    monkeypatch.setenv("ARMDYN_CACHE_DIR", str(folder))
    monkeypatch.setattr(build, "_loaded", {})
    with pytest.warns(armdyn.ArmdynWarning, match=r"ARMDYN_CACHE_DIR=.*: cannot write .*"
                                                  r"every run builds them again"):
        dynamics = armdyn.load_urdf(urdf_path("pendulum")).dynamics(backend="numpy")
    assert not dynamics.from_cache
    assert abs(dynamics.M([0.0])[0, 0] - 0.51) < 1e-12
    monkeypatch.setattr(build, "_loaded", {})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a second build: no second warning
        armdyn.load_urdf(urdf_path("pendulum")).dynamics(backend="numpy")


_WORKER = textwrap.dedent("""
    import os, sys, time
    import armdyn
    arm = armdyn.load_urdf(sys.argv[1])
    print("ready", flush=True)
    while not os.path.exists(sys.argv[2]):
        time.sleep(0.001)
    dynamics = arm.dynamics(backend="c")
    print(dynamics.from_cache, dynamics.timings["compile"] > 0, flush=True)
""")


def test_processes_building_one_model_build_it_once(tmp_path):
    """Two processes asking for the same new model at the same moment: one builds it, the
    other waits for the entry's lock and loads what the first built."""
    env = {**os.environ, "ARMDYN_CACHE_DIR": str(tmp_path / "cache")}
    go = tmp_path / "go"
    workers = [subprocess.Popen([sys.executable, "-c", _WORKER, str(urdf_path("planar_2r")),
                                 str(go)], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True) for _ in range(2)]
    for worker in workers:  # both loaded the URDF and wait
        assert worker.stdout.readline().strip() == "ready", worker.stderr.read()
    time.sleep(0.05)
    go.write_text("")
    results = [worker.communicate(timeout=300) for worker in workers]
    assert all(worker.returncode == 0 for worker in workers), results
    built = sorted(out.split() for out, _ in results)
    assert built == [["False", "True"], ["True", "False"]], results
    models = [p for p in (tmp_path / "cache" / "models").iterdir() if not p.name.startswith(".")]
    assert len(models) == 1
