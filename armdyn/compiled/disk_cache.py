"""The on-disk cache of built kernels: entries, their checks, and a lock per entry.

The cache (``ARMDYN_CACHE_DIR``, default ``~/.cache/armdyn``; empty turns it off) holds one
folder per build request under ``models/``, named by its key (which the chain's content, the
backend, the method and the armdyn version determine; parsed chains are under ``chains/``,
see :mod:`armdyn.loading`). Entries are written to a temporary folder and renamed into place, so
concurrent builders never see a half-written entry; an entry whose checksum or loading fails
is evicted and rebuilt. Objects every model's extension shares (its ``wrapper.c``, compiled
once per configuration) are entries of ``objects/``. Processes building the same entry at
once take its lock in turn (``locks/``, an advisory ``flock`` released when the process
ends), so the later ones load what the first built.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

from armdyn._files import cache_dir, cache_writable

try:  # POSIX; elsewhere (Windows) concurrent builders each build, as before
    import fcntl
except ImportError:  # pragma: no cover - not on Linux or macOS
    fcntl = None  # type: ignore[assignment]

CACHE_FORMAT = 1


def models_folder() -> Path | None:
    """The cache's ``models/`` folder, or None when the cache is off."""
    root = cache_dir()
    return root / "models" if root is not None else None


def objects_folder() -> Path | None:
    """The cache's ``objects/`` folder (compiled units models share), or None.

    None: the cache is off or cannot be written.
    """
    root = cache_dir()
    if root is None:
        return None
    folder = root / "objects"
    return folder if cache_writable(folder) else None


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes, hex."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def writable(root: Path | None) -> str | None:
    """``root`` when a build folder can be made in it, else None (the system's temp folder).

    A cache folder that cannot be written is said once (:func:`armdyn._files.cache_writable`).
    """
    if root is None or not cache_writable(root):
        return None
    return str(root)


@contextlib.contextmanager
def entry_lock(root: Path | None, key: str,
               on_wait: Callable[[], None] | None = None) -> Iterator[bool]:
    """Hold the cross-process lock of the entry ``key`` (yields whether a lock is held).

    ``on_wait()`` is called first when another process holds it. None is held when the cache
    is off or cannot be written (the build then goes on alone).
    """
    if root is None or fcntl is None or not cache_writable(root.parent / "locks"):
        yield False
        return
    try:
        handle = open(root.parent / "locks" / f"{key}.lock", "a+b")  # noqa: SIM115 - held below
    except OSError:
        yield False
        return
    with handle:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            if on_wait is not None:
                on_wait()
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield True
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def read_entry(entry: Path, check: Callable[[dict], bool], load: Callable[[Path], object]):
    """What ``load(artifact)`` gives of a cache entry, or None (the entry is then evicted).

    ``check(meta)``: whether the entry's ``meta.json`` is that of the kernels asked for.
    """
    meta_path = entry / "meta.json"
    if not meta_path.exists():
        return None
    try:
        meta = json.loads(meta_path.read_text())
        artifact = entry / meta["artifact"]
        if (meta.get("format") != CACHE_FORMAT or not check(meta)
                or file_sha256(artifact) != meta["sha256"]):
            raise ValueError("stale or corrupt entry")
        return load(artifact)
    except Exception:  # any problem with an entry: rebuild, never trust it
        evict(entry)
        return None


def write_meta(folder: Path, artifact: Path, meta: dict) -> None:
    """The entry's ``meta.json``: ``meta`` with the format, the artifact and its checksum."""
    meta = {"format": CACHE_FORMAT, **meta, "artifact": artifact.name,
            "sha256": file_sha256(artifact)}
    (folder / "meta.json").write_text(json.dumps(meta, indent=1))


def store(folder: Path, entry: Path, timings: dict) -> None:
    """Move a finished build into the cache atomically; a concurrent winner is kept."""
    meta_path = folder / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["timings"] = timings
    meta_path.write_text(json.dumps(meta, indent=1))
    staged = entry.parent / f".{entry.name}.{uuid.uuid4().hex}"
    try:
        shutil.copytree(folder, staged)
        os.replace(staged, entry) if not entry.exists() else shutil.rmtree(staged)
    except OSError:
        # Another process renamed its identical entry first, or the cache is read-only.
        shutil.rmtree(staged, ignore_errors=True)


def evict(entry: Path) -> None:
    """Remove a cache entry (renamed away first, so no reader sees it half-deleted)."""
    trash = entry.parent / f".trash.{entry.name}.{uuid.uuid4().hex}"
    try:
        os.replace(entry, trash)
        shutil.rmtree(trash, ignore_errors=True)
    except OSError:
        pass
