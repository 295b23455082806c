"""Files armdyn writes: the cache folder, atomic writes, and files a user named.

The cache (``ARMDYN_CACHE_DIR``, default ``$XDG_CACHE_HOME/armdyn`` or ``~/.cache/armdyn``;
empty turns it off) is only a cache: a folder that cannot be written is skipped, never an
error. A file the user named (``--json PATH``, ``-o DIR``) that cannot be written is an error.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

from armdyn.errors import UsageError


def cache_dir() -> Path | None:
    """The cache folder, or None when ``ARMDYN_CACHE_DIR`` is set to the empty string."""
    value = os.environ.get("ARMDYN_CACHE_DIR")
    if value is not None:
        return Path(value) if value.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "armdyn"


def atomic_write(path: Path, text: str) -> None:
    """Write a file so that readers see the old content or the new, never a part; a cache
    that cannot be written is skipped (it is only a cache)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.parent / f".{path.name}.{uuid.uuid4().hex}"
        temporary.write_text(text)
        os.replace(temporary, path)
    except OSError:
        pass


def write_output(path, text: str, option: str) -> None:
    """Write a file the user named; one clear line (:class:`UsageError`) when impossible."""
    try:
        Path(path).write_text(text)
    except OSError as exc:
        raise UsageError(f"{option} {path}: cannot write it ({exc.strerror}); give a path in an "
                         "existing, writable folder") from exc
