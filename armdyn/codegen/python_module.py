"""A model as a standalone Python module for JAX, PyTorch or CasADi.

The functions (every one a :class:`~armdyn.codegen.python_program.Kernel` printed by
:func:`~armdyn.codegen.python_program.function_text`, or a few lines composing them) go into
the target's template (``armdyn/codegen/templates/<target>_module.py``), whose marked regions
(``# armdyn: NAME`` to ``# armdyn: end``) receive the docstring, the constants and the
functions; nothing printed is read back.

* ``M(q)``, ``C(q, dq)``, ``g(q)``, ``tau(q, dq, ddq)``: the model's programs (JAX's M and
  τ of a serial chain without parameters: the recursion of
  :mod:`armdyn.codegen.python_recursion`);
* ``ddq(q, dq, tau)``: the articulated-body program when the derivation has one
  (:mod:`armdyn.symbolic.forward`), else M ddq = τ − τ(q, dq, 0) by the framework's solver;
* ``Minv(q)``: the framework's inverse of M;
* ``tau_derivatives(q, dq, ddq)``: ∂τ/∂q, ∂τ/∂dq, M; ``g_derivative(q)``: ∂g/∂q
  (:func:`armdyn.symbolic.derivatives.derivative_outputs`);
* ``ddq_derivatives(q, dq, tau)``: −M⁻¹ ∂τ/∂q and −M⁻¹ ∂τ/∂dq at the ddq solved, and M⁻¹;
* ``regressor(q, dq, ddq)``: Y with Y π = τ (a parametric model's with the geometry and
  gravity of ``p``);
* with ``frames=``: the frame functions of :mod:`armdyn.codegen.python_frames`.

A parametric model's functions take ``p`` last.
"""

from __future__ import annotations

import textwrap
from importlib import resources
from pathlib import Path

from armdyn._version import __version__
from armdyn.chain import Chain, refuse_floating, refuse_mimic
from armdyn.codegen.printer import number_text
from armdyn.codegen.python_program import Kernel, function_text, prepare, signature
from armdyn.codegen.python_recursion import function_texts, recursive, tables_text
from armdyn.codegen.targets import Target, target
from armdyn.description import JointTerms, ParameterMap, ParameterSpace

# The public functions, their arguments (without p) and their outputs' names.
FUNCTIONS = {
    "M": (("q",), ("M",)),
    "C": (("q", "dq"), ("C",)),
    "g": (("q",), ("g",)),
    "tau": (("q", "dq", "ddq"), ("tau",)),
    "ddq": (("q", "dq", "tau"), ("ddq",)),
    "Minv": (("q",), ("Minv",)),
    "tau_derivatives": (("q", "dq", "ddq"), ("dtau_dq", "dtau_ddq", "M")),
    "ddq_derivatives": (("q", "dq", "tau"), ("dddq_dq", "dddq_ddq", "Minv")),
    "g_derivative": (("q",), ("dg_dq",)),
    "regressor": (("q", "dq", "ddq"), ("Y",)),
}

_SHAPES = "shape batch + (n, n)"
_DOCS = {
    "M": f"Mass matrix M(q), {_SHAPES}, kg m^2 (revolute) / kg (prismatic).",
    "C": f"Christoffel Coriolis matrix C(q, dq), {_SHAPES}; C dq is the bias.",
    "g": "Generalised gravity g(q), shape batch + (n,), N m or N.",
    "tau": "Inverse dynamics tau = M ddq + C dq + g, shape batch + (n,).",
    "tau_derivatives": f"dtau/dq, dtau/ddq and dtau/dddq = M, each {_SHAPES}: entry (i, k) "
                       "is d tau_i / d x_k.",
    "g_derivative": f"dg/dq, {_SHAPES}.",
    "regressor": "Regressor Y(q, dq, ddq), shape batch + (n, w), with Y pi = tau (REGRESSOR "
                 "names pi's entries).",
    "_aba": "ddq by the articulated-body algorithm (no check that M is positive definite).",
    "_mass_bias": "M(q) and the bias tau(q, dq, 0).",
    "_dtau": "dtau/dq and dtau/ddq.",
}


