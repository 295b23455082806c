"""Progress of slow builds: one line to a hook (by default stderr, when it is a terminal)."""

from __future__ import annotations

import sys
import threading
from collections.abc import Callable

# A build that takes longer than this (seconds) tells the progress hook what it is doing.
PROGRESS_AFTER = 1.0


def _terminal(line: str) -> None:
    """The default progress hook: the line on stderr, when that is a terminal."""
    if _on_terminal():
        sys.stderr.write(line + "\n")
        sys.stderr.flush()


_progress_hook: Callable[[str], None] | None = _terminal


def set_progress(hook: Callable[[str], None] | None) -> None:
    """Where slow builds report what they are doing (``"armdyn: ur5 (6 joints): deriving..."``).

    Args:
        hook: called with one line of text (from a timer thread); None turns progress off.
            The default writes to stderr when it is a terminal.
    """
    global _progress_hook
    _progress_hook = hook


class Progress:
    """Tells the progress hook what is happening when a build takes over a second."""

    def __init__(self, what: str):
        self.what = what
        self.stage = "deriving"
        self.shown = False
        self._hook = _progress_hook
        self._timer = None
        if self._hook is not None and (self._hook is not _terminal or _on_terminal()):
            self._timer = threading.Timer(PROGRESS_AFTER, self._show)
            self._timer.daemon = True
            self._timer.start()

    def _show(self):
        self.shown = True
        self._hook(f"armdyn: {self.what}: {self.stage}...")

    def set(self, stage: str):
        """The stage now under way (shown again if the line was already shown)."""
        self.stage = stage
        if self.shown:
            self._show()

    def close(self):
        """Stop the timer (the build is over)."""
        if self._timer is not None:
            self._timer.cancel()


def _on_terminal() -> bool:
    stream = sys.stderr
    return stream is not None and hasattr(stream, "isatty") and stream.isatty()
