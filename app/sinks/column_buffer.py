"""Preallocated, double-buffered columns: the loop writes rows, a sender thread takes them.

The control loop must not allocate or block on telemetry. :class:`ColumnBuffer` holds two
preallocated row-major float64 tables; each named column is a view into a range of a
table's columns. The loop writes one row per tick into the active table under a lock held
only for the copy (a few µs), and the sender thread swaps the tables under the same lock.
The filled rows are one contiguous block, so they leave the process as raw bytes
(:meth:`take_packed`, ``Connection.send_bytes``: the GIL is released while they are
written) instead of being pickled column by column while the loop waits for the GIL.
:func:`unpack` gives the columns back on the other side. Rows past the capacity (a sender
that fell more than ``capacity`` ticks behind) are counted in ``dropped``, never waited for.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping

import numpy as np

#: (name, first column, row shape) of each field, in table order.
Layout = tuple[tuple[str, int, tuple[int, ...]], ...]


def make_layout(fields: Mapping[str, tuple[int, ...]]) -> tuple[Layout, int]:
    """The fields' places in a row of the table, and the row's width (float64 values)."""
    out, off = [], 0
    for name, shape in fields.items():
        out.append((name, off, tuple(shape)))
        off += math.prod(shape)
    return tuple(out), off


def views(table: np.ndarray, layout: Layout) -> dict[str, np.ndarray]:
    """Named views of ``table`` (rows × width), each ``(rows, *shape)``; no copies."""
    n = table.shape[0]
    out = {}
    for name, off, shape in layout:
        v = table[:, off : off + math.prod(shape)]
        v.shape = (n, *shape)  # a view (raises rather than copy)
        out[name] = v
    return out


def unpack(data: bytes | bytearray | memoryview, layout: Layout, width: int) -> dict[str, np.ndarray]:
    """The columns of rows sent by :meth:`ColumnBuffer.take_packed` (read-only views)."""
    table = np.frombuffer(data, dtype=np.float64).reshape(-1, width)
    return views(table, layout)


class ColumnBuffer:
    """Named float64 columns of ``shape`` per row, ``capacity`` rows, two tables."""

    def __init__(self, fields: Mapping[str, tuple[int, ...]], capacity: int) -> None:
        self.capacity = capacity
        self.layout, self.width = make_layout(fields)
        self._tables = [np.zeros((capacity, self.width)) for _ in range(2)]
        self._sets = [views(t, self.layout) for t in self._tables]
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

    def _swap(self) -> tuple[int, int]:
        with self.lock:
            k, n = self._active, self._n
            self._active ^= 1
            self._n = 0
        return k, n

    def take(self) -> tuple[dict[str, np.ndarray], int]:
        """Swap the tables; returns the filled one's columns and its row count. Only the
        sender calls this, and it must be done with the arrays before its next ``take``."""
        k, n = self._swap()
        return self._sets[k], n

    def take_packed(self) -> tuple[np.ndarray, int]:
        """As :meth:`take`, the filled rows as one C-contiguous (n, width) block."""
        k, n = self._swap()
        return self._tables[k][:n], n