def module_source(chain: Chain, lang: str, method: str = "fast",
                  space: ParameterSpace | None = None, parameters: ParameterMap | None = None,
                  joint_terms: JointTerms | None = None, title: str = "",
                  frames: tuple = ()) -> str:
    """The Python module of a chain's model for ``lang`` (``"jax"``, ``"torch"``, ``"casadi"``).

    Args:
        chain: the chain.
        lang: one of :data:`armdyn.codegen.targets.TARGETS`.
        method: the derivation (``"fast"`` or ``"christoffel"``).
        space, parameters: a parametric model's parameters (every function takes ``p`` last).
        joint_terms: armature and friction in M, τ, ddq and the derivatives; the regressor
            gets their columns.
        title: the docstring's first line (default: the robot and the framework).
        frames: links whose frame functions the module has (:mod:`armdyn.codegen.python_frames`;
            a parametric model's take ``p`` last, and it has no centre of mass).

    Raises:
        InputError: an unknown ``lang``.
        FrameNotFoundError: a frame that is not a link of the URDF.
    """
    target(lang)
    return PythonModel(chain, method, space, parameters, joint_terms, frames).source(lang,
                                                                                     title)


class PythonModel:
    """A chain's model derived once, its kernels' statements ready for any Python target.

    Args: as :func:`module_source`.
    """

    def __init__(self, chain: Chain, method: str = "fast", space: ParameterSpace | None = None,
                 parameters: ParameterMap | None = None, joint_terms: JointTerms | None = None,
                 frames: tuple = ()):
        # Deferred: SymEngine's derivations (about 65 ms to import), for generating only.
        from armdyn.codegen.python_frames import frame_kernels
        from armdyn.symbolic.equations import derive

        for refuse in (refuse_floating, refuse_mimic):
            refuse(chain, "the JAX, PyTorch and CasADi exports")
        self.chain, self.parameters, self.joint_terms = chain, parameters, joint_terms
        derivation = derive(chain, method, space, parameters or (), joint_terms=joint_terms)
        self.aba = derivation.forward is not None
        self.parametric = bool(derivation.parameters)
        kernels = _model_kernels(derivation)
        self.regressor = _regressor(chain, space, parameters, joint_terms, derivation)
        width = len(self.regressor.names)
        kernels.append((self.regressor, Kernel(
            "regressor", ("q", "dq", "ddq"),
            (("Y", (chain.dof, width), self.regressor.kernels["Y"]),), _DOCS["regressor"])))
        if self.parametric:
            kernels = [(source, Kernel(k.name, (*k.arguments, "p"), k.blocks, k.doc))
                       for source, k in kernels]
        self.frame_table: list = []
        if frames:
            framed, self.frame_table = frame_kernels(chain, list(frames), space,
                                                     parameters if self.parametric else None)
            kernels += framed
        self.kernels = kernels
        self.prepared = [prepare(source, k) for source, k in self.kernels]

    def source(self, lang: str, title: str = "", recursion: bool = True) -> str:
        """The module for ``lang`` (see :func:`module_source`).

        ``recursion=False``: M and τ printed as programs for JAX too (benchmarks/exports.py
        measures both).
        """
        # Deferred: SymEngine's frame programs (about 65 ms to import), for generating only.
        from armdyn.codegen.python_frames import frame_functions

        chosen = target(lang)
        recursion = recursion and recursive(self.chain, chosen, self.parametric)
        replaced = function_texts(_DOCS) if recursion else {}
        functions = [replaced.get(k.name) or function_text(source, k, chosen, prepared)
                     for (source, k), prepared in zip(self.kernels, self.prepared)]
        functions += _composed(chosen, self.parametric, self.aba)
        names = list(FUNCTIONS)
        if chosen.prefix:  # CasADi: the Functions of the printed bodies
            functions.append("\n".join(_casadi_function(name, self.parametric)
                                       for name in names) + "\n")
        if self.frame_table:
            functions.append(frame_functions(chosen, self.frame_table, bool(chosen.prefix),
                                             self.parametric))
        constants = _constants(self.chain, self.parameters, self.regressor)
        if recursion:
            constants += tables_text(self.chain, self.joint_terms)
        docstring = _docstring(self.chain, chosen, self.parameters, self.joint_terms, names,
                               title, self.aba, self.frame_table, self.parametric,
                               recursion)
        return _fill(_template(chosen), {"docstring": docstring, "constants": constants,
                                         "functions": "\n\n".join(functions)})


