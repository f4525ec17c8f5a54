"""Preallocated, double-buffered columns: the loop writes rows, a sender thread takes them.

The control loop must not allocate or block on telemetry. :class:`ColumnBuffer` holds two
sets of preallocated arrays; the loop writes one row per tick into the active set under a
lock held only for the copy (a few µs), and the sender thread swaps the sets under the same
lock and reads the filled rows at leisure. Rows past the capacity (a sender that fell more
than ``capacity`` ticks behind) are counted in ``dropped``, never waited for.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping

import numpy as np


class ColumnBuffer:
    """Named float64 columns of ``shape`` per row, ``capacity`` rows, two sets."""

    def __init__(self, fields: Mapping[str, tuple[int, ...]], capacity: int) -> None:
        self.capacity = capacity
        self._sets = [{k: np.zeros((capacity, *shape)) for k, shape in fields.items()} for _ in range(2)]
        self._active = 0
        self._n = 0
        self.lock = threading.Lock()
        self.dropped = 0

    def begin_row(self) -> tuple[dict[str, np.ndarray], int] | None:
        """Acquire the lock and return (columns, row) to write; None (lock released) when
        full. The caller writes the row and calls :meth:`end_row`."""
        self.lock.acquire()
        i = self._n
        if i >= self.capacity:
            self.dropped += 1
            self.lock.release()
            return None
        return self._sets[self._active], i

    def end_row(self) -> None:
        self._n += 1
        self.lock.release()

    def take(self) -> tuple[dict[str, np.ndarray], int]:
        """Swap the sets; returns the filled one and its row count. Only the sender calls
        this, and it must be done with the returned arrays before its next ``take``."""
        with self.lock:
            filled, n = self._sets[self._active], self._n
            self._active ^= 1
            self._n = 0
        return filled, n
