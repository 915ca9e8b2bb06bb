"""A progress bar on stderr for long work; silent with ``--quiet``.

The bar is redrawn in place (``\r``); :func:`end_line` ends a bar left drawn by work that stopped
part-way, so that an error message starts its own line.
"""

from __future__ import annotations

import sys
import time


class Progress:
    """Call with the fraction done (0..1); ``close()`` ends the line.

    Redrawn at most every 0.1 s; nothing is written when ``quiet``.
    """

    def __init__(self, label: str, *, quiet: bool = False, width: int = 30):
        self.label, self.quiet, self.width = label, quiet, width
        self._last = 0.0
        self._drawn = False

    def __call__(self, fraction: float) -> None:
        now = time.monotonic()
        if self.quiet or (now - self._last < 0.1 and fraction < 1.0):
            return
        self._last = now
        filled = int(round(self.width * min(max(fraction, 0.0), 1.0)))
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {100 * fraction:3.0f}%")
        sys.stderr.flush()
        self._drawn = True
        _drawn.add(self)

    def close(self) -> None:
        if self._drawn and not self.quiet:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self._drawn = False
        _drawn.discard(self)


_drawn: set[Progress] = set()
"""Bars whose line is still open on stderr."""


def end_line() -> None:
    """End the line of any bar still drawn (work that stopped part-way)."""
    for bar in list(_drawn):
        bar.close()


def stages(subject: str, *, quiet: bool = False):
    """Return ``bar(label)``: a fresh Progress "LABEL SUBJECT" for each stage of a work, ending the one before."""
    current: list[Progress] = []

    def bar(label: str) -> Progress:
        for old in current:
            old.close()
        current[:] = [Progress(f"{label} {subject}", quiet=quiet)]
        return current[0]

    return bar
