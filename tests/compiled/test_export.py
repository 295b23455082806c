"""`armdyn export --lang c`: self-contained C99 that compiles alone and matches Pinocchio."""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest

from armdyn.cli import main
from armdyn.compiled.c_extension import find_c_compiler
from armdyn.checks.validate import PinocchioReference
from conftest import arm_of, random_states, urdf_path

pytestmark = pytest.mark.skipif(find_c_compiler() is None, reason="needs a C compiler")
RTOL = 1e-9


def _build(tmp_path, name, tip=None):
    argv = ["export", str(urdf_path(name)), "-o", str(tmp_path), "--name", "arm"]
    assert main(argv + (["--tip", tip] if tip else [])) == 0
    library = tmp_path / "libarm.so"
    # Strict C99, every warning an error, nothing but libm.
    subprocess.run([find_c_compiler(), "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-O1", "-shared", "-fPIC", str(tmp_path / "arm.c"), "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    return ctypes.CDLL(str(library))


def _call(function, n, *arrays, out_size):
    out = np.empty(out_size)
    pointer = ctypes.POINTER(ctypes.c_double)
    args = [np.ascontiguousarray(a, dtype=float).ctypes.data_as(pointer) for a in arrays]
    code = function(*args, out.ctypes.data_as(pointer))
    return out, code


@pytest.mark.parametrize("name, tip", [("ur5", None), ("panda", "panda_hand"),
                                       ("double_pendulum_continuous", None)])
def test_exported_c_matches_pinocchio(tmp_path, name, tip):
    """The exported functions give Pinocchio's M, C, g, τ and forward dynamics."""
    library = _build(tmp_path, name, tip)
    library.arm_ddq.restype = ctypes.c_int
    arm = arm_of(name)
    reference = PinocchioReference(arm)
    n = arm.dof
    q, dq, ddq = random_states(arm, 10, seed=11)
    for s in range(q.shape[0]):
        tau_ref = reference.evaluate(q[s], dq[s], ddq[s], np.zeros(n))["tau"]
        ref = reference.evaluate(q[s], dq[s], ddq[s], tau_ref)
        M, _ = _call(library.arm_M, n, q[s], out_size=n * n)
        C, _ = _call(library.arm_C, n, q[s], dq[s], out_size=n * n)
        g, _ = _call(library.arm_g, n, q[s], out_size=n)
        tau, _ = _call(library.arm_tau, n, q[s], dq[s], ddq[s], out_size=n)
        acc, code = _call(library.arm_ddq, n, q[s], dq[s], tau_ref, out_size=n)
        assert code == 0
        for label, ours, theirs in [("M", M.reshape(n, n), ref["M"]),
                                    ("C", C.reshape(n, n), ref["C"]), ("g", g, ref["g"]),
                                    ("tau", tau, ref["tau"]), ("ddq", acc, ref["ddq"])]:
            scale = max(np.abs(theirs).max(), 1.0)
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=RTOL * scale,
                                       err_msg=f"{name} {label} state {s}")


def test_header_documents_joint_order(tmp_path):
    """The header names the joints in coordinate order, with units and the DOF macro."""
    assert main(["export", str(urdf_path("design_arm")), "-o", str(tmp_path)]) == 0
    header = (tmp_path / "design_arm.h").read_text()
    assert "#define DESIGN_ARM_DOF 6" in header
    assert header.index("[0] joint1") < header.index("[5] joint6")
    assert "rad" in header and "N m" in header
    assert shutil.which("nm") is None or "design_arm_kernel" not in subprocess.run(
        ["nm", "-g", "--defined-only", str(_compile_object(tmp_path))], capture_output=True,
        text=True).stdout  # the kernels stay private: only the five functions are exported


def _compile_object(folder):
    target = folder / "design_arm.o"
    subprocess.run([find_c_compiler(), "-std=c99", "-c", str(folder / "design_arm.c"), "-o",
                    str(target)], check=True)
    return target
