"""The compiled model as self-contained C for embedding in a controller (``armdyn export``).

The source compiles as C99 and as C++ (``restrict``, a C99 keyword, is defined away for C++);
the header also carries the joints' names and URDF limits as arrays.

The source needs nothing beyond libm. It holds the same kernels as the compiled
Python backend (method ``fast``: M = Σ m Jvᵀ Jv + Jωᵀ R I Rᵀ Jω regrouped by
composite bodies, g = ∂V/∂q, the Christoffel C and τ through the Jacobians' time
derivatives, forward dynamics by Cholesky).
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from armdyn._files import check_output, write_output
from armdyn._version import __version__
from armdyn.chain import Chain, refuse_floating
from armdyn.description import JointTerms, ParameterMap
from armdyn.errors import ArmdynWarning, UsageError

# Public functions of the exported C, with what they compute.
PUBLIC_API = """\
/* M(q): mass matrix, row-major n x n. */
void {p}M(const double q[{n}], double M[{nn}]);
/* C(q, dq): Christoffel Coriolis matrix, row-major n x n; C(q, dq) dq is the bias. */
void {p}C(const double q[{n}], const double dq[{n}], double C[{nn}]);
/* g(q): generalised gravity. */
void {p}g(const double q[{n}], double g[{n}]);
/* tau = M(q) ddq + C(q, dq) dq + g(q): inverse dynamics. */
void {p}tau(const double q[{n}], const double dq[{n}], const double ddq[{n}], double tau[{n}]);
/* ddq = M(q)^-1 (tau - C(q, dq) dq - g(q)): forward dynamics. Returns 0, or 1 when M is
   not positive definite (no result written). */
int {p}ddq(const double q[{n}], const double dq[{n}], const double tau[{n}], double ddq[{n}]);

/* The joints in coordinate order, with their URDF limits: position (rad or m; -INFINITY and
   INFINITY for continuous joints), velocity (rad/s or m/s) and effort (N m or N), INFINITY
   where the URDF gives none. */
extern const char *const {p}joint_names[{n}];
extern const double {p}position_lower[{n}], {p}position_upper[{n}];
extern const double {p}velocity_limit[{n}], {p}effort_limit[{n}];
"""

# The derivative functions (entry (i, k) of each n x n matrix is d out_i / d x_k).
DERIVATIVE_API = """
/* Derivatives of inverse dynamics: dtau/dq, dtau/ddq and dtau/dddq = M(q). */
void {p}tau_derivatives(const double q[{n}], const double dq[{n}], const double ddq[{n}],
                        {pp}double dtau_dq[{nn}], double dtau_ddq[{nn}], double M[{nn}]);
/* Derivatives of forward dynamics at ddq = ddq(q, dq, tau): dddq/dq = -M^-1 dtau/dq,
   dddq/ddq = -M^-1 dtau/ddq and dddq/dtau = M^-1. Returns 0, or 1 when M is not positive
   definite (no result written). */
int {p}ddq_derivatives(const double q[{n}], const double dq[{n}], const double tau[{n}],
                       {pp}double dddq_dq[{nn}], double dddq_ddq[{nn}], double Minv[{nn}]);
/* dg/dq: derivative of generalised gravity. */
void {p}g_derivative(const double q[{n}], {pp}double dg_dq[{nn}]);
/* M(q)^-1. Returns 0, or 1 when M is not positive definite (no result written). */
int {p}Minv(const double q[{n}], {pp}double Minv[{nn}]);
"""
# The regressors, linear in the inertial parameters pi (10 per body about its joint frame's
# origin: m, m cx, m cy, m cz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz, Pinocchio's order).
REGRESSOR_API = """
/* Y(q, dq, ddq), row-major n x 10n, with Y pi = tau (rigid bodies, the URDF's gravity). */
void {p}regressor(const double q[{n}], const double dq[{n}], const double ddq[{n}],
                  double Y[{ny}]);
