"""SIGINT and SIGTERM during long runs: the library's one signal mechanism, in two parts.

* :func:`stop_on_signals` turns a signal into an :class:`Interrupted` exception in
  the main thread, so a command stops at once and cleanly (``python -m thesislib``
  prints how to resume).
* :func:`deferred_interrupts` holds the signals while a group of writes must
  complete together (a checkpoint's files) and delivers them after; inside
  :func:`stop_on_signals`, that delivery raises :class:`Interrupted` once the
  writes are whole.

A signal the process was started ignoring (SIGINT for a background job of a
script, say) stays ignored by both. Both touch handlers in the main thread only.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Interrupted", "stop_on_signals", "deferred_interrupts"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM during a run."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _install(handler) -> dict:
    """Install ``handler`` for the signals not ignored; returns the previous handlers."""
    return {sig: signal.signal(sig, handler) for sig in _SIGNALS if signal.getsignal(sig) is not signal.SIG_IGN}


def _restore(previous: dict) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, signal.SIG_DFL if handler is None else handler)


@contextlib.contextmanager
def stop_on_signals():
    """SIGINT and SIGTERM raise :class:`Interrupted` in the main thread (the handlers are restored after)."""
    def stop(signum, frame):
        raise Interrupted(signum)

    previous = _install(stop)
    try:
        yield
    finally:
        _restore(previous)


@contextlib.contextmanager
def deferred_interrupts():
    """Hold SIGINT and SIGTERM until the block is done, then deliver them (main thread only).

    A signal that arrived is delivered even if the block failed: the user's interrupt wins.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous: dict = {}
    try:
        previous = _install(lambda signum, frame: pending.append(signum))
        yield
    finally:
        _restore(previous)
        if pending:
            signal.raise_signal(pending[0])
