"""`armdyn export --lang c`: self-contained C99 that compiles alone and matches Pinocchio."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import armdyn
from armdyn.checks.reference import joint_id
from armdyn.checks.validate import PinocchioReference
from armdyn.cli import main
from armdyn.compiled.c_extension import find_c_compiler
from conftest import REPO, arm_of, random_states, urdf_path

pytestmark = pytest.mark.skipif(find_c_compiler() is None, reason="needs a C compiler")
RTOL = 1e-9


# Strict C99, or C++11 (g++ compiles a .c file as C++), every warning an error, only libm.
LANGUAGES = {"c99": lambda: [find_c_compiler(), "-std=c99"],
             "c++11": lambda: [shutil.which("g++"), "-std=c++11"]}
# Each robot's export in C99, and in C++ on UR5 and the double pendulum: the printer and the
# language are the same for every arm (Panda's export took 6.4 s of g++ more).
EXPORTS = [pytest.param(name, tip, language, id=f"{name}-{tip}-{language}")
           for language in sorted(LANGUAGES)
           for name, tip in [("ur5", None), ("panda", "panda_hand"),
                             ("double_pendulum_continuous", None)]
           if language == "c99" or name != "panda"]


def _build(tmp_path, name, tip=None, language="c99", parameters=None):
    _export(tmp_path, name, tip, parameters)
    return _compile(tmp_path, language)


def _export(folder, name, tip=None, parameters=None):
    """``armdyn export URDF -o folder --name arm``: arm.h and arm.c in ``folder``."""
    argv = ["export", str(urdf_path(name)), "-o", str(folder), "--name", "arm"]
    argv += ["--parameters", ",".join(parameters)] if parameters else []
    assert main(argv + (["--tip", tip] if tip else [])) == 0


def _compile(folder, language):
    """arm.c of ``folder`` compiled alone as ``language``, every warning an error, loaded."""
    library = folder / f"libarm-{language}.so"
    if LANGUAGES[language]()[0] is None:
        pytest.skip(f"no {language} compiler")
    subprocess.run([*LANGUAGES[language](), "-pedantic", "-Wall", "-Wextra", "-Werror",
                    "-O1", "-shared", "-fPIC", str(folder / "arm.c"), "-o", str(library),
                    "-lm"], check=True, capture_output=True, text=True)
    return ctypes.CDLL(str(library))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """``exported(name, tip, language)`` -> (library, folder): each robot's default export
    (derivatives and regressors included) made once, and compiled once per language, for the
    tests that only read it (an export and a build of a 7-DoF arm take seconds each)."""
    folders, libraries = {}, {}

    def get(name, tip=None, language="c99"):
        if (name, tip) not in folders:
            folder = tmp_path_factory.mktemp(f"export-{name}")
            _export(folder, name, tip)
            folders[name, tip] = folder
        folder = folders[name, tip]
        if (name, tip, language) not in libraries:
            libraries[name, tip, language] = _compile(folder, language)
        return libraries[name, tip, language], folder

    return get


def _call(function, n, *arrays, out_size):
    out = np.empty(out_size)
    pointer = ctypes.POINTER(ctypes.c_double)
    args = [np.ascontiguousarray(a, dtype=float).ctypes.data_as(pointer) for a in arrays]
    code = function(*args, out.ctypes.data_as(pointer))
    return out, code


@pytest.mark.parametrize("name, tip, language", EXPORTS)
def test_exported_c_matches_pinocchio(exported, name, tip, language):
    """The exported functions, compiled as C99 or as C++, give Pinocchio's M, C, g, τ and
    forward dynamics."""
    library, _ = exported(name, tip, language)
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
def test_header_carries_joint_names_limits_and_locked_joints(exported, name, tip):
    """The library exports the joint names and URDF limits in coordinate order (infinite
    position limits for continuous joints); the header comment lists the locked joints."""
    library, folder = exported(name, tip)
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
    header = (folder / "arm.h").read_text()
    for locked in chain.locked_joints:
        assert locked in header.split("Locked at 0")[1]


def test_header_records_xacro_arguments(tmp_path):
    """xacro arguments the URDF was made with are written into the header."""
    from armdyn.compiled.export import export_c

    header, _ = export_c(arm_of("planar_2r"), tmp_path, "arm", xacro_args={"payload": "2.5"})
    assert "xacro arguments: payload:=2.5" in header.read_text()


@pytest.mark.parametrize("language", sorted(LANGUAGES))
def test_exported_derivatives_match_pinocchio(exported, language):
    """The exported derivative functions give Pinocchio's computeRNEADerivatives,
    computeABADerivatives and computeGeneralizedGravityDerivatives."""
    library, _ = exported("double_pendulum_continuous", None, language)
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


def test_parametric_header_says_which_entries_of_p_are_gravity(tmp_path):
    """Gravity chosen as parameters is p[...], not the URDF's fixed (0, 0, -9.81)."""
    assert main(["export", str(urdf_path("planar_2r")), "-o", str(tmp_path), "--parameters",
                 "link2.mass,gravity.*"]) == 0
    header = " ".join((tmp_path / "planar_2r.h").read_text().replace(" * ", " ").split())
    assert "Gravity (0, 0, -9.81) m/s^2" not in header
    assert "gravity.x = p[1], gravity.y = p[2], gravity.z = p[3]" in header


