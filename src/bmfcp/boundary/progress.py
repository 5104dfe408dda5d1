"""A live status line for long work: which step a command is on and for how long.

``bmfcp run`` and ``make demo`` trim, compile and fly for seconds to minutes; on a terminal they
say what they are doing on one line of stderr, rewritten in place four times a second
(``seaplane-landing: flying 60 s of flight ... 7 s``) and erased when the step is done, so the
output a user keeps (stdout, files) is the same with or without it. Off when stderr is not a
terminal (CI logs, pipes, the tests), with ``--quiet``, and with ``BMFCP_PROGRESS=off``.
"""
from __future__ import annotations

import os
import sys
import threading
import time


def wanted(stream=None, quiet: bool = False) -> bool:
    """Whether a live line should be shown on ``stream`` (default stderr)."""
    if quiet or os.environ.get("BMFCP_PROGRESS", "").strip().lower() == "off":
        return False
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):          # (a closed or foreign stream)
        return False


class Status:
    """``with Status("carrier-landing") as st: st.phase("trimming"); ...``: the label, the current
    phase and the seconds spent in it, redrawn by a daemon thread while enabled; a no-op when not
    (:func:`wanted`)."""

    def __init__(self, label: str, *, enabled: bool | None = None, stream=None, interval_s: float = 0.25):
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = wanted(self.stream) if enabled is None else bool(enabled)
        self.interval_s = interval_s
        self._text = ""
        self._since = time.monotonic()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = None
        self._width = 0

    def phase(self, text: str) -> None:
        """Start a new phase (its clock starts at zero)."""
        with self._lock:
            self._text, self._since = text, time.monotonic()
        self._draw()

    def clear(self) -> None:
        """Erase the line until the next phase (before a line of ordinary output)."""
        self.phase("")

    def _draw(self, clear: bool = False) -> None:
        if not self.enabled:
            return
        with self._lock:
            clear = clear or not self._text
            if clear and not self._width:
                return
            line = "" if clear else f"{self.label}: {self._text} ... {time.monotonic() - self._since:.0f} s"
            pad = max(0, self._width - len(line))
            self._width = len(line)
        try:
            self.stream.write("\r" + line + " " * pad + ("\r" if clear else ""))
            self.stream.flush()
        except (OSError, ValueError):
            self.enabled = False

    def _loop(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._draw()

    def __enter__(self) -> "Status":
        if self.enabled:
            self._thread = threading.Thread(target=self._loop, name="bmfcp-status", daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self._draw(clear=True)


#: the status of a caller that asked for none
QUIET = Status("", enabled=False)


def elapsed(seconds: float) -> str:
    """``42.3 s``, ``3 min 05 s``: a duration as a person reads it."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s"


__all__ = ["Status", "QUIET", "wanted", "elapsed"]
