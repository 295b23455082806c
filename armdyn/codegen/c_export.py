"""The self-contained C99 export as text: ``<name>.h`` and ``<name>.c`` from one configuration.

The kernels come from :mod:`armdyn.codegen.c_source` and
:mod:`armdyn.codegen.derivative_source` (``static``, named ``<name>_kernel_...`` and
``<name>_derivative_...``); the public functions, their prototypes and the header's frame are
the templates ``export*.h`` and ``export*.c``, filled from an :class:`ExportConfig` and from
the kernels' own :class:`~armdyn.codegen.c_source.CSource` (the prepared parameters' size).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from armdyn.chain import Chain
from armdyn.codegen.c_source import CTarget, c_program_source
from armdyn.codegen.derivative_source import c_derivative_program
from armdyn.codegen.template import render, template_bytes
from armdyn.description import ParameterMap
from armdyn.symbolic.derivatives import derivative_outputs
from armdyn.symbolic.energy import derive_energy_regressors
from armdyn.symbolic.equations import EquationsOfMotion
from armdyn.symbolic.regressor import derive_regressor

__all__ = ["ExportConfig", "comment_block", "export_header", "export_source",
           "free_flyer_header", "free_flyer_source", "identifier", "joint_data",
           "parameter_data"]


def identifier(text: str) -> str:
    """A C identifier made of ``text`` (robot names may hold '-', '.', spaces)."""
    name = re.sub(r"\W", "_", text).strip("_").lower() or "arm"
    return name if not name[0].isdigit() else f"arm_{name}"


@dataclass(frozen=True)
class ExportConfig:
    """One export's names and contents.

    Attributes:
        name: file and function prefix (a C identifier, :func:`identifier`).
        dof: joints (n).
        parameters: a parametric model's parameters (k; every function takes ``p[k]``), or 0.
        derivatives: with ``tau_derivatives``, ``ddq_derivatives``, ``g_derivative``, ``Minv``.
        regressors: with ``regressor`` and the energy regressors (never parametric).
    """

    name: str
    dof: int
    parameters: int = 0
    derivatives: bool = True
    regressors: bool = True

    @property
    def prefix(self) -> str:
        """Of the public functions and arrays."""
        return f"{self.name}_"

    @property
    def kernels(self) -> CTarget:
        """The model's kernels: private to the file."""
        return CTarget(f"{self.name}_kernel_", "static ")

    @property
    def derivative_kernels(self) -> CTarget:
        """The derivative kernels: private, apart from the model's (own prepared set)."""
        return CTarget(f"{self.name}_derivative_", "static ")

    def fields(self) -> dict[str, object]:
        """The fields every export template shares."""
        n = self.dof
        k = self.parameters
        return {"p": self.prefix, "k": self.kernels.prefix, "n": n, "nn": n * n, "w": 10 * n,
                "ny": 10 * n * n, "pp": f"const double p[{k}], " if k else ""}


def comment_block(text: str) -> str:
    """``text`` as a C comment of `` * `` lines (a ``*/`` in it cannot end the comment)."""
    safe = text.replace("*/", "* /")
    return "/*\n" + "\n".join(f" * {line}".rstrip() for line in safe.splitlines()) + "\n */"


def export_header(config: ExportConfig, comment: str) -> str:
    """``<name>.h``: the prototypes of every exported function and array."""
    fields = config.fields()
    api = render("export_api.h", **fields)
    defines = f"#define {config.name.upper()}_DOF {config.dof}\n"
    if config.regressors and not config.parameters:
        api += render("export_regressor_api.h", **fields)
    if config.parameters:
        defines += f"#define {config.name.upper()}_PARAMETERS {config.parameters}\n"
    if config.derivatives:
        api += render("export_derivative_api.h", **fields)
    if config.parameters:
        api += render("export_parameter_api.h", p=config.prefix, k=config.parameters)
    return render("export.h", comment=comment_block(comment),
                  guard=f"{config.name.upper()}_DYNAMICS_H", defines=defines, api=api)


def export_source(config: ExportConfig, comment: str, derivation: EquationsOfMotion,
                  chain: Chain, parameters: ParameterMap | None = None) -> str:
    """``<name>.c``: the kernels of ``derivation`` and the public functions on them.

    ``chain``: for the joint arrays and the regressors (derived here from it);
    ``parameters``: a parametric model's, for the arrays of names and nominal values.
    """
    kernels = c_program_source(derivation, config.kernels)
    functions = render("export_bodies.c", **config.fields(),
                       **_prepared_fields(config.kernels, kernels.prepared))
    if config.derivatives:
        functions += _derivative_functions(config, derivation)
    if config.regressors and not config.parameters:
        functions += _regressor_kernels(config, chain)
        functions += render("export_regressor_bodies.c", **config.fields())
    source = render("export.c", comment=comment_block(comment), name=config.name,
                    kernels=kernels.body, functions=functions)
    source += joint_data(chain, config.prefix)
    if parameters is not None:
        source += parameter_data(parameters, config.prefix)
    return source


