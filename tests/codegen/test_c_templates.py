"""The C targets: ``wrapper.c`` compiled as written with a configuration header, templates whose
fields are all filled, and values (the prepared parameters' size, τ's own kernel) taken from
the objects that wrote the kernels, never read back from the generated text."""

from __future__ import annotations

import shutil
import subprocess
import sysconfig

import numpy as np
import pytest

from armdyn.codegen.c_source import CTarget, c_program_source, outputs, parameter_plan
from armdyn.codegen.extension_source import (
    derivative_units,
    energy_units,
    model_units,
    regressor_units,
)
from armdyn.codegen.template import template_bytes
from armdyn.symbolic.derivatives import derivative_outputs
from armdyn.symbolic.energy import derive_energy_regressors
from armdyn.symbolic.equations import derive
from armdyn.symbolic.regressor import derive_regressor
from conftest import arm_of

MODULE = "armdyn_model_test"


def _parametric():
    arm = arm_of("planar_2r")
    chosen = arm.parameter_map(["link2.mass", "gravity.z"])
    return derive(arm.chain, "fast", arm.parameter_space, chosen)


def _sources():
    """(kind, ExtensionSource) of every family of kernels, plain and parametric."""
    chain = arm_of("planar_2r").chain
    plain, parametric = derive(chain, "fast"), _parametric()
    return [("model", model_units(plain, MODULE)),
            ("parametric model", model_units(parametric, MODULE)),
            ("derivatives", derivative_units(plain, derivative_outputs(plain, fused=True),
                                             MODULE)),
            ("parametric derivatives", derivative_units(
                parametric, derivative_outputs(parametric, fused=True), MODULE)),
            ("regressor", regressor_units(derive_regressor(chain), MODULE)),
            ("energy", energy_units(derive_energy_regressors(chain, split=True), MODULE))]


@pytest.mark.parametrize("kind, source", _sources(), ids=lambda value: str(value)[:24])
def test_wrapper_is_compiled_as_written(kind, source):
    """Every module's wrapper.c is the template itself, byte for byte (no field is filled in
    it), and the header beside it says the model's size and module name."""
    assert source.units["wrapper.c"].encode() == template_bytes("wrapper.c"), kind
    header = source.headers["armdyn_config.h"]
    assert "#define ARMDYN_DOF 2\n" in header and f"PyInit_{MODULE}\n" in header, header


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("kind, source", _sources(), ids=lambda value: str(value)[:24])
def test_every_unit_compiles_with_its_header(kind, source, tmp_path):
    """Each translation unit, the wrapper with its configuration header, compiles warning-free
    (the prototypes the wrapper declares are those the kernels define)."""
    for name, text in {**source.headers, **source.units}.items():
        (tmp_path / name).write_text(text)
    joined = tmp_path / "all.c"  # one unit: a prototype that disagrees is an error
    kernels = [name for name in source.units if name != "wrapper.c"]
    joined.write_text("".join(f'#include "{name}"\n' for name in ["wrapper.c", *kernels]))
    includes = [f"-I{sysconfig.get_paths()['include']}", f"-I{np.get_include()}"]
    done = subprocess.run(["gcc", "-fsyntax-only", "-std=gnu11", "-Wall", "-Werror",
                           "-Wno-unused-function", *includes, str(joined)],
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, f"{kind}: {done.stderr[:2000]}"


def test_prepared_size_comes_from_the_plan():
    """A parametric model's prepared set: the size the wrapper is configured with is the
    parameter plan's, from the object that wrote the kernels."""
    derivation = _parametric()
    source = c_program_source(derivation, CTarget(vector=True))
    size = parameter_plan(derivation, outputs(derivation)).size
    assert source.prepared == size > 1
    header = model_units(derivation, MODULE).headers["armdyn_config.h"]
    assert f"#define ARMDYN_NPREPARED {size}\n" in header
    assert "#define ARMDYN_NPARAM 2\n" in header


@pytest.mark.parametrize("parameters", [None, ["link2.mass", "gravity.z"]])
def test_export_has_no_unfilled_field(parameters, tmp_path):
    """An export (plain and parametric, with derivatives and regressors) holds no template
    field: every ``${...}`` was given."""
    from armdyn.compiled.export import export_c

    header, source = export_c(arm_of("planar_2r"), tmp_path, parameters=parameters)
    for path in (header, source):
        text = path.read_text()
        assert "${" not in text and "@" not in text, path
