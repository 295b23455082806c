"""The version is written once, in ``armdyn/_version.py``; packaging and every module read it
(the layer test forbids ``from armdyn import __version__`` below the package)."""

from __future__ import annotations

import warnings

import armdyn
from armdyn._version import __version__
from conftest import REPO


def test_pyproject_reads_the_version_from_the_package():
    """pyproject declares the version dynamic and setuptools resolves it to ``_version``'s."""
    from setuptools.config.pyprojecttoml import read_configuration

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "[tool.setuptools] ... is still beta"
        static = read_configuration(REPO / "pyproject.toml", expand=False)["project"]
        project = read_configuration(REPO / "pyproject.toml", expand=True)["project"]
    assert "version" not in static and "version" in static["dynamic"]
    assert project["version"] == __version__ == armdyn.__version__
