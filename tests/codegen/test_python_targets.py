"""The Python targets' printer and templates: barriers change no value, the templates' text
outside their regions is copied as written, an unknown target is refused."""

from __future__ import annotations

import dataclasses
import types
from importlib import resources

import numpy as np
import pytest

from armdyn.codegen import python_module
from armdyn.codegen.targets import TARGETS, target
from armdyn.errors import InputError
from conftest import LazyModule, arm_of, needs, random_states

# Imported by the test that runs JAX, not at collection (LazyModule); in float64.
jax = LazyModule("jax", lambda jax: jax.config.update("jax_enable_x64", True))


def _run(text: str):
    module = types.ModuleType("exported")
    exec(compile(text, "<exported>", "exec"), module.__dict__)
    return module


@needs("jax", "needs jax (armdyn[jax])")
def test_barriers_change_no_value(monkeypatch):
    """Barriers every 2 statements (each passing the values used later) give the same bits as
    none: the live values are passed on, none lost."""
    jax.load()  # in float64 before the exported modules run
    model = python_module.PythonModel(arm_of("planar_2r").chain)
    q, dq, ddq = random_states(arm_of("planar_2r"), 2, seed=1)
    modules = []
    for every in (0, 2):
        monkeypatch.setitem(TARGETS, "jax", dataclasses.replace(TARGETS["jax"],
                                                                barrier_every=every))
        text = model.source("jax")
        assert ("= _barrier((" in text) == bool(every)
        modules.append(_run(text))
    for name in ("M", "C", "tau", "ddq", "tau_derivatives", "regressor"):
        arguments = {"M": (q,), "C": (q, dq)}.get(name, (q, dq, ddq))
        plain, barred = (getattr(m, name)(*arguments) for m in modules)
        for a, b in zip(jax.tree_util.tree_leaves(plain), jax.tree_util.tree_leaves(barred)):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)


@pytest.mark.parametrize("lang", sorted(TARGETS))
def test_the_template_outside_its_regions_is_copied_as_written(lang):
    """Every line of the template outside the ``# armdyn: NAME`` regions is in the module, in
    order; the regions' markers are not."""
    template = (resources.files("armdyn.codegen") / "templates" / target(lang).template
                ).read_text()
    text = python_module.module_source(arm_of("planar_2r").chain, lang)
    kept, inside = [], False
    for line in template.splitlines():
        if line.startswith("# armdyn: "):
            inside = line != "# armdyn: end"
            continue
        if not inside:
            kept.append(line)
    lines = iter(text.splitlines())
    assert all(any(line == other for other in lines) for line in kept)
    assert "# armdyn:" not in text


def test_a_template_without_a_region_and_an_unknown_target_are_refused():
    """A region missing from a template is an error, not a module without it; lang='matlab'
    names the targets."""
    with pytest.raises(ValueError, match="regions"):
        python_module._fill("import jax\n", {"functions": "def f(): pass\n"})
    with pytest.raises(InputError, match="lang='matlab'.*jax, torch, casadi"):
        target("matlab")
