"""TOML reading: the standard library's ``tomllib`` (Python 3.11+), else ``tomli`` (3.10).

``pyproject.toml`` installs ``tomli`` on Python 3.10 only; the two have the same API.
"""

from __future__ import annotations

import sys

if sys.version_info >= (3, 11):
    import tomllib as toml
else:  # pragma: no cover - Python 3.10 only
    import tomli as toml

__all__ = ["toml"]
