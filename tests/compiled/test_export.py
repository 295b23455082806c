"""`armdyn export --lang c`: self-contained C99 that compiles alone and matches Pinocchio."""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest

from armdyn.checks.validate import PinocchioReference
from armdyn.cli import main
from armdyn.compiled.c_extension import find_c_compiler
from conftest import arm_of, random_states, urdf_path

pytestmark = pytest.mark.skipif(find_c_compiler() is None, reason="needs a C compiler")
RTOL = 1e-9


# Strict C99, or C++11 (g++ compiles a .c file as C++), every warning an error, only libm.
LANGUAGES = {"c99": lambda: [find_c_compiler(), "-std=c99"],
             "c++11": lambda: [shutil.which("g++"), "-std=c++11"]}


def _build(tmp_path, name, tip=None, language="c99"):
    argv = ["export", str(urdf_path(name)), "-o", str(tmp_path), "--name", "arm"]
    assert main(argv + (["--tip", tip] if tip else [])) == 0
    library = tmp_path / "libarm.so"
    if LANGUAGES[language]()[0] is None:
        pytest.skip(f"no {language} compiler")
    subprocess.run([*LANGUAGES[language](), "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-O1", "-shared", "-fPIC", str(tmp_path / "arm.c"), "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    return ctypes.CDLL(str(library))


def _call(function, n, *arrays, out_size):
    out = np.empty(out_size)
    pointer = ctypes.POINTER(ctypes.c_double)
    args = [np.ascontiguousarray(a, dtype=float).ctypes.data_as(pointer) for a in arrays]
    code = function(*args, out.ctypes.data_as(pointer))
    return out, code


@pytest.mark.parametrize("language", sorted(LANGUAGES))
@pytest.mark.parametrize("name, tip", [("ur5", None), ("panda", "panda_hand"),
                                       ("double_pendulum_continuous", None)])
def test_exported_c_matches_pinocchio(tmp_path, name, tip, language):
    """The exported functions, compiled as C99 or as C++, give Pinocchio's M, C, g, τ and
    forward dynamics."""
    library = _build(tmp_path, name, tip, language)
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


@pytest.mark.parametrize("name, tip", [("panda", "panda_hand"),
                                       ("double_pendulum_continuous", None)])
def test_header_carries_joint_names_limits_and_locked_joints(tmp_path, name, tip):
    """The library exports the joint names and URDF limits in coordinate order (infinite
    position limits for continuous joints); the header comment lists the locked joints."""
    library = _build(tmp_path, name, tip)
    chain = arm_of(name).chain
    n = chain.dof
    names = (ctypes.c_char_p * n).in_dll(library, "arm_joint_names")
    assert [value.decode() for value in names] == chain.joint_names
    for array, attribute, missing in [("arm_position_lower", "lower", -np.inf),
                                      ("arm_position_upper", "upper", np.inf),
                                      ("arm_velocity_limit", "velocity", np.inf),
                                      ("arm_effort_limit", "effort", np.inf)]:
        values = list((ctypes.c_double * n).in_dll(library, array))
        expected = [missing if getattr(j, attribute) is None else getattr(j, attribute)
                    for j in chain.joints]
        assert values == expected, array
    header = (tmp_path / "arm.h").read_text()
    for locked in chain.locked_joints:
        assert locked in header.split("Locked at 0")[1]


def test_header_records_xacro_arguments(tmp_path):
    """xacro arguments the URDF was made with are written into the header."""
    from armdyn.compiled.export import export_c

    header, _ = export_c(arm_of("planar_2r"), tmp_path, "arm", xacro_args={"payload": "2.5"})
    assert "xacro arguments: payload:=2.5" in header.read_text()


@pytest.mark.parametrize("language", sorted(LANGUAGES))
def test_exported_derivatives_match_pinocchio(tmp_path, language):
    """The exported derivative functions give Pinocchio's computeRNEADerivatives,
    computeABADerivatives and computeGeneralizedGravityDerivatives."""
    library = _build(tmp_path, "double_pendulum_continuous", None, language)
    arm = arm_of("double_pendulum_continuous")
    reference, n = PinocchioReference(arm), arm.dof
    pointer = ctypes.POINTER(ctypes.c_double)
    q, dq, ddq = random_states(arm, 4, seed=12)
    for s in range(q.shape[0]):
        tau = reference.evaluate(q[s], dq[s], ddq[s], np.zeros(n))["tau"]
        ref = reference.derivatives(q[s], dq[s], ddq[s], tau)
        for name, x, expected in [("tau_derivatives", ddq[s], ref["tau_derivatives"]),
                                  ("ddq_derivatives", tau, ref["ddq_derivatives"])]:
            blocks = [np.empty((n, n)) for _ in range(3)]
            inputs = [np.ascontiguousarray(a, dtype=float) for a in (q[s], dq[s], x)]
            getattr(library, f"arm_{name}")(*(a.ctypes.data_as(pointer) for a in inputs),
                                            *(b.ctypes.data_as(pointer) for b in blocks))
            for block, theirs in zip(blocks, expected):
                np.testing.assert_allclose(block, theirs, rtol=0,
                                           atol=RTOL * max(np.abs(theirs).max(), 1.0))
        dg, _ = _call(library.arm_g_derivative, n, q[s], out_size=n * n)
        Minv, code = _call(library.arm_Minv, n, q[s], out_size=n * n)
        assert code == 0
        np.testing.assert_allclose(dg.reshape(n, n), ref["g_derivative"], rtol=0, atol=RTOL)
        np.testing.assert_allclose(Minv.reshape(n, n), ref["Minv"], rtol=0,
                                   atol=RTOL * np.abs(ref["Minv"]).max())
