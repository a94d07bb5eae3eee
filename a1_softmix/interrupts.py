"""The training's SIGINT/SIGTERM handler: one interrupt, then quiet while it saves."""

from __future__ import annotations

import atexit
import signal


def interrupt_once(signum, frame) -> None:
    """Handler for SIGINT and SIGTERM: raise KeyboardInterrupt once, then ignore both.

    ``timeout -s TERM`` signals the whole process group, and a user may press Ctrl-C twice;
    a second signal must not cut short the checkpoint save or the workers' shutdown. Ignored
    by a Python handler, not SIG_IGN: a second signal already caught by the C handler when
    SIG_IGN is set raises "Signal 15 ignored due to race condition".
    """
    signal.signal(signal.SIGINT, ignore_signal)
    signal.signal(signal.SIGTERM, ignore_signal)
    atexit.register(ignore_at_exit)
    raise KeyboardInterrupt


def ignore_signal(signum, frame) -> None:
    """The handler after the first interrupt: nothing."""


def ignore_at_exit() -> None:
    """At exit, after an interrupt: hand both signals to the kernel as ignored.

    Interpreter shutdown resets every signal with a Python handler to its default action, so a
    second signal that arrives after a quick save, while the process exits, would kill it with
    -15 instead of exit 130. SIG_IGN survives shutdown, and no Python code is left to race.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
