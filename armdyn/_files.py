"""Files armdyn writes: the cache folder, atomic writes, and files a user named.

The cache (``ARMDYN_CACHE_DIR``, default ``$XDG_CACHE_HOME/armdyn`` or ``~/.cache/armdyn``;
empty turns it off) is only a cache: a folder that cannot be written is skipped, never an
error. A file the user named (``--json PATH``, ``-o DIR``) that cannot be written is an error.
"""

from __future__ import annotations

import os
import tempfile
import uuid
import warnings
from pathlib import Path

from armdyn.errors import ArmdynWarning, UsageError

_WARNED: set = set()


def cache_dir() -> Path | None:
    """The cache folder, or None when ``ARMDYN_CACHE_DIR`` is set to the empty string.

    A ``ARMDYN_CACHE_DIR`` that is an existing file (not a folder) turns the cache off too,
    with an :class:`~armdyn.errors.ArmdynWarning` naming it (once per path).
    """
    value = os.environ.get("ARMDYN_CACHE_DIR")
    if value is not None:
        if not value.strip():
            return None
        path = Path(value)
        if path.exists() and not path.is_dir():
            if value not in _WARNED:
                _WARNED.add(value)
                warnings.warn(f"ARMDYN_CACHE_DIR={value}: that is a file, not a folder; "
                              "compiled models are not cached (give a folder, or '' to turn "
                              "the cache off)", ArmdynWarning, stacklevel=2)
            return None
        return path
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "armdyn"


def cache_writable(root: Path) -> bool:
    """Whether files can be made below ``root`` (a folder of the cache), made if absent.

    When they cannot (a read-only mount, a pseudo-filesystem, a path below a regular file),
    an :class:`~armdyn.errors.ArmdynWarning` says so, once per folder: nothing built is kept,
    so every run builds again. Entries already there are still read.
    """
    try:
        root.mkdir(parents=True, exist_ok=True)
        os.rmdir(tempfile.mkdtemp(prefix=".armdyn-probe-", dir=root))
        return True
    except OSError as exc:
        once = ("unwritable", str(root.parent))  # one warning for chains/ and models/
        if once not in _WARNED:
            _WARNED.add(once)
            value = os.environ.get("ARMDYN_CACHE_DIR")
            where = f"ARMDYN_CACHE_DIR={value}" if value else f"the cache folder {root.parent}"
            warnings.warn(f"{where}: cannot write {root} ({exc.strerror or exc}); compiled "
                          "models are not cached, so every run builds them again (set "
                          "ARMDYN_CACHE_DIR to a writable folder, or to '' to turn the cache "
                          "off)", ArmdynWarning, stacklevel=2)
        return False


def atomic_write(path: Path, text: str, *, must_succeed: bool = False) -> None:
    r"""Write a file so that readers see the old content or the new, never a part.

    Args:
        path: the file; text: its content (UTF-8, ``\n`` line ends).
        must_succeed: raise the OSError when the file cannot be written; otherwise it is
            skipped (for the cache, which is only a cache).
    """
    temporary = path.parent / f".{path.name}.{uuid.uuid4().hex}"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(temporary, "w", encoding="utf-8", newline="\n") as out:
            out.write(text)
        os.replace(temporary, path)
    except OSError:
        if temporary.exists():
            temporary.unlink()
        if must_succeed:
            raise


def _named(option: str, path) -> str:
    """The path as a message names it: ``name='path'``, ``FLAG path`` or the path alone.

    ``option`` is a Python argument as ``"name="``, a command-line flag (``-o``, ``--json``),
    or ``""`` (a file the library names itself, e.g. in a folder it was given).
    """
    if not option:
        return str(path)
    return f"{option}{str(path)!r}" if option.endswith("=") else f"{option} {path}"


def write_output(path, text: str, option: str) -> None:
    """Write a file the user named; one clear line (:class:`UsageError`) when impossible.

    ``option``: how messages name the path: the Python argument as ``"name="`` (library
    callers), or the command line's flag.
    """
    check_output(path, option)
    try:
        Path(path).write_text(text)
    except OSError as exc:
        raise UsageError(f"{_named(option, path)}: cannot write it ({exc.strerror}); give a path "
                         "in an existing, writable folder") from exc


def check_output(path, option: str) -> None:
    """Refuse now (one :class:`UsageError` line) a file the user named that cannot be written.

    A command checks its output paths before its work, so that a long run does not fail at its
    end: the path must not be a folder, and its folder must exist and be writable.
    """
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{_named(option, path)}: is a folder; give the path of a file to write")
    _check_folder(path.parent, path, option)


def check_output_folder(path, option: str) -> None:
    """Like :func:`check_output` for a folder the command writes files into (made if absent)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{_named(option, path)}: is a file, not a folder; give a folder to "
                         "write into")
    _check_folder(path if path.is_dir() else path.parent, path, option)


def _check_folder(folder: Path, path: Path, option: str) -> None:
    if not folder.is_dir():
        raise UsageError(f"{_named(option, path)}: cannot write it (folder {folder} does not "
                         "exist); "
                         "give a path in an existing, writable folder")
    if not os.access(folder, os.W_OK):
        raise UsageError(f"{_named(option, path)}: cannot write it (folder {folder} is not "
                         "writable); "
                         "give a path in an existing, writable folder")
