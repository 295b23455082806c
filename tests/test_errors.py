"""Every exception armdyn raises is a specific class of armdyn.errors with its own exit code."""

from __future__ import annotations

import ast
import inspect

import pytest

from armdyn import errors
from armdyn.cli.exit_codes import EXIT_CODES
from conftest import REPO

CLASSES = [c for _, c in inspect.getmembers(errors, inspect.isclass)
           if issubclass(c, errors.ArmdynError) and c is not errors.ArmdynError]


def _bare_raises(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call):
            called = node.exc.func
            if isinstance(called, ast.Name) and called.id == "ArmdynError":
                yield node.lineno


@pytest.mark.parametrize("path", sorted((REPO / "armdyn").rglob("*.py")),
                         ids=lambda p: str(p.relative_to(REPO)))
def test_no_bare_armdyn_error_is_raised(path):
    """A failure raises a subclass, so that its exit code says what kind it is."""
    found = list(_bare_raises(path))
    assert not found, f"{path.relative_to(REPO)} raises a bare ArmdynError at lines {found}"


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_error_class_has_an_exit_code_row(cls):
    """Each class is covered by a row of EXIT_CODES other than the ArmdynError fallback."""
    rows = [classes if isinstance(classes, tuple) else (classes,) for classes, _ in EXIT_CODES]
    assert any(issubclass(cls, c) for row in rows for c in row if c is not errors.ArmdynError)
