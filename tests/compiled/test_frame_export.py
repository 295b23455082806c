"""armdyn export --frames: the frames' C99 functions, compiled and called, against Pinocchio."""

from __future__ import annotations

import ctypes
import subprocess

import numpy as np
import pinocchio as pin
import pytest

from armdyn.checks.reference import frame_id, root_frame_reference
from armdyn.cli import main
from armdyn.compiled.c_extension import find_c_compiler
from conftest import arm_of, random_states, urdf_path

pytestmark = pytest.mark.skipif(find_c_compiler() is None, reason="no C compiler")


def test_exported_frames_against_pinocchio(tmp_path, capsys):
    """The exported placement, Jacobian and classical acceleration of UR5's tool0 (and of
    world, fixed) compile as strict C99 and equal Pinocchio's at random states."""
    assert main(["export", str(urdf_path("ur5")), "-o", str(tmp_path), "--frames",
                 "tool0,world"]) == 0
    assert "ur5_frames.c" in capsys.readouterr().out
    library = tmp_path / "libframes.so"
    subprocess.run([find_c_compiler(), "-std=c99", "-pedantic", "-Werror", "-Wall", "-O1",
                    "-fPIC", "-shared", str(tmp_path / "ur5_frames.c"), "-o", str(library),
                    "-lm"], check=True, capture_output=True)
    functions = ctypes.CDLL(str(library))
    arm = arm_of("ur5")
    ref = root_frame_reference(arm)
    model, data = ref.model, ref.data
    pointer = ctypes.POINTER(ctypes.c_double)

    def call(function, *arrays, size):
        out = np.empty(size)
        function(*(a.ctypes.data_as(pointer) for a in (*arrays, out)))
        return out

    Q, DQ, DDQ = (x[-3:] for x in random_states(arm, 3, 31))
    for s in range(3):
        q, dq, ddq = (np.ascontiguousarray(x[s]) for x in (Q, DQ, DDQ))
        qp = ref.to_q(q)
        pin.forwardKinematics(model, data, qp, ref.to_v(dq), ref.to_v(ddq))
        pin.updateFramePlacements(model, data)
        i = frame_id(model, "tool0")
        np.testing.assert_allclose(call(functions.ur5_tool0_placement, q, size=16).reshape(4, 4),
                                   data.oMf[i].homogeneous, rtol=0, atol=1e-12)
        J = pin.computeFrameJacobian(model, data, qp, i, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(call(functions.ur5_tool0_jacobian, q, size=36).reshape(6, 6),
                                   np.asarray(J)[:, ref.v_index], rtol=0, atol=1e-12)
        pin.forwardKinematics(model, data, qp, ref.to_v(dq), ref.to_v(ddq))
        expected = pin.getFrameClassicalAcceleration(model, data, i, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(call(functions.ur5_tool0_acceleration, q, dq, ddq, size=6),
                                   expected.vector, rtol=0, atol=1e-11)
        np.testing.assert_array_equal(call(functions.ur5_world_placement, q, size=16),
                                      np.eye(4).ravel())


def test_unknown_frame_exits_2_before_writing(tmp_path, capsys):
    """An unknown frame is one line naming the closest, exit 2, and nothing is written."""
    assert main(["export", str(urdf_path("ur5")), "-o", str(tmp_path / "out"), "--frames",
                 "tool0,tool"]) == 2
    error = capsys.readouterr().err.strip()
    assert "closest: tool0" in error and "\n" not in error
    assert not (tmp_path / "out").exists()
