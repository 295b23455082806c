"""The C export of a free flyer, compiled (C99 and C++, every warning an error) and called.

Against Pinocchio's own free-flyer model (``buildModelFromUrdf(path, JointModelFreeFlyer())``)
on solo12 of example-robot-data and on a random floating tree, at random states with unit
quaternions: M, C, g, nle, τ, forward dynamics and the regressor of q (nq = n + 7) and v
(nv = n + 6); the state map is the C text the extension compiles (``templates/free_flyer.c``),
not a copy.
"""

from __future__ import annotations

import ctypes
import functools
import shutil
import subprocess

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.checks.reference import PinocchioReference
from armdyn.cli import main
from armdyn.codegen.extension_source import FREE_FLYER_HEADER, ExtensionConfig, ExtensionSource
from armdyn.codegen.template import template_bytes
from armdyn.compiled.c_extension import find_c_compiler
from armdyn.errors import ArmdynWarning, InputError
from conftest import urdf_path
from trees.random_trees import random_tree

pytestmark = pytest.mark.skipif(find_c_compiler() is None, reason="needs a C compiler")
# Both sides are exact in double precision; forward dynamics carries M's condition number.
RTOL = 1e-10
LANGUAGES = {"c99": lambda: [find_c_compiler(), "-std=c99"],
             "c++11": lambda: [shutil.which("g++"), "-std=c++11", "-x", "c++"]}
BASE = ('<link name="base"><inertial><origin xyz="0.02 -0.01 0.03" rpy="0.4 -0.2 0.7"/>'
        '<mass value="2.5"/><inertia ixx="0.02" ixy="0.002" ixz="-0.001" iyy="0.03" '
        'iyz="0.001" izz="0.04"/></inertial></link>')


@functools.lru_cache(maxsize=None)  # solo12's export compiled once per language (~5 s each)
def _compile(folder, language):
    library = folder / f"libarm-{language}.so"
    if LANGUAGES[language]()[0] is None:
        pytest.skip(f"no {language} compiler")
    subprocess.run([*LANGUAGES[language](), "-pedantic", "-Wall", "-Wextra", "-Werror", "-O1",
                    "-shared", "-fPIC", str(folder / "arm.c"), "-o", str(library), "-lm"],
                   check=True, capture_output=True, text=True)
    return ctypes.CDLL(str(library))


@pytest.fixture(scope="module")
def solo(tmp_path_factory):
    """``armdyn export solo12.urdf --root-joint free-flyer``: the folder and the arm."""
    folder = tmp_path_factory.mktemp("solo-export")
    assert main(["export", str(urdf_path("solo12")), "--root-joint", "free-flyer", "-o",
                 str(folder), "--name", "arm"]) == 0
    return folder, armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")


def _call(function, *arrays, out_size):
    out = np.full(out_size, 7.0)
    pointer = ctypes.POINTER(ctypes.c_double)
    args = [np.ascontiguousarray(a, dtype=float).ctypes.data_as(pointer) for a in arrays]
    function.restype = ctypes.c_int
    return out, function(*args, out.ctypes.data_as(pointer))


def _states(arm, count, seed):
    """armdyn's states (q of nq with a unit quaternion, v, a of nv) and Pinocchio's q."""
    rng = np.random.default_rng(seed)
    reference = PinocchioReference(arm)
    for _ in range(count):
        quaternion = rng.normal(size=4)
        q = np.concatenate([rng.uniform(-1, 1, 3), quaternion / np.linalg.norm(quaternion),
                            rng.uniform(-2, 2, arm.dof)])
        yield q, rng.normal(size=arm.nv), rng.normal(size=arm.nv), reference.to_q(q)


def _check_against_pinocchio(library, arm, urdf, count=6, seed=0, regressor=True):
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    data = model.createData()
    nv = arm.nv
    for s, (q, v, a, qp) in enumerate(_states(arm, count, seed)):
        M = np.triu(pin.crba(model, data, qp))
        M = M + np.triu(M, 1).T
        tau = pin.rnea(model, data, qp, v, a)
        expected = {"M": M, "C": pin.computeCoriolisMatrix(model, data, qp, v),
                    "g": pin.computeGeneralizedGravity(model, data, qp),
                    "nle": pin.nonLinearEffects(model, data, qp, v), "tau": tau,
                    "ddq": pin.aba(model, data, qp, v, tau)}
        inputs = {"M": (q,), "C": (q, v), "g": (q,), "nle": (q, v), "tau": (q, v, a),
                  "ddq": (q, v, tau)}
        for name, theirs in expected.items():
            ours, code = _call(getattr(library, f"arm_{name}"), *inputs[name],
                               out_size=theirs.size)
            assert code == 0, (name, s)
            scale = max(float(np.abs(theirs).max()), 1.0)
            np.testing.assert_allclose(ours.reshape(theirs.shape), theirs, rtol=0,
                                       atol=RTOL * scale, err_msg=f"{name} state {s}")
        assert theirs.shape == (nv,)
        if regressor:  # Y (nv x 10 (n + 1)): the base body's columns first
            theirs = pin.computeJointTorqueRegressor(model, data, qp, v, a)
            ours, code = _call(library.arm_regressor, q, v, a, out_size=theirs.size)
            assert code == 0 and theirs.shape == (nv, 10 * (arm.dof + 1))
            scale = max(float(np.abs(theirs).max()), 1.0)
            np.testing.assert_allclose(ours.reshape(theirs.shape), theirs, rtol=0,
                                       atol=RTOL * scale, err_msg=f"Y state {s}")


