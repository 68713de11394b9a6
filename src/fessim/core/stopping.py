"""Stopping a run from outside: Ctrl-C, SIGTERM (what Slurm sends at a time-out) and SIGHUP all end it
as 'interrupted', with everything recorded so far written, and the exit code saying which signal it was.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

# Exit codes of the shell's convention, 128 + the signal number.
EXIT_CODE_BY_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGHUP: 129}


class Stopped(KeyboardInterrupt):
    """A stop signal, raised where the run is, so it ends as Ctrl-C does (the loop catches
    KeyboardInterrupt); `signal_number` says which."""

    def __init__(self, signal_number: int):
        super().__init__(signal.Signals(signal_number).name)
        self.signal_number = signal_number


def stop_name(stop: KeyboardInterrupt) -> str:
    """'the user' for Ctrl-C, else the signal's name, e.g. 'SIGTERM'."""
    return signal.Signals(stop.signal_number).name if isinstance(stop, Stopped) else "the user"


class StopSignals:
    """The stop signals received within `stop_signals_interrupt()`, and the exit code they ask for."""

    def __init__(self):
        self.received: list[int] = []

    @property
    def exit_code(self) -> int:
        """130 for Ctrl-C (or nothing received), 143 for SIGTERM, 129 for SIGHUP."""
        return EXIT_CODE_BY_SIGNAL[self.received[-1]] if self.received else EXIT_CODE_BY_SIGNAL[signal.SIGINT]


@contextmanager
def stop_signals_interrupt():
    """Within the block, SIGTERM and SIGHUP raise Stopped as Ctrl-C raises KeyboardInterrupt;
    yields the StopSignals that records them."""
    signals = StopSignals()

    def handler(signal_number, frame):
        signals.received.append(signal_number)
        raise Stopped(signal_number)

    previous = {number: signal.signal(number, handler) for number in (signal.SIGTERM, signal.SIGHUP)}
    try:
        yield signals
    finally:
        for number, old in previous.items():
            signal.signal(number, old)


@contextmanager
def stop_signals_deferred():
    """Hold Ctrl-C, SIGTERM and SIGHUP while the block runs, so a stop never lands half-way through
    it (e.g. after a chunk is written but before it is marked written); a signal received meanwhile
    acts as the block ends, through the handler it would have met. Python runs signal handlers in the
    main thread only, so elsewhere the block simply runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.getsignal(number) for number in EXIT_CODE_BY_SIGNAL}
    previous = {number: handler for number, handler in previous.items() if handler is not None}  # not Python's
    received: list[tuple[int, object]] = []
    for number in previous:
        signal.signal(number, lambda number, frame: received.append((number, frame)))
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        for number, frame in received:
            handler = previous[number]
            if callable(handler):
                handler(number, frame)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(number)