def _exported_derivatives(library, n, q, dq, ddq, tau, p) -> dict:
    """The four exported derivative functions at one state, p before the results."""
    pointer = ctypes.POINTER(ctypes.c_double)

    def call(name, inputs, blocks):
        arrays = [np.ascontiguousarray(a, dtype=float) for a in inputs]
        outs = [np.empty((n, n)) for _ in range(blocks)]
        getattr(library, f"arm_{name}")(*(a.ctypes.data_as(pointer) for a in arrays),
                                        *(o.ctypes.data_as(pointer) for o in outs))
        return tuple(outs) if blocks > 1 else outs[0]

    return {"tau_derivatives": call("tau_derivatives", (q, dq, ddq, p), 3),
            "ddq_derivatives": call("ddq_derivatives", (q, dq, tau, p), 3),
            "g_derivative": call("g_derivative", (q, p), 1), "Minv": call("Minv", (q, p), 1)}


def _derivative_error(library, arm, reference, p, seed) -> float:
    """The largest relative error of the exported derivatives against ``reference``."""
    n, worst = arm.dof, 0.0
    q, dq, ddq = random_states(arm, 3, seed=seed)
    for s in range(q.shape[0]):
        tau = reference.evaluate(q[s], dq[s], ddq[s], np.zeros(n))["tau"]
        expected = reference.derivatives(q[s], dq[s], ddq[s], tau)
        ours = _exported_derivatives(library, n, q[s], dq[s], ddq[s], tau, p)
        for name, value in ours.items():
            theirs = expected[name] if isinstance(value, tuple) else (expected[name],)
            for mine, block in zip(value if isinstance(value, tuple) else (value,), theirs):
                scale = max(np.abs(block).max(), 1.0)
                worst = max(worst, np.abs(mine - block).max() / scale)
    return worst


@pytest.mark.parametrize("language", sorted(LANGUAGES))
def test_exported_parametric_derivatives_match_pinocchio(tmp_path, language):
    """A parametric export's derivative functions take p: at random physical parameter sets
    they give Pinocchio's on the URDF with those values written in; another set's p does
    not."""
    from armdyn.checks.parametric import parameter_references

    parameters = ["*.mass", "joint2.origin.z"]
    library = _build(tmp_path, "design_arm", None, language, parameters)
    arm = arm_of("design_arm")
    references, values = parameter_references(arm, parameters, sets=3, seed=7)
    for k in (1, 2):
        assert _derivative_error(library, arm, references[k], values[k], seed=k) <= RTOL, k
    assert _derivative_error(library, arm, references[1], values[2], seed=0) > 1e-6