def _model_kernels(derivation) -> list:
    """``[(derivation, Kernel)]`` of M, C, g, τ, forward dynamics and the derivatives."""
    # Deferred: SymEngine (about 65 ms to import), for generating only.
    from armdyn.symbolic.derivatives import derivative_outputs, substituted

    n = derivation.chain.dof
    square, nn = (n, n), n * n
    flat_M = [derivation.M[i][j] for i in range(n) for j in range(n)]
    flat_C = [derivation.C[i][j] for i in range(n) for j in range(n)]
    kernels = [Kernel("M", ("q",), (("M", square, flat_M),), _DOCS["M"]),
               Kernel("C", ("q", "dq"), (("C", square, flat_C),), _DOCS["C"]),
               Kernel("g", ("q",), (("g", (n,), list(derivation.g)),), _DOCS["g"]),
               Kernel("tau", ("q", "dq", "ddq"), (("tau", (n,), list(derivation.tau)),),
                      _DOCS["tau"])]
    if derivation.forward is not None:
        kernels.append(Kernel("_aba", ("q", "dq", "tau"),
                              (("ddq", (n,), list(derivation.forward.ddq)),), _DOCS["_aba"]))
    else:
        bias = substituted(derivation.program, list(derivation.tau),
                           {a: 0 for a in derivation.ddq})
        kernels.append(Kernel("_mass_bias", ("q", "dq"),
                              (("M", square, flat_M), ("b", (n,), bias)), _DOCS["_mass_bias"]))
    outputs = derivative_outputs(derivation)
    kernels += [
        Kernel("tau_derivatives", ("q", "dq", "ddq"),
               tuple((name, square, outputs["dtauM"][k * nn:(k + 1) * nn])
                     for k, name in enumerate(("dtau_dq", "dtau_ddq", "M"))),
               _DOCS["tau_derivatives"]),
        Kernel("_dtau", ("q", "dq", "ddq"), (("dtau_dq", square, outputs["dtau"][:nn]),
                                             ("dtau_ddq", square, outputs["dtau"][nn:])),
               _DOCS["_dtau"]),
        Kernel("g_derivative", ("q",), (("dg_dq", square, outputs["dg"]),),
               _DOCS["g_derivative"])]
    return [(derivation, kernel) for kernel in kernels]


def _regressor(chain: Chain, space, parameters, joint_terms, derivation):
    """The regressor's program (a parametric model's: of the chain with its symbols ``p<k>``).

    The geometry and gravity of ``p`` are inputs; its columns are the URDF's bodies'
    parameters.
    """
    # Deferred: SymEngine (about 65 ms to import), for generating only.
    from armdyn.symbolic.parametric import parametric_chain, urdf_expressions
    from armdyn.symbolic.regressor import derive_regressor

    columns = joint_terms.kinds if joint_terms else ()
    if not derivation.parameters:
        return derive_regressor(chain, columns)
    symbols = list(derivation.parameters)
    model = parametric_chain(chain, space, urdf_expressions(parameters, symbols))
    regressor = derive_regressor(model, columns)
    regressor.chain, regressor.parameters = chain, symbols
    return regressor


def _composed(chosen: Target, parametric: bool, aba: bool) -> list[str]:
    """ddq, Minv and ddq_derivatives from the printed kernels and the template's solver."""
    f = chosen.prefix
    p = ", p" if parametric else ""

    def head(name, arguments, doc):
        return (f"def {f}{name}({signature((*arguments, *(('p',) if parametric else ())), chosen)}"
                f"):\n    \"\"\"{doc}\"\"\"\n")

    if aba:
        ddq = (head("ddq", ("q", "dq", "tau"), "Forward dynamics ddq = M^-1 (tau - C dq - g) by "
                    "the articulated-body algorithm, shape batch + (n,).")
               + f"    return {f}_aba(q, dq, tau{p})\n")
    else:
        ddq = (head("ddq", ("q", "dq", "tau"), "Forward dynamics ddq = M^-1 (tau - C dq - g) by "
                    f"{chosen.solver}, shape batch + (n,).")
               + "    q, dq, tau = _states(q=q, dq=dq, tau=tau)\n"
               + f"    mass, bias = {f}_mass_bias(q, dq{p})\n"
               + "    return _solve(mass, tau - bias)\n")
    inverse = (head("Minv", ("q",), "The inverse mass matrix M(q)^-1, shape batch + (n, n).")
               + f"    return _inverse({f}M(q{p}))\n")
    derivatives = (head("ddq_derivatives", ("q", "dq", "tau"),
                        "dddq/dq = -M^-1 dtau/dq, dddq/ddq = -M^-1 dtau/ddq (at the ddq of "
                        "forward dynamics) and dddq/dtau = M^-1, each shape batch + (n, n).")
                   + f"    acceleration = {f}ddq(q, dq, tau{p})\n"
                   + f"    dtau_dq, dtau_ddq = {f}_dtau(q, dq, acceleration{p})\n"
                   + f"    inverse = {f}Minv(q{p})\n"
                   + "    return (-_matmul(inverse, dtau_dq), -_matmul(inverse, dtau_ddq), "
                     "inverse)\n")
    return [ddq, inverse, derivatives]


