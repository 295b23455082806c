"""The generated parts of the docs (docs/_hooks/generated.py) cover what they claim to, and
the figures of the README and the docs come from the benchmark results, not from typing."""

from __future__ import annotations

import importlib.util
import json
import re
import sys

import pytest

from conftest import REPO

DOCS = REPO / "docs"


@pytest.fixture(scope="module")
def generated():
    spec = importlib.util.spec_from_file_location("docs_generated",
                                                  DOCS / "_hooks" / "generated.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_cli_reference_has_every_command_and_option(generated):
    """Each command has a section, and each of its options appears in its table."""
    from armdyn.cli import COMMANDS, _parser

    text = generated.cli_reference()
    parser = _parser()
    sections = re.split(r"^## ", text, flags=re.MULTILINE)
    for name in COMMANDS:
        section = next(s for s in sections if s.startswith(f"`armdyn {name}`"))
        for action in parser.subcommands[name]._actions:
            for option in action.option_strings:
                if option not in ("-h", "--help"):
                    assert f"`{option}" in section, (name, option)


def test_exit_code_table_has_every_code_and_error_class(generated):
    """Every ExitCode is a row saying when it happens, and every class of EXIT_CODES is named
    in its code's row."""
    from armdyn.cli.exit_codes import EXIT_CODES, ExitCode

    rows = {int(line.split("|")[1]): line for line in generated.exit_codes().splitlines()
            if re.match(r"^\| \d+ ", line)}
    assert set(rows) == {int(code) for code in ExitCode}
    assert {code.name for code in ExitCode} <= set(generated.EXIT_MEANINGS)
    for classes, code in EXIT_CODES:
        for error in classes if isinstance(classes, tuple) else (classes,):
            assert f"`{error.__name__}`" in rows[int(code)]


def test_api_reference_covers_the_public_surface(generated):
    """One mkdocstrings block per name of armdyn.__all__ (and PinocchioReference), no other."""
    import armdyn

    targets = re.findall(r"^::: (\S+)$", generated.api_reference(), re.MULTILINE)
    names = {target.rsplit(".", 1)[1] for target in targets}
    assert names == set(armdyn.__all__) - {"__version__"} | {"PinocchioReference"}
    assert len(targets) == len(names)


def test_every_generated_marker_is_known(generated):
    """A page asks only for parts the hook knows, and expanding replaces the marker."""
    for page in sorted(DOCS.rglob("*.md")):
        for name in generated.MARKER.findall(page.read_text()):
            assert name in generated.GENERATORS, (page, name)
    with pytest.raises(ValueError, match="unknown generated part"):
        generated.expand("<!-- generated: nothing-such -->", "page.md")
    assert "<!-- generated" not in generated.expand("<!-- generated: exit-codes -->")


def test_readme_speed_block_is_the_results_summary():
    """The README's headline tables are what benchmarks/run.py --readme writes from
    benchmarks/results/bench.json (a hand edit, or results without the README, fail)."""
    from armdyn.bench.markdown import speed_summary

    text = (REPO / "README.md").read_text()
    start, end = "<!-- speed:start -->\n", "<!-- speed:end -->"
    block = text[text.index(start) + len(start):text.index(end)]
    document = json.loads((REPO / "benchmarks" / "results" / "bench.json").read_text())
    assert block == speed_summary(document)


def test_benchmark_tables_name_their_machine(generated):
    """The machine line, performance, headline and derivative tables say where and when they
    were measured."""
    document = json.loads(generated.BENCH_JSON.read_text())
    for part in (generated.machine, generated.performance, generated.speed_summary,
                 generated.derivative_figures):
        text = part()
        assert document["machine"]["cpu"] in text and document["created"][:10] in text


def test_docs_speed_figures_are_generated_not_typed():
    """No page (nor the README outside its generated block) holds a typed timing: a µs figure or
    a ratio to Pinocchio typed into a guide goes stale (as Panda's tau_derivatives did)."""
    typed = re.compile(r"\d\s?µs\b|\b0\.\d+×")
    readme = (REPO / "README.md").read_text()
    readme = re.sub(r"<!-- speed:start -->.*<!-- speed:end -->", "", readme, flags=re.S)
    texts = [(page.relative_to(REPO), page.read_text()) for page in sorted(DOCS.rglob("*.md"))]
    found = [f"{name}:{number}: {line.strip()}" for name, text in texts + [("README", readme)]
             for number, line in enumerate(text.splitlines(), 1) if typed.search(line)]
    assert not found, "\n".join(found)


def test_make_snapshot_documents_the_schema_it_writes():
    """make_snapshot's docstring names the schema of the snapshot it returns."""
    from armdyn import make_snapshot
    from armdyn.checks.snapshot import SCHEMA

    doc = make_snapshot.__doc__
    assert SCHEMA in doc
    assert set(re.findall(r"armdyn\.snapshot/\d+", doc)) == {SCHEMA}


def test_sphinx_roles_become_inline_code():
    """The API reference's griffe extension: a role with ~ keeps the last name, else the path."""
    pytest.importorskip("griffe")  # the [docs] extra
    spec = importlib.util.spec_from_file_location("docs_sphinx_roles",
                                                  DOCS / "_hooks" / "sphinx_roles.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.plain("see :func:`~armdyn.arm.load_urdf` and :class:`armdyn.Arm`.") == (
        "see `load_urdf` and `armdyn.Arm`.")


IDENTIFICATION_PARTS = ("identification-panda", "identification-speed", "identification-offsets")


def test_identification_tables_are_the_results_file(generated):
    """The identification guide shows benchmarks/results/identification.md as written from its
    JSON: the file is current with the JSON, and each generated part is a piece of it."""
    results = REPO / "benchmarks" / "results"
    text = (results / "identification.md").read_text()
    document = json.loads((results / "identification.json").read_text())
    assert generated._identification_script().markdown(document) == text
    lines = set(text.splitlines())
    for part in (generated.identification_panda(), generated.identification_speed()):
        assert "|---|" in part and set(part.splitlines()) <= lines
    offsets = generated.identification_offsets()
    fit = next(fit for fit in document["panda"]["fits"] if fit["offsets"])
    assert f"{round(fit['offsets']['panda_joint2'], 2):.2f}" in offsets
    guide = (DOCS / "guides" / "identify.md").read_text()
    for name in IDENTIFICATION_PARTS:
        assert f"<!-- generated: {name} -->" in guide, name


def test_identification_figures_are_generated_not_typed(generated):
    """No page (nor the README) types a percentage or a time of the identification results:
    they come into the guide from benchmarks/results/identification.json when the site is
    built."""
    parts = generated.identification_panda() + generated.identification_speed()
    figures = set(re.findall(r"\b\d+\.\d+ (?:%|s\b)", parts))
    assert len(figures) > 10
    texts = [(page.relative_to(REPO), page.read_text())
             for page in [REPO / "README.md", *sorted(DOCS.rglob("*.md"))]]
    found = [f"{name}:{number}: {figure}" for name, text in texts
             for number, line in enumerate(text.splitlines(), 1)
             for figure in figures if re.search(rf"(?<![\d.]){re.escape(figure)}", line)]
    assert not found, "\n".join(found)


def test_trees_table_is_the_results_with_their_targets(generated, monkeypatch):
    """benchmarks/results/trees.md is what benchmarks/trees_timing.py writes from trees.json
    (a hand edit fails), and every figure over its target, only those, says "(missed)"."""
    spec = importlib.util.spec_from_file_location("trees_timing",
                                                  REPO / "benchmarks" / "trees_timing.py")
    script = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "trees_timing", script)  # its dataclass looks itself up
    spec.loader.exec_module(script)
    document = json.loads((REPO / "benchmarks" / "results" / "trees.json").read_text())
    assert generated.trees_speed() == script.markdown(document)
    assert document["machine"]["cpu"] in generated.trees_speed()
    slower = json.loads(json.dumps(document))
    slower["robots"][0]["per_call"]["M"]["ratio"] = slower["robots"][0]["target"] * 1.01
    for doc in (document, slower):
        lines = script.markdown(doc).splitlines()
        for row in doc["robots"]:
            line = next(text for text in lines if text.startswith(f"| {row['label']} |"))
            over = sum(entry["ratio"] > row["target"] for entry in row["per_call"].values())
            target = row["build_target_s"]
            over += target is not None and row["build_s"] > target
            assert line.count("(missed)") == over, line