/* y_T(q, dq) with y_T pi = T = dq^T M(q) dq / 2. */
void {p}kinetic_energy_regressor(const double q[{n}], const double dq[{n}], double y_T[{w}]);
/* y_V(q) with y_V pi = V = -sum m g0^T c (c in the root link's frame). */
void {p}potential_energy_regressor(const double q[{n}], double y_V[{w}]);
"""

REGRESSOR_BODIES = """
void {p}regressor(const double q[{n}], const double dq[{n}], const double ddq[{n}],
                  double Y[{ny}]) {{
    {k}regressor_Y(q, dq, ddq, Y);
}}
void {p}kinetic_energy_regressor(const double q[{n}], const double dq[{n}], double y_T[{w}]) {{
    double all[2 * {w}];
    {k}energy_Y(q, dq, dq, all);
    for (int i = 0; i < {w}; ++i) y_T[i] = all[i];
}}
void {p}potential_energy_regressor(const double q[{n}], double y_V[{w}]) {{
    double all[2 * {w}];
    {k}energy_Y(q, q, q, all);
    for (int i = 0; i < {w}; ++i) y_V[i] = all[{w} + i];
}}
"""

PUBLIC_BODIES = """
void {p}M(const double q[{n}], double M[{nn}]) {{ {k}M(q, q, q, M); }}
void {p}C(const double q[{n}], const double dq[{n}], double C[{nn}]) {{ {k}C(q, dq, q, C); }}
void {p}g(const double q[{n}], double g[{n}]) {{ {k}g(q, q, q, g); }}
void {p}tau(const double q[{n}], const double dq[{n}], const double ddq[{n}], double tau[{n}]) {{
    {k}tau(q, dq, ddq, tau);
}}
int {p}ddq(const double q[{n}], const double dq[{n}], const double tau[{n}], double ddq[{n}]) {{
    return {k}ddq(q, dq, tau, ddq);
}}
"""

# {d}: the derivative kernels' prefix; {pp}, {e}: a parametric model's p and prepared set.
DERIVATIVE_BODIES = """
static void {d}split(const double *all, double *a, double *b, double *c) {{
    for (int i = 0; i < {nn}; ++i) {{
        a[i] = all[i]; b[i] = all[{nn} + i]; c[i] = all[2 * {nn} + i];
    }}
}}
void {p}tau_derivatives(const double q[{n}], const double dq[{n}], const double ddq[{n}],
                        {pp}double dtau_dq[{nn}], double dtau_ddq[{nn}], double M[{nn}]) {{
    double all[3 * {nn}];{prepare}
    {d}tau_derivatives(q, dq, ddq, {e}all);
    {d}split(all, dtau_dq, dtau_ddq, M);
}}
int {p}ddq_derivatives(const double q[{n}], const double dq[{n}], const double tau[{n}],
                       {pp}double dddq_dq[{nn}], double dddq_ddq[{nn}], double Minv[{nn}]) {{
    double all[3 * {nn}];{prepare}
    if ({d}ddq_derivatives(q, dq, tau, {e}all)) return 1;
    {d}split(all, dddq_dq, dddq_ddq, Minv);
    return 0;
}}
void {p}g_derivative(const double q[{n}], {pp}double dg_dq[{nn}]) {{{prepare}
    {d}g_derivative(q, q, q, {e}dg_dq);
}}
int {p}Minv(const double q[{n}], {pp}double Minv[{nn}]) {{{prepare}
    return {d}Minv(q, q, q, {e}Minv);
}}
"""


# A parametric model's functions take its parameters p (in the order of
# <prefix>parameter_names, nominal values <prefix>parameter_nominal) before the result.
PARAMETER_API = """
/* The parameters p every function takes, in order, with their nominal values. */
extern const char *const {p}parameter_names[{k}];
extern const double {p}parameter_nominal[{k}];
"""
_OUTPUT = re.compile(r"(?<!const )double (M|C|g|tau|ddq)\[")
_KERNEL_CALL = re.compile(r"((?:return )?)(\w+kernel_)(\w+\([^()]*?), (M|C|g|tau|ddq)\);")


def parametric_api(text: str, count: int, prepared: int = 0) -> str:
    """The public prototypes (or bodies) with ``const double p[count]`` before the result.

    In the bodies, the kernels are called with the parameters prepared (``prepared`` values,
    :class:`~armdyn.compiled.c_source.ParameterPlan`).
    """
    text = _OUTPUT.sub(lambda m: f"const double p[{count}], double {m.group(1)}[", text)
    return _KERNEL_CALL.sub(
        lambda m: (f"double e[{prepared}]; {m.group(2)}prepare(p, e); "
                   f"{m.group(1)}{m.group(2)}{m.group(3)}, e, {m.group(4)});"), text)


def parameter_data(parameters: ParameterMap, prefix: str) -> str:
    """The arrays of parameter names and nominal values."""
    names = ", ".join(_c_string(name) for name in parameters.inputs)
    values = ", ".join(_number_text(v) for v in parameters.nominal)
    k = len(parameters.inputs)
    return (f"const char *const {prefix}parameter_names[{k}] = {{{names}}};\n"
            f"const double {prefix}parameter_nominal[{k}] = {{{values}}};\n")


# C99's restrict is no C++ keyword: the source compiles as either language.
CPLUSPLUS_RESTRICT = """\
#ifdef __cplusplus
#define restrict
#endif
"""


def identifier(text: str) -> str:
    """A C identifier made of ``text`` (robot names may hold '-', '.', spaces)."""
    name = re.sub(r"\W", "_", text).strip("_").lower() or "arm"
    return name if not name[0].isdigit() else f"arm_{name}"


def _comment_safe(text: str) -> str:
    """Text that cannot end a C comment early."""
    return text.replace("*/", "* /")


def header_comment(model: Any, xacro_args: dict | None = None,
                   parameters: ParameterMap | None = None,
                   joint_terms: JointTerms | None = None, notes: Sequence[str] = ()) -> str:
    """The comment opening both files: origin, joint order and limits, units, gravity.

    ``parameters``: a parametric model's :class:`~armdyn.urdf.parameter_map.ParameterMap`,
    which says which entries of p set gravity, if any. ``joint_terms``: the armature and
    friction in the model, listed per joint; ``notes``: lines on what the model leaves out.
    """
    chain = _chain(model)
    digest = getattr(model, "urdf_sha256", None)
    lines = [f"{chain.robot_name}: dynamics generated by armdyn {__version__}",
             f"from {Path(chain.source).name}" + (f" (sha256 {digest})," if digest else ","),
             f"chain {chain.base} -> {chain.tip}, {chain.dof} joints."]
    if xacro_args:
        lines.append("xacro arguments: " + " ".join(f"{k}:={v}" for k, v in xacro_args.items()))
    lines += ["", "Coordinates, in this order (q in rad for revolute/continuous, m for prismatic;",
              "dq in rad/s or m/s, ddq in rad/s^2 or m/s^2; tau in N m or N), with the URDF's",
              "position limits:"]
    for i, joint in enumerate(chain.joints):
        limits = ("" if joint.lower is None or joint.upper is None else
                  f", {_number_text(joint.lower)} .. {_number_text(joint.upper)}")
        lines.append(f"  [{i}] {joint.name} ({joint.type}{limits})")
    if chain.locked_joints:
        lines += ["", "Locked at 0 (actuated joints off the chain): " + ", ".join(
            chain.locked_joints) + "."]
    if joint_terms:
        lines += ["", _joint_terms_text(chain, joint_terms)]
    lines += [*(["", *notes] if notes else []), "", _gravity_text(chain, parameters),
              "Matrices are row-major. Needs only <math.h> (link with -lm). C99 or C++."]
    return _comment_safe("\n".join(lines))


_JOINT_TERM_TEXT = {"armature": "armature Ia (kg m^2 or kg)",
                    "viscous": "viscous friction fv (N m s/rad or N s/m)",
                    "coulomb": "Coulomb friction fc (N m or N)"}


def _joint_terms_text(chain: Chain, terms: JointTerms) -> str:
    """The joint terms of the model, per joint, and where they enter."""
    lines = ["Joint terms in the model: M + diag(Ia); tau + Ia ddq + fv dq + fc sign(dq),",
             "sign(0) = 0 (ddq and the derivatives likewise; the regressors are of the rigid",
             "bodies only):"]
    for kind in terms.kinds:
        values = ", ".join(f"{joint.name} {_number_text(value)}"
                           for joint, value in zip(chain.joints, getattr(terms, kind)))
        lines.append(f"  {_JOINT_TERM_TEXT[kind]}: {values}")
    return "\n".join(lines)


def _left_out(model: Any, terms: JointTerms | None, hint: dict | None = None) -> list[str]:
    """Lines on the URDF's <dynamics> and the joint-terms file's armature the model leaves out.

    ``hint``: how to add each (``{"friction": ..., "armature": ...}``), in the caller's words.
    """
    if isinstance(model, Chain):
        return []
    hint = {**_HINT, **(hint or {})}
    notes = []
    note = model.left_out_note(terms, hint["friction"])  # the Arm reads its URDF's <dynamics>
    if note:
        notes.append(note)
    armature = getattr(model, "file_joint_terms", {}).get("armature")
    if armature and any(armature) and (terms is None or terms.armature is None):
        notes.append("note: the armature of the joint-terms file loaded with the URDF is not "
                     f"in this model; add it with {hint['armature']}")
    return notes


_HINT = {"friction": 'joint_terms="viscous,coulomb"', "armature": 'joint_terms="armature"'}


def _gravity_text(chain: Chain, parameters: ParameterMap | None = None) -> str:
    """Gravity in the root link's frame: the URDF's, or the entries of p that set it."""
    gravity = ", ".join(f"{v:g}" for v in chain.gravity)
    fixed = f"Gravity ({gravity}) m/s^2 in the frame of the root link '{chain.root}'."
    if parameters is None:
        return fixed
    if parameters.expressions:
        set_by = [f"{name} = {text}" for name, text in parameters.expressions
                  if name.startswith("gravity.")]
    else:
        set_by = [f"{name} = p[{k}]" for k, name in enumerate(parameters.inputs)
                  if name.startswith("gravity.")]
    if not set_by:
        return fixed
    return (f"Gravity in m/s^2 in the frame of the root link '{chain.root}' from the "
            f"parameters: {', '.join(set_by)} (nominal ({gravity})); the other components "
            "as given.")


def _number_text(value: float) -> str:
    return repr(float(value))


def _c_double(value: float | None, missing: str) -> str:
    return missing if value is None else repr(float(value))


def _c_string(text: str) -> str:
    """A C string literal of ``text`` (UTF-8; quotes, backslashes, controls escaped)."""
    escaped = "".join(chr(b) if 32 <= b < 127 and b not in (34, 92) else f"\\{b:03o}"
                      for b in text.encode())
    return f'"{escaped}"'


def joint_data(chain: Chain, prefix: str) -> str:
    """C definitions of the header's joint arrays (names and URDF limits)."""
    joints = chain.joints
    rows = {"position_lower": [_c_double(j.lower, "-INFINITY") for j in joints],
            "position_upper": [_c_double(j.upper, "INFINITY") for j in joints],
            "velocity_limit": [_c_double(j.velocity, "INFINITY") for j in joints],
            "effort_limit": [_c_double(j.effort, "INFINITY") for j in joints]}
    lines = [f"const char *const {prefix}joint_names[{chain.dof}] = "
             f"{{{', '.join(_c_string(j.name) for j in joints)}}};"]
    lines += [f"const double {prefix}{name}[{chain.dof}] = {{{', '.join(values)}}};"
              for name, values in rows.items()]
    return "\n".join(lines) + "\n"


