"""One interrupt flag for the whole process: a signal is an interrupt, never a result.

:func:`install` (called by :func:`motionopt.cli.main`) makes SIGINT and SIGTERM set the
flag and raise :class:`~motionopt.errors.Interrupted`. Raised in Python code, that
exception simply propagates. Raised while C code runs (a CasADi integrator calls back
into Python to check for Ctrl-C), the library turns it into its own ``RuntimeError``
("rhs failed: KeyboardInterrupt") and the call looks like a failed integration. The
flag is what survives that: the place that turns a failure into a result
(:mod:`motionopt.plant.simulate`'s failure path, a failed sweep point) calls
:func:`raise_if_interrupted` first, so that every caller (black box, collocation,
sweeps, export) sees the interrupt, not an infeasible design.

:func:`install` also gates ``sys.stderr``: once a signal is received, what the rest of
the run would print there (CasADi's "rhs failed: KeyboardInterrupt", a progress bar's
last state) is dropped, so that the CLI's own line is the only one; the CLI writes that
line to :func:`unwrapped_stderr`.

:func:`deferred` holds signals back for a few lines that must not be cut in two (the
renames that publish a set of result files); the signal is raised when it ends.
:func:`hold_to_exit` holds them for the rest of the command, once its results are
complete: a signal then comes too late to stop it (it would cut between the published
files and the exit code: exit 130 with the new files in place).
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from motionopt.errors import Interrupted

__all__ = [
    "HANDLED_SIGNALS",
    "install",
    "pending",
    "raise_if_interrupted",
    "deferred",
    "hold_to_exit",
    "reset",
    "unwrapped_stderr",
]

#: The signals that stop a command cleanly (exit 128 + signum: 130, 143).
HANDLED_SIGNALS: tuple[int, ...] = (signal.SIGINT, signal.SIGTERM)

_state: dict[str, Any] = {"signum": None, "defer": 0, "held": None}


def pending() -> int | None:
    """The first signal received since :func:`install` (or :func:`reset`), else None."""
    return _state["signum"]


def raise_if_interrupted() -> None:
    """Raise :class:`Interrupted` if a signal was received (even one a library swallowed).

    Call it where a failure is about to become a result (a failed simulation, a failed
    sweep point): an interrupt must not be reported as either.
    """
    signum = _state["signum"]
    if signum is not None:
        raise Interrupted(signum)


def reset() -> None:
    """Forget a received signal and any hold (a new command run in the same process)."""
    _state["signum"] = None
    _state["held"] = None
    _state["defer"] = 0


def hold_to_exit() -> None:
    """Hold SIGINT/SIGTERM back until the command ends (its results are complete; see
    the module doc): a signal that arrives later only sets the flag, never raises.
    :func:`install` (the next command) lifts the hold."""
    _state["defer"] += 1


def _handler(signum: int, frame: Any) -> None:
    if _state["signum"] is None:
        _state["signum"] = signum
    if _state["defer"] == 0:
        raise Interrupted(signum)
    _state["held"] = signum


class _StderrGate:
    """``sys.stderr`` that goes quiet once a signal is received (see the module doc)."""

    def __init__(self, stream: Any) -> None:
        self.unwrapped = stream

    def write(self, text: str) -> int:
        if _state["signum"] is None:
            return self.unwrapped.write(text)
        return len(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.unwrapped, name)


def unwrapped_stderr() -> Any:
    """The stream under the gate (for the one line that reports the interrupt)."""
    return getattr(sys.stderr, "unwrapped", sys.stderr)


def install() -> Callable[[], None]:
    """Route SIGINT and SIGTERM to the flag and gate ``sys.stderr``; returns a function
    restoring the old handlers and stream.

    Only the main thread can set handlers; elsewhere (a test calling ``main`` from a
    thread) nothing is installed and the returned function does nothing.
    """
    reset()
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    old = {s: signal.signal(s, _handler) for s in HANDLED_SIGNALS}
    stream = sys.stderr
    sys.stderr = _StderrGate(stream)

    def restore() -> None:
        for s, h in old.items():
            signal.signal(s, h)
        if isinstance(sys.stderr, _StderrGate):
            sys.stderr = sys.stderr.unwrapped

    return restore


@contextmanager
def deferred(*, raise_at_end: bool = True) -> Iterator[None]:
    """Hold SIGINT/SIGTERM back inside the block; raise one that arrived when it ends.

    A signal received before the block (being handled already) is not raised again;
    with ``raise_at_end=False`` (the last clean-up of a process) none is.
    """
    _state["defer"] += 1
    try:
        yield
    finally:
        _state["defer"] -= 1
    held = _state["held"]
    if _state["defer"] == 0 and held is not None:
        _state["held"] = None
        if raise_at_end:
            raise Interrupted(held)
