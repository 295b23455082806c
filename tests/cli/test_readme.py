"""The README's two set-up commands are what CI runs and what the project offers."""

from __future__ import annotations

import re

from conftest import REPO


def _commands():
    text = (REPO / "README.md").read_text()
    return re.findall(r"```sh\n(.+?)\n```", text)


def test_readme_has_the_two_setup_commands():
    """First the main job (validate the design arm), then the tests."""
    main, tests = _commands()[:2]
    assert main.endswith("armdyn validate urdf/design_arm.urdf")
    assert "pytest" in tests


def test_ci_runs_the_readme_test_command_verbatim():
    """.ci/run contains the README's test command as one line."""
    tests = _commands()[1]
    assert tests in (REPO / ".ci" / "run").read_text().splitlines()


def test_ci_runs_the_slow_tests_the_readme_command_leaves_out():
    """pyproject's addopts deselect the tests marked slow (so the README's command stays
    short); .ci/run runs exactly those as a step of its own, so CI checks every test."""
    import shlex

    from armdyn._toml import toml

    options = toml.loads((REPO / "pyproject.toml").read_text())["tool"]["pytest"][
        "ini_options"]
    addopts = shlex.split(options["addopts"])
    assert addopts[addopts.index("-m") + 1] == "not slow"
    assert any(line.startswith("slow:") for line in options["markers"])
    assert ".venv/bin/python -m pytest -q -m slow" in (REPO / ".ci" / "run").read_text(
        ).splitlines()


CI_GUIDE = REPO / "docs" / "guides" / "ci.md"


def _workflows() -> list[dict]:
    """The CI examples of the CI guide: GitHub Actions, then GitLab CI."""
    yaml = __import__("pytest").importorskip("yaml")
    return [yaml.safe_load(block)
            for block in re.findall(r"```yaml\n(.+?)\n```", CI_GUIDE.read_text(), re.S)]


def _workflow() -> dict:
    return _workflows()[0]


def test_ci_example_can_report_and_caches_within_bounds():
    """The GitHub Actions example: checks: write for the JUnit report, a pip cache, a --tip,
    and a model cache key without restore-keys (a new key starts empty, so it cannot grow)."""
    workflow = _workflow()
    assert workflow["permissions"]["checks"] == "write"
    steps = workflow["jobs"]["dynamics"]["steps"]
    python = next(s for s in steps if s.get("uses", "").startswith("actions/setup-python"))
    assert python["with"]["cache"] == "pip"
    cache = next(s for s in steps if s.get("uses", "").startswith("actions/cache"))
    assert "restore-keys" not in cache["with"] and "ARMDYN" in cache["with"]["key"]
    assert any("armdyn validate" in s.get("run", "") and "--tip" in s["run"] for s in steps)


def test_gitlab_example_reports_both_steps_and_fails_on_either():
    """The GitLab CI example: JUnit reports kept whatever the outcome, check run after a
    failed validate, and the job's status the worse of the two."""
    job = _workflows()[1]["dynamics"]
    assert job["artifacts"]["when"] == "always" and job["artifacts"]["reports"]["junit"]
    script = job["script"]
    validate = next(i for i, line in enumerate(script) if line.startswith("armdyn validate"))
    check = next(i for i, line in enumerate(script) if line.startswith("armdyn check"))
    assert validate < check and script[-1] == "exit $status"
    assert all(script[i].endswith("|| status=1") for i in (validate, check))


def test_readme_has_platform_notes():
    """Linux, macOS and Windows each have a note (Windows: no Pinocchio wheel on PyPI)."""
    text = (REPO / "README.md").read_text()
    start = text.index("### Platforms")
    section = text[start:text.index("\n## ", start)]
    assert "**Linux**" in section and "**macOS**" in section and "sysconfig" in section
    assert "**Windows**" in section and "WSL" in section and "conda" in section


def test_user_facing_text_names_equations_not_numbers():
    """No "eq. 16", "issue 11" or "this machine": the equations and conventions are named."""
    pattern = re.compile(r"\beqs?\. ?\d|\bequations? \d|\bissue #?\d|this machine|report's eq",
                         re.IGNORECASE)
    files = [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md")),
             *sorted((REPO / "examples").glob("*.py")),
             *sorted((REPO / "urdf").glob("*.toml")), REPO / "urdf" / "generate.py",
             *sorted((REPO / "armdyn").rglob("*.py")), *sorted((REPO / "armdyn").rglob("*.c"))]
    found = [f"{path.relative_to(REPO)}:{number}: {line.strip()}" for path in files
             for number, line in enumerate(path.read_text().splitlines(), 1)
             if pattern.search(line)]
    assert not found, "\n".join(found)