def _in_armdyn_order(reference, arm, matrix) -> np.ndarray:
    """Pinocchio's 10-column blocks (rows of Y: its velocity order) in armdyn's joint order."""
    matrix = np.atleast_2d(matrix)
    if len(matrix) > 1:  # Y, not an energy row
        matrix = matrix[reference.v_index]
    first = [10 * (joint_id(reference.model, name, arm.source) - 1) for name in arm.joint_names]
    return np.hstack([matrix[:, k:k + 10] for k in first])


@pytest.mark.parametrize("name, tip, language", EXPORTS)
def test_exported_regressors_match_pinocchio(exported, name, tip, language):
    """<name>_regressor is computeJointTorqueRegressor, <name>_kinetic_energy_regressor
    computeKineticEnergyRegressor; the potential one is armdyn's (checked against Pinocchio's
    in the root link's frame by tests/compiled/test_energy_regressors.py)."""
    library, _ = exported(name, tip, language)
    arm = arm_of(name)
    reference, n, dyn = PinocchioReference(arm), arm.dof, arm.dynamics()
    pin, model, data = reference.pin, reference.model, reference.data
    pi, _ = arm.inertial_parameters()
    q, dq, ddq = random_states(arm, 6, seed=13)
    for s in range(q.shape[0]):
        Y, _ = _call(library.arm_regressor, n, q[s], dq[s], ddq[s], out_size=10 * n * n)
        y_T, _ = _call(library.arm_kinetic_energy_regressor, n, q[s], dq[s], out_size=10 * n)
        y_V, _ = _call(library.arm_potential_energy_regressor, n, q[s], out_size=10 * n)
        pq, pv, pa = reference.to_q(q[s]), reference.to_v(dq[s]), reference.to_v(ddq[s])
        for ours, theirs in [
                (Y.reshape(n, 10 * n), pin.computeJointTorqueRegressor(model, data, pq, pv, pa)),
                (y_T[None], pin.computeKineticEnergyRegressor(model, data, pq, pv)[None])]:
            theirs = _in_armdyn_order(reference, arm, theirs)
            np.testing.assert_allclose(ours, theirs, rtol=0,
                                       atol=1e-12 * max(np.abs(theirs).max(), 1.0))
        tau = reference.tau(q[s], dq[s], ddq[s])
        np.testing.assert_allclose(Y.reshape(n, 10 * n) @ pi, tau, rtol=0,
                                   atol=1e-12 * max(np.abs(tau).max(), 1.0))
        np.testing.assert_allclose(y_V, dyn.potential_energy_regressor(q[s]), rtol=0,
                                   atol=1e-12 * max(np.abs(y_V).max(), 1.0))


def test_unwritable_output_is_refused_before_the_derivation(tmp_path, monkeypatch):
    """A <name>.c that is a folder fails at once, in one line, without deriving the model."""
    import armdyn.symbolic.equations as equations

    (tmp_path / "arm.c").mkdir()
    derived = []
    monkeypatch.setattr(equations, "derive", lambda *a, **k: derived.append(a))
    from armdyn.compiled.export import export_c
    from armdyn.errors import UsageError

    with pytest.raises(UsageError, match=r"^/.*arm\.c: is a folder; give the path") as caught:
        export_c(arm_of("planar_2r"), tmp_path, "arm")
    assert derived == [] and "\n" not in str(caught.value)
    assert not (tmp_path / "arm.h").exists()


MIXED = str(REPO / "tests" / "data" / "mixed_joints.urdf")


