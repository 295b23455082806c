"""Every Python and shell code block of the docs and the README runs, or says why it does not.

Each page runs in a fresh folder holding copies of ``urdf/`` and ``examples/`` (so that what a
block writes never lands in the repository): its Python blocks in one namespace, in order; its
shell blocks line by line, ``armdyn ...`` through :func:`armdyn.cli.main` and ``python FILE ...``
in-process. A line ``$ command`` is followed by the command's expected output, where ``...``
stands for any text (on a line of its own: for any lines). A block that cannot run has
``<!-- not run: REASON -->`` on the line before its fence. Compiled models come from the test
session's cache (``conftest.py``), so a page costs what its own commands cost.
"""

from __future__ import annotations

import contextlib
import io
import re
import runpy
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from armdyn.cli import main
from conftest import REPO

PAGES = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]
FENCE = re.compile(r"^(?P<indent> *)```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$",
                   re.MULTILINE | re.DOTALL)
NOT_RUN = re.compile(r"<!-- not run: (?P<reason>[^>]*\S)\s*-->\s*$")
PYTHON = {"python", "py", "pycon"}
SHELL = {"sh", "bash", "shell", "console"}
COPIED = ("urdf", "examples")


@dataclass
class Block:
    page: Path
    line: int
    lang: str
    code: str
    reason: str | None  # why it is not run; None: it runs

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(REPO)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of a page, with the reason given before those that do not run."""
    text = page.read_text()
    found = []
    for match in FENCE.finditer(text):
        before = text[:match.start()].rstrip("\n").rsplit("\n", 1)[-1]
        reason = NOT_RUN.search(before)
        indent = len(match.group("indent"))
        code = "\n".join(line[indent:] for line in match.group("body").splitlines())
        found.append(Block(page, text.count("\n", 0, match.start()) + 1, match.group("lang"),
                           code, reason.group("reason") if reason else None))
    return found


def runnable(page: Path) -> list[Block]:
    return [b for b in blocks(page) if b.lang in PYTHON | SHELL and b.reason is None]


def test_every_page_is_found_and_every_runnable_block_runs_or_says_why():
    """The pages are read; a Python or shell block either runs here or gives its reason, and a
    reason marker stands only before a block that would run (so none is stale)."""
    assert len(PAGES) > 15
    for page in PAGES:
        text = page.read_text()
        markers = len(re.findall(r"^ *<!-- not run:", text, re.MULTILINE))
        marked = [b for b in blocks(page) if b.reason is not None]
        assert markers == len(marked), f"{page}: a 'not run' marker is not before a fence"
        for block in marked:
            assert block.lang in PYTHON | SHELL, f"{block.where}: 'not run' before {block.lang}"
    assert sum(len(runnable(page)) for page in PAGES) > 15


def _expected_matches(expected: list[str], actual: list[str]) -> bool:
    """``...`` alone on a line matches any lines; within a line, any text."""
    pattern = "".join(r"(?:.*\n)*?" if line.strip() == "..." else
                      ".*".join(re.escape(part) for part in line.rstrip().split("...")) + r"\n"
                      for line in expected)
    text = "".join(line.rstrip() + "\n" for line in actual)
    return re.fullmatch(pattern, text) is not None


def _commands(code: str) -> list[tuple[str, list[str]]]:
    """(command, expected output lines) of a shell block; continuation lines joined."""
    lines = code.replace("\\\n", " ").splitlines()
    prompts = any(line.startswith("$ ") for line in lines)
    commands: list[tuple[str, list[str]]] = []
    for line in lines:
        if prompts and not line.startswith("$ "):
            commands[-1][1].append(line)
        elif line.strip():
            commands.append((line.removeprefix("$ "), []))
    return commands


def _run_command(command: str, where: str) -> tuple[int, str]:
    words = shlex.split(command, comments=True)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        if words[0] == "armdyn":
            code = main(words[1:])
        elif words[0] == "python" and words[1:2] != ["-m"]:
            argv, sys.argv = sys.argv, words[1:]
            try:
                runpy.run_path(words[1], run_name="__main__")
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
            finally:
                sys.argv = argv
        else:
            pytest.fail(f"{where}: the docs test runs only 'armdyn ...' and 'python FILE ...'; "
                        f"mark the block '<!-- not run: REASON -->': {command}")
    return code, out.getvalue() + err.getvalue()


def _run_shell(block: Block) -> None:
    for command, expected in _commands(block.code):
        code, output = _run_command(command, block.where)
        assert code == 0, f"{block.where}: `{command}` exited {code}:\n{output}"
        if expected:
            assert _expected_matches(expected, output.splitlines()), (
                f"{block.where}: `{command}` printed\n{output}\nexpected\n" + "\n".join(expected))


PAGES_WITH_CODE = [page for page in PAGES if runnable(page)]


@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=lambda p: str(p.relative_to(REPO)))
def test_code_blocks_of_the_page_run(page, tmp_path, monkeypatch):
    """Python blocks in one namespace, shell commands exit 0 and print what the page shows."""
    for folder in COPIED:
        shutil.copytree(REPO / folder, tmp_path / folder,
                        ignore=shutil.ignore_patterns("__pycache__", "*.dyn.json"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(tmp_path / "examples"))
    namespace: dict = {"__name__": "__docs__"}
    for block in runnable(page):
        if block.lang in PYTHON:
            with contextlib.redirect_stdout(io.StringIO()):
                exec(compile(block.code, block.where, "exec"), namespace)
        else:
            _run_shell(block)


def test_expected_output_matching():
    """``...`` matches lines and text; a different line does not match."""
    assert _expected_matches(["a ... c", "...", "z"], ["a b c", "x", "y", "z"])
    assert _expected_matches(["a", "...", "z"], ["a", "z"])
    assert not _expected_matches(["a ... c", "z"], ["a b c", "y"])
    assert not _expected_matches(["PASS"], ["FAIL"])


def test_readme_links_into_the_docs_exist():
    """Every relative link of the README names a file of the repository."""
    text = (REPO / "README.md").read_text()
    links = re.findall(r"\]\(((?!https?:)[^)#\s]+)(?:#[^)]*)?\)", text)
    assert links
    missing = [link for link in links if not (REPO / link).exists()]
    assert not missing, missing


def test_readme_tour_commands_are_the_identification_guides():
    """The README's identification commands are the guide's, which tests/test_examples.py runs."""
    def commands(path: Path) -> list[str]:
        shell = [b for b in blocks(path) if b.lang == "sh" and "armdyn excite" in b.code][0]
        return [" ".join(shlex.split(c, comments=True)) for c, _ in _commands(shell.code)
                if c.startswith(("armdyn excite", "python examples/identify", "armdyn identify"))]

    tour = commands(REPO / "README.md")
    guide = commands(REPO / "docs" / "guides" / "identify.md")
    assert tour and tour == guide[:len(tour)]
