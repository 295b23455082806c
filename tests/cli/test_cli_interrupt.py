"""Ctrl-C: one line and exit 130, compiler jobs ended, the cache still consistent."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import REPO, urdf_path

PLANAR = str(urdf_path("planar_2r"))


def _children(pid: int) -> set[int]:
    """The child processes of every thread of ``pid`` (Linux's /proc)."""
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(word) for word in (task / "children").read_text().split()}
        except OSError:  # the thread ended meanwhile
            pass
    return found


def _descendants(pid: int) -> set[int]:
    """``pid``'s children, their children and so on (the compiler driver's cc1 and as)."""
    found, todo = set(), [pid]
    while todo:
        new = _children(todo.pop()) - found
        found |= new
        todo.extend(new)
    return found


def _running(pid: int) -> str | None:
    """The command line of process ``pid`` while it runs (None: ended, or a zombie)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        command = Path(f"/proc/{pid}/cmdline").read_text().replace("\0", " ")
    except OSError:
        return None
    return None if state in "ZX" else command


def _sigint_default() -> None:
    """In the child before exec: SIGINT unblocked and at its default action."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _signal_masks(pid: int) -> str:
    """The process's blocked, ignored and caught signals (Linux's /proc), for a failure."""
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return "ended"
    return " ".join(line for line in lines if line.startswith(("SigBlk", "SigIgn", "SigCgt")))


@pytest.mark.skipif(not Path(f"/proc/{os.getpid()}/task").is_dir(), reason="needs Linux's /proc")
@pytest.mark.skipif(not (shutil.which("gcc") or shutil.which("cc")), reason="needs a C compiler")
def test_ctrl_c_while_compiling_is_one_line_and_exit_130(tmp_path):
    """SIGINT while the C compiler runs (a fresh cache): ``armdyn: interrupted``, exit 130, no
    compiler left running; the next run builds from that cache and passes, without a warning,
    and the one after it loads the model from the cache (no compiler job)."""
    # The compiler as CC, each compile job 2 s slower: the interrupt lands while one runs even
    # on a loaded machine (the run could otherwise end between seeing a job and the signal).
    slow = tmp_path / "slow-cc"
    slow.write_text('#!/bin/sh\ncase " $* " in *" -c "*) sleep 2;; esac\n'
                    f'exec {shutil.which("gcc") or shutil.which("cc")} "$@"\n')
    slow.chmod(0o755)
    env = {**os.environ, "ARMDYN_CACHE_DIR": str(tmp_path / "cache"), "CC": str(slow)}
    argv = [sys.executable, "-m", "armdyn", "validate", PLANAR, "--samples", "2",
            "--backend", "c"]
    # As a shell starts it: SIGINT neither blocked nor ignored (a pytest worker's may be, and a
    # child inherits both).
    child = subprocess.Popen(argv, cwd=REPO, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, preexec_fn=_sigint_default)
    deadline = time.monotonic() + 300
    compilers = set()
    while not compilers and child.poll() is None and time.monotonic() < deadline:
        compilers = {pid for pid in _children(child.pid) if " -c " in (_running(pid) or "")}
        time.sleep(0.005)
    assert compilers, "the build ended before a compile job was seen"
    compilers |= _descendants(child.pid)
    masks = _signal_masks(child.pid)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    assert (child.returncode, err) == (130, "armdyn: interrupted\n"), (err, masks)
    assert not [_running(pid) for pid in compilers if _running(pid)]
    done = subprocess.run(argv, cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert (done.returncode, done.stderr) == (0, ""), done.stderr
    assert done.stdout.splitlines()[-1].startswith("PASS")
    # and the run after that loads the model from the cache: no compiler job at all
    again = subprocess.Popen(argv, cwd=REPO, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    jobs = set()
    while again.poll() is None:
        jobs |= {command for command in map(_running, _children(again.pid))
                 if command and " -c " in command}
        time.sleep(0.005)
    out, err = again.communicate(timeout=60)
    assert (again.returncode, err, jobs) == (0, "", set())