def test_exported_joint_terms_match_pinocchio(tmp_path, capsys):
    """export --joint-terms armature,viscous,coulomb --joint-terms-file (what armdyn identify
    writes): M, τ, ddq and their derivatives carry them, as Pinocchio with model.armature and
    the friction added; the header lists the values (issue 24, item 5)."""
    terms_file = tmp_path / "mixed.joint_terms.toml"
    terms_file.write_text('format = "armdyn.joint_terms/1"\nurdf = "m.urdf"\n\n[armature]\n'
                          '"j1" = 0.05\n"j2" = 0.4\n"j3" = 0.02\n"j4" = 0.01\n')
    out = tmp_path / "out"
    assert main(["export", MIXED, "--tip", "l4", "-o", str(out), "--name", "arm",
                 "--joint-terms", "armature,viscous,coulomb", "--joint-terms-file",
                 str(terms_file)]) == 0
    assert capsys.readouterr().err == ""
    header = (out / "arm.h").read_text()
    assert " *   armature Ia (kg m^2 or kg): j1 0.05, j2 0.4, j3 0.02, j4 0.01\n" in header
    assert " *   viscous friction fv (N m s/rad or N s/m): j1 0.7, j2 2.0, j3 0.0, j4 0.0\n" \
        in header and "<dynamics>" not in header
    library = _compile(out, "c99")
    arm = armdyn.load_urdf(MIXED, tip="l4", joint_terms_file=terms_file)
    reference = PinocchioReference(arm, joint_terms=arm.joint_terms("armature,viscous,coulomb"))
    n = arm.dof
    pointer = ctypes.POINTER(ctypes.c_double)
    q, dq, ddq = random_states(arm, 5, seed=13)
    for s in range(q.shape[0]):
        ref = reference.evaluate(q[s], dq[s], ddq[s])
        M, _ = _call(library.arm_M, n, q[s], out_size=n * n)
        tau, _ = _call(library.arm_tau, n, q[s], dq[s], ddq[s], out_size=n)
        acc, code = _call(library.arm_ddq, n, q[s], dq[s], ref["tau"], out_size=n)
        assert code == 0
        derivatives = reference.derivatives(q[s], dq[s], ddq[s], ref["tau"])
        for label, ours, theirs in [("M", M.reshape(n, n), ref["M"]), ("tau", tau, ref["tau"]),
                                    ("ddq", acc, ddq[s])]:
            np.testing.assert_allclose(ours, theirs, rtol=0,
                                       atol=RTOL * max(np.abs(theirs).max(), 1.0),
                                       err_msg=f"{label} state {s}")
        for name, x in [("tau_derivatives", ddq[s]), ("ddq_derivatives", ref["tau"])]:
            blocks = [np.empty((n, n)) for _ in range(3)]
            inputs = [np.ascontiguousarray(a, dtype=float) for a in (q[s], dq[s], x)]
            getattr(library, f"arm_{name}")(*(a.ctypes.data_as(pointer) for a in inputs),
                                            *(b.ctypes.data_as(pointer) for b in blocks))
            for block, theirs in zip(blocks, derivatives[name]):
                np.testing.assert_allclose(block, theirs, rtol=0,
                                           atol=RTOL * max(np.abs(theirs).max(), 1.0),
                                           err_msg=f"{name} state {s}")


def test_export_says_what_it_leaves_out(tmp_path, capsys):
    """Without --joint-terms, the URDF's <dynamics> and an armature file beside the URDF (as
    armdyn identify -o writes it) are not silently dropped: a header note and warnings."""
    urdf = tmp_path / "identified.urdf"
    urdf.write_text(Path(MIXED).read_text())
    (tmp_path / "identified.joint_terms.toml").write_text(
        'format = "armdyn.joint_terms/1"\nurdf = "identified.urdf"\n\n[armature]\n"j1" = 0.1\n')
    assert main(["export", str(urdf), "--tip", "l4", "-o", str(tmp_path / "out"), "--name",
                 "arm"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("armdyn: warning: ") for line in err), err
    assert "identified.joint_terms.toml beside the URDF holds armature this export leaves " \
           "out; add --joint-terms armature,viscous,coulomb --joint-terms-file" in err[0]
    assert "(damping on j1, j2; friction on j1) is not in this rigid-body model; add it with " \
           "--joint-terms viscous,coulomb" in err[1]
    header = (tmp_path / "out" / "arm.h").read_text()
    assert " * note: the URDF's <dynamics> (damping on j1, j2; friction on j1)" in header
