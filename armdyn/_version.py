"""armdyn's version, defined here alone (``pyproject.toml`` reads it; every module imports it)."""

__version__ = "0.2.0"
