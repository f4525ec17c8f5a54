"""SIGINT and SIGTERM arrive between ticks, never inside one.

A Python signal handler runs in the main thread at whatever bytecode it happens to
interrupt. Ctrl-C's ``KeyboardInterrupt`` (or the ``SystemExit(143)`` that ``--rerun``
installs for SIGTERM) raised inside a sink can leave a lock held or a row half written:
a telemetry sink's column buffer stayed locked that way and its ``close()`` then waited
forever for it (a CI run timed out there). While the loop runs, :class:`DeferredSignals`
only notes the signal; the loop hands it to the previous handler at the end of the tick,
with every sink's ``on_tick`` finished. A second one of the same signal is handed on at
once, so a loop stuck inside a tick can still be interrupted.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType, TracebackType
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class DeferredSignals:
    """Context manager: while active (in the main thread, for signals with a Python
    handler), SIGINT and SIGTERM are held until :meth:`deliver`. Elsewhere it does nothing
    (signals can only be handled in the main thread; SIG_DFL and SIG_IGN stay as they are)."""

    def __init__(self) -> None:
        self.pending: list[int] = []
        self._prev: dict[int, Any] = {}

    def __enter__(self) -> DeferredSignals:
        if threading.current_thread() is not threading.main_thread():
            return self
        for sig in SIGNALS:
            prev = signal.getsignal(sig)
            if callable(prev):
                self._prev[sig] = prev
                signal.signal(sig, self._note)
        return self

    def _note(self, signum: int, frame: FrameType | None) -> None:
        if signum in self.pending:  # asked twice: the tick may be stuck, do not wait for it
            self.pending.remove(signum)
            self._prev[signum](signum, frame)
            return
        self.pending.append(signum)

    def deliver(self) -> None:
        """Run the previous handler of each signal noted so far (it may raise)."""
        self._deliver(self._prev)

    def _deliver(self, handlers: dict[int, Any]) -> None:
        while self.pending:
            sig = self.pending.pop(0)
            handlers[sig](sig, None)

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        prev, self._prev = self._prev, {}
        for sig, handler in prev.items():
            signal.signal(sig, handler)
        if exc_type is None:  # noted in the last tick of a loop that then ended by itself
            self._deliver(prev)