def _casadi_function(name: str, parametric: bool) -> str:
    arguments, outputs = FUNCTIONS[name]
    inputs = (*arguments, "p") if parametric else arguments
    return f"{name} = _function({name!r}, _{name}, {inputs!r}, {outputs!r})"


def _template(chosen: Target) -> str:
    return (resources.files("armdyn.codegen") / "templates" / chosen.template).read_text()


def _fill(template: str, slots: dict[str, str]) -> str:
    """The template with each marked region replaced by its slot's text."""
    out, lines, filled = [], iter(template.splitlines(keepends=True)), set()
    for line in lines:
        if line.startswith("# armdyn: ") and line.strip() != "# armdyn: end":
            name = line.strip().removeprefix("# armdyn: ")
            for inner in lines:
                if inner.strip() == "# armdyn: end":
                    break
            text = slots[name]
            out.append(text if text.endswith("\n") else text + "\n")
            filled.add(name)
        else:
            out.append(line)
    missing = set(slots) - filled
    if missing:
        raise ValueError(f"template without the regions {sorted(missing)}")
    return "".join(out)


def _tuple(values) -> str:
    values = list(values)
    return "(" + "".join(f"{v}, " for v in values).rstrip(" ") + ")" if values else "()"


def _limit(value, missing: str) -> str:
    return missing if value is None else number_text(float(value))


_INFINITY, _MINUS_INFINITY = 'float("inf")', '-float("inf")'


def _constants(chain: Chain, parameters: ParameterMap | None, regressor) -> str:
    joints = chain.joints
    inputs = parameters.inputs if parameters else ()
    nominal = parameters.nominal if parameters else ()

    def limits(field, missing):
        return _tuple(_limit(getattr(j, field), missing) for j in joints)

    lines = [f"DOF = {chain.dof}",
             f"JOINT_NAMES: tuple = {_tuple(repr(j.name) for j in joints)}",
             f"JOINT_TYPES: tuple = {_tuple(repr(j.type) for j in joints)}",
             "# URDF limits (rad or m, rad/s or m/s, N m or N); inf where the URDF gives none.",
             f"POSITION_LOWER: tuple = {limits('lower', _MINUS_INFINITY)}",
             f"POSITION_UPPER: tuple = {limits('upper', _INFINITY)}",
             f"VELOCITY_LIMIT: tuple = {limits('velocity', _INFINITY)}",
             f"EFFORT_LIMIT: tuple = {limits('effort', _INFINITY)}",
             "# Gravity in the root link's frame, m/s^2.",
             f"GRAVITY: tuple = {_tuple(number_text(float(v)) for v in chain.gravity)}",
             f"PARAMETERS: tuple = {_tuple(repr(name) for name in inputs)}",
             f"NOMINAL: tuple = {_tuple(number_text(float(v)) for v in nominal)}"]
    lines.append(f"REGRESSOR: tuple = {_tuple(repr(name) for name in regressor.names)}")
    return "\n".join(lines) + "\n"


