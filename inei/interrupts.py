"""Ctrl-C that is never lost.

Python turns SIGINT into a ``KeyboardInterrupt`` wherever the main thread happens to be. If
that is inside a C callback (numba's compiler calls back into Python through ctypes), the
exception is printed as "ignored" and swallowed, and the render goes on as if no key had
been pressed. :func:`install` makes SIGINT also set a flag, which the progressive render
loop and the CLI's handler read with :func:`requested`, so a swallowed Ctrl-C still stops
the render and gives exit status 130, and CPython's "Exception ignored" report of it is left out.
"""
from __future__ import annotations

import signal
import sys
import threading

_requested = threading.Event()


def _on_sigint(signal_number, frame):
    _requested.set()
    raise KeyboardInterrupt


def _quiet_swallowed_interrupts(unraisable, report=sys.unraisablehook):
    """CPython's hook for exceptions it cannot raise, less those that are a swallowed Ctrl-C:
    the flag holds it, and the CLI says "interrupted" once instead of a traceback."""
    if not isinstance(unraisable.exc_value, KeyboardInterrupt):
        report(unraisable)


def install() -> None:
    """Handle SIGINT by setting the flag and raising ``KeyboardInterrupt`` (main thread only),
    and leave out of stderr the Ctrl-C that CPython swallows in a C callback."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _on_sigint)
        if sys.unraisablehook is not _quiet_swallowed_interrupts:
            sys.unraisablehook = _quiet_swallowed_interrupts


def requested() -> bool:
    """True once Ctrl-C was pressed since the process started (or since :func:`clear`)."""
    return _requested.is_set()


def clear() -> None:
    """Forget an earlier Ctrl-C (for tests and long-lived processes)."""
    _requested.clear()
