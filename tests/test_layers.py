"""The package's layers, read from the source with ``ast`` (nothing is imported).

Stages, each importing only itself and earlier ones:
_version/_toml, errors, chain/description/methods, _files/_provenance/_optional -> urdf
-> symbolic -> codegen -> compiled -> arm/loading -> checks -> identification -> bench -> cli
-> pytest_plugin; the package's ``__init__`` and ``__main__`` are on top. Only
``armdyn/checks/reference.py`` imports pinocchio at module level.
An import inside a function (deferred) of armdyn's own modules or of yourdfpy, sympy, pinocchio
or matplotlib says why on its line or the line above: the import cost, or that the package is
optional.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from conftest import REPO

PACKAGE = REPO / "armdyn"
RANK = {"_version": 0, "_toml": 0, "errors": 0, "chain": 1, "chain_json": 1, "description": 1,
        "methods": 1,
        "_files": 2, "_provenance": 2, "_optional": 2, "urdf": 3, "symbolic": 4, "codegen": 5,
        "compiled": 6, "arm": 7, "loading": 7, "checks": 8, "identification": 9, "bench": 10,
        "cli": 11, "pytest_plugin": 12}
TOP = max(RANK.values()) + 1  # armdyn/__init__.py, armdyn/__main__.py
HEAVY = ("yourdfpy", "sympy", "pinocchio", "matplotlib")
# A deferred import's comment names its cost ("~0.3 s", "costs") or why it may be missing.
REASON = re.compile(r"\d\s*(ms|s|MB)\b|cost|optional|installed|cycle|slow", re.IGNORECASE)
REFERENCE = "armdyn.checks.reference"

# Test -> module -> why that case fails in this branch: other helpers' work in progress, true
# after the merge.


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(REPO).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _stage(module: str) -> int:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__main__":
        return TOP
    return RANK[parts[1]]


def _imports(path: Path):
    """(line, imported module, deferred) of every import in a file, relative ones resolved."""
    tree = ast.parse(path.read_text(), str(path))
    package = _package_of(path)
    deferred_nodes = {id(node) for scope in ast.walk(tree)
                      if isinstance(scope, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
                      for node in ast.walk(scope)}
    seen = set()
    for node in ast.walk(tree):
        deferred = id(node) in deferred_nodes
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, deferred
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            for alias in node.names:
                # `from armdyn import cli` imports the module armdyn.cli; `from armdyn import
                # __version__` only the package.
                target = f"{base}.{alias.name}"
                found = (node.lineno, target if target in MODULES else base, deferred)
                if found not in seen:
                    seen.add(found)
                    yield found


def _package_of(path: Path) -> str:
    parts = list(path.relative_to(REPO).parent.parts)
    return ".".join(parts)


def _armdyn_imports(module: str):
    for line, target, deferred in _imports(MODULES[module]):
        if target == "armdyn" or target.startswith("armdyn."):
            yield line, target, deferred


@pytest.mark.parametrize("module", MODULES)
def test_no_stage_imports_a_later_stage(module):
    """A module imports only its own stage and earlier ones, never the package ``armdyn`` itself
    (whose ``__init__`` imports every stage: ``from armdyn import __version__`` worked only by
    line order; the version is in ``armdyn/_version.py``)."""
    later = []
    for line, target, _ in _armdyn_imports(module):
        if target == "armdyn":
            later.append(f"line {line}: the package armdyn (import from the module instead)")
        elif _stage(target) > _stage(module):
            later.append(f"line {line}: {target}")
    assert not later, f"{module} imports later stages: " + "; ".join(later)


@pytest.mark.parametrize("module", [m for m in MODULES if _stage(m) < RANK["cli"]])
def test_nothing_below_the_cli_imports_it(module):
    """The library never reaches into the command line (its errors and writers are below it)."""
    found = [f"line {line}" for line, target, _ in _armdyn_imports(module)
             if target == "armdyn.cli" or target.startswith("armdyn.cli.")]
    assert not found, f"{module} imports armdyn.cli at " + ", ".join(found)


@pytest.mark.parametrize("module", [m for m in MODULES if m != REFERENCE])
def test_only_the_reference_imports_pinocchio_at_module_level(module):
    """Pinocchio (~0.2 s to import) is loaded at import time by checks/reference.py alone."""
    found = [f"line {line}" for line, target, deferred in _imports(MODULES[module])
             if target.split(".")[0] == "pinocchio" and not deferred]
    assert not found, f"{module} imports pinocchio at module level at " + ", ".join(found)


@pytest.mark.parametrize("module", [REFERENCE])
def test_the_reference_imports_pinocchio(module):
    """checks/reference.py exists and imports pinocchio at module level."""
    assert module in MODULES, f"{module} does not exist"
    assert any(target.split(".")[0] == "pinocchio" and not deferred
               for _, target, deferred in _imports(MODULES[module]))


@pytest.mark.parametrize("module", MODULES)
def test_deferred_imports_name_their_cost(module):
    """A deferred import of armdyn or a heavy dependency has a comment saying why."""
    path = MODULES[module]
    lines = path.read_text().splitlines()
    bare = []
    for line, target, deferred in _imports(path):
        top = target.split(".")[0]
        if not deferred or (top not in HEAVY and top != "armdyn"):
            continue
        if not REASON.search(_comments_of(lines, line)):
            bare.append(f"line {line}: {target}")
    assert not bare, (f"{module}: deferred imports without a comment naming their cost: "
                      + "; ".join(bare))


def _comments_of(lines: list[str], line: int) -> str:
    """The comments on an import's line, the imports right above it and the line above those
    (a comment may head a block of deferred imports)."""
    found = []
    index = line - 1
    while index >= 0:
        text = lines[index]
        found.append(text[text.index("#"):] if "#" in text else "")
        if index < line - 1 and text.strip() and not re.match(r"\s*(import|from)\s", text):
            break
        index -= 1
    return " ".join(found)


SUBPACKAGES = ["armdyn"] + [m for m, p in MODULES.items() if p.name == "__init__.py"
                            and m != "armdyn"]


@pytest.mark.parametrize("module", SUBPACKAGES)
def test_package_init_has_a_sorted_all(module):
    """Each package ``__init__`` re-exports its public names in a sorted ``__all__``."""
    tree = ast.parse(MODULES[module].read_text())
    names = None
    bound = set()
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets):
            names = ast.literal_eval(node.value)
        for target in getattr(node, "targets", []):
            bound.update(n.id for n in ast.walk(target) if isinstance(n, ast.Name))
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            bound.update((a.asname or a.name).split(".")[0] for a in node.names)
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            bound.add(node.name)
    assert names, f"{module} has no __all__ (or an empty one)"
    assert list(names) == sorted(names), f"{module}.__all__ is not sorted"
    assert not set(names) - bound, f"{module}.__all__ names unbound {set(names) - bound}"


ENGINE_ADAPTERS = {"idyntree": "armdyn.checks.engine_idyntree",
                   "mujoco": "armdyn.checks.engine_mujoco"}


@pytest.mark.parametrize("engine", ENGINE_ADAPTERS)
@pytest.mark.parametrize("module", MODULES)
def test_only_an_engine_adapter_imports_its_engine(module, engine):
    """iDynTree and MuJoCo are imported by their own adapter module alone (optional extras)."""
    found = [f"line {line}" for line, target, _ in _imports(MODULES[module])
             if target.split(".")[0] == engine and module != ENGINE_ADAPTERS[engine]]
    assert not found, f"{module} imports {engine} at " + ", ".join(found)


# A command-line flag in a string of the library: ``--tip``, ``--xacro-arg``, ``--armdyn-update``.
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9]+(?:-[a-z0-9]+)*")


def _flags_in_strings(path: Path):
    """(line, flag) of every flag in a string literal that is not a docstring, nor one word of
    another program's argument list (``[compiler, "--version"]``)."""
    tree = ast.parse(path.read_text(), str(path))
    skip = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) and isinstance(
                body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            skip.add(id(body[0].value))
        if isinstance(node, (ast.List, ast.Tuple)):
            skip.update(id(e) for e in node.elts if isinstance(e, ast.Constant)
                        and isinstance(e.value, str) and FLAG.fullmatch(e.value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip:
            for match in FLAG.finditer(node.value):
                yield node.lineno, match.group()


@pytest.mark.parametrize("module", [m for m in MODULES if _stage(m) < RANK["cli"]])
def test_no_command_line_flag_below_the_cli(module):
    """The library's messages name Python arguments (``tip=``), never flags: the command line
    maps them to its flags (armdyn/cli/_flags.py), so a library user reads their own words."""
    found = [f"line {line}: {flag}" for line, flag in _flags_in_strings(MODULES[module])]
    assert not found, f"{module} names command-line flags: " + "; ".join(found)


@pytest.mark.parametrize("module", [m for m in MODULES
                                    if _stage(m) in (RANK["symbolic"], RANK["codegen"],
                                                     RANK["compiled"])])
def test_the_model_stages_do_not_reach_into_the_urdf_reader(module):
    """The symbolic and compiled stages take the model description (chain, joint terms,
    parameters) from the shared stage (armdyn/description.py), not from the URDF reader."""
    found = [f"line {line}: {target}" for line, target, _ in _armdyn_imports(module)
             if target == "armdyn.urdf" or target.startswith("armdyn.urdf.")]
    assert not found, f"{module} imports the URDF reader: " + "; ".join(found)


@pytest.mark.parametrize("module", [m for m in MODULES if _stage(m) != RANK["urdf"]])
def test_only_the_urdf_stage_reads_xml(module):
    """lxml is imported by armdyn/urdf/ alone: the checks hand engines the text it makes."""
    found = [f"line {line}" for line, target, _ in _imports(MODULES[module])
             if target.split(".")[0] == "lxml"]
    assert not found, f"{module} imports lxml at " + ", ".join(found)
