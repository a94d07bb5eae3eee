"""The training's SIGINT/SIGTERM handler: one interrupt, then quiet while it saves; and the
handler of a process whose children do the work (a Hydra multirun's launcher): pass the
interrupt on to them once and wait for them, so each saves before it exits."""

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


class ForwardToChildren:
    """SIGINT/SIGTERM handler of a parent that waits on children: the first signal goes on to
    every descendant as SIGINT (what Ctrl-C sends the whole process group; a second one reaching a
    training is ignored by ``interrupt_once``, the physics workers ignore SIGINT), later ones do
    nothing, and no KeyboardInterrupt is raised, so the parent keeps waiting for the children
    (joblib would kill them on one). ``fired``: whether a signal came."""

    def __init__(self) -> None:
        self.fired = False

    def install(self) -> "ForwardToChildren":
        signal.signal(signal.SIGINT, self)
        signal.signal(signal.SIGTERM, self)
        return self

    def __call__(self, signum, frame) -> None:
        if self.fired:
            return
        self.fired = True
        import psutil

        for child in psutil.Process().children(recursive=True):
            try:
                child.send_signal(signal.SIGINT)
            except psutil.Error:  # gone already
                pass
