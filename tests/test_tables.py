"""One table per concept: the quantities, the derivation methods (read with ``ast`` and run)."""

from __future__ import annotations

import ast

import pytest

from armdyn.bench.workload import TIMED, TIMED_DERIVATIVES
from armdyn.checks.snapshot import SNAPSHOT_QUANTITIES
from armdyn.cli.exit_codes import ExitCode, exit_code
from armdyn.compiled import DERIVATIVE_QUANTITIES, QUANTITIES, compile_dynamics
from armdyn.errors import InputError
from armdyn.methods import METHODS
from armdyn.symbolic.equations import derive
from armdyn.symbolic.sympy_view import SYMBOLIC_QUANTITIES
from conftest import REPO, arm_of

# A name bound at module level -> the one module that may bind it.
ONE_DEFINITION = {"QUANTITIES": "armdyn/compiled/quantities.py", "METHODS": "armdyn/methods.py",
                  "compare": "armdyn/checks/user_model.py"}


def _bound_at_top(path):
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            yield node.name
        for target in getattr(node, "targets", []):
            yield from (n.id for n in ast.walk(target) if isinstance(n, ast.Name))


@pytest.mark.parametrize("name", ONE_DEFINITION)
def test_one_definition(name):
    """``QUANTITIES``, ``METHODS`` and ``compare`` are each defined by one module (others import
    it, or name their own table after what it holds)."""
    found = sorted(str(path.relative_to(REPO)) for path in (REPO / "armdyn").rglob("*.py")
                   if name in _bound_at_top(path))
    assert found == [ONE_DEFINITION[name]]


def test_every_quantity_list_names_the_table():
    """The lists of snapshots, derivations and benchmarks are names from the one table."""
    names = {quantity.name for quantity in QUANTITIES + DERIVATIVE_QUANTITIES}
    for listed in (SNAPSHOT_QUANTITIES, SYMBOLIC_QUANTITIES, TIMED, TIMED_DERIVATIVES):
        assert set(listed) <= names, listed


def test_an_unknown_method_is_a_usage_error_everywhere():
    """derive and compile_dynamics refuse an unknown method alike: InputError, exit 2."""
    chain = arm_of("pendulum").chain
    assert METHODS == ("fast", "christoffel")
    for build in (derive, compile_dynamics):
        with pytest.raises(InputError, match=r"unknown method 'lagrange'; valid: fast, "
                                              "christoffel") as caught:
            build(chain, method="lagrange")
        assert exit_code(caught.value) == ExitCode.USAGE
