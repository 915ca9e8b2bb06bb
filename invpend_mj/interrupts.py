"""SIGINT and SIGTERM end a command cleanly: both raise :class:`Interrupted`, a KeyboardInterrupt that carries
the signal.

:func:`handled` installs the handlers for the duration of a CLI command (and restores the
previous ones), so every ``except BaseException`` / ``finally`` on the way out removes its
temporary files and folders, and a run's log is finished with every row it had (``simulate.run``, ``McapWriter``).
:func:`deferred` holds both signals back (under :func:`handled`) while a block of output is written,
so a file is never cut inside a record; a signal that arrives meanwhile is raised when the block ends.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from pathlib import Path

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM: the signal, and where the work was (a run's time, the log it finished)."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__()
        self.signum = signum
        self.sim_time: float | None = None
        self.log: Path | None = None


def interrupted(exc: KeyboardInterrupt) -> Interrupted:
    """Return ``exc`` as an Interrupted (a plain KeyboardInterrupt is SIGINT's)."""
    return exc if isinstance(exc, Interrupted) else Interrupted()


def signal_of(exc: KeyboardInterrupt) -> signal.Signals:
    """Return the signal behind an interruption (SIGINT for a plain KeyboardInterrupt)."""
    return signal.Signals(interrupted(exc).signum)


def exit_status(exc: KeyboardInterrupt) -> int:
    """Return the shell's status for a command ended by a signal: 128 + its number (130, 143)."""
    return 128 + int(signal_of(exc))


def describe(exc: KeyboardInterrupt) -> str:
    """Return the one line that says where an interruption left the work (its signal, a run's time, a finished log)."""
    exc = interrupted(exc)
    how = f"interrupted ({signal_of(exc).name})"
    if exc.sim_time is not None:
        how += f" at t = {exc.sim_time:g} s"
    return f"{how}; log finished as {exc.log}" if exc.log else f"{how}; no partial file left"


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


_holding: list[int] | None = None
"""While a :func:`deferred` block runs: the signals that arrived in it, in order (None outside one)."""


def _raise(signum: int, frame) -> None:
    if _holding is not None:  # inside a deferred block: raised when it ends
        _holding.append(signum)
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back inside the block (under :func:`handled`); one that arrived is raised
    (as Interrupted) when the block ends.

    The handler looks at the block's state rather than a signal mask: Python runs a signal's handler
    some bytecodes after the signal came, so one that came just before the block is held too (a mask
    would let it raise inside). Blocks nest: the outermost one holds, and raises at its end.
    """
    global _holding
    if _holding is not None or threading.current_thread() is not threading.main_thread():
        yield  # nested, or a thread that the signals never reach
        return
    _holding = []
    try:
        yield
    finally:
        held, _holding = _holding, None
        if held:
            raise Interrupted(held[0])
