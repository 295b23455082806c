"""tests/long_tests.txt names tests that exist (a renamed test would silently run again in the
README's command), and the README's command leaves a listed test out."""

from __future__ import annotations

import re

import pytest

from conftest import REPO, long_tests


def test_every_long_test_names_a_test_function_of_a_test_file():
    chosen = long_tests()
    assert chosen
    for node in sorted(chosen):
        path, _, name = node.partition("::")
        function = name.split("[", 1)[0]
        source = REPO / path
        assert source.is_file(), f"tests/long_tests.txt: {node}: no file {path}"
        assert re.search(rf"^def {re.escape(function)}\(", source.read_text(), re.MULTILINE), (
            f"tests/long_tests.txt: {node}: {path} has no test {function}")


@pytest.mark.parametrize("listed", sorted(long_tests())[:1])
def test_the_first_listed_test_is_deselected_by_the_readme_command(listed, pytestconfig):
    """Under the README's command (-m 'not slow') a listed test is not collected to run."""
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0",
                           "-p", "no:cacheprovider", listed], cwd=REPO, capture_output=True,
                          text=True, timeout=300)
    assert "1 deselected" in done.stdout, done.stdout[-2000:]
