"""SIGINT and SIGTERM end a command cleanly: both raise KeyboardInterrupt, which carries the signal.

:func:`handled` installs the handlers for the duration of a CLI command (and restores the
previous ones), so every ``except BaseException`` / ``finally`` on the way out removes its
temporary files and folders, and a run's log keeps what it had (``simulate.run``, ``McapWriter``).
:func:`deferred` holds both signals back while a block of output is written, so a file is never
cut inside a record; a signal that arrives meanwhile is raised when the block ends.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _raise(signum: int, frame) -> None:
    exc = KeyboardInterrupt()
    exc.signum = signum
    raise exc


def signal_of(exc: KeyboardInterrupt) -> signal.Signals:
    """Return the signal behind an interruption (SIGINT for a plain KeyboardInterrupt)."""
    return signal.Signals(getattr(exc, "signum", signal.SIGINT))


def exit_status(exc: KeyboardInterrupt) -> int:
    """Return the shell's status for a command ended by a signal: 128 + its number (130, 143)."""
    return 128 + int(signal_of(exc))


def describe(exc: KeyboardInterrupt) -> str:
    """Return the one line that says where an interruption left the work (its signal, a run's time, a kept log)."""
    how = f"interrupted ({signal_of(exc).name})"
    if hasattr(exc, "sim_time"):
        how += f" at t = {exc.sim_time:g} s"
    partial = getattr(exc, "partial", None)
    return f"{how}; partial log kept as {partial}" if partial else f"{how}; no partial file left"


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """Raise KeyboardInterrupt (with ``signum``) on SIGINT and SIGTERM inside the block (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back inside the block; one that arrived is raised after it."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
