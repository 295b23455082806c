"""Where a result came from: library versions, the CPU, armdyn's git revision.

Recorded in validation reports, snapshots and benchmark results so that a figure can be
traced to what produced it.
"""

from __future__ import annotations

import hashlib
import platform
import subprocess
from pathlib import Path

from armdyn._version import __version__

PACKAGE = Path(__file__).resolve().parent


def versions(extra: tuple[str, ...] = ()) -> dict:
    """Versions of armdyn, its dependencies, Python and ``extra`` distributions.

    Those of armdyn, Pinocchio, SymPy, SymEngine, NumPy and Python, and of the ``extra``
    distributions (e.g. ``("xacro",)``) where installed.
    """
    import numpy
    import pinocchio  # deferred: its import costs ~0.2 s
    import symengine
    import sympy

    out = {"armdyn": __version__, "pinocchio": pinocchio.__version__, "sympy": sympy.__version__,
           "symengine": symengine.__version__, "numpy": numpy.__version__,
           "python": platform.python_version()}
    from importlib import metadata  # deferred: ~20 ms at start-up, needed for reports only

    for name in extra:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_revision() -> str | None:
    """``HEAD`` of the checkout armdyn runs from (``+dirty`` with local changes), if any."""
    try:
        head = subprocess.run(["git", "-C", str(PACKAGE), "rev-parse", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(PACKAGE), "status", "--porcelain", "--",
                                str(PACKAGE)], capture_output=True, text=True,
                               check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("+dirty" if dirty.strip() else "")


def source_fingerprint() -> str:
    """sha256 of armdyn's own source files: a run whose code changed midway is flagged."""
    digest = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        digest.update(str(path.relative_to(PACKAGE)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()