def _docstring(chain: Chain, chosen: Target, parameters: ParameterMap | None,
               joint_terms: JointTerms | None, names: list, title: str, aba: bool,
               frame_table: list, parametric: bool = False, recursion: bool = False) -> str:
    framework = {"jax": "JAX", "torch": "PyTorch", "casadi": "CasADi"}[chosen.name]
    lines = [title or f"{chain.robot_name}: dynamics for {framework}, written by armdyn "
             f"{__version__}.", "",
             f"From {Path(chain.source).name}, chain {chain.base} -> {chain.tip}, {chain.dof} "
             f"joints. Imports only {chosen.module}.", "",
             "Coordinates in this order (q in rad or m, dq in rad/s or m/s, ddq in rad/s^2 or "
             "m/s^2, tau in N m or N), with the URDF's limits (position; velocity; effort):"]
    for i, joint in enumerate(chain.joints):
        position = ("no position limits" if joint.lower is None or joint.upper is None
                    else f"{joint.lower:g} .. {joint.upper:g}")
        lines.append(f"    [{i}] {joint.name} ({joint.type}; {position}; velocity "
                     f"{_text(joint.velocity)}; effort {_text(joint.effort)})")
    gravity = ", ".join(f"{v:g}" for v in chain.gravity)
    lines += ["", f"Gravity ({gravity}) m/s^2 in the frame of the root link '{chain.root}'"
              + (" unless set by parameters." if parameters and any(
                  n.startswith("gravity.") for n in parameters.inputs) else ".")]
    if joint_terms:
        lines += ["", "Joint terms in the model: M + diag(Ia); tau + Ia ddq + fv dq + "
                  f"fc sign(dq) ({', '.join(joint_terms.kinds)})."]
    if parameters:
        lines += ["", f"Every function takes the parameters p (shape (k,) or batch + (k,), "
                  f"k = {len(parameters.inputs)}) last, in this order, with their nominal "
                  "values (PARAMETERS, NOMINAL):"]
        lines += [f"    p[{k}] {name} = {number_text(float(value))}"
                  for k, (name, value) in enumerate(zip(parameters.inputs, parameters.nominal))]
        if chosen.name != "casadi":
            lines.append("p=None stands for NOMINAL.")
    lines += ["", "Functions: " + ", ".join(names) + "."]
    lines += ["", _USAGE[chosen.name]]
    if recursion:
        lines += ["", "M, tau: the composite-rigid-body and recursive Newton-Euler algorithms, "
                  "one jax.lax.scan step per body of _BODIES (the other functions: the "
                  "model's straight-line programs)."]
    lines += ["", "ddq: " + ("the articulated-body algorithm (no check that M is positive "
                              "definite)." if aba else f"a solve of M ddq = tau - C dq - g by "
                              f"{chosen.solver}.")]
    lines.append("regressor: Y with Y pi = tau, pi's entries named by REGRESSOR (per body "
                 "about its joint frame's origin: m, m c, I in Pinocchio's order)"
                 + ("; p sets its geometry and gravity (pi holds the inertial parameters)."
                    if parameters else "."))
    if frame_table:
        frames = ", ".join(dict.fromkeys(name for name, *_ in frame_table))
        p = ", p=None" if parametric else ""
        lines += ["", f"Frames (FRAMES): {frames}. placement(q, frame{p}), jacobian(q, frame, "
                  f"reference{p}), velocity(q, dq, frame, reference{p}), acceleration(q, dq, "
                  f"ddq, frame, reference, classical=True{p}), jacobian_dot(q, dq, frame, "
                  f"reference{p}) with reference 'local_world_aligned' (default), 'world' or "
                  "'local' as Pinocchio's; "
                  + ("p (None: NOMINAL) moves them where it holds joint origins; no centre of "
                     "mass with parameters; " if parametric else
                     "com(q), com_jacobian(q) of the moving bodies; ")
                  + "frame_function(frame, kind, reference) gives one quantity's function"
                  + (" (of q, ..., p)." if parametric else ".")]
    body = "\n".join(line if line.startswith("    ") else textwrap.fill(line, 92)
                     for line in lines).replace("\\", "\\\\").replace('"', '\\"')
    return f'"""{body}\n"""\n'


def _text(value) -> str:
    return "none" if value is None else f"{value:g}"


_USAGE = {
    "jax": "Pure functions of jax arrays with any leading batch dimensions (q of shape (..., "
           "n)); jit, vmap, grad and jacfwd work through each. Enable float64 with "
           "jax.config.update('jax_enable_x64', True) before use: without it JAX computes in "
           "float32; float32 inputs compute in float32 either way. Every state must have the "
           "same shape and dtype (no broadcasting; a ValueError says which).",
    "torch": "Functions of tensors with any leading batch dimensions (q of shape (..., n)), "
             "on the inputs' device, with autograd through every output. float32 inputs "
             "compute in float32. Every state must have the same shape and dtype (no "
             "broadcasting; a ValueError says which).",
    "casadi": "casadi.Function objects (SX) with named inputs and outputs (column vectors of "
              "n entries; f.name_in(), f.name_out()), for Opti, nlpsol and acados; "
              "f.map(N) evaluates N states given as the columns of (n, N) matrices. Fast calls "
              "from Python: FastCall(f, inputs, outputs) evaluates f on arrays in place "
              "(about 0.2 us of CasADi per call, where f(q) costs some 20 us converting "
              "arrays), compiled(f) the same Function evaluated as machine code (CasADi's "
              "jit with gcc).",
}
