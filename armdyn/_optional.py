"""Optional packages imported when a feature first needs them."""

from __future__ import annotations

from armdyn.errors import MissingDependencyError


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (files, no display).

    Raises:
        MissingDependencyError: matplotlib is not installed (with the command that installs it).
    """
    try:  # deferred: matplotlib is optional and its import costs ~0.3 s
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # (optional, as above)
    except ImportError as exc:
        raise MissingDependencyError("plots need matplotlib: pip install 'armdyn[bench]' "
                                     "(or pip install matplotlib)") from exc
    return plt
