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
