"""The translation units of a CPython extension module: the kernels, and ``wrapper.c``.

``wrapper.c`` (a template without fields) is compiled as written; what differs between
modules (the name, the model's size, which family of kernels it wraps) is the header
``armdyn_config.h`` beside it, written from an :class:`ExtensionConfig`. The kernels'
translation units come from :mod:`armdyn.codegen.c_source` and
:mod:`armdyn.codegen.derivative_source`, with the values the wrapper needs (the prepared
parameters' size, whether τ is a kernel of its own) taken from the objects that wrote them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from armdyn.chain import is_virtual_free_flyer
from armdyn.codegen.c_source import CTarget, c_program_source
from armdyn.codegen.derivative_source import c_derivative_program
from armdyn.codegen.template import template_bytes
from armdyn.symbolic.equations import EquationsOfMotion
from armdyn.symbolic.regressor import RegressorProgram

__all__ = ["CONFIG_HEADER", "FREE_FLYER_HEADER", "KINDS", "ExtensionConfig", "ExtensionSource",
           "derivative_units", "energy_units", "free_flyer_text", "model_units",
           "regressor_units", "wrapper_text"]

# The headers wrapper.c includes, written beside it in the build folder (the second for a
# free flyer only).
CONFIG_HEADER = "armdyn_config.h"
FREE_FLYER_HEADER = "armdyn_free_flyer.h"
# The families of kernels a module wraps, and the macro wrapper.c selects each by.
KINDS = {"model": None, "derivatives": "ARMDYN_DERIVATIVES", "regressor": "ARMDYN_REGRESSOR",
         "energy": "ARMDYN_ENERGY"}
# The extension's kernels: the armdyn_ names wrapper.c declares, with two-state versions.
EXTENSION = CTarget(prefix="armdyn_", storage="", vector=True)


@dataclass(frozen=True)
class ExtensionConfig:
    """What ``wrapper.c`` is compiled with for one module (its ``armdyn_config.h``).

    Attributes:
        module: the module's name (a C identifier).
        dof: joints (n).
        kind: one of :data:`KINDS`.
        parameters: a parametric model's parameters (k), 0 for none.
        prepared: the values its ``armdyn_prepare`` computes from them, 0 for none.
        tau_kernel: the model's τ is a kernel of its own (with a two-state version), not
            assembled from M, C and g.
        width: the regressor's columns (``kind="regressor"``).
        free_flyer: the model is a free flyer's virtual chain (:func:`armdyn.chain.
            is_virtual_free_flyer`): the wrapper adds the free flyer's entries
            (``bind_free_flyer``), which map its state in C. Written only when set, so that
            every other module's header and wrapper are the same as without it.
    """

    module: str
    dof: int
    kind: str = "model"
    parameters: int = 0
    prepared: int = 0
    tau_kernel: bool = False
    width: int = 0
    free_flyer: bool = False

    def header(self) -> str:
        """The text of ``armdyn_config.h``."""
        lines = ["/* The configuration of wrapper.c for one extension module (written by "
                 "armdyn.codegen.extension_source). */",
                 f'#define ARMDYN_MODULE_NAME "{self.module}"',
                 f"#define ARMDYN_MODULE_INIT PyInit_{self.module}",
                 f"#define ARMDYN_DOF {self.dof}",
                 f"#define ARMDYN_NPARAM {self.parameters}",
                 f"#define ARMDYN_NPREPARED {max(self.prepared, 1)}",
                 f"#define ARMDYN_TAU_KERNEL {int(self.tau_kernel)}"]
        if self.free_flyer:
            lines.append("#define ARMDYN_FREE_FLYER 1")
        macro = KINDS[self.kind]
        if macro is not None:
            lines.append(f"#define {macro}" + (f" {self.width}" if self.kind == "regressor"
                                               else ""))
        return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class ExtensionSource:
    """An extension module's translation units (in link order) and the header beside them."""

    config: ExtensionConfig
    units: dict[str, str] = field(default_factory=dict)

    @property
    def headers(self) -> dict[str, str]:
        """{file name: text} of the headers the units include from their folder.

        A free flyer's module also gets :data:`FREE_FLYER_HEADER`: the state map the C export
        shares (``templates/free_flyer.c``, :func:`free_flyer_text`).
        """
        headers = {CONFIG_HEADER: self.config.header()}
        if self.config.free_flyer:
            headers[FREE_FLYER_HEADER] = free_flyer_text()
        return headers


def wrapper_text() -> str:
    """``wrapper.c`` as written (the same for every module)."""
    return template_bytes("wrapper.c").decode()


def free_flyer_text() -> str:
    """``templates/free_flyer.c`` as written (shared by ``wrapper.c`` and the C export).

    A free flyer's state map and functions on its virtual chain's kernels.
    """
    return template_bytes("free_flyer.c").decode()


def model_units(derivation: EquationsOfMotion, module: str) -> ExtensionSource:
    """The model's module: M, g, C, τ, ddq (scalar and two-state kernels) and the wrapper."""
    source = c_program_source(derivation, EXTENSION)
    free_flyer = is_virtual_free_flyer(derivation.chain) and not derivation.parameters
    config = ExtensionConfig(module, derivation.chain.dof, "model", len(derivation.parameters),
                             source.prepared, tau_kernel="tau" in source.kernels,
                             free_flyer=free_flyer)
    return ExtensionSource(config, {"kernels.c": source.text(), "wrapper.c": wrapper_text(),
                                    "kernels_x2.c": source.paired})


def derivative_units(derivation: EquationsOfMotion, kernels: dict, module: str) -> ExtensionSource:
    """The derivative functions' module (``kernels`` from ``derivative_outputs``)."""
    source = c_derivative_program(derivation, kernels, EXTENSION)
    config = ExtensionConfig(module, derivation.chain.dof, "derivatives",
                             len(derivation.parameters), source.prepared)
    return ExtensionSource(config, {"derivatives.c": source.text(),
                                    "wrapper.c": wrapper_text(),
                                    "derivatives_x2.c": source.paired})


def regressor_units(program: RegressorProgram, module: str) -> ExtensionSource:
    """The module of the regressor Y of a :class:`~armdyn.symbolic.regressor.RegressorProgram`."""
    source = c_program_source(program, EXTENSION)
    width = len(program.kernels["Y"]) // program.chain.dof
    config = ExtensionConfig(module, program.chain.dof, "regressor", width=width)
    return ExtensionSource(config, {"regressor.c": source.text(), "wrapper.c": wrapper_text(),
                                    "regressor_x2.c": source.paired})


def energy_units(program: RegressorProgram, module: str) -> ExtensionSource:
    """The module of the energy regressors y_T (kernel ``T``) and y_V (``V``)."""
    source = c_program_source(program, EXTENSION)
    config = ExtensionConfig(module, program.chain.dof, "energy")
    return ExtensionSource(config, {"energy.c": source.text(), "wrapper.c": wrapper_text(),
                                    "energy_x2.c": source.paired})