def _free_flyer_fields(config: ExportConfig) -> dict[str, object]:
    """The free flyer's template fields: ``config.dof`` is the virtual chain's (nv = n + 6)."""
    nv = config.dof
    w = 10 * (nv - 5)  # the base body's ten parameters, then each body's
    return {"p": config.prefix, "P": f"{config.name.upper()}_", "k": config.kernels.prefix,
            "n": nv - 6, "nq": nv + 1, "nv": nv, "nvnv": nv * nv, "w": w, "wv": 10 * nv,
            "ny": nv * w}


def free_flyer_header(config: ExportConfig, comment: str, tolerance: float) -> str:
    """``<name>.h`` of a free flyer: its functions of q (nq) and v (nv), Pinocchio's order.

    ``config``: of the virtual chain (``dof`` = nv); ``tolerance``: of the quaternion's norm.
    """
    fields = _free_flyer_fields(config)
    upper = config.name.upper()
    defines = (f"#define {upper}_DOF {fields['n']}\n#define {upper}_NQ {fields['nq']}\n"
               f"#define {upper}_NV {fields['nv']}\n"
               f"#define {upper}_QUATERNION_TOL {tolerance!r}\n")
    api = render("export_free_flyer_api.h", **fields)
    if config.regressors:
        api += render("export_free_flyer_regressor_api.h", **fields)
    return render("export.h", comment=comment_block(comment),
                  guard=f"{upper}_DYNAMICS_H", defines=defines, api=api)


def free_flyer_source(config: ExportConfig, comment: str, derivation: EquationsOfMotion,
                      chain: Chain) -> str:
    """``<name>.c`` of a free flyer: kernels, the shared state map, the public functions.

    The virtual chain's kernels (``derivation``), the state map ``templates/free_flyer.c``
    (the text the CPython extension includes, pasted as written) and the public functions on
    them; ``chain``: the floating chain (its joints' arrays, its gravity).
    """
    # g of the virtual chain (no gravity) is never called when τ has a kernel of its own
    omit = ("g",) if not derivation.tau_from_terms else ()
    kernels = c_program_source(derivation, config.kernels, omit)
    gravity = ", ".join(number_text(value) for value in chain.gravity)
    fields = _free_flyer_fields(config)
    functions = render("export_free_flyer_bodies.c", **fields, gravity=gravity,
                       free_flyer=template_bytes("free_flyer.c").decode())
    if config.regressors:  # the torque regressor (not the energy regressors yet)
        program = derive_regressor(derivation.chain)
        functions += "\n" + c_program_source(program, CTarget(
            f"{config.kernels.prefix}regressor_", "static ")).body
        functions += render("export_free_flyer_regressor_bodies.c", **fields)
    source = render("export.c", comment=comment_block(comment), name=config.name,
                    kernels=kernels.body, functions=functions)
    return source + joint_data(chain, config.prefix)


def _prepared_fields(target: CTarget, prepared: int) -> dict[str, str]:
    """The fields of a function that prepares p before it calls its kernel (0: it does not)."""
    if not prepared:
        return {"prepare": "", "e": ""}
    return {"prepare": f"double e[{prepared}]; {target.prefix}prepare(p, e); ", "e": "e, "}


def _derivative_functions(config: ExportConfig, derivation: EquationsOfMotion) -> str:
    """The static derivative kernels and the four public functions."""
    target = config.derivative_kernels
    source = c_derivative_program(derivation, derivative_outputs(derivation, fused=True), target)
    extra = {"d": target.prefix, "prepare": "", "e": ""}
    if source.prepared:
        extra.update(prepare=f"\n    double e[{source.prepared}]; {target.prefix}prepare(p, e);",
                     e="e, ")
    return "\n" + source.body + render("export_derivative_bodies.c", **config.fields(), **extra)


def _regressor_kernels(config: ExportConfig, chain: Chain) -> str:
    """The static kernels ``<kernel prefix>regressor_Y`` (Y) and ``..._energy_Y`` ([y_T, y_V])."""
    internal = config.kernels.prefix
    programs = (("regressor", derive_regressor(chain)), ("energy", derive_energy_regressors(chain)))
    return "".join("\n" + c_program_source(program, CTarget(f"{internal}{kind}_", "static ")).body
                   for kind, program in programs)


def number_text(value: float) -> str:
    """A double as the shortest text that reads back as it."""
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


def parameter_data(parameters: ParameterMap, prefix: str) -> str:
    """The arrays of parameter names and nominal values."""
    names = ", ".join(_c_string(name) for name in parameters.inputs)
    values = ", ".join(number_text(v) for v in parameters.nominal)
    k = len(parameters.inputs)
    return (f"const char *const {prefix}parameter_names[{k}] = {{{names}}};\n"
            f"const double {prefix}parameter_nominal[{k}] = {{{values}}};\n")