def _chain(model: Any) -> Chain:
    """The chain of an :class:`~armdyn.arm.Arm` (which also knows its URDF), or a chain."""
    return model if isinstance(model, Chain) else model.chain


def regressor_source(chain: Chain, internal: str) -> str:
    """The static kernels ``<internal>regressor_Y`` (Y) and ``<internal>energy_Y`` ([y_T, y_V])."""
    # Deferred: SymEngine (about 65 ms), which only exporting needs.
    from armdyn.compiled.c_source import c_source
    from armdyn.symbolic.energy import derive_energy_regressors
    from armdyn.symbolic.regressor import derive_regressor

    return "".join(c_source(program, prefix=f"{internal}{kind}_",  # type: ignore[arg-type]
                            storage="static ")  # a RegressorProgram prints like equations
                   .replace("#include <math.h>\n", "", 1)
                   for kind, program in (("regressor", derive_regressor(chain)),
                                         ("energy", derive_energy_regressors(chain))))


def derivative_functions(derivation: Any, fields: dict, kernels: str, count: int) -> str:
    """The static derivative kernels (named ``<kernels>...``) and the four public functions.

    A parametric model's (``count`` parameters) prepare p with ``<kernels>prepare``, the
    derivative kernels' own prepared set, apart from the model kernels'.
    """
    # Deferred: both import SymEngine (about 65 ms), which only exporting needs.
    from armdyn.compiled.c_source import prepared_size
    from armdyn.compiled.derivative_source import c_derivative_source
    from armdyn.symbolic.derivatives import derivative_outputs

    source = c_derivative_source(derivation, derivative_outputs(derivation, fused=True), kernels,
                                 "static ").replace("#include <math.h>\n", "", 1)
    extra = {"d": kernels, "pp": "", "e": "", "prepare": ""}
    if count:
        size = max(prepared_size(source), 1)
        extra.update(pp=f"const double p[{count}], ", e="e, ",
                     prepare=f"\n    double e[{size}]; {kernels}prepare(p, e);")
    return source + DERIVATIVE_BODIES.format(**fields, **extra)