@pytest.mark.parametrize("language", sorted(LANGUAGES))
def test_exported_free_flyer_matches_pinocchio(solo, language):
    """solo12's M, C, g, nle, τ, ddq and the regressor Y of q (19) and v (18), compiled as
    C99 or as C++."""
    folder, arm = solo
    _check_against_pinocchio(_compile(folder, language), arm, urdf_path("solo12"))


def test_a_quaternion_not_of_unit_length_is_refused_in_c(solo):
    """Each function returns 2 and writes nothing when |quaternion| is not 1 (never
    normalised), as FloatingDynamics refuses it."""
    folder, arm = solo
    library = _compile(folder, "c99")
    q, v, a, _ = next(_states(arm, 1, 3))
    q[3:7] *= 1.01
    for name, inputs, size in (("M", (q,), arm.nv ** 2), ("C", (q, v), arm.nv ** 2),
                               ("g", (q,), arm.nv), ("nle", (q, v), arm.nv),
                               ("tau", (q, v, a), arm.nv), ("ddq", (q, v, a), arm.nv)):
        out, code = _call(getattr(library, f"arm_{name}"), *inputs, out_size=size)
        assert code == 2 and np.all(out == 7.0), name
    with pytest.raises(InputError, match="has norm"):
        arm.dynamics().M(q)


def test_the_header_documents_the_free_flyer(solo):
    """Sizes as macros, Pinocchio's order of q and v, the joints at q[7 + i], world gravity."""
    folder, _ = solo
    header = (folder / "arm.h").read_text()
    for text in ("#define ARM_DOF 12", "#define ARM_NQ 19", "#define ARM_NV 18",
                 "#define ARM_QUATERNION_TOL 1e-09", "JointModelFreeFlyer",
                 "q = [x, y, z, qx, qy, qz, qw, joints]", "v = [vx, vy, vz, wx, wy, wz, dq]",
                 "(q[7 + i], v[6 + i]", "[0] FL_HAA (revolute", "in the world's frame",
                 "int arm_ddq(const double q[19], const double v[18], const double tau[18], "
                 "double a[18]);", "int arm_regressor(const double q[19], const double "
                 "v[18], const double a[18], double Y[2340]);",
                 "derivatives and energy regressors of a floating base are not"):
        assert text in header, text


def test_the_state_map_is_the_extensions_text(solo):
    """The export pastes templates/free_flyer.c as written, and the extension module of a
    free flyer includes the same file: one text, not two."""
    folder, _ = solo
    shared = template_bytes("free_flyer.c").decode()
    assert shared in (folder / "arm.c").read_text()
    source = ExtensionSource(ExtensionConfig("m", 18, free_flyer=True))
    assert source.headers[FREE_FLYER_HEADER] == shared
    assert FREE_FLYER_HEADER not in ExtensionSource(ExtensionConfig("m", 18)).headers
    wrapper = template_bytes("wrapper.c").decode()
    assert f'#include "{FREE_FLYER_HEADER}"' in wrapper
    assert "static int ff_configuration(" not in wrapper and "static int ff_compute(" in shared


def test_a_random_floating_tree_exports(tmp_path):
    """A random tree (continuous joints: their angle in q, as armdyn's q) on a free flyer."""
    urdf = tmp_path / "tree.urdf"
    urdf.write_text(random_tree(6, 3, 4).replace('<link name="base"/>', BASE))
    arm = armdyn.load_urdf(urdf, root_joint="free-flyer")
    armdyn.export_c(arm, tmp_path, "arm", derivatives=False, regressors=False)
    library = _compile(tmp_path, "c99")
    assert not hasattr(library, "arm_regressor")
    _check_against_pinocchio(library, arm, urdf, count=4, seed=5, regressor=False)


def test_what_a_floating_export_refuses_or_leaves_out(tmp_path):
    """A planar base, parameters and joint terms: one line each; the derivatives and energy
    regressors the default asks for: a warning (and the header's note)."""
    planar = armdyn.load_urdf(urdf_path("solo12"), root_joint="planar")
    with pytest.raises(InputError, match=r"^export_c: not modelled for a planar base yet"):
        armdyn.export_c(planar, tmp_path)
    floating = armdyn.load_urdf(urdf_path("solo12"), root_joint="free-flyer")
    with pytest.raises(InputError, match=r"^export_c: parameters of a floating base are not "
                       r"exported yet"):
        armdyn.export_c(floating, tmp_path, parameters=["base_link.mass"])
    with pytest.raises(InputError, match=r"^export_c: joint terms of a floating base"):
        armdyn.export_c(floating, tmp_path, joint_terms="viscous")
    with pytest.warns(ArmdynWarning, match=r"solo12.urdf: the derivatives and energy regressors "
                      r"of a floating base are not exported yet"):
        armdyn.export_c(floating, tmp_path, "solo")