def export_c(model: Any, folder: str | Path, name: str | None = None,
             xacro_args: dict | None = None, parameters: Any = None,
             derivatives: bool = True, regressors: bool = True,
             joint_terms: Any = None, hint: dict | None = None) -> tuple[Path, Path]:
    """Write ``<name>.h`` and ``<name>.c`` into ``folder``; returns their paths.

    Args:
        model: an :class:`~armdyn.arm.Arm` (its URDF's sha256 goes into the header) or a
            :class:`~armdyn.chain.Chain`.
        folder: made if missing.
        name: file and function prefix (default: the robot name, as a C identifier).
        xacro_args: the ``.xacro`` arguments the URDF was made with, recorded in the header.
        parameters: what ``arm.dynamics(parameters=...)`` takes (an Arm only): every function
            then takes ``const double p[k]`` before its result, and the header declares
            ``<name>_parameter_names`` and ``<name>_parameter_nominal``.
        derivatives: also export ``tau_derivatives``, ``ddq_derivatives``, ``g_derivative``
            and ``Minv`` (:mod:`armdyn.compiled.derivative_source`), a parametric model's
            with ``const double p[k]`` before the results as well.
        regressors: also export ``regressor`` (Y, n × 10 n), ``kinetic_energy_regressor``
            and ``potential_energy_regressor`` (10 n each), linear in the inertial parameters
            of :meth:`armdyn.Arm.inertial_parameters`; not for a parametric model.
        joint_terms: armature and friction in M, τ, ddq and the derivatives, as
            ``arm.dynamics(joint_terms=...)`` takes them (a
            :class:`~armdyn.urdf.joint_terms.JointTerms` for a Chain), listed in the header.
            The URDF's ``<dynamics>`` values, or the armature of the joint-terms file loaded
            with the arm, that the model leaves out are said in the header and warned about
            (:class:`~armdyn.errors.ArmdynWarning`).
        hint: how to add what is left out, ``{"friction": ..., "armature": ...}`` (default
            the ``joint_terms=`` to give), in the caller's words.

    Raises:
        UsageError: the folder cannot be made or the files written.
        InputError: a bad joint term.
    """
    # Deferred: both import SymEngine (about 65 ms), which only exporting needs.
    from armdyn.compiled.c_source import c_source, prepared_size
    from armdyn.symbolic.equations import derive

    chain = _chain(model)
    refuse_floating(chain, "export_c")
    name = identifier(name or chain.robot_name)
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"folder={str(folder)!r}: cannot make that folder ({exc.strerror})"
                         ) from exc
    header_path, source_path = folder / f"{name}.h", folder / f"{name}.c"
    for path in (header_path, source_path):  # now, not after the derivation's seconds
        check_output(path, "")
    n = chain.dof
    prefix, internal = f"{name}_", f"{name}_kernel_"
    fields = {"p": prefix, "k": internal, "n": n, "nn": n * n, "w": 10 * n, "ny": 10 * n * n}
    chosen = model.parameter_map(parameters) if parameters else None
    if isinstance(model, Chain):
        terms = joint_terms or None
    else:
        terms = model.joint_terms(joint_terms) or None
    notes = _left_out(model, terms, hint)
    for note in notes:
        warnings.warn(f"{Path(chain.source).name}: {note.removeprefix('note: ')}",
                      ArmdynWarning, stacklevel=2)
    comment = header_comment(model, xacro_args, chosen, terms, notes)
    api, bodies = PUBLIC_API.format(**fields), PUBLIC_BODIES.format(**fields)
    defines = f"#define {name.upper()}_DOF {n}\n"
    regressors = regressors and not chosen
    if regressors:
        api += REGRESSOR_API.format(**fields)
    k = len(chosen.inputs) if chosen else 0
    if chosen:
        api = parametric_api(api, k)
        defines += f"#define {name.upper()}_PARAMETERS {k}\n"
    if derivatives:
        api += DERIVATIVE_API.format(**fields, pp=f"const double p[{k}], " if k else "")
    if chosen:
        api += PARAMETER_API.format(p=prefix, k=k)
    guard = f"{name.upper()}_DYNAMICS_H"
    header = ("/*\n" + "\n".join(f" * {line}".rstrip() for line in comment.splitlines())
              + "\n */\n"
              f"#ifndef {guard}\n#define {guard}\n\n{defines}\n"
              "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n" + api
              + "\n#ifdef __cplusplus\n}\n#endif\n\n#endif\n")
    derivation = (derive(chain, "fast", model.parameter_space, chosen, joint_terms=terms)
                  if chosen else derive(chain, "fast", joint_terms=terms))
    source = c_source(derivation, header_comment=comment, prefix=internal, storage="static ")
    if chosen:  # after the kernels: they say how many values the prepared set has
        bodies = parametric_api(PUBLIC_BODIES.format(**fields), k, prepared_size(source))
    source = source.replace("#include <math.h>\n", f'#include <math.h>\n#include "{name}.h"\n'
                            + CPLUSPLUS_RESTRICT, 1)
    source += bodies
    if derivatives:
        source += derivative_functions(derivation, fields, f"{name}_derivative_", k)
    if regressors:
        source += regressor_source(chain, internal) + REGRESSOR_BODIES.format(**fields)
    source += "\n" + joint_data(chain, prefix)
    if chosen:
        source += parameter_data(chosen, prefix)
    write_output(header_path, header, "")
    write_output(source_path, source, "")
    return header_path, source_path
